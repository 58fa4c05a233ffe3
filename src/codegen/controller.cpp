#include "cpdip/codegen/controller.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "cpdip/core/error.hpp"
#include "cpdip/loop/supervisor.hpp"
#include "fixed.hpp"
#include "parts.hpp"

namespace cpdip::codegen {

namespace {

using detail::Literal;
using detail::Safe;

constexpr double kInf = std::numeric_limits<double>::infinity();

// C99's keywords and the names <stdint.h> brings: a prefix may not be one
constexpr std::array<std::string_view, 44> kReserved = {
    "auto",     "break",   "case",   "char",     "const",      "continue", "default",  "do",
    "double",   "else",    "enum",   "extern",   "float",      "for",      "goto",     "if",
    "inline",   "int",     "long",   "register", "restrict",   "return",   "short",    "signed",
    "sizeof",   "static",  "struct", "switch",   "typedef",    "union",    "unsigned", "void",
    "volatile", "while",   "_Bool",  "_Complex", "_Imaginary", "int32_t",  "int64_t",  "uint32_t",
    "uint64_t", "uint8_t", "int8_t", "main"};

std::string Upper(const std::string& s) {
  std::string u = s;
  for (char& c : u) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return u;
}

/// A comment line (text wrapped at 78 columns) in a C block comment.
void Comment(std::string& out, std::string_view text, std::string_view indent = "") {
  std::string line;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    std::size_t next = text.find(' ', pos);
    if (next == std::string_view::npos) next = text.size();
    const std::string_view word = text.substr(pos, next - pos);
    if (!line.empty() && line.size() + 1 + word.size() + indent.size() > 74) {
      out += fmt::format("{} * {}\n", indent, line);
      line.clear();
    }
    if (!line.empty()) line += ' ';
    line += word;
    pos = next + 1;
  }
  if (!line.empty()) out += fmt::format("{} * {}\n", indent, line);
}

// The generated C's trip reasons, from the one list (CPDIP_TRIP_REASONS):
// those it can trip for, their comments aligned in one column
std::vector<const TripReasonInfo*> GeneratedTrips() {
  std::vector<const TripReasonInfo*> out;
  for (const TripReasonInfo& t : kTripReasons) {
    if (t.c_code >= 0) out.push_back(&t);
  }
  return out;
}

std::string TripEnum(const std::string& P, const std::string& U) {
  const std::vector<const TripReasonInfo*> trips = GeneratedTrips();
  std::vector<std::string> heads;
  std::size_t column = 0;
  for (std::size_t i = 0; i < trips.size(); ++i) {
    // "NAME = N," (the last without its comma, in the comma's place)
    heads.push_back(fmt::format("{}_TRIP_{} = {}{}", U, Upper(std::string(trips[i]->name)),
                                trips[i]->c_code, i + 1 < trips.size() ? "," : ""));
    if (!trips[i]->c_comment.empty()) column = std::max(column, heads.back().size() + 1);
  }
  std::string out = "enum {\n";
  for (std::size_t i = 0; i < trips.size(); ++i) {
    std::string line = "  " + heads[i];
    if (!trips[i]->c_comment.empty()) {
      std::string comment(trips[i]->c_comment);
      if (const std::size_t at = comment.find("PREFIX"); at != std::string::npos) {
        comment.replace(at, 6, P);
      }
      line += std::string(column - heads[i].size(), ' ') + "/* " + comment + " */";
    }
    out += line + "\n";
  }
  return out + "};\n\n";
}

std::string TripNames(const std::string& P, const std::string& U) {
  std::string out = fmt::format("const char *{}_trip_name(int trip) {{\n  switch (trip) {{\n", P);
  for (const TripReasonInfo* t : GeneratedTrips()) {
    out += fmt::format("    case {}_TRIP_{}: return \"{}\";\n", U, Upper(std::string(t->name)),
                       t->name);
  }
  return out + "    default: return \"?\";\n  }\n}\n\n";
}

}  // namespace

