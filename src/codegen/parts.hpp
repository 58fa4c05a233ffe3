#pragma once
// Internal to codegen/: the generated C's parts, one type per part of the
// C++ Controller (control/estimators.hpp, control/laws.hpp). Each writes its
// state, its constants, its reset and its share of the step; the generator
// (controller.cpp) composes the chosen estimator's and law's code as the
// Controller composes the parts, and a new kind of part is a new type here.

#include <fmt/format.h>

#include <memory>
#include <string>
#include <string_view>

#include "cpdip/codegen/controller.hpp"
#include "cpdip/control/controller.hpp"

namespace cpdip::codegen::detail {

/// A constant as a C literal of exactly the value the C++ uses: hexadecimal
/// (C99 6.4.4.2), the double's bits or the float nearest it.
struct Literal {
  Precision precision;
  std::string operator()(double v) const {
    if (precision == Precision::kDouble) return fmt::format("{:a}", v);
    return fmt::format("{:a}f", static_cast<float>(v));
  }
  /// the same value in decimal, for the comment beside it
  std::string Decimal(double v) const {
    if (precision == Precision::kDouble) return fmt::format("{:.17g}", v);
    return fmt::format("{:.9g}", static_cast<double>(static_cast<float>(v)));
  }
};

/// "* /" can not end a comment early: a scenario's text is quoted in them
inline std::string Safe(std::string s) {
  for (std::size_t i; (i = s.find("*/")) != std::string::npos;) s.replace(i, 2, "* /");
  return s;
}

/// What every part writes with: the controller, the names, the arithmetic.
struct Context {
  const ControllerParams& c;
  const SupervisorLimits& limits;
  Literal lit;
  std::string P, U;  ///< the prefix, and in upper case
  std::string real;  ///< the arithmetic's typedef
  std::string zero;  ///< 0 as a literal of it
  std::string rig;   ///< where the rig came from, for the comments
  bool dbl = true;
  /// `text` with its names {P}, {U}, {real} and {zero} (and `extra`,
  /// fmt::arg("name", value)) put in: the generated code's named arguments
  template <class... Extra>
  std::string Code(std::string_view text, const Extra&... extra) const {
    return fmt::format(fmt::runtime(text), fmt::arg("P", P), fmt::arg("U", U),
                       fmt::arg("real", real), fmt::arg("zero", zero), extra...);
  }
  /// `static const real name[n] = {...};` under the comment `what`
  template <class Values>
  void Array(std::string& o, const std::string& name, const Values& values, std::size_t n,
             const std::string& what) const {
    o += "/* " + what + " */\n";
    o += fmt::format("static const {} {}[{}] = {{", real, name, n);
    for (std::size_t i = 0; i < n; ++i) {
      o += fmt::format("{}\n    {} /* {} */", i ? "," : "", lit(values[i]), lit.Decimal(values[i]));
    }
    o += "};\n";
  }
};

class LawCode;

/// An estimator's code. In the step, e[0..2] hold the period's readings (SI)
/// and r the law's reference of the period (a pointer to six numbers; only
/// a law with one declares it).
class EstimatorCode {
 public:
  virtual ~EstimatorCode() = default;
  /// the members of the state struct
  virtual std::string Fields(const Context& x) const = 0;
  /// its constants, and the static functions its step calls
  virtual void Constants(const Context& x, const LawCode& law, std::string& o) const = 0;
  virtual void Functions(const Context& x, std::string& o) const = 0;
  /// in P_reset: its memory at rest on the counts
  virtual void Reset(const Context& x, const LawCode& law, std::string& o) const = 0;
  /// in P_step: e[3..5] (and e[0..2] for a model), and v from the law
  virtual void Estimate(const Context& x, const LawCode& law, std::string& o) const = 0;
  /// at the step's end: the command the drive got
  virtual void Applied(const Context& x, std::string& o) const = 0;
};

/// A law's code: v from the estimate e.
class LawCode {
 public:
  virtual ~LawCode() = default;
  /// the schedule tracked, or null
  virtual const TrackingSchedule* plan() const = 0;
  virtual void Constants(const Context& x, std::string& o) const = 0;
  /// in P_step before the estimate: the period's index k (and reference r)
  virtual void Begin(const Context& x, std::string& o) const = 0;
  /// statements setting v from e (and out->planned)
  virtual void Feedback(const Context& x, std::string& o) const = 0;
  /// after v: the test signal (or nothing)
  virtual void WithSignal(const Context& x, std::string& o) const = 0;
  /// the stationary law's expression -K (e - x_ref), StateFeedback's order
  static std::string StationaryExpression(const Context& x);
};

/// The parts of `c`, as the Controller chooses them; InputError for a kind
/// the generated C does not have (the EKF, the ideal loop).
std::unique_ptr<EstimatorCode> EstimatorCodeFor(const ControllerParams& c);
std::unique_ptr<LawCode> LawCodeFor(const ControllerParams& c);

}  // namespace cpdip::codegen::detail
