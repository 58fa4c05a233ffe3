// The compiled part of the Python module: cpdip._cpdip (docs/python.md).

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <optional>

#include "common.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/io/rig_file.hpp"
#include "cpdip_version.hpp"

namespace cpdip::py {

std::string TypeName(const pyb::handle& v) {
  return pyb::str(pyb::type::handle_of(v).attr("__name__")).cast<std::string>();
}

pyb::object FromJson(const nlohmann::json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::null:
      return pyb::none();
    case nlohmann::json::value_t::boolean:
      return pyb::bool_(j.get<bool>());
    case nlohmann::json::value_t::number_integer:
      return pyb::int_(j.get<std::int64_t>());
    case nlohmann::json::value_t::number_unsigned:
      return pyb::int_(j.get<std::uint64_t>());
    case nlohmann::json::value_t::number_float:
      return pyb::float_(j.get<double>());
    case nlohmann::json::value_t::string:
      return pyb::str(j.get<std::string>());
    case nlohmann::json::value_t::array: {
      pyb::list out;
      for (const auto& e : j) out.append(FromJson(e));
      return out;
    }
    case nlohmann::json::value_t::object: {
      pyb::dict out;
      for (const auto& [k, v] : j.items()) out[pyb::str(k)] = FromJson(v);
      return out;
    }
    default:
      return pyb::none();
  }
}

namespace {

// a float array of any shape from anything numpy reads as numbers
pyb::array_t<double> AsDoubles(const pyb::handle& v, std::string_view what) {
  try {
    return pyb::array_t<double, pyb::array::c_style | pyb::array::forcecast>::ensure(v);
  } catch (const pyb::error_already_set&) {
  }
  throw InputError(fmt::format("{}: expected numbers", what));
}

}  // namespace

Eigen::MatrixXd ToMatrix(const pyb::handle& v, std::string_view what, Eigen::Index rows,
                         Eigen::Index cols) {
  if (v.is_none()) throw InputError(fmt::format("{}: expected numbers, got None", what));
  pyb::array_t<double> a = AsDoubles(v, what);
  if (!a) throw InputError(fmt::format("{}: expected numbers", what));
  Eigen::Index r = 0, c = 0;
  if (a.ndim() == 0) {
    r = c = 1;
  } else if (a.ndim() == 1) {
    // a vector: a column, or a row when a row is what is asked for
    r = a.shape(0);
    c = 1;
    if (rows == 1) std::swap(r, c);
  } else if (a.ndim() == 2) {
    r = a.shape(0);
    c = a.shape(1);
  } else {
    throw InputError(fmt::format("{}: expected a matrix, got {} dimensions", what, a.ndim()));
  }
  if ((rows >= 0 && r != rows) || (cols >= 0 && c != cols)) {
    throw InputError(fmt::format("{}: expected {} x {}, got {} x {}", what,
                                 rows >= 0 ? std::to_string(rows) : std::string("n"),
                                 cols >= 0 ? std::to_string(cols) : std::string("n"), r, c));
  }
  if (r == 0 || c == 0) throw InputError(fmt::format("{}: expected numbers, got none", what));
  Eigen::MatrixXd m(r, c);
  const double* d = a.data();
  for (Eigen::Index i = 0; i < r; ++i) {
    for (Eigen::Index k = 0; k < c; ++k) m(i, k) = d[i * c + k];
  }
  if (!m.allFinite()) throw InputError(fmt::format("{}: expected finite numbers", what));
  return m;
}

State ToState(const pyb::handle& v, std::string_view what) {
  if (v.is_none()) throw InputError(fmt::format("{}: expected 6 numbers, got None", what));
  pyb::array_t<double> a = AsDoubles(v, what);
  if (a.ndim() != 1 || a.shape(0) != 6) {
    throw InputError(fmt::format(
        "{}: expected 6 numbers [x, th1, th2, xd, th1d, th2d] (m, rad, m/s, rad/s), got shape {}",
        what, fmt::join(std::vector<pyb::ssize_t>(a.shape(), a.shape() + a.ndim()), "x")));
  }
  State x = Eigen::Map<const State>(a.data());
  if (!x.allFinite()) throw InputError(fmt::format("{}: expected 6 finite numbers", what));
  return x;
}

double ToFinite(const pyb::handle& v, std::string_view what) {
  double d = 0.0;
  try {
    d = pyb::cast<double>(v);
  } catch (const pyb::cast_error&) {
    throw InputError(fmt::format("{}: expected a number, got {}", what, TypeName(v)));
  }
  if (!std::isfinite(d))
    throw InputError(fmt::format("{} = {}: expected a finite number", what, d));
  return d;
}

namespace {
// a whole number's value, or empty
std::optional<long> WholeValue(const pyb::handle& e) {
  if (pyb::isinstance<pyb::bool_>(e) ||
      (!pyb::hasattr(e, "__index__") && !pyb::isinstance<pyb::float_>(e))) {
    return std::nullopt;
  }
  const double d = pyb::cast<double>(pyb::float_(pyb::reinterpret_borrow<pyb::object>(e)));
  if (!std::isfinite(d) || d != std::floor(d) || std::abs(d) > 1e15) return std::nullopt;
  return static_cast<long>(d);
}
}  // namespace

