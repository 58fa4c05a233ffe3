#include "cpdip/model/rig.hpp"

#include <fmt/format.h>

#include <array>
#include <cmath>

#include "cpdip/core/error.hpp"

namespace cpdip {
namespace {

// accessors for a number inside a sub-struct of Rig (cart, link1, ...)
template <auto Outer, auto Inner>
FieldSpec Number(std::string_view key, std::string_view symbol, std::string_view unit,
                 std::string_view meaning, double min, bool min_open, double max) {
  FieldSpec f;
  f.key = key;
  f.symbol = symbol;
  f.unit = unit;
  f.meaning = meaning;
  f.kind = FieldKind::kNumber;
  f.min = min;
  f.min_open = min_open;
  f.max = max;
  f.get = [](const Rig& r) -> FieldValue { return (r.*Outer).*Inner; };
  f.set = [](Rig& r, const FieldValue& v) { (r.*Outer).*Inner = std::get<double>(v); };
  return f;
}

// a key a file may leave out (the built-in rig's value then)
FieldSpec Optional(FieldSpec f) {
  f.required = false;
  return f;
}

template <auto Outer, auto Inner>
FieldSpec Integer(std::string_view key, std::string_view unit, std::string_view meaning, double min,
                  double max) {
  FieldSpec f;
  f.key = key;
  f.unit = unit;
  f.meaning = meaning;
  f.kind = FieldKind::kInteger;
  f.min = min;
  f.max = max;
  f.get = [](const Rig& r) -> FieldValue { return (r.*Outer).*Inner; };
  f.set = [](Rig& r, const FieldValue& v) { (r.*Outer).*Inner = std::get<std::int64_t>(v); };
  return f;
}

template <auto Outer, auto Inner>
FieldSpec Boolean(std::string_view key, std::string_view meaning) {
  FieldSpec f;
  f.key = key;
  f.meaning = meaning;
  f.kind = FieldKind::kBoolean;
  f.get = [](const Rig& r) -> FieldValue { return (r.*Outer).*Inner; };
  f.set = [](Rig& r, const FieldValue& v) { (r.*Outer).*Inner = std::get<bool>(v); };
  return f;
}

constexpr std::array<std::string_view, 2> kActuatorChoices = {"force", "speed"};
constexpr std::array<std::string_view, 2> kZeroChoices = {"upright", "hanging"};

template <bool EncoderParams::*Member>
FieldSpec ZeroField(std::string_view key, std::string_view meaning) {
  FieldSpec f;
  f.key = key;
  f.meaning = meaning;
  f.kind = FieldKind::kChoice;
  f.choices = kZeroChoices;
  f.required = false;
  f.get = [](const Rig& r) -> FieldValue {
    return std::string(r.encoders.*Member ? "hanging" : "upright");
  };
  f.set = [](Rig& r, const FieldValue& v) {
    r.encoders.*Member = std::get<std::string>(v) == "hanging";
  };
  return f;
}

// the link sections are alike; only the symbols and the pointer differ
template <auto Link>
std::array<FieldSpec, 5> LinkFields(std::string_view m, std::string_view l, std::string_view lp,
                                    std::string_view i, std::string_view b) {
  return {
      Number<Link, &LinkParams::mass_kg>("mass", m, "kg", "mass of the link", 0.0, true, 100.0),
      Number<Link, &LinkParams::com_m>(
          "com", l, "m", "distance from the link's pivot to its centre of mass", 0.0, false, 10.0),
      Number<Link, &LinkParams::length_m>(
          "length", lp, "m", "distance from the link's pivot to its far end (link 1: the elbow)",
          0.0, true, 10.0),
      Number<Link, &LinkParams::inertia_kg_m2>(
          "inertia", i, "kg m^2", "moment of inertia about the centre of mass (0: point mass)", 0.0,
          false, 100.0),
      Number<Link, &LinkParams::friction_n_m_s_per_rad>(
          "friction", b, "N m s/rad", "viscous friction coefficient of the link's joint", 0.0,
          false, 100.0),
  };
}

constexpr std::array<std::string_view, 2> kFrictionChoices = {"physical", "paper"};

std::vector<FieldSpec> MakeRootFields() {
  std::vector<FieldSpec> fields;
  FieldSpec name;
  name.key = "name";
  name.meaning = "free text naming the rig";
  name.kind = FieldKind::kText;
  name.get = [](const Rig& r) -> FieldValue { return r.name; };
  name.set = [](Rig& r, const FieldValue& v) { r.name = std::get<std::string>(v); };
  fields.push_back(name);

  FieldSpec g;
  g.key = "gravity";
  g.symbol = "g";
  g.unit = "m/s^2";
  g.meaning = "gravitational acceleration";
  g.kind = FieldKind::kNumber;
  g.min = 0.0;
  g.max = 100.0;
  g.get = [](const Rig& r) -> FieldValue { return r.gravity_m_per_s2; };
  g.set = [](Rig& r, const FieldValue& v) { r.gravity_m_per_s2 = std::get<double>(v); };
  fields.push_back(g);

  FieldSpec fm;
  fm.key = "friction_model";
  fm.meaning =
      "\"physical\": dampers on c xd, b1 th1d, b2 th2d (docs/paper.md erratum 2); \"paper\": the "
      "paper's eq 5 literally, b2 on (th1d - th2d)";
  fm.kind = FieldKind::kChoice;
  fm.required = false;
  fm.choices = kFrictionChoices;
  fm.get = [](const Rig& r) -> FieldValue { return std::string(ToString(r.friction_model)); };
  fm.set = [](Rig& r, const FieldValue& v) {
    r.friction_model =
        std::get<std::string>(v) == "paper" ? FrictionModel::kPaper : FrictionModel::kPhysical;
  };
  fields.push_back(fm);

  FieldSpec as;
  as.key = "assumptions";
  as.meaning = "decisions taken where the source of the numbers was silent";
  as.kind = FieldKind::kTextList;
  as.required = false;
  as.get = [](const Rig& r) -> FieldValue { return r.assumptions; };
  as.set = [](Rig& r, const FieldValue& v) {
    r.assumptions = std::get<std::vector<std::string>>(v);
  };
  fields.push_back(as);
  return fields;
}

struct Schema {
  std::vector<FieldSpec> root = MakeRootFields();
  std::array<FieldSpec, 4> cart = {
      Number<&Rig::cart, &CartParams::mass_kg>("mass", "m0", "kg", "mass of the cart", 0.0, true,
                                               1000.0),
      Number<&Rig::cart, &CartParams::friction_n_s_per_m>(
          "friction", "c", "N s/m", "viscous friction coefficient between cart and rail", 0.0,
          false, 1.0e4),
      [] {
        FieldSpec f = Number<&Rig::cart, &CartParams::coulomb_friction_n>(
            "coulomb_friction", "Fc", "N",
            "Coulomb (sliding) friction of the rail, -Fc sign(xd) while the cart moves; 0: none",
            0.0, false, 1.0e4);
        f.required = false;
        return f;
      }(),
      [] {
        FieldSpec f = Number<&Rig::cart, &CartParams::static_friction_n>(
            "static_friction", "Fs", "N",
            "stiction: a cart at rest stays while it needs at most this to stay; 0: Fc", 0.0, false,
            1.0e4);
        f.required = false;
        return f;
      }(),
  };
  std::array<FieldSpec, 5> link1 = LinkFields<&Rig::link1>("m1", "l1", "Lp1", "I1", "b1");
  std::array<FieldSpec, 5> link2 = LinkFields<&Rig::link2>("m2", "l2", "Lp2", "I2", "b2");
  std::array<FieldSpec, 4> circuit = {
      Number<&Rig::circuit, &CircuitParams::virtual_capacitance_f>(
          "virtual_capacitance", "C1", "F",
          "the cart's virtual capacitor of eqs 10-11 (the paper: very large, 1e9)", 0.0, true,
          1e300),
      Number<&Rig::circuit, &CircuitParams::m12_h>(
          "m12", "m12", "H", "mutual inductance cart - link 1 of the paper's circuit (Table 2)",
          -100.0, false, 100.0),
      Number<&Rig::circuit, &CircuitParams::m13_h>(
          "m13", "m13", "H", "mutual inductance cart - link 2 of the paper's circuit (Table 2)",
          -100.0, false, 100.0),
      Number<&Rig::circuit, &CircuitParams::m23_h>(
          "m23", "m23", "H", "mutual inductance link 1 - link 2 of the paper's circuit (Table 2)",
          -100.0, false, 100.0),
  };
  std::array<FieldSpec, 7> encoders = {
      Integer<&Rig::encoders, &EncoderParams::cart_counts_per_rev>(
          "cart_counts_per_rev", "lines/rev", "cart encoder lines per revolution (paper: 1024)", 1,
          1e9),
      Integer<&Rig::encoders, &EncoderParams::link1_counts_per_rev>(
          "link1_counts_per_rev", "lines/rev", "link 1 encoder lines per revolution (paper: 1000)",
          1, 1e9),
      Integer<&Rig::encoders, &EncoderParams::link2_counts_per_rev>(
          "link2_counts_per_rev", "lines/rev", "link 2 encoder lines per revolution (paper: 3000)",
          1, 1e9),
      Boolean<&Rig::encoders, &EncoderParams::quadrature>(
          "quadrature", "x4 quadrature decoding, 4 counts per line (not stated in the paper)"),
      Number<&Rig::encoders, &EncoderParams::cart_travel_per_rev_m>(
          "cart_travel_per_rev", "", "m",
          "cart travel per encoder revolution (belt pulley; not in the paper)", 0.0, true, 10.0),
      ZeroField<&EncoderParams::link1_zero_hanging>(
          "link1_zero",
          "where link 1's encoder reads 0 counts (where it was at power-up): \"upright\" (th1 = "
          "0) or \"hanging\" (th1 = pi)"),
      ZeroField<&EncoderParams::link2_zero_hanging>(
          "link2_zero",
          "where link 2's encoder reads 0 counts, as link 2's own direction: \"upright\" or "
          "\"hanging\" (th2 = 0 at zero counts when both links' zeros agree, pi when not)"),
  };
  std::array<FieldSpec, 3> filters = {
      Number<&Rig::filters, &FilterParams::cart_cutoff_hz>(
          "cart_cutoff", "fc", "Hz", "eq 32 derivative filter bandwidth for xd", 0.0, true, 1e5),
      Number<&Rig::filters, &FilterParams::link_cutoff_hz>(
          "link_cutoff", "fc", "Hz", "eq 32 derivative filter bandwidth for th1d, th2d", 0.0, true,
          1e5),
      Number<&Rig::filters, &FilterParams::damping>("damping", "zeta", "", "eq 32 damping ratio",
                                                    0.0, true, 10.0),
  };
  std::array<FieldSpec, 8> actuator = {
      Number<&Rig::actuator, &ActuatorParams::max_voltage_v>(
          "max_voltage", "", "V", "the command saturates at +-this", 0.0, true, 1e4),
      Number<&Rig::actuator, &ActuatorParams::newton_per_volt>(
          "newton_per_volt", "", "N/V", "force mode: force per volt (the paper's circuit: 1)", 0.0,
          true, 1e6),
      [] {
        FieldSpec f;
        f.key = "model";
        f.meaning =
            "\"force\": F = newton_per_volt * u; \"speed\": the drive in speed mode, F = "
            "speed_loop_gain * (speed_per_volt * u - xd)";
        f.kind = FieldKind::kChoice;
        f.choices = kActuatorChoices;
        f.get = [](const Rig& r) -> FieldValue {
          return std::string(r.actuator.model == ActuatorModel::kSpeed ? "speed" : "force");
        };
        f.set = [](Rig& r, const FieldValue& v) {
          r.actuator.model =
              std::get<std::string>(v) == "speed" ? ActuatorModel::kSpeed : ActuatorModel::kForce;
        };
        return f;
      }(),
      Number<&Rig::actuator, &ActuatorParams::speed_per_volt>(
          "speed_per_volt", "", "m/s/V", "speed mode: commanded cart speed per volt", 0.0, true,
          1e3),
      Number<&Rig::actuator, &ActuatorParams::speed_loop_gain>(
          "speed_loop_gain", "", "N s/m", "speed mode: force per unit speed error", 0.0, true, 1e6),
      Optional(Number<&Rig::actuator, &ActuatorParams::force_limit_n>(
          "force_limit", "", "N",
          "the drive's largest force either way (its current limit), in both modes; 1e6: none", 0.0,
          true, 1e6)),
      Optional(Number<&Rig::actuator, &ActuatorParams::lag_s>(
          "lag_s", "", "s",
          "the drive's first-order lag: it acts on v, dv/dt = (u - v) / lag_s, in either mode; "
          "0: none",
          0.0, false, 1.0)),
      Optional(Number<&Rig::actuator, &ActuatorParams::delay_s>(
          "delay_s", "", "s",
          "the drive's dead time: a command takes effect this much after it is written, a whole "
          "number of the run's periods; 0: none",
          0.0, false, 0.1)),
  };
  std::array<FieldSpec, 1> rail = {
      Number<&Rig::rail, &RailParams::half_travel_m>(
          "half_travel", "", "m",
          "the cart's travel from the rail's centre (x = 0) to either end stop; the simulator "
          "and the swing-up planner keep within it",
          0.0, true, 100.0),
  };
  std::array<SectionSpec, 9> sections = {
      SectionSpec{"", "the rig as a whole", true, root},
      SectionSpec{"cart", "the cart on its rail; x positive to the right", true, cart},
      SectionSpec{"link1",
                  "the bottom link; th1 from the upward vertical, counter-clockwise positive", true,
                  link1},
      SectionSpec{"link2", "the top link; th2 relative to link 1, counter-clockwise positive", true,
                  link2},
      SectionSpec{"circuit",
                  "the paper's equivalent circuit (Table 2): the elements the mechanics does not "
                  "fix; optional, the paper's values when absent",
                  false, circuit},
      SectionSpec{"encoders", "the incremental encoders; optional, the paper's when absent", false,
                  encoders},
      SectionSpec{"filters", "eq 32's derivative filters for the velocities; optional", false,
                  filters},
      SectionSpec{"actuator", "the servo drive and its +-10 V command; optional", false, actuator},
      SectionSpec{"rail", "the rail's travel; optional, 0.5 m either way when absent", false, rail},
  };
};

const Schema& TheSchema() {
  static const Schema schema;
  return schema;
}

}  // namespace

std::span<const SectionSpec> RigSchema() { return TheSchema().sections; }

std::string QualifiedKey(const SectionSpec& section, const FieldSpec& field) {
  return section.name.empty() ? std::string(field.key)
                              : fmt::format("{}.{}", section.name, field.key);
}

const FieldSpec* FindNumberField(std::string_view key) {
  for (const SectionSpec& section : RigSchema()) {
    for (const FieldSpec& field : section.fields) {
      if (field.kind == FieldKind::kNumber && QualifiedKey(section, field) == key) return &field;
    }
  }
  return nullptr;
}

std::array<double, 3> EncoderParams::ZeroCounts() const {
  const double x4 = quadrature ? 4.0 : 1.0;
  const double half1 = 0.5 * static_cast<double>(link1_counts_per_rev) * x4;
  const double half2 = 0.5 * static_cast<double>(link2_counts_per_rev) * x4;
  // th1 = pi at zero counts: pi / res1 = half a turn of counts; th2 at zero
  // counts is link 2's zero direction less link 1's
  const int rel = (link2_zero_hanging ? 1 : 0) - (link1_zero_hanging ? 1 : 0);
  return {0.0, link1_zero_hanging ? half1 : 0.0, rel * half2};
}

std::string_view ToString(FrictionModel model) {
  return model == FrictionModel::kPaper ? "paper" : "physical";
}

Rig DefaultRig() {
  Rig rig;
  rig.name =
      "Yaren & Kizir CPDIP (Kocaeli University), paper values with the decisions of docs/paper.md";
  rig.gravity_m_per_s2 = 9.80665;
  rig.cart = {1.095, 0.001};
  rig.link1 = {0.096, 0.160, 0.32, 0.0, 0.000565};
  rig.link2 = {0.120, 0.150, 0.30, 0.0, 0.000072};
  rig.friction_model = FrictionModel::kPhysical;
  rig.circuit = {1e9, 0.0514, 0.0, 0.0026};
  rig.assumptions = {
      "link1.length = 0.32 m: Lp1 is not given in the paper; the bottom link is taken as a "
      "0.32 m rod with l1 = Lp1/2",
      "link2.length = 0.30 m: Lp2 is not given; taken as 2 l2 (it does not enter the dynamics)",
      "inertia = 0 for both links: point masses, as the paper's eq 7",
      "gravity = 9.80665 m/s^2: not given; Table 2's C2 = 6.6388 F implies it",
      "cart.friction = 0.001 N s/m: assumed by the paper's authors, not measured",
      "friction_model = physical: the elbow damper acts on th2d (docs/paper.md erratum 2), not the "
      "paper's eq 5",
      "circuit.m12 = 0.0514 H, m13 = 0, m23 = 0.0026 H: as printed in Table 2, whose coupling "
      "factors are not given",
      "encoders.cart_travel_per_rev = 0.05 m (a 50 mm-per-turn belt pulley) and quadrature = "
      "true: not given in the paper",
      "actuator: force mode, 1 N per V, +-10 V, as the paper's circuit implies; the speed-mode "
      "numbers (0.1 m/s/V, 30 N s/m) are placeholders for a rig that measures them",
      "the default after the drive study (docs/simulation.md): force mode and Lp1 = 0.32 m are "
      "kept; of 100 plausible speed drives 3 make Fig 3 and Fig 6 hold together, none gives "
      "Fig 6's cart offset, and rigs/identified.toml's geometry changes Figs 6 and 8 little",
  };
  return rig;
}

std::vector<RigViolation> Violations(const Rig& rig) {
  std::vector<RigViolation> out;
  for (const SectionSpec& section : RigSchema()) {
    for (const FieldSpec& field : section.fields) {
      const FieldValue value = field.get(rig);
      // the key is formatted for a violation only: a batch validates every run
      switch (field.kind) {
        case FieldKind::kNumber:
        case FieldKind::kInteger: {
          const double v = std::holds_alternative<double>(value)
                               ? std::get<double>(value)
                               : static_cast<double>(std::get<std::int64_t>(value));
          const bool below = field.min_open ? !(v > field.min) : !(v >= field.min);
          if (!std::isfinite(v) || below || !(v <= field.max)) {
            out.push_back({QualifiedKey(section, field), FormatNumber(v), DescribeRange(field)});
          }
          break;
        }
        case FieldKind::kText:
          if (std::get<std::string>(value).empty()) {
            out.push_back({QualifiedKey(section, field), "\"\"", DescribeRange(field)});
          }
          break;
        default:
          break;
      }
    }
  }
  // combinations no single field can see
  const auto com_within = [&out](const LinkParams& link, std::string_view name) {
    if (link.com_m > link.length_m) {
      out.push_back({fmt::format("{}.com", name), FormatNumber(link.com_m),
                     fmt::format("at most {}.length = {} m (the centre of mass lies on the link)",
                                 name, FormatNumber(link.length_m))});
    }
  };
  com_within(rig.link1, "link1");
  com_within(rig.link2, "link2");
  // a link balanced on its pivot still needs rotational inertia, else M(q) is singular
  const auto has_inertia = [&out](const LinkParams& link, std::string_view name) {
    if (link.com_m == 0.0 && link.inertia_kg_m2 == 0.0) {
      out.push_back({fmt::format("{}.inertia", name), "0",
                     fmt::format("> 0 kg m^2 when {}.com = 0 (a point mass on its own pivot "
                                 "has no rotational inertia of its own)",
                                 name)});
    }
  };
  has_inertia(rig.link1, "link1");
  has_inertia(rig.link2, "link2");
  // a zero half a turn away must be a whole number of counts
  const EncoderParams& enc = rig.encoders;
  const auto even_turn = [&](bool needed, std::int64_t lines, std::string_view key) {
    const std::int64_t counts = lines * (enc.quadrature ? 4 : 1);
    if (needed && counts % 2 != 0) {
      out.push_back({std::string(key), "\"hanging\"",
                     fmt::format("\"upright\" with {} counts per turn (half a turn from upright "
                                 "must be a whole count: an even number of counts per turn)",
                                 counts)});
    }
  };
  even_turn(enc.link1_zero_hanging, enc.link1_counts_per_rev, "encoders.link1_zero");
  even_turn(enc.link1_zero_hanging != enc.link2_zero_hanging, enc.link2_counts_per_rev,
            "encoders.link2_zero");
  if (rig.cart.static_friction_n > 0.0 &&
      rig.cart.static_friction_n < rig.cart.coulomb_friction_n) {
    out.push_back({"cart.static_friction", FormatNumber(rig.cart.static_friction_n),
                   fmt::format("at least cart.coulomb_friction = {} N (sticking holds at least "
                               "what sliding loses), or 0 for equal",
                               FormatNumber(rig.cart.coulomb_friction_n))});
  }
  return out;
}

void Validate(const Rig& rig, std::string_view source) {
  const std::vector<RigViolation> violations = Violations(rig);
  if (violations.empty()) return;
  std::string message;
  for (const RigViolation& v : violations) {
    if (!message.empty()) message += '\n';
    message += fmt::format("{}: {} = {}: expected {}", source, v.key, v.value, v.expected);
  }
  throw InputError(message);
}

}  // namespace cpdip