void ValidatePrefix(const std::string& prefix) {
  const auto bad = [&](std::string_view why) {
    throw InputError(fmt::format(
        "codegen: --name '{}': {}; expected a C identifier (letters, digits and '_', not "
        "starting with a digit or '_', at most 20 characters: C99 keeps 31 of an external name)",
        prefix, why));
  };
  if (prefix.empty()) bad("empty");
  if (prefix.size() > 20) bad("longer than 20 characters");
  if (prefix[0] == '_') bad("starts with '_' (reserved for the C implementation)");
  if (std::isdigit(static_cast<unsigned char>(prefix[0]))) bad("starts with a digit");
  for (const char c : prefix) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_') ||
        static_cast<unsigned char>(c) > 127) {
      bad(fmt::format("the character '{}' is not a letter, digit or '_'", c));
    }
  }
  for (const std::string_view r : kReserved) {
    if (prefix == r) bad("a C keyword or a name of <stdint.h>");
  }
}

GeneratedController GenerateController(const ControllerSpec& spec, Precision precision,
                                       const std::string& prefix) {
  ValidatePrefix(prefix);
  const ControllerParams& c = spec.controller;
  c.Validate();
  spec.limits.Validate();
  // the parts, as the Controller chooses them (InputError for a kind not generated)
  const std::unique_ptr<detail::EstimatorCode> estimator = detail::EstimatorCodeFor(c);
  const std::unique_ptr<detail::LawCode> law = detail::LawCodeFor(c);
  const Literal lit{precision};
  const bool dbl = precision == Precision::kDouble;
  const std::string P = prefix, U = Upper(prefix);
  const std::string real = P + "_real";
  const SupervisorLimits& l = spec.limits;
  const TrackingSchedule* plan = law->plan();
  const std::string rig = spec.rig_source.empty() ? "the scenario's rig" : spec.rig_source;
  const std::string zero = lit(0.0);
  const detail::Context x{c, l, lit, P, U, real, zero, rig, dbl};
  const double slew_step = c.max_slew_v_per_s * c.period_s;  // as Controller::Limit computes it
  const bool has_slew = c.max_slew_v_per_s < kInf;
  const bool has_vmax = c.max_voltage_v < kInf;
  const std::string type_name = dbl ? "double" : "float";
  const std::string guard = U + "_H_";
  GeneratedController g;
  g.header_name = P + ".h";
  g.source_name = P + ".c";

  // ------------------------------------------------------------ the header
  std::string& h = g.header;
  h += fmt::format("/* {}: the controller of '{}' as C99 ({}).\n", g.header_name, Safe(spec.name),
                   type_name);
  h += " *\n";
  // the command on a line of its own, unwrapped: it can be copied and run
  h += fmt::format(" * Generated by {}, with:\n *   {}\n", Safe(spec.program), Safe(spec.command));
  Comment(h, "Do not edit: generate it again (docs/codegen.md).");
  h += " *\n";
  Comment(h,
          "Conventions (docs/CONVENTIONS.md): the state is [x, th1, th2, xd, th1d, th2d] in m, "
          "rad, m/s, rad/s; x the cart from the rail's centre, th1 link 1 from upright, th2 "
          "link 2 relative to link 1, counter-clockwise positive facing the rig; u = -K (xh - "
          "x_ref) in V, positive pushing the cart to +x (the right).");
  h += " *\n";
  Comment(h, "Use: once at switch-on, " + P +
                 "_reset(&s, counts) with the encoders' first reading; then once per period Ts, " +
                 P + "_step(&s, counts, healthy, &out) and write out.u_v to the drive. " + P +
                 "_arm(&s) lets the supervisor run (it starts disarmed: 0 V); " + P +
                 "_stop(&s) trips it from outside. A trip is latched until the next reset.");
  h += " *\n";
  Comment(h, std::string(dbl ? "Arithmetic: double, the C++ Controller's operation for "
                               "operation (its commands bit for bit)"
                             : "Arithmetic: float, the double code's operations in single "
                               "precision (within the bound of docs/codegen.md)") +
                 "; compile with contraction into fused multiply-adds off (GCC: -std=c99 or "
                 "-ffp-contract=off; clang obeys the pragma in the source). No libm, no "
                 "allocation, no global state: <stdint.h> only.");
  if (!spec.assumptions.empty()) {
    h += " *\n * The scenario's assumptions:\n";
    for (const std::string& a : spec.assumptions) Comment(h, "- " + Safe(a));
  }
  h += " */\n";
  h += fmt::format("#ifndef {0}\n#define {0}\n\n#include <stdint.h>\n\n", guard);
  h += "#ifdef __cplusplus\nextern \"C\" {\n#endif\n\n";
  h += fmt::format("/* the arithmetic of every computation and constant */\ntypedef {} {};\n\n",
                   type_name, real);
  h += fmt::format("/* the sample period Ts, s ({}): call {}_step once per period */\n",
                   plan ? "the scenario's, the plan's" : "the scenario's", P);
  // decimal literals with a point, so that a macro is a double (10., not the integer 10)
  const auto decimal = [](double v) {
    std::string t = fmt::format("{:.17g}", v);
    if (t.find_first_of(".eE") == std::string::npos) t += ".0";
    return t;
  };
  h += fmt::format("#define {}_PERIOD_S {}\n", U, decimal(c.period_s));
  h += fmt::format("/* the command's limit, V (rig [actuator] max_voltage{}) */\n",
                   has_vmax ? "" : ": none");
  if (has_vmax) h += fmt::format("#define {}_MAX_VOLTAGE_V {}\n", U, decimal(c.max_voltage_v));
  if (plan) {
    h += fmt::format(
        "/* a swing-up: the plan's periods tracked after reset, then the law that catches */\n"
        "#define {}_PLAN_SAMPLES {}\n",
        U, plan->samples());
  }
  h += "\n/* the supervisor's states (cpdip::SupervisorState) */\n";
  h += fmt::format(
      "enum {{\n  {0}_DISARMED = 0, /* 0 V until {1}_arm */\n  {0}_ARMED = 1,    /* the next "
      "step runs if its checks pass */\n  {0}_RUNNING = 2,  /* the command goes to the drive */\n"
      "  {0}_TRIPPED = 3   /* 0 V, latched until {1}_reset */\n}};\n\n",
      U, P);
  h += "/* why it tripped (cpdip::TripReason; " + P + "_trip_name gives cpdip's names) */\n";
  h += TripEnum(P, U);
  h += "/* The working memory: the caller owns it (one per controller), nothing else is kept. */\n";
  h += fmt::format(
      "typedef struct {{\n"
      "{3}"
      "  {0} last_u_v;      /* the last command after its limits, V */\n"
      "  uint64_t period;   /* the plan's or the test signal's period index */\n"
      "  uint64_t steps;    /* periods stepped since reset */\n"
      "  int caught;        /* a swing-up: its plan has ended, the law holds */\n"
      "  int mode;          /* {1}_DISARMED ... {1}_TRIPPED */\n"
      "  int trip;          /* {1}_TRIP_*: the first reason, latched */\n"
      "  int trip_coordinate; /* {1}_TRIP_TRACKING: which of the six (else -1) */\n"
      "  {0} trip_value;    /* what passed the limit (m, rad, m/s or rad/s) */\n"
      "  {0} trip_limit;    /* the limit it passed */\n"
      "  uint64_t trip_period; /* the period of the trip (0: the first after reset) */\n"
      "}} {2}_state;\n\n",
      real, U, P, estimator->Fields(x));
  h += fmt::format(
      "/* One period's answer. */\n"
      "typedef struct {{\n"
      "  {0} u_v;            /* to the drive, V: the controller's while running, else 0 V */\n"
      "  {0} u_controller_v; /* the controller's command after its limits, V */\n"
      "  {0} estimate[6];    /* xh = [x, th1, th2, xd, th1d, th2d], SI */\n"
      "  int saturated;      /* a limit (range or slew) cut the command */\n"
      "  int mode, trip;     /* the supervisor after this period */\n"
      "  const {0} *planned; /* a swing-up: the plan's state of this period, else 0 */\n"
      "}} {1}_output;\n\n",
      real, P);
  h += fmt::format(
      "/* Switch-on: the estimate at rest on these counts (as if the rig had stood there\n"
      " * forever), the last command 0 V, the supervisor disarmed. counts: cart, link 1,\n"
      " * link 2 since power-up, x4 quadrature (docs/protocol.md). */\n"
      "void {0}_reset({0}_state *s, const int32_t counts[3]);\n"
      "/* disarmed -> armed; nothing in any other state (a trip stays latched) */\n"
      "void {0}_arm({0}_state *s);\n"
      "/* trips from outside ({1}_TRIP_OPERATOR), latched */\n"
      "void {0}_stop({0}_state *s);\n"
      "/* One period: the estimate from the counts, the law, its limits, the supervisor.\n"
      " * healthy = 0: the encoders read with a fault (trips). Writes *out whole. */\n"
      "void {0}_step({0}_state *s, const int32_t counts[3], int healthy, {0}_output *out);\n"
      "/* cpdip's name of a trip reason (\"angle_window\", ...), \"?\" for none known */\n"
      "const char *{0}_trip_name(int trip);\n\n",
      P, U);
  h += "#ifdef __cplusplus\n}\n#endif\n\n";
  h += fmt::format("#endif /* {} */\n", guard);

  // ------------------------------------------------------------ the source
  std::string& o = g.source;
  o += fmt::format("/* {}: the controller of '{}' as C99 ({}); see {}. */\n", g.source_name,
                   Safe(spec.name), type_name, g.header_name);
  o += fmt::format("/* Generated by {} */\n", Safe(spec.program));
  o += fmt::format("#include \"{}\"\n\n", g.header_name);
  o += "/* no fused multiply-adds: each product rounds as the C++'s does (GCC: -std=c99\n"
       " * or -ffp-contract=off, it knows no such pragma) */\n";
  o += "#if defined(__clang__)\n#pragma STDC FP_CONTRACT OFF\n#endif\n\n";
  o += "/* each operation rounded to its type, as the C++ on SSE2 (no x87 extended precision) */\n"
       "#include <float.h>\n"
       "#if defined(FLT_EVAL_METHOD) && FLT_EVAL_METHOD != 0 && FLT_EVAL_METHOD != -1\n"
       "#error \"this target evaluates in extended precision (FLT_EVAL_METHOD): the commands would "
       "differ; compile for SSE or an FPU of the type's width\"\n"
       "#endif\n\n";
  const auto arr = [&](const std::string& name, const auto& values, std::size_t n,
                       const std::string& what) { x.Array(o, name, values, n, what); };
  o += fmt::format("/* Ts = {} s, the sample period (the scenario's [controller] period) */\n\n",
                   lit.Decimal(c.period_s));
  arr(P + "_resolution", c.resolution, 3,
      "m per count (cart), rad per count (link 1, link 2): " + Safe(rig) +
          ", [encoders] counts_per_rev (x4 quadrature) and cart_travel_per_rev");
  o += fmt::format(
      "/* counts added before scaling: where each encoder's zero lies ({}, [encoders]\n"
      " * link1_zero, link2_zero: half a turn for a link switched on hanging) */\n"
      "static const int64_t {}_zero_counts[3] = {{{}, {}, {}}};\n",
      Safe(rig), P, std::llround(c.zero_counts[0]), std::llround(c.zero_counts[1]),
      std::llround(c.zero_counts[2]));
  estimator->Constants(x, *law, o);
  arr(P + "_K", c.K, 6,
      "K: u = -K (xh - x_ref), V per m, rad, m/s, rad/s of [x, th1, th2, xd, th1d, th2d]; " +
          Safe(spec.gain_source.empty() ? std::string("the scenario's gain") : spec.gain_source));
  arr(P + "_x_ref", c.x_ref, 6, "x_ref: the state held, SI (the scenario's)");
  if (has_vmax) {
    o += fmt::format("/* the command's range, +- V: [actuator] max_voltage of {} */\n", Safe(rig));
    o += fmt::format("static const {} {}_max_v = {}; /* {} */\n", real, P, lit(c.max_voltage_v),
                     lit.Decimal(c.max_voltage_v));
  }
  if (has_slew) {
    o += fmt::format(
        "/* the slew limit per period, V: the scenario's [controller] max_slew {} V/s x Ts */\n",
        c.max_slew_v_per_s);
    o += fmt::format("static const {} {}_slew_step_v = {}; /* {} */\n", real, P, lit(slew_step),
                     lit.Decimal(slew_step));
  }
  o += "/* the supervisor's limits (the scenario's [supervisor], else the rig's rail and fall\n"
       " * angle, as `cpdip run`); a limit left out here is none */\n";
  const auto limit = [&](double v, const std::string& name, const std::string& what) {
    if (v < kInf) {
      o += fmt::format("static const {} {}_{} = {}; /* {}: {} */\n", real, P, name, lit(v), what,
                       lit.Decimal(v));
    } else {
      o += fmt::format("/* {}: none */\n", what);
    }
  };
  limit(l.cart_travel_m, "cart_travel_m", "|x| limit, m");
  limit(l.angle_window_rad, "angle_window_rad", "|th1| and |th1 + th2| limit, rad");
  limit(l.cart_rate_m_per_s, "cart_rate_m_per_s", "|xd| limit, m/s");
  limit(l.link_rate_rad_per_s, "link_rate_rad_per_s", "|th1d| and |th2d| limit, rad/s");
  o += "/* (the measurement's age is not checked: the board reads its encoders each period) */\n";
  law->Constants(x, o);
  o += "\n";

  // the code: each expression as the C++'s (control/controller.hpp,
  // loop/supervisor.hpp), in its order
  // (the fixed parts: src/codegen/fixed.c)
  o += detail::FixedC("abs_finite", P, U, zero);
  o += detail::FixedC("position", P, U, zero);
  estimator->Functions(x, o);
  o += fmt::format("void {0}_reset({0}_state *s, const int32_t counts[3]) {{\n  int i;\n", P);
  estimator->Reset(x, *law, o);
  o += fmt::format(
      "  s->last_u_v = {1};\n  s->period = 0u;\n  s->steps = 0u;\n  s->caught = 0;\n"
      "  s->mode = {2}_DISARMED;\n  s->trip = {2}_TRIP_NONE;\n  s->trip_coordinate = -1;\n"
      "  s->trip_value = s->trip_limit = {1};\n  s->trip_period = 0u;\n}}\n\n",
      P, zero, U);
  o += detail::FixedC("arm", P, U, zero);
  o += detail::FixedC("trip_stop", P, U, zero);
  o += TripNames(P, U);

  // the step
  o += fmt::format(
      "void {0}_step({0}_state *s, const int32_t counts[3], int healthy, {0}_output *out) {{\n"
      "  {1} e[6], v, u;\n  int i;\n  ++s->steps;\n",
      P, real);
  law->Begin(x, o);
  o += fmt::format(
      "  e[0] = {0}_position(counts, 0);\n  e[1] = {0}_position(counts, 1);\n"
      "  e[2] = {0}_position(counts, 2);\n",
      P);
  // the estimate and the law, as the Controller composes them
  estimator->Estimate(x, *law, o);
  law->WithSignal(x, o);
  o += "  /* the limits: slew, then range (Controller::Limit; clamp as std::clamp) */\n  u = v;\n";
  if (has_slew) {
    o += fmt::format(
        "  {{\n    const {1} lo = s->last_u_v - {0}_slew_step_v, hi = s->last_u_v + "
        "{0}_slew_step_v;\n"
        "    u = u < lo ? lo : (hi < u ? hi : u);\n  }}\n",
        P, real);
  }
  if (has_vmax) {
    o += fmt::format("  u = u < -{0}_max_v ? -{0}_max_v : ({0}_max_v < u ? {0}_max_v : u);\n", P);
    o += fmt::format("  out->saturated = {0}_abs(u) >= {0}_max_v || u != v;\n", P);
  } else {
    o += fmt::format("  out->saturated = u != v || ({0}_abs(u) > {1}); /* |u| >= inf */\n", P,
                     dbl ? "0x1.fffffffffffffp+1023" : "0x1.fffffep+127f");
  }
  o += "  s->last_u_v = u;\n  out->u_controller_v = u;\n";
  o += "  for (i = 0; i < 6; ++i) out->estimate[i] = e[i];\n";
  // the supervisor
  o += fmt::format(
      "  /* the supervisor (Supervisor::Update): its checks in order, the first trips */\n"
      "  out->u_v = {2};\n"
      "  if (s->mode == {1}_ARMED || s->mode == {1}_RUNNING) {{\n"
      "    int ok = 1;\n"
      "    if (!healthy) {{\n      {0}_trip(s, {1}_TRIP_UNHEALTHY, {2}, {2}, -1);\n      ok = 0;\n"
      "    }}\n"
      "    for (i = 0; ok && i < 7; ++i) {{\n"
      "      if (!{0}_finite(i < 6 ? e[i] : u)) {{\n"
      "        {0}_trip(s, {1}_TRIP_NON_FINITE, {2}, {2}, -1);\n        ok = 0;\n      }}\n"
      "    }}\n",
      P, U, zero);
  if (l.cart_travel_m < kInf) {
    o += fmt::format(
        "    if (ok && {0}_abs(e[0]) > {0}_cart_travel_m) {{\n"
        "      {0}_trip(s, {1}_TRIP_CART_TRAVEL, {0}_abs(e[0]), {0}_cart_travel_m, -1);\n"
        "      ok = 0;\n    }}\n",
        P, U);
  }
  const bool has_tracking_bound = plan && [&] {
    for (int i = 0; i < 6; ++i)
      if (l.tracking_error[i] < kInf) return true;
    return false;
  }();
  std::string window;
  if (l.angle_window_rad < kInf) {
    window = fmt::format(
        "      const {2} top = e[1] + e[2];\n"
        "      if ({0}_abs(e[1]) > {0}_angle_window_rad) {{\n"
        "        {0}_trip(s, {1}_TRIP_ANGLE_WINDOW, {0}_abs(e[1]), {0}_angle_window_rad, -1);\n"
        "        ok = 0;\n"
        "      }} else if ({0}_abs(top) > {0}_angle_window_rad) {{\n"
        "        {0}_trip(s, {1}_TRIP_ANGLE_WINDOW, {0}_abs(top), {0}_angle_window_rad, -1);\n"
        "        ok = 0;\n      }}\n",
        P, U, real);
  }
  if (plan) {
    o += "    if (ok && out->planned) {\n";
    if (has_tracking_bound) {
      o += fmt::format(
          "      /* a swing: the estimate against the plan (no angle window: it passes 180 deg) "
          "*/\n"
          "      for (i = 0; ok && i < 6; ++i) {{\n"
          "        const {2} err = {0}_abs(e[i] - r[i]);\n"
          "        if (err > {0}_tracking_bound[i]) {{\n"
          "          {0}_trip(s, {1}_TRIP_TRACKING, err, {0}_tracking_bound[i], i);\n"
          "          ok = 0;\n        }}\n      }}\n",
          P, U, real);
    } else {
      o += "      /* a swing: no tracking bound, and no angle window (it passes 180 deg) */\n";
    }
    o += "    } else if (ok) {\n" + window + "    }\n";
  } else if (!window.empty()) {
    o += "    if (ok) {\n" + window + "    }\n";
  }
  if (l.cart_rate_m_per_s < kInf) {
    o += fmt::format(
        "    if (ok && {0}_abs(e[3]) > {0}_cart_rate_m_per_s) {{\n"
        "      {0}_trip(s, {1}_TRIP_CART_RATE, {0}_abs(e[3]), {0}_cart_rate_m_per_s, -1);\n"
        "      ok = 0;\n    }}\n",
        P, U);
  }
  if (l.link_rate_rad_per_s < kInf) {
    o += fmt::format(
        "    for (i = 4; ok && i < 6; ++i) {{\n"
        "      if ({0}_abs(e[i]) > {0}_link_rate_rad_per_s) {{\n"
        "        {0}_trip(s, {1}_TRIP_LINK_RATE, {0}_abs(e[i]), {0}_link_rate_rad_per_s, -1);\n"
        "        ok = 0;\n      }}\n    }}\n",
        P, U);
  }
  o += fmt::format(
      "    if (ok) {{\n      s->mode = {0}_RUNNING;\n      out->u_v = u;\n    }}\n  }}\n", U);
  estimator->Applied(x, o);
  o += "  out->mode = s->mode;\n  out->trip = s->trip;\n}\n";
  return g;
}

}  // namespace cpdip::codegen
