#include "cpdip/codegen/controller.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <limits>
#include <string_view>

#include "cpdip/core/error.hpp"

namespace cpdip::codegen {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// C99's keywords and the names <stdint.h> brings: a prefix may not be one
constexpr std::array<std::string_view, 44> kReserved = {
    "auto",     "break",   "case",   "char",     "const",      "continue", "default",  "do",
    "double",   "else",    "enum",   "extern",   "float",      "for",      "goto",     "if",
    "inline",   "int",     "long",   "register", "restrict",   "return",   "short",    "signed",
    "sizeof",   "static",  "struct", "switch",   "typedef",    "union",    "unsigned", "void",
    "volatile", "while",   "_Bool",  "_Complex", "_Imaginary", "int32_t",  "int64_t",  "uint32_t",
    "uint64_t", "uint8_t", "int8_t", "main"};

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

/// "* /" can not end a comment early: a scenario's text is quoted in them
std::string Safe(std::string s) {
  for (std::size_t i; (i = s.find("*/")) != std::string::npos;) s.replace(i, 2, "* /");
  return s;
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
  if (c.full_state) {
    throw InputError(
        "codegen: the scenario's controller is the ideal full-state loop (ideal = true): it "
        "reads no encoders, so there is no controller for a board; expected a scenario with "
        "the rig's sensors");
  }
  if (c.estimator == EstimatorKind::kExtendedKalman) {
    throw InputError(
        "codegen: the ekf estimator is not generated: it needs sin and cos (the generated code "
        "has no libm) and a 6x6 covariance update each period; expected --estimator filters or "
        "kalman");
  }
  const bool kalman = c.estimator == EstimatorKind::kKalman;
  const Literal lit{precision};
  const bool dbl = precision == Precision::kDouble;
  const std::string P = prefix, U = Upper(prefix);
  const std::string real = P + "_real";
  const SupervisorLimits& l = spec.limits;
  const TrackingSchedule* plan = c.tracking.get();
  const bool has_signal = c.test_signal.impulse_amplitude_v != 0.0;
  // the test signal in whole periods, as the Controller counts them
  const TestSignal::Periods sig = c.test_signal.InPeriods(c.period_s);
  const double slew_step = c.max_slew_v_per_s * c.period_s;  // as Controller::Limit computes it
  const bool has_slew = c.max_slew_v_per_s < kInf;
  const bool has_vmax = c.max_voltage_v < kInf;
  // the filters exactly as the Controller builds them
  const std::array<DerivativeFilter, 3> filters = {
      DerivativeFilter(c.filters.cart_cutoff_hz, c.filters.damping, c.period_s),
      DerivativeFilter(c.filters.link_cutoff_hz, c.filters.damping, c.period_s),
      DerivativeFilter(c.filters.link_cutoff_hz, c.filters.damping, c.period_s)};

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
  h += fmt::format(
      "enum {{\n  {0}_TRIP_NONE = 0,\n  {0}_TRIP_UNHEALTHY = 1,    /* the caller said the "
      "encoders read with a fault */\n  {0}_TRIP_NON_FINITE = 2,   /* the estimate or the "
      "command was not finite */\n  {0}_TRIP_CART_TRAVEL = 3,  /* |x| passed the travel limit "
      "*/\n  {0}_TRIP_ANGLE_WINDOW = 4, /* |th1| or |th1 + th2| passed the window */\n"
      "  {0}_TRIP_CART_RATE = 5,    /* |xd| passed its limit */\n  {0}_TRIP_LINK_RATE = 6,    "
      "/* |th1d| or |th2d| passed its limit */\n  {0}_TRIP_OPERATOR = 7,     /* {1}_stop */\n"
      "  {0}_TRIP_TRACKING = 8      /* a swing-up left its plan by more than the bound */\n"
      "}};\n\n",
      U, P);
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
      real, U, P,
      kalman ? fmt::format("  {0} xh[6];        /* the Kalman filter's estimate x_k|k, SI */\n"
                           "  {0} applied_u_v;   /* the command the drive got last period, V */\n"
                           "  int fresh;         /* the next step is the first after reset */\n",
                           real)
             : fmt::format("  {0} s1[3], s2[3];  /* eq 32 filters' delay states: cart, link 1, "
                           "link 2 */\n",
                           real));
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
                       const std::string& what) {
    o += "/* " + what + " */\n";
    o += fmt::format("static const {} {}[{}] = {{", real, name, n);
    for (std::size_t i = 0; i < n; ++i) {
      o += fmt::format("{}\n    {} /* {} */", i ? "," : "", lit(values[i]), lit.Decimal(values[i]));
    }
    o += "};\n";
  };
  const std::string rig = spec.rig_source.empty() ? "the scenario's rig" : spec.rig_source;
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
  if (kalman) {
    // the Controller's own numbers (Controller::LinearOf)
    const Controller::Linear k = Controller::LinearOf(c);
    std::array<double, 36> m{};
    std::array<double, 18> lv{};
    std::array<double, 6> n{}, gx{};
    std::array<double, 3> gy{};
    std::copy(k.m, k.m + 36, m.begin());
    std::copy(k.l, k.l + 18, lv.begin());
    std::copy(k.n, k.n + 6, n.begin());
    std::copy(k.gx, k.gx + 6, gx.begin());
    std::copy(k.gy, k.gy + 3, gy.begin());
    o += fmt::format(
        "/* The steady-state Kalman filter of {}'s upright linearisation sampled with a\n"
        " * zero-order hold at Ts (control/kalman.hpp; `cpdip kalman` prints its design):\n"
        " * x_k|k = M x_k-1|k-1 + L y_k + N u_k-1, M = (I - L C) Ad, N = (I - L C) Bd, C = [I3 "
        "0],\n"
        " * u_k-1 the command the drive got. Column-major: M[6 j + i] = M(i, j). Units: M and L\n"
        " * map SI to SI; N in SI per V. */\n",
        Safe(rig));
    arr(P + "_kf_m", m, 36, "M = (I - L C) Ad");
    arr(P + "_kf_l", lv, 18, "L, the measurement update's gain");
    arr(P + "_kf_n", n, 6, "N = (I - L C) Bd, per V");
    if (!plan) {
      // (with a plan the law is the plan's or, once caught, Law on the estimate)
      o += "/* the law on the update, -K (x_k|k - x_ref) = gx x_k-1|k-1 + gy y_k + gu u_k-1 + c:\n"
           " * gx = -K M, gy = -K L, gu = -K N, c = K x_ref (Controller::KalmanLaw) */\n";
      arr(P + "_kf_gx", gx, 6, "gx = -K M, V per SI unit");
      arr(P + "_kf_gy", gy, 3, "gy = -K L, V per m, rad, rad");
      o += fmt::format("static const {} {}_kf_gu = {}; /* gu = -K N: {} */\n", real, P, lit(k.gu),
                       lit.Decimal(k.gu));
      o += fmt::format("static const {} {}_kf_c = {}; /* c = K x_ref, V: {} */\n", real, P,
                       lit(k.c), lit.Decimal(k.c));
    }
  } else {
    std::array<double, 3> b0{}, b2{}, a1{}, a2{};
    for (int i = 0; i < 3; ++i) {
      b0[i] = filters[i].b0();
      b2[i] = filters[i].b2();
      a1[i] = filters[i].a1();
      a2[i] = filters[i].a2();
    }
    o += fmt::format(
        "/* eq 32's derivative filters H(s) = Wc^2 s / (s^2 + 2 zeta Wc s + Wc^2), Tustin at Ts\n"
        " * (cart: fc = {} Hz; links: fc = {} Hz; zeta = {}; {} [filters] or the scenario's):\n"
        " * y_k = b0 u_k + s1, s1 = -a1 y_k + s2, s2 = b2 u_k - a2 y_k; per filter: cart, link 1,\n"
        " * link 2. Units: b0, b2 in 1/s; a1, a2 none. */\n",
        c.filters.cart_cutoff_hz, c.filters.link_cutoff_hz, c.filters.damping, Safe(rig));
    arr(P + "_b0", b0, 3, "b0, 1/s");
    arr(P + "_b2", b2, 3, "b2 = -b0, 1/s");
    arr(P + "_a1", a1, 3, "a1");
    arr(P + "_a2", a2, 3, "a2");
  }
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
  if (has_signal) {
    o += fmt::format(
        "/* the test signal (Fig 8): {} V added to the command for periods k (from reset) with\n"
        " * k >= start and (k - start) mod period < width; the scenario's [disturbance]\n"
        " * impulse (start {} s, period {} s, width {} s) rounded to whole periods, as the\n"
        " * C++ Controller counts them */\n",
        c.test_signal.impulse_amplitude_v, c.test_signal.impulse_start_s,
        c.test_signal.impulse_period_s, c.test_signal.impulse_width_s);
    o += fmt::format("static const {} {}_impulse_v = {}; /* {} */\n", real, P,
                     lit(c.test_signal.impulse_amplitude_v),
                     lit.Decimal(c.test_signal.impulse_amplitude_v));
    o += fmt::format(
        "static const int64_t {0}_impulse_start = {1}, {0}_impulse_period = {2}, "
        "{0}_impulse_width = {3};\n",
        P, sig.start, sig.period, sig.width);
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
  if (plan) {
    const int n = plan->samples();
    std::array<double, 6> bound{};
    for (int i = 0; i < 6; ++i) bound[i] = l.tracking_error[i];
    o += "/* a swing-up's tracking error bounds, per coordinate, SI (the scenario's) */\n";
    bool any = false;
    for (const double b : bound) any = any || b < kInf;
    if (any) {
      o += fmt::format("static const {} {}_tracking_bound[6] = {{", real, P);
      for (int i = 0; i < 6; ++i) {
        // an absent bound is none: the largest finite value stands for it
        o += fmt::format("{}{}", i ? ", " : "",
                         bound[i] < kInf ? lit(bound[i])
                                         : (dbl ? std::string("0x1.fffffffffffffp+1023")
                                                : std::string("0x1.fffffep+127f")));
      }
      o += "};\n";
    }
    o += fmt::format(
        "/* The swing-up's plan (swingup::PlanSwingup, its rig, sampled at Ts) and the\n"
        " * time-varying LQR along it: period k < {0}_PLAN_SAMPLES gives\n"
        " * u_k = plan_u[k] - plan_K[k] (xh_k - plan_x[k]); plan_x has one state more (where\n"
        " * the plan ends: the filters' reference once caught). Rates estimated {1}. */\n",
        U,
        plan->filter_tracking_error ? "on the tracking error, plan_xd + H(y - plan_y)"
                                    : "by eq 32's filters on the readings");
    o += fmt::format("static const {} {}_plan_x[{} + 1][6] = {{\n", real, P, U + "_PLAN_SAMPLES");
    for (int k = 0; k <= n; ++k) {
      o += "  {";
      for (int i = 0; i < 6; ++i) o += (i ? ", " : "") + lit(plan->x[k][i]);
      o += k < n ? "},\n" : "}\n";
    }
    o += "};\n";
    o += fmt::format("/* V */\nstatic const {} {}_plan_u[{}] = {{\n", real, P, U + "_PLAN_SAMPLES");
    for (int k = 0; k < n; ++k) o += "  " + lit(plan->u[k]) + (k + 1 < n ? ",\n" : "\n");
    o += "};\n";
    o += fmt::format("/* V per SI unit */\nstatic const {} {}_plan_K[{}][6] = {{\n", real, P,
                     U + "_PLAN_SAMPLES");
    for (int k = 0; k < n; ++k) {
      o += "  {";
      for (int i = 0; i < 6; ++i) o += (i ? ", " : "") + lit(plan->K[k][i]);
      o += k + 1 < n ? "},\n" : "}\n";
    }
    o += "};\n";
  }
  o += "\n";

  // the code: each expression as the C++'s (control/controller.hpp,
  // loop/supervisor.hpp), in its order
  const std::string zero = lit(0.0);
  o += fmt::format(
      "static {0} {1}_abs({0} v) {{ return v < {2} ? -v : v; }}\n"
      "/* false for an infinity and for NaN (no isfinite: no libm) */\n"
      "static int {1}_finite({0} v) {{ return v - v == {2}; }}\n\n",
      real, P, zero);
  if (!kalman)
    o += fmt::format(
        "/* eq 32's filter i, direct form II transposed (DerivativeFilter::Step) */\n"
        "static {0} {1}_filter({1}_state *s, int i, {0} u) {{\n"
        "  const {0} y = {1}_b0[i] * u + s->s1[i];\n"
        "  s->s1[i] = -{1}_a1[i] * y + s->s2[i];\n"
        "  s->s2[i] = {1}_b2[i] * u - {1}_a2[i] * y;\n"
        "  return y;\n"
        "}}\n\n",
        real, P);
  o += fmt::format(
      "/* counts to m or rad: (counts + zero) * resolution, the sum exact in integers */\n"
      "static {0} {1}_position(const int32_t counts[3], int i) {{\n"
      "  return ({0})((int64_t)counts[i] + {1}_zero_counts[i]) * {1}_resolution[i];\n"
      "}}\n\n",
      real, P);
  o += fmt::format("void {0}_reset({0}_state *s, const int32_t counts[3]) {{\n  int i;\n", P);
  if (kalman) {
    o += fmt::format(
        "  /* at rest on the readings (the first step takes its own) */\n"
        "  for (i = 0; i < 6; ++i) s->xh[i] = i < 3 ? {0}_position(counts, i) : {1};\n"
        "  s->applied_u_v = {1};\n  s->fresh = 1;\n",
        P, zero);
  } else {
    o += "  for (i = 0; i < 3; ++i) {\n";
    if (plan && plan->filter_tracking_error) {
      o += fmt::format("    const {0} y = {1}_position(counts, i) - {1}_plan_x[0][i];\n", real, P);
    } else {
      o += fmt::format("    const {0} y = {1}_position(counts, i);\n", real, P);
    }
    o += fmt::format(
        "    /* at rest on y: s1 = s2 = b2 y */\n"
        "    s->s1[i] = s->s2[i] = {0}_b2[i] * y;\n"
        "  }}\n",
        P);
  }
  o += fmt::format(
      "  s->last_u_v = {1};\n  s->period = 0u;\n  s->steps = 0u;\n  s->caught = 0;\n"
      "  s->mode = {2}_DISARMED;\n  s->trip = {2}_TRIP_NONE;\n  s->trip_coordinate = -1;\n"
      "  s->trip_value = s->trip_limit = {1};\n  s->trip_period = 0u;\n}}\n\n",
      P, zero, U);
  o += fmt::format(
      "void {0}_arm({0}_state *s) {{\n  if (s->mode == {1}_DISARMED) s->mode = {1}_ARMED;\n}}\n\n",
      P, U);
  o += fmt::format(
      "static void {0}_trip({0}_state *s, int reason, {2} value, {2} limit, int coordinate) {{\n"
      "  s->mode = {1}_TRIPPED;\n  s->trip = reason;\n  s->trip_value = value;\n"
      "  s->trip_limit = limit;\n  s->trip_coordinate = coordinate;\n"
      "  s->trip_period = s->steps == 0u ? 0u : s->steps - 1u;\n}}\n\n"
      "void {0}_stop({0}_state *s) {{\n"
      "  if (s->mode != {1}_TRIPPED) {0}_trip(s, {1}_TRIP_OPERATOR, {3}, {3}, -1);\n}}\n\n",
      P, U, real, zero);
  o += fmt::format(
      "const char *{0}_trip_name(int trip) {{\n  switch (trip) {{\n"
      "    case {1}_TRIP_NONE: return \"none\";\n"
      "    case {1}_TRIP_UNHEALTHY: return \"unhealthy\";\n"
      "    case {1}_TRIP_NON_FINITE: return \"non_finite\";\n"
      "    case {1}_TRIP_CART_TRAVEL: return \"cart_travel\";\n"
      "    case {1}_TRIP_ANGLE_WINDOW: return \"angle_window\";\n"
      "    case {1}_TRIP_CART_RATE: return \"cart_rate\";\n"
      "    case {1}_TRIP_LINK_RATE: return \"link_rate\";\n"
      "    case {1}_TRIP_OPERATOR: return \"operator\";\n"
      "    case {1}_TRIP_TRACKING: return \"tracking\";\n"
      "    default: return \"?\";\n  }}\n}}\n\n",
      P, U);

  // the step
  o += fmt::format(
      "void {0}_step({0}_state *s, const int32_t counts[3], int healthy, {0}_output *out) {{\n"
      "  {1} e[6], v, u;\n  int i;\n  ++s->steps;\n",
      P, real);
  if (plan) {
    o += fmt::format(
        "  /* the period's sample of the plan; from its end on, its last state and the law */\n"
        "  const uint64_t n = {0}_PLAN_SAMPLES;\n"
        "  const uint64_t k = s->period < n ? s->period : n;\n"
        "  const {1} *r = {2}_plan_x[k];\n"
        "  s->caught = k >= n;\n"
        "  if (s->period <= n) ++s->period;\n",
        U, real, P);
  } else {
    o += fmt::format(
        "  const uint64_t k = s->period; /* the period's index since reset */\n"
        "  ++s->period;\n");
  }
  o += fmt::format(
      "  e[0] = {0}_position(counts, 0);\n  e[1] = {0}_position(counts, 1);\n"
      "  e[2] = {0}_position(counts, 2);\n",
      P);
  // the stationary law, Controller::Law's order
  const std::string law = fmt::format(
      "-((({0}_K[4] * (e[4] - {0}_x_ref[4]) + {0}_K[2] * (e[2] - {0}_x_ref[2])) +\n"
      "          {0}_K[0] * (e[0] - {0}_x_ref[0])) +\n"
      "         (({0}_K[5] * (e[5] - {0}_x_ref[5]) + {0}_K[3] * (e[3] - {0}_x_ref[3])) +\n"
      "          {0}_K[1] * (e[1] - {0}_x_ref[1])))",
      P);
  if (kalman) {
    o += fmt::format(
        "  if (s->fresh) {{\n"
        "    /* the first period: at rest on the readings */\n"
        "    s->fresh = 0;\n"
        "    for (i = 0; i < 6; ++i) s->xh[i] = i < 3 ? e[i] : {1};\n"
        "{3}"
        "  }} else {{\n"
        "    {2} a[6], b[6];\n"
        "    const {2} *x = s->xh, u0 = s->applied_u_v;\n"
        "{4}"
        "    /* the update in the C++'s order (Controller::KalmanUpdate) */\n"
        "    for (i = 0; i < 6; ++i) {{\n"
        "      a[i] = (({0}_kf_l[i] * e[0] + {0}_kf_l[6 + i] * e[1]) + {0}_kf_l[12 + i] * e[2]) +\n"
        "             (({0}_kf_m[i] * x[0] + {0}_kf_m[6 + i] * x[1]) + {0}_kf_m[12 + i] * x[2]);\n"
        "    }}\n"
        "    for (i = 0; i < 6; ++i)\n"
        "      b[i] = ({0}_kf_m[18 + i] * x[3] + {0}_kf_m[24 + i] * x[4]) + {0}_kf_m[30 + i] * "
        "x[5];\n"
        "    for (i = 0; i < 6; ++i) s->xh[i] = (a[i] + b[i]) + {0}_kf_n[i] * u0;\n"
        "  }}\n"
        "  for (i = 0; i < 6; ++i) e[i] = s->xh[i];\n",
        P, zero, real,
        plan ? std::string()
             : fmt::format("    for (i = 0; i < 6; ++i) e[i] = s->xh[i];\n"
                           "    /* the law u = -K (xh - x_ref), its terms summed as the C++'s */\n"
                           "    v = {};\n",
                           law),
        plan ? std::string()
             : fmt::format(
                   "    /* the law folded into the update, before it (Controller::KalmanLaw) */\n"
                   "    v = ((((({0}_kf_c + {0}_kf_gy[0] * e[0]) + {0}_kf_gy[1] * e[1]) + "
                   "{0}_kf_gy[2] "
                   "* e[2]) +\n"
                   "         (({0}_kf_gx[0] * x[0] + {0}_kf_gx[1] * x[1]) + {0}_kf_gx[2] * x[2])) "
                   "+\n"
                   "         (({0}_kf_gx[3] * x[3] + {0}_kf_gx[4] * x[4]) + {0}_kf_gx[5] * x[5])) "
                   "+\n"
                   "        {0}_kf_gu * u0;\n",
                   P));
  } else if (plan && plan->filter_tracking_error) {
    o += fmt::format(
        "  e[3] = r[3] + {0}_filter(s, 0, e[0] - r[0]);\n"
        "  e[4] = r[4] + {0}_filter(s, 1, e[1] - r[1]);\n"
        "  e[5] = r[5] + {0}_filter(s, 2, e[2] - r[2]);\n",
        P);
  } else {
    o += fmt::format(
        "  e[3] = {0}_filter(s, 0, e[0]);\n  e[4] = {0}_filter(s, 1, e[1]);\n"
        "  e[5] = {0}_filter(s, 2, e[2]);\n",
        P);
  }
  if (plan) {
    o += fmt::format(
        "  out->planned = 0;\n"
        "  if (s->caught) {{\n"
        "    /* the law that catches, u = -K (xh - x_ref): even and odd terms as the C++ */\n"
        "    v = {1};\n"
        "  }} else {{\n"
        "    const {2} *K = {0}_plan_K[k];\n"
        "    v = {0}_plan_u[k] - (((K[4] * (e[4] - r[4]) + K[2] * (e[2] - r[2])) +\n"
        "                         K[0] * (e[0] - r[0])) +\n"
        "                        ((K[5] * (e[5] - r[5]) + K[3] * (e[3] - r[3])) +\n"
        "                         K[1] * (e[1] - r[1])));\n"
        "    out->planned = r;\n"
        "  }}\n",
        P, law, real);
  } else {
    if (!kalman) {
      o += "  /* the law u = -K (xh - x_ref), its terms summed as the C++ sums them */\n";
      o += fmt::format("  v = {}\n", law + ";");
    }
    if (has_signal) {
      o += fmt::format(
          "  /* plus the test signal (0 V outside its impulses: the sum as the C++'s) */\n"
          "  v = v + (((int64_t)k >= {0}_impulse_start &&\n"
          "            ((int64_t)k - {0}_impulse_start) % {0}_impulse_period < {0}_impulse_width)\n"
          "               ? {0}_impulse_v\n"
          "               : {1});\n",
          P, zero);
    } else {
      o += fmt::format("  v = v + {}; /* no test signal: 0 V (as the C++'s sum) */\n", zero);
      o += "  (void)k;\n";
    }
    o += "  out->planned = 0;\n";
  }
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
      "    if (ok) {{\n      s->mode = {0}_RUNNING;\n      out->u_v = u;\n    }}\n  }}\n"
      "{1}"
      "  out->mode = s->mode;\n  out->trip = s->trip;\n}}\n",
      U,
      kalman ? "  /* what the drive got: the next period's prediction (Controller::Applied) */\n"
               "  s->applied_u_v = out->u_v;\n"
             : "");
  return g;
}

}  // namespace cpdip::codegen
