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

namespace {

// What the parts of the generated code are written from: the Context every
// part shares, the scenario's words, the chosen estimator and law.
struct Parts {
  const detail::Context& x;
  const ControllerSpec& spec;
  const detail::EstimatorCode& estimator;
  const detail::LawCode& law;
  const TrackingSchedule* plan;  ///< a swing-up's, or null
  std::string header_name, source_name;
  bool has_slew, has_vmax;
  double slew_step;  ///< as Controller::Limit computes it
  std::string type_name;
};

// ------------------------------------------------------------ the header

void HeaderComment(const Parts& g, std::string& h) {
  const detail::Context& x = g.x;
  h += fmt::format("/* {header}: the controller of '{name}' as C99 ({type}).\n",
                   fmt::arg("header", g.header_name), fmt::arg("name", Safe(g.spec.name)),
                   fmt::arg("type", g.type_name));
  h += " *\n";
  // the command on a line of its own, unwrapped: it can be copied and run
  h += fmt::format(" * Generated by {program}, with:\n *   {command}\n",
                   fmt::arg("program", Safe(g.spec.program)),
                   fmt::arg("command", Safe(g.spec.command)));
  Comment(h, "Do not edit: generate it again (docs/codegen.md).");
  h += " *\n";
  Comment(h,
          "Conventions (docs/CONVENTIONS.md): the state is [x, th1, th2, xd, th1d, th2d] in m, "
          "rad, m/s, rad/s; x the cart from the rail's centre, th1 link 1 from upright, th2 "
          "link 2 relative to link 1, counter-clockwise positive facing the rig; u = -K (xh - "
          "x_ref) in V, positive pushing the cart to +x (the right).");
  h += " *\n";
  Comment(h, x.Code("Use: once at switch-on, {P}_reset(&s, counts) with the encoders' first "
                    "reading; then once per period Ts, {P}_step(&s, counts, healthy, &out) and "
                    "write out.u_v to the drive. {P}_arm(&s) lets the supervisor run (it starts "
                    "disarmed: 0 V); {P}_stop(&s) trips it from outside. A trip is latched "
                    "until the next reset."));
  h += " *\n";
  Comment(h, std::string(x.dbl ? "Arithmetic: double, the C++ Controller's operation for "
                                 "operation (its commands bit for bit)"
                               : "Arithmetic: float, the double code's operations in single "
                                 "precision (within the bound of docs/codegen.md)") +
                 "; compile with contraction into fused multiply-adds off (GCC: -std=c99 or "
                 "-ffp-contract=off; clang obeys the pragma in the source). No libm, no "
                 "allocation, no global state: <stdint.h> only.");
  if (!g.spec.assumptions.empty()) {
    h += " *\n * The scenario's assumptions:\n";
    for (const std::string& a : g.spec.assumptions) Comment(h, "- " + Safe(a));
  }
  h += " */\n";
}

// the period, the voltage limit, the plan's length
void HeaderConstants(const Parts& g, std::string& h) {
  const detail::Context& x = g.x;
  const ControllerParams& c = x.c;
  h += x.Code("/* the arithmetic of every computation and constant */\ntypedef {type} {real};\n\n",
              fmt::arg("type", g.type_name));
  h += x.Code("/* the sample period Ts, s ({whose}): call {P}_step once per period */\n",
              fmt::arg("whose", g.plan ? "the scenario's, the plan's" : "the scenario's"));
  // decimal literals with a point, so that a macro is a double (10., not the integer 10)
  const auto decimal = [](double v) {
    std::string t = fmt::format("{:.17g}", v);
    if (t.find_first_of(".eE") == std::string::npos) t += ".0";
    return t;
  };
  h += x.Code("#define {U}_PERIOD_S {ts}\n", fmt::arg("ts", decimal(c.period_s)));
  h += fmt::format("/* the command's limit, V (rig [actuator] max_voltage{none}) */\n",
                   fmt::arg("none", g.has_vmax ? "" : ": none"));
  if (g.has_vmax) {
    h += x.Code("#define {U}_MAX_VOLTAGE_V {v}\n", fmt::arg("v", decimal(c.max_voltage_v)));
  }
  if (g.plan) {
    h += x.Code(
        "/* a swing-up: the plan's periods tracked after reset, then the law that catches */\n"
        "#define {U}_PLAN_SAMPLES {n}\n",
        fmt::arg("n", g.plan->samples()));
  }
}

// the supervisor's states and trips, the state, the output, the functions
void HeaderTypes(const Parts& g, std::string& h) {
  const detail::Context& x = g.x;
  h += "\n/* the supervisor's states (cpdip::SupervisorState) */\n";
  h += x.Code(
      "enum {{\n  {U}_DISARMED = 0, /* 0 V until {P}_arm */\n  {U}_ARMED = 1,    /* the next "
      "step runs if its checks pass */\n  {U}_RUNNING = 2,  /* the command goes to the drive */\n"
      "  {U}_TRIPPED = 3   /* 0 V, latched until {P}_reset */\n}};\n\n");
  h += x.Code("/* why it tripped (cpdip::TripReason; {P}_trip_name gives cpdip's names) */\n");
  h += TripEnum(x.P, x.U);
  h += "/* The working memory: the caller owns it (one per controller), nothing else is kept. */\n";
  h += x.Code(
      "typedef struct {{\n"
      "{estimator}"
      "  {real} last_u_v;      /* the last command after its limits, V */\n"
      "  uint64_t period;   /* the plan's or the test signal's period index */\n"
      "  uint64_t steps;    /* periods stepped since reset */\n"
      "  int caught;        /* a swing-up: its plan has ended, the law holds */\n"
      "  int mode;          /* {U}_DISARMED ... {U}_TRIPPED */\n"
      "  int trip;          /* {U}_TRIP_*: the first reason, latched */\n"
      "  int trip_coordinate; /* {U}_TRIP_TRACKING: which of the six (else -1) */\n"
      "  {real} trip_value;    /* what passed the limit (m, rad, m/s or rad/s) */\n"
      "  {real} trip_limit;    /* the limit it passed */\n"
      "  uint64_t trip_period; /* the period of the trip (0: the first after reset) */\n"
      "}} {P}_state;\n\n",
      fmt::arg("estimator", g.estimator.Fields(x)));
  h += x.Code(
      "/* One period's answer. */\n"
      "typedef struct {{\n"
      "  {real} u_v;            /* to the drive, V: the controller's while running, else 0 V */\n"
      "  {real} u_controller_v; /* the controller's command after its limits, V */\n"
      "  {real} estimate[6];    /* xh = [x, th1, th2, xd, th1d, th2d], SI */\n"
      "  int saturated;      /* a limit (range or slew) cut the command */\n"
      "  int mode, trip;     /* the supervisor after this period */\n"
      "  const {real} *planned; /* a swing-up: the plan's state of this period, else 0 */\n"
      "}} {P}_output;\n\n");
  h += x.Code(
      "/* Switch-on: the estimate at rest on these counts (as if the rig had stood there\n"
      " * forever), the last command 0 V, the supervisor disarmed. counts: cart, link 1,\n"
      " * link 2 since power-up, x4 quadrature (docs/protocol.md). */\n"
      "void {P}_reset({P}_state *s, const int32_t counts[3]);\n"
      "/* disarmed -> armed; nothing in any other state (a trip stays latched) */\n"
      "void {P}_arm({P}_state *s);\n"
      "/* trips from outside ({U}_TRIP_OPERATOR), latched */\n"
      "void {P}_stop({P}_state *s);\n"
      "/* One period: the estimate from the counts, the law, its limits, the supervisor.\n"
      " * healthy = 0: the encoders read with a fault (trips). Writes *out whole. */\n"
      "void {P}_step({P}_state *s, const int32_t counts[3], int healthy, {P}_output *out);\n"
      "/* cpdip's name of a trip reason (\"angle_window\", ...), \"?\" for none known */\n"
      "const char *{P}_trip_name(int trip);\n\n");
}

std::string Header(const Parts& g) {
  const std::string guard = g.x.U + "_H_";
  std::string h;
  HeaderComment(g, h);
  h += fmt::format("#ifndef {guard}\n#define {guard}\n\n#include <stdint.h>\n\n",
                   fmt::arg("guard", guard));
  h += "#ifdef __cplusplus\nextern \"C\" {\n#endif\n\n";
  HeaderConstants(g, h);
  HeaderTypes(g, h);
  h += "#ifdef __cplusplus\n}\n#endif\n\n";
  h += fmt::format("#endif /* {guard} */\n", fmt::arg("guard", guard));
  return h;
}

// ------------------------------------------------------------ the source

void Preamble(const Parts& g, std::string& o) {
  o += fmt::format("/* {source}: the controller of '{name}' as C99 ({type}); see {header}. */\n",
                   fmt::arg("source", g.source_name), fmt::arg("name", Safe(g.spec.name)),
                   fmt::arg("type", g.type_name), fmt::arg("header", g.header_name));
  o += fmt::format("/* Generated by {program} */\n", fmt::arg("program", Safe(g.spec.program)));
  o += fmt::format("#include \"{header}\"\n\n", fmt::arg("header", g.header_name));
  o += "/* no fused multiply-adds: each product rounds as the C++'s does (GCC: -std=c99\n"
       " * or -ffp-contract=off, it knows no such pragma) */\n";
  o += "#if defined(__clang__)\n#pragma STDC FP_CONTRACT OFF\n#endif\n\n";
  o += "/* each operation rounded to its type, as the C++ on SSE2 (no x87 extended precision) */\n"
       "#include <float.h>\n"
       "#if defined(FLT_EVAL_METHOD) && FLT_EVAL_METHOD != 0 && FLT_EVAL_METHOD != -1\n"
       "#error \"this target evaluates in extended precision (FLT_EVAL_METHOD): the commands would "
       "differ; compile for SSE or an FPU of the type's width\"\n"
       "#endif\n\n";
}

// the readings' scale, the estimator's, the gain and reference, the limits, the law's
void Constants(const Parts& g, std::string& o) {
  const detail::Context& x = g.x;
  const ControllerParams& c = x.c;
  const SupervisorLimits& l = x.limits;
  const std::string rig = Safe(x.rig);
  const auto arr = [&](const std::string& name, const auto& values, std::size_t n,
                       const std::string& what) { x.Array(o, name, values, n, what); };
  o += fmt::format("/* Ts = {ts} s, the sample period (the scenario's [controller] period) */\n\n",
                   fmt::arg("ts", x.lit.Decimal(c.period_s)));
  arr(x.P + "_resolution", c.resolution, 3,
      "m per count (cart), rad per count (link 1, link 2): " + rig +
          ", [encoders] counts_per_rev (x4 quadrature) and cart_travel_per_rev");
  o += x.Code(
      "/* counts added before scaling: where each encoder's zero lies ({rig}, [encoders]\n"
      " * link1_zero, link2_zero: half a turn for a link switched on hanging) */\n"
      "static const int64_t {P}_zero_counts[3] = {{{z0}, {z1}, {z2}}};\n",
      fmt::arg("rig", rig), fmt::arg("z0", std::llround(c.zero_counts[0])),
      fmt::arg("z1", std::llround(c.zero_counts[1])),
      fmt::arg("z2", std::llround(c.zero_counts[2])));
  g.estimator.Constants(x, g.law, o);
  arr(x.P + "_K", c.K, 6,
      "K: u = -K (xh - x_ref), V per m, rad, m/s, rad/s of [x, th1, th2, xd, th1d, th2d]; " +
          Safe(g.spec.gain_source.empty() ? std::string("the scenario's gain")
                                          : g.spec.gain_source));
  arr(x.P + "_x_ref", c.x_ref, 6, "x_ref: the state held, SI (the scenario's)");
  if (g.has_vmax) {
    o += fmt::format("/* the command's range, +- V: [actuator] max_voltage of {rig} */\n",
                     fmt::arg("rig", rig));
    o += x.Code("static const {real} {P}_max_v = {v}; /* {decimal} */\n",
                fmt::arg("v", x.lit(c.max_voltage_v)),
                fmt::arg("decimal", x.lit.Decimal(c.max_voltage_v)));
  }
  if (g.has_slew) {
    o += fmt::format(
        "/* the slew limit per period, V: the scenario's [controller] max_slew {slew} V/s x Ts "
        "*/\n",
        fmt::arg("slew", c.max_slew_v_per_s));
    o += x.Code("static const {real} {P}_slew_step_v = {v}; /* {decimal} */\n",
                fmt::arg("v", x.lit(g.slew_step)), fmt::arg("decimal", x.lit.Decimal(g.slew_step)));
  }
  o += "/* the supervisor's limits (the scenario's [supervisor], else the rig's rail and fall\n"
       " * angle, as `cpdip run`); a limit left out here is none */\n";
  const auto limit = [&](double v, const std::string& name, const std::string& what) {
    if (v < kInf) {
      o += x.Code("static const {real} {P}_{name} = {v}; /* {what}: {decimal} */\n",
                  fmt::arg("name", name), fmt::arg("v", x.lit(v)), fmt::arg("what", what),
                  fmt::arg("decimal", x.lit.Decimal(v)));
    } else {
      o += fmt::format("/* {what}: none */\n", fmt::arg("what", what));
    }
  };
  limit(l.cart_travel_m, "cart_travel_m", "|x| limit, m");
  limit(l.angle_window_rad, "angle_window_rad", "|th1| and |th1 + th2| limit, rad");
  limit(l.cart_rate_m_per_s, "cart_rate_m_per_s", "|xd| limit, m/s");
  limit(l.link_rate_rad_per_s, "link_rate_rad_per_s", "|th1d| and |th2d| limit, rad/s");
  o += "/* (the measurement's age is not checked: the board reads its encoders each period) */\n";
  g.law.Constants(x, o);
  o += "\n";
}

// the fixed C (src/codegen/fixed.c), the estimator's functions, reset
void Functions(const Parts& g, std::string& o) {
  const detail::Context& x = g.x;
  o += detail::FixedC("abs_finite", x.P, x.U, x.zero);
  o += detail::FixedC("position", x.P, x.U, x.zero);
  g.estimator.Functions(x, o);
  o += x.Code("void {P}_reset({P}_state *s, const int32_t counts[3]) {{\n  int i;\n");
  g.estimator.Reset(x, g.law, o);
  o += x.Code(
      "  s->last_u_v = {zero};\n  s->period = 0u;\n  s->steps = 0u;\n  s->caught = 0;\n"
      "  s->mode = {U}_DISARMED;\n  s->trip = {U}_TRIP_NONE;\n  s->trip_coordinate = -1;\n"
      "  s->trip_value = s->trip_limit = {zero};\n  s->trip_period = 0u;\n}}\n\n");
  o += detail::FixedC("arm", x.P, x.U, x.zero);
  o += detail::FixedC("trip_stop", x.P, x.U, x.zero);
  o += TripNames(x.P, x.U);
}

// the command's limits: slew, then range (Controller::Limit)
void Limits(const Parts& g, std::string& o) {
  const detail::Context& x = g.x;
  o += "  /* the limits: slew, then range (Controller::Limit; clamp as std::clamp) */\n  u = v;\n";
  if (g.has_slew) {
    o += x.Code(
        "  {{\n    const {real} lo = s->last_u_v - {P}_slew_step_v, hi = s->last_u_v + "
        "{P}_slew_step_v;\n"
        "    u = u < lo ? lo : (hi < u ? hi : u);\n  }}\n");
  }
  if (g.has_vmax) {
    o += x.Code("  u = u < -{P}_max_v ? -{P}_max_v : ({P}_max_v < u ? {P}_max_v : u);\n");
    o += x.Code("  out->saturated = {P}_abs(u) >= {P}_max_v || u != v;\n");
  } else {
    o += x.Code("  out->saturated = u != v || ({P}_abs(u) > {largest}); /* |u| >= inf */\n",
                fmt::arg("largest", x.dbl ? "0x1.fffffffffffffp+1023" : "0x1.fffffep+127f"));
  }
  o += "  s->last_u_v = u;\n  out->u_controller_v = u;\n";
  o += "  for (i = 0; i < 6; ++i) out->estimate[i] = e[i];\n";
}

// the supervisor (Supervisor::Update): its checks in order, the first trips
void Supervisor(const Parts& g, std::string& o) {
  const detail::Context& x = g.x;
  const SupervisorLimits& l = x.limits;
  o += x.Code(
      "  /* the supervisor (Supervisor::Update): its checks in order, the first trips */\n"
      "  out->u_v = {zero};\n"
      "  if (s->mode == {U}_ARMED || s->mode == {U}_RUNNING) {{\n"
      "    int ok = 1;\n"
      "    if (!healthy) {{\n      {P}_trip(s, {U}_TRIP_UNHEALTHY, {zero}, {zero}, -1);\n"
      "      ok = 0;\n"
      "    }}\n"
      "    for (i = 0; ok && i < 7; ++i) {{\n"
      "      if (!{P}_finite(i < 6 ? e[i] : u)) {{\n"
      "        {P}_trip(s, {U}_TRIP_NON_FINITE, {zero}, {zero}, -1);\n        ok = 0;\n      }}\n"
      "    }}\n");
  if (l.cart_travel_m < kInf) {
    o += x.Code(
        "    if (ok && {P}_abs(e[0]) > {P}_cart_travel_m) {{\n"
        "      {P}_trip(s, {U}_TRIP_CART_TRAVEL, {P}_abs(e[0]), {P}_cart_travel_m, -1);\n"
        "      ok = 0;\n    }}\n");
  }
  const bool has_tracking_bound = g.plan && [&] {
    for (int i = 0; i < 6; ++i)
      if (l.tracking_error[i] < kInf) return true;
    return false;
  }();
  std::string window;
  if (l.angle_window_rad < kInf) {
    window = x.Code(
        "      const {real} top = e[1] + e[2];\n"
        "      if ({P}_abs(e[1]) > {P}_angle_window_rad) {{\n"
        "        {P}_trip(s, {U}_TRIP_ANGLE_WINDOW, {P}_abs(e[1]), {P}_angle_window_rad, -1);\n"
        "        ok = 0;\n"
        "      }} else if ({P}_abs(top) > {P}_angle_window_rad) {{\n"
        "        {P}_trip(s, {U}_TRIP_ANGLE_WINDOW, {P}_abs(top), {P}_angle_window_rad, -1);\n"
        "        ok = 0;\n      }}\n");
  }
  if (g.plan) {
    o += "    if (ok && out->planned) {\n";
    if (has_tracking_bound) {
      o += x.Code(
          "      /* a swing: the estimate against the plan (no angle window: it passes 180 deg) "
          "*/\n"
          "      for (i = 0; ok && i < 6; ++i) {{\n"
          "        const {real} err = {P}_abs(e[i] - r[i]);\n"
          "        if (err > {P}_tracking_bound[i]) {{\n"
          "          {P}_trip(s, {U}_TRIP_TRACKING, err, {P}_tracking_bound[i], i);\n"
          "          ok = 0;\n        }}\n      }}\n");
    } else {
      o += "      /* a swing: no tracking bound, and no angle window (it passes 180 deg) */\n";
    }
    o += "    } else if (ok) {\n" + window + "    }\n";
  } else if (!window.empty()) {
    o += "    if (ok) {\n" + window + "    }\n";
  }
  if (l.cart_rate_m_per_s < kInf) {
    o += x.Code(
        "    if (ok && {P}_abs(e[3]) > {P}_cart_rate_m_per_s) {{\n"
        "      {P}_trip(s, {U}_TRIP_CART_RATE, {P}_abs(e[3]), {P}_cart_rate_m_per_s, -1);\n"
        "      ok = 0;\n    }}\n");
  }
  if (l.link_rate_rad_per_s < kInf) {
    o += x.Code(
        "    for (i = 4; ok && i < 6; ++i) {{\n"
        "      if ({P}_abs(e[i]) > {P}_link_rate_rad_per_s) {{\n"
        "        {P}_trip(s, {U}_TRIP_LINK_RATE, {P}_abs(e[i]), {P}_link_rate_rad_per_s, -1);\n"
        "        ok = 0;\n      }}\n    }}\n");
  }
  o += x.Code("    if (ok) {{\n      s->mode = {U}_RUNNING;\n      out->u_v = u;\n    }}\n  }}\n");
}

// the step: the readings, the estimate and the law as the Controller
// composes them, the limits, the supervisor
void Step(const Parts& g, std::string& o) {
  const detail::Context& x = g.x;
  o += x.Code(
      "void {P}_step({P}_state *s, const int32_t counts[3], int healthy, {P}_output *out) {{\n"
      "  {real} e[6], v, u;\n  int i;\n  ++s->steps;\n");
  g.law.Begin(x, o);
  o += x.Code(
      "  e[0] = {P}_position(counts, 0);\n  e[1] = {P}_position(counts, 1);\n"
      "  e[2] = {P}_position(counts, 2);\n");
  g.estimator.Estimate(x, g.law, o);
  g.law.WithSignal(x, o);
  Limits(g, o);
  Supervisor(g, o);
  g.estimator.Applied(x, o);
  o += "  out->mode = s->mode;\n  out->trip = s->trip;\n}\n";
}

}  // namespace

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
  const std::string rig = spec.rig_source.empty() ? "the scenario's rig" : spec.rig_source;
  const detail::Context x{c,        spec.limits, lit, prefix, Upper(prefix), prefix + "_real",
                          lit(0.0), rig,         dbl};
  const Parts parts{x,
                    spec,
                    *estimator,
                    *law,
                    law->plan(),
                    prefix + ".h",
                    prefix + ".c",
                    c.max_slew_v_per_s < kInf,
                    c.max_voltage_v < kInf,
                    c.max_slew_v_per_s * c.period_s,
                    dbl ? "double" : "float"};
  GeneratedController g;
  g.header_name = parts.header_name;
  g.source_name = parts.source_name;
  g.header = Header(parts);
  Preamble(parts, g.source);
  Constants(parts, g.source);
  // the code: each expression as the C++'s (control/controller.hpp,
  // loop/supervisor.hpp), in its order
  Functions(parts, g.source);
  Step(parts, g.source);
  return g;
}

}  // namespace cpdip::codegen