namespace {
// "WHAT = VALUE: expected EXPECTED"
InputError Refused(const pyb::handle& v, std::string_view what, std::string_view expected) {
  return InputError(
      fmt::format("{} = {}: expected {}", what, pyb::repr(v).cast<std::string>(), expected));
}

// each of `count` items of a sequence (not a str) converted by `one`, which
// gives empty for an item it refuses
template <class T, class One>
std::vector<T> Items(const pyb::handle& v, std::string_view what, std::size_t count,
                     std::string_view expected, One&& one) {
  if (pyb::isinstance<pyb::str>(v) || !pyb::isinstance<pyb::sequence>(v)) {
    throw Refused(v, what, expected);
  }
  const pyb::sequence seq = pyb::reinterpret_borrow<pyb::sequence>(v);
  if (seq.size() != count) throw Refused(v, what, expected);
  std::vector<T> out;
  for (const pyb::handle& e : seq) {
    std::optional<T> item = one(e);
    if (!item) throw Refused(v, what, expected);
    out.push_back(std::move(*item));
  }
  return out;
}
}  // namespace

long ToWholeNumber(const pyb::handle& v, std::string_view what, std::string_view expected) {
  if (const std::optional<long> n = WholeValue(v)) return *n;
  throw Refused(v, what, expected);
}

std::vector<long> ToWholeNumbers(const pyb::handle& v, std::string_view what, std::size_t count,
                                 std::string_view expected) {
  return Items<long>(v, what, count, expected, WholeValue);
}

std::vector<std::string> ToStrings(const pyb::handle& v, std::string_view what, std::size_t count,
                                   std::string_view expected) {
  return Items<std::string>(v, what, count, expected,
                            [](const pyb::handle& e) -> std::optional<std::string> {
                              if (!pyb::isinstance<pyb::str>(e)) return std::nullopt;
                              return e.cast<std::string>();
                            });
}

Rig ToRig(const pyb::handle& v) {
  if (v.is_none()) return DefaultRig();
  if (pyb::isinstance<Rig>(v)) return v.cast<Rig>();
  const pyb::object os = pyb::module_::import("os");
  if (pyb::isinstance<pyb::str>(v) || pyb::hasattr(v, "__fspath__")) {
    const std::string path = os.attr("fspath")(v).cast<std::string>();
    return LoadRigFile(path);
  }
  throw InputError(
      fmt::format("rig: expected a cpdip.Rig, a rig file's path or None, got {}", TypeName(v)));
}

ProgressArg::ProgressArg(const pyb::object& progress, std::string label,
                         std::optional<std::size_t> total)
    : label_(std::move(label)), total_(total) {
  if (progress.is_none()) return;
  if (pyb::isinstance<pyb::bool_>(progress)) {
    bar_ = progress.cast<bool>();
  } else if (PyCallable_Check(progress.ptr()) != 0) {
    callback_ = progress;
  } else {
    throw InputError(fmt::format("progress: expected None, True or a callable(done, total), got {}",
                                 TypeName(progress)));
  }
}

void ProgressArg::Show() {
  const std::size_t n = done_.load(std::memory_order_relaxed);
  if (n == shown_) return;
  shown_ = n;
  const pyb::object total = total_ ? pyb::object(pyb::int_(*total_)) : pyb::object(pyb::none());
  if (callback_) callback_(n, total);
  if (bar_) {
    std::cerr << (total_ ? fmt::format("\r{}: {}/{} runs", label_, n, *total_)
                         : fmt::format("\r{}: {} runs", label_, n))
              << std::flush;
  }
}

void ProgressArg::Finish() {
  Show();
  if (bar_ && shown_ > 0) std::cerr << '\n';
}

}  // namespace cpdip::py

PYBIND11_MODULE(_cpdip, m) {
  using namespace cpdip::py;
  namespace pyb = pybind11;
  m.doc() =
      "cpdip's library from Python: the rig, the Euler-Lagrange and Brayton-Moser models, "
      "the circuits, LQR design and the simulator. State order [x, th1, th2, xd, th1d, th2d] "
      "(m, rad, m/s, rad/s), angles from upright, counter-clockwise positive; u = -K (x - x_ref) "
      "in V. See docs/python.md.";
  m.attr("__version__") = CPDIP_VERSION;
  m.attr("revision") = CPDIP_REVISION;
  // cpdip.InputError is a ValueError: bad input, the program's message
  // (BmDomainError, an InputError, is caught as one)
  pyb::register_exception<cpdip::InputError>(m, "InputError", PyExc_ValueError);
  pyb::register_exception<cpdip::NumericalError>(m, "NumericalError", PyExc_ArithmeticError);
  BindRig(m);
  BindModel(m);
  BindDesign(m);
  BindSim(m);
  BindReach(m);
  BindEnv(m);
  BindRun(m);
}
