// The paper's pipeline end to end, one stage after another (`cpdip reproduce`,
// cpdip.reproduce, and `cpdip report`'s data).
//
// Stages so far: 1 the rig and its assumptions, 2 the linearisation and the
// open-loop poles, 3 the equivalent circuits (Table 2 beside the paper's
// printed values and the exact circuit), 4 the LQR design of Section 3 beside
// the paper's two printed gains, 5 the experiments of Section 4 simulated,
// 6 the free-swing identification of Section 2.3 (eq 24) on synthetic swings,
// 7 the design and the experiments on this rig beside the identified geometry.
// Each later part appends its stage.

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <Eigen/LU>
#include <iostream>
#include <limits>

#include "cpdip/control/analysis.hpp"
#include "cpdip/control/design.hpp"
#include "cpdip/control/lqr.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/core/units.hpp"
#include "cpdip/docs/circuit.hpp"
#include "cpdip/docs/design.hpp"
#include "cpdip/docs/format.hpp"
#include "cpdip/docs/identification.hpp"
#include "cpdip/docs/reproduce.hpp"
#include "cpdip/docs/simulation.hpp"
#include "cpdip/docs/study.hpp"
#include "cpdip/ident/pendulum_fit.hpp"
#include "cpdip/ident/rig_update.hpp"
#include "cpdip/model/circuit.hpp"
#include "cpdip/model/euler_lagrange.hpp"
#include "cpdip/numerics/spectral.hpp"
#include "cpdip/paper/paper.hpp"
#include "cpdip/paper/presets.hpp"

namespace cpdip::docs {
namespace {

// stage 1: the rig, every number with its symbol and unit, then the assumptions
nlohmann::json StageRig(const Rig& rig, std::ostream& out) {
  nlohmann::json j;
  out << fmt::format("== Stage 1: the rig ==\n{}\n", rig.name);
  // the key column as wide as the longest key, so that every row lines up
  std::size_t width = 3;
  for (const SectionSpec& section : RigSchema()) {
    for (const FieldSpec& field : section.fields) {
      if (field.kind == FieldKind::kNumber) {
        width = std::max(width, QualifiedKey(section, field).size());
      }
    }
  }
  out << fmt::format("  {:<{}} {:<6} {:>12}  {}\n", "key", width, "symbol", "value", "unit");
  for (const SectionSpec& section : RigSchema()) {
    for (const FieldSpec& field : section.fields) {
      if (field.kind != FieldKind::kNumber) continue;
      const double v = std::get<double>(field.get(rig));
      const std::string key = QualifiedKey(section, field);
      out << fmt::format("  {:<{}} {:<6} {:>12.6g}  {}\n", key, width, field.symbol, v, field.unit);
      j["values"][key] = v;
    }
  }
  out << fmt::format("  friction model: {}\n", ToString(rig.friction_model));
  j["friction_model"] = ToString(rig.friction_model);
  out << "assumptions:\n";
  if (rig.assumptions.empty()) out << "  (none stated in the rig file)\n";
  for (const std::string& a : rig.assumptions) out << "  - " << a << '\n';
  j["name"] = rig.name;
  j["assumptions"] = rig.assumptions;
  return j;
}

// stage 2: A, B at the upright equilibrium and the open-loop poles at all four
nlohmann::json StageLinearization(const EulerLagrangeModel& model, std::ostream& out) {
  nlohmann::json j;
  const Linearization up = model.Linearize(Equilibrium::kUpright);
  out << "\n== Stage 2: linearisation (Euler-Lagrange, analytic) ==\n";
  out << "about the upright equilibrium, state [x, th1, th2, xd, th1d, th2d], input F (N)\nA =\n"
      << MatrixText(up.A) << "B =\n"
      << MatrixText(up.B.transpose());
  j["A"] = ToJson(up.A);
  j["B"] = VectorJson(up.B);
  out << "open-loop poles (1/s; the paper prints none to compare with):\n";
  for (Equilibrium eq : kAllEquilibria) {
    const auto eig = SortedEigenvalues(model.Linearize(eq).A);
    int unstable = 0;
    for (const auto& z : eig) unstable += z.real() > 1e-9 ? 1 : 0;
    std::string text;
    for (const auto& z : eig) text += (text.empty() ? "" : ", ") + ComplexText(z);
    out << fmt::format("  {:<8} {} unstable: {}\n", ToString(eq), unstable, text);
    j["poles"][std::string(ToString(eq))] = EigenvaluesJson(eig);
  }
  return j;
}

// stage 3: Table 2 computed from the rig, as printed, and the exact circuit
nlohmann::json StageCircuit(const Rig& rig, const EulerLagrangeModel& model, std::ostream& out) {
  const Circuit paper = PaperCircuit(rig);
  const Circuit exact = ExactCircuit(model, Equilibrium::kUpright);
  out << "\n== Stage 3: the equivalent circuit (Table 2; eqs 22-23) ==\n";
  out << fmt::format("  {:<4} {:<16} {:>14} {:>14}   {:<28} {:>14}\n", "elem", "paper formula",
                     "from the rig", "printed", "exact circuit (upright)", "value");
  nlohmann::json rows = nlohmann::json::array();
  for (const paper::Table2Element& p : paper::kTable2) {
    const CircuitElement& pe = paper.element(p.element);
    const CircuitElement& ee = exact.element(p.element);
    out << fmt::format("  {:<4} {:<16} {:>14} {:>14}   {:<28} {:>14}\n", p.element, pe.expression,
                       ElementValueText(pe), p.printed, ee.expression, ElementValueText(ee));
    rows.push_back({{"element", p.element},
                    {"paper", pe.value ? nlohmann::json(*pe.value) : nlohmann::json(nullptr)},
                    {"printed", p.printed},
                    {"exact", ee.value ? nlohmann::json(*ee.value) : nlohmann::json(nullptr)}});
  }
  const CircuitElement& r4 = exact.element("R4");
  out << fmt::format("  {:<4} {:<16} {:>14} {:>14}   {:<28} {:>14}\n", "R4", "-", "-", "-",
                     r4.expression, ElementValueText(r4));
  out << "  (the exact circuit's charges are [x, th1, th1 + th2]; its R3 = b2 is shared by meshes "
         "2 "
         "and 3)\n";
  const auto poles = [](const Circuit& c) {
    std::string text;
    for (const auto& z : SortedEigenvalues(c.A))
      text += (text.empty() ? "" : ", ") + ComplexText(z);
    return text;
  };
  out << "open-loop poles, paper's circuit (eqs 22-23 as printed): " << poles(paper) << '\n';
  out << "open-loop poles, exact circuit (= the mechanical linearisation): " << poles(exact)
      << '\n';
  for (const std::string& w : paper.warnings) out << "  paper's circuit: " << w << '\n';
  for (const std::string& w : exact.warnings) out << "  exact circuit: " << w << '\n';
  return {{"table2", rows}, {"paper", CircuitJson(paper)}, {"exact", CircuitJson(exact)}};
}

// stage 4: the paper's LQR design, every K on every model, and erratum 9
nlohmann::json StageController(const Rig& rig, std::ostream& out) {
  const Eigen::MatrixXd q = paper::Q(), r = paper::R();
  out << "\n== Stage 4: the LQR design (Section 3, eqs 25-31) ==\n";
  out << fmt::format("the paper's weights Q = diag({}), R = {}; u = -K x\n",
                     fmt::join(paper::kQDiagonal, ", "), paper::kR);
  // eqs 29-30 with the printed charge errors; the velocities' errors are not
  // printed ("as low as possible"), 1 here
  const auto& e = paper::kBrysonMaxErrors;
  const BrysonWeights bryson = Bryson(
      {e[0], e[1], e[2], std::numeric_limits<double>::infinity(), 1.0, 1.0}, paper::kUMaxVolts);
  out << fmt::format(
      "(Bryson's rule with the printed errors {} and u_max = {} V gives Q11 = {:.4g}, "
      "Q22 = {:.4g}, Q33 = {:.4g}, R = {:.4g}: the paper's Q11 = {} is not 1/{}^2, erratum 7)\n",
      fmt::join(e, ", "), paper::kUMaxVolts, bryson.Q(0, 0), bryson.Q(1, 1), bryson.Q(2, 2),
      bryson.R(0, 0), paper::kQDiagonal[0], e[0]);

  const DesignModel el = MakeDesignModel(rig, "el");
  const DesignModel pc = MakeDesignModel(rig, "paper-circuit");
  const DesignModel ec = MakeDesignModel(rig, "exact-circuit");
  const auto design = [&](const DesignModel& m) {
    return Eigen::MatrixXd(DesignGain(rig, m.name, q, r, false, paper::kTs));
  };
  const Eigen::MatrixXd k_printed = paper::PrintedGain(), k_eq31 = paper::Eq31Gain();
  struct Gain {
    const char* name;
    const char* what;
    Eigen::MatrixXd k;
  };
  const std::vector<Gain> gains = {
      {"K_el", "LQR on the mechanical linearisation", design(el)},
      {"K_paper_circuit", "LQR on eqs 22-23 as printed", design(pc)},
      {"K_exact_circuit", "LQR on the exact circuit (Q on its charges)", design(ec)},
      {"K_printed", "printed before eq 31 (from Q, R)", k_printed},
      {"K_eq31", "eq 31, tuned on the rig", k_eq31},
  };
  out << "gains on [x, th1, th2, xd, th1d, th2d]:\n";
  nlohmann::json jg = nlohmann::json::object();
  for (const Gain& g : gains) {
    std::string ks;
    for (int i = 0; i < 6; ++i) ks += fmt::format("{}{:9.4f}", i ? " " : "", g.k(0, i));
    out << fmt::format("  {:<16} [{}]  {}\n", g.name, ks, g.what);
    jg[g.name] = VectorJson(g.k.row(0).transpose());
  }
  // closed loops: each K (mechanical coordinates) on each model
  const auto worst = [](const DesignModel& m, const Eigen::MatrixXd& k_mech) {
    const auto poles = ClosedLoopPoles(m.A, m.B, k_mech * m.to_mechanical);
    return poles.front();
  };
  out << "closed loop, the rightmost eigenvalue of each K on each model:\n";
  out << fmt::format("  {:<16} {:>34} {:>34}\n", "", "mechanical model (= exact circuit)",
                     "paper's circuit (eqs 22-23)");
  nlohmann::json jcl = nlohmann::json::object();
  for (const Gain& g : gains) {
    const Pole a = worst(el, g.k), b = worst(pc, g.k);
    const auto cell = [](const Pole& p) {
      return fmt::format("{} {}", ComplexText(p.value), p.value.real() < 0 ? "stable" : "UNSTABLE");
    };
    out << fmt::format("  {:<16} {:>34} {:>34}\n", g.name, cell(a), cell(b));
    nlohmann::json row;
    for (const auto& [model, name] : {std::pair{&el, "el"}, std::pair{&pc, "paper_circuit"}}) {
      nlohmann::json ev = nlohmann::json::array();
      for (const Pole& p : ClosedLoopPoles(model->A, model->B, g.k * model->to_mechanical)) {
        ev.push_back({{"re", p.value.real()}, {"im", p.value.imag()}});
      }
      row[name] = ev;
    }
    jcl[g.name] = row;
  }

  // erratum 9: can any reading of eqs 22-23 give the printed K?
  out << "erratum 9, LQR on readings of eqs 22-23 against the printed K (|K - K_printed| / "
         "|K_printed|):\n";
  nlohmann::json jv = nlohmann::json::array();
  const Circuit base = PaperCircuit(rig);
  struct Variant {
    bool rounded;      // Table 2's printed L2 = 0.0025 H instead of m1 l1^2 = 0.0024576 H
    double c2, c3, e;  // signs of mesh 2's and mesh 3's capacitor terms and of the source
  };
  // as printed (+C2, -C3 in eq 22, -E in eq 23), each sign flipped, and the printed L2
  std::vector<Variant> variants;
  for (double c2 : {1.0, -1.0}) {
    for (double c3 : {-1.0, 1.0}) {
      for (double e : {-1.0, 1.0}) variants.push_back({false, c2, c3, e});
    }
  }
  variants.push_back({true, 1.0, -1.0, -1.0});
  for (const Variant& var : variants) {
    Circuit c = base;
    if (var.rounded) c.inductance(1, 1) = paper::Table2("L2").value;
    c.elastance[1] = var.c2 * std::abs(base.elastance[1]);
    c.elastance[2] = var.c3 * std::abs(base.elastance[2]);
    c.source_sign = var.e;
    RecomputeStateSpace(c);
    const Eigen::MatrixXd k = Lqr(c.A, c.B, q, r).K;
    const double rel = (k - k_printed).norm() / k_printed.norm();
    const double rel_flip = (k + k_printed).norm() / k_printed.norm();
    std::string ks;
    for (int i = 0; i < 6; ++i) ks += fmt::format("{}{:9.4f}", i ? " " : "", k(0, i));
    const std::string what = fmt::format(
        "{}C2 {}C3 {}E{}", var.c2 > 0 ? "+" : "-", var.c3 > 0 ? "+" : "-", var.e > 0 ? "+" : "-",
        var.rounded ? fmt::format(", L2 = {}", paper::Table2("L2").value)
                    : std::string(var.c2 > 0 && var.c3 < 0 && var.e < 0 ? " (as printed)" : ""));
    out << fmt::format("  {:<28} [{}]  distance {:.3f}, sign-flipped {:.3f}\n", what, ks, rel,
                       rel_flip);
    jv.push_back({{"variant", what},
                  {"K", VectorJson(k.row(0).transpose())},
                  {"relative_distance", rel},
                  {"relative_distance_sign_flipped", rel_flip}});
  }
  out << "  none of them is the printed K: the paper's K does not follow from its printed model\n"
         "  (confirmed). With the source as -E, K1 = -31.6228: the sign convention of eq 23's "
         "input is\n"
         "  the opposite of u = -Kx on a force to the right; K1 = sqrt(Q11/R) = 31.6228 is the "
         "only\n"
         "  entry every variant shares (in magnitude), as it must for a free cart integrator.\n";
  return {{"Q_diagonal", VectorJson(q.diagonal())},
          {"R", paper::kR},
          {"gains", jg},
          {"closed_loops", jcl},
          {"erratum9_variants", jv}};
}

// stage 5: the experiments of Section 4 (Figs 3, 6-8) simulated on this rig
nlohmann::json StageSimulation(const Rig& rig, std::ostream& out) {
  out << "\n== Stage 5: the experiments (Section 4, Figs 3 and 6-8), simulated ==\n";
  out << "1 ms sampling, encoders 1024/1000/3000 lines x4, eq 32 filters (Tustin), +-10 V at 1 "
         "N/V,\n"
         "RK4 with 4 sub-steps, the eq 31 gains\n";
  nlohmann::json j;
  std::vector<std::string> names = {"fig6", "fig7", "fig7-literal", "fig8"};
  std::vector<SimulationConfig> configs;
  for (const std::string& n : names) {
    SimulationConfig c = Preset(n);
    c.rig = rig;
    c.record = false;
    configs.push_back(c);
  }
  const std::vector<SimulationResult> results = SimulateBatch(configs, 0);
  out << fmt::format("  {:<13} {:^20} {:^18} {:^18} {:^17}  {}\n", "experiment", "cart x (mm)",
                     "th1 (deg)", "th2 (deg)", "u (V)", "");
  const auto range = [](const paper::Range& r) { return fmt::format("{} .. {}", r.min, r.max); };
  out << fmt::format("  {:<13} {:^20} {:^18} {:^18} {:^17}  {}\n", "Fig 6 (rig)",
                     range(paper::kFig6CartMm), range(paper::kFig6Th1Deg),
                     range(paper::kFig6Th2Deg), "-", "measured, as printed");
  for (std::size_t i = 0; i < names.size(); ++i) {
    const SimulationSummary& m = results[i].summary;
    const std::string status =
        results[i].fell ? fmt::format("FELL at {:.3f} s", *results[i].fell_at_s) : "balanced 20 s";
    out << fmt::format(
        "  {:<13} {:>8.1f} .. {:<8.1f} {:>7.2f} .. {:<7.2f} {:>7.2f} .. {:<7.2f} "
        "{:>6.2f} .. {:<7.2f}  {}\n",
        names[i], m.x_min * 1e3, m.x_max * 1e3, m.th1_min * kDegPerRad, m.th1_max * kDegPerRad,
        m.th2_min * kDegPerRad, m.th2_max * kDegPerRad, m.u_min, m.u_max, status);
    j[names[i]] = SummaryJson(PresetScenario(names[i]), results[i]);
  }
  // Fig 3: which way do the cart and the links move first?
  out << "Fig 3 (switch-on at [0, -0.3, 0.5, 0, 0, 0]; the paper: cart and th1 move positive, th2 "
         "negative):\n";
  for (bool ideal : {false, true}) {
    SimulationConfig c = Preset("fig3");
    c.rig = rig;
    c.ideal = ideal;
    c.duration_s = 0.05;
    const SimulationResult r = Simulate(c);
    const State d = r.trajectory.back().x - c.x0;
    const nlohmann::json m = MovementJson(r.trajectory.back().x, c.x0, r.trajectory.back().t);
    out << fmt::format("  {:<40} after 50 ms: x {}, th1 {}, th2 {}{}\n",
                       ideal ? "unsaturated full-state loop (--ideal)" : "the rig model (+-10 N)",
                       m["x"].get<std::string>(), m["th1"].get<std::string>(),
                       m["th2"].get<std::string>(),
                       m["as_paper"].get<bool>() ? "  (as the paper)" : "  (not as the paper)");
    j[ideal ? "fig3_ideal_first_move" : "fig3_first_move"] = {d[0], d[1], d[2]};
  }
  // rail friction beyond viscous: can stiction hold the cart off centre?
  out << "Fig 6 with rail friction (Coulomb Fc, stiction Fs = 1.5 Fc; cart.coulomb_friction, "
         "cart.static_friction):\n";
  nlohmann::json jf = nlohmann::json::array();
  {
    std::vector<SimulationConfig> fc_runs;
    const std::vector<double> levels = {0.25, 0.5, 1.0, 2.0};
    for (double fc : levels) {
      SimulationConfig c = Preset("fig6");
      c.rig = rig;
      c.rig.cart.coulomb_friction_n = fc;
      c.rig.cart.static_friction_n = 1.5 * fc;
      c.record = false;
      fc_runs.push_back(c);
    }
    const std::vector<SimulationResult> fr = SimulateBatch(fc_runs, 0);
    for (std::size_t i = 0; i < levels.size(); ++i) {
      const SimulationSummary& m = fr[i].summary;
      out << fmt::format(
          "  Fc = {:<5} N  x {:>7.1f} .. {:<7.1f} mm  th1 {:>6.2f} .. {:<6.2f} deg  th2 {:>6.2f} "
          ".. "
          "{:<6.2f} deg  {}\n",
          levels[i], m.x_min * 1e3, m.x_max * 1e3, m.th1_min * kDegPerRad, m.th1_max * kDegPerRad,
          m.th2_min * kDegPerRad, m.th2_max * kDegPerRad,
          fr[i].fell ? fmt::format("FELL at {:.3f} s", *fr[i].fell_at_s) : "balanced 20 s");
      jf.push_back({{"coulomb_friction_n", levels[i]},
                    {"static_friction_n", 1.5 * levels[i]},
                    {"fell", fr[i].fell},
                    {"x_mm", {m.x_min * 1e3, m.x_max * 1e3}},
                    {"th1_deg", {m.th1_min * kDegPerRad, m.th1_max * kDegPerRad}},
                    {"th2_deg", {m.th2_min * kDegPerRad, m.th2_max * kDegPerRad}}});
    }
  }
  j["rail_friction"] = jf;
  {
    const nlohmann::json study = DriveStudy(rig);
    out << DriveStudySummary(study);
    j["drive_study"] = {{"holding", study["holding"]}, {"chosen", study["chosen"]}};
  }
  out << "what the model leaves out that the rig had:\n"
         "  - the drive: the paper's +-10 V is a speed command to a 400 W servo in speed mode; "
         "the\n"
         "    default actuator is 1 N/V force, far weaker (Fig 3 needs ~136 V = 136 N at "
         "switch-on)\n"
         "  - rail friction beyond viscous c (Coulomb, stiction) and belt compliance: the rig's "
         "cart\n"
         "    sits at -88..-55 mm, an offset no viscous model produces\n"
         "  - the links' true lengths and inertias (Lp1 assumed, point masses; the identified J1, "
         "J2\n"
         "    are not used), encoder offsets at switch-on, the DS1103's computation delay\n"
         "  - the cart noise of Fig 7 read literally falls within 0.5 s (erratum 11); fig7 uses 1 "
         "mm\n";
  return j;
}

// stage 6: the two locked-joint swings of Section 2.3, synthesised with the
// paper's fits and the rig's geometry and encoders, fitted back, and mapped
// onto the rig
nlohmann::json StageIdentification(const Rig& rig, std::ostream& out) {
  out << "\n== Stage 6: identification from free swings (Section 2.3, eq 24) ==\n";
  out << "synthetic records: the paper's J, b; released at rest from 90 deg 13 ms before the "
         "first sample;\n20 s at 1 kHz, the rig's encoder (x4), Gaussian noise of variance 1e-5 "
         "rad^2 (Fig 7's), seed 1\n";
  nlohmann::json j;
  out << fmt::format("  {:<14} {:>10} {:>10} {:>24} {:>9}  {:>11} {:>11} {:>24} {:>8}  {}\n",
                     "experiment", "J paper", "J fit", "95% interval", "error", "b paper", "b fit",
                     "95% interval", "error", "RMS resid.");
  Rig updated = rig;
  std::vector<std::string> refusals;
  for (SwingExperiment e : {SwingExperiment::kBottomLocked, SwingExperiment::kElbowLocked}) {
    const SwingValues paper = PaperSwingFit(e);
    const PendulumFitOptions fo = ExperimentFitOptions(rig, e);
    const PendulumFit f = FitPendulum(SynthesizeSwing(PaperSwingSynthesis(rig, e, 1)), fo);
    out << fmt::format(
        "  {:<14} {:>10.6f} {:>10.6f} {:>11.6f}..{:<11.6f} {:>+8.3f}%  {:>11.3e} {:>11.3e} "
        "{:>11.3e}..{:<11.3e} {:>+7.2f}%  {:.2e} rad\n",
        SwingExperimentName(e), paper.J, f.J, f.J_ci[0], f.J_ci[1], 100.0 * (f.J / paper.J - 1.0),
        paper.b, f.b, f.b_ci[0], f.b_ci[1], 100.0 * (f.b / paper.b - 1.0), f.rms_residual_rad);
    nlohmann::json je = FitJson(f, fo);
    je["paper"] = {{"J", paper.J}, {"b", paper.b}};
    try {
      const RigUpdate u = ApplySwingFit(updated, e, f);
      updated = u.rig;
      je["rig_update"] = {{"inertia_kg_m2", u.inertia_kg_m2},
                          {"friction_n_m_s_per_rad", u.friction_n_m_s_per_rad},
                          {"note", u.note}};
    } catch (const InputError& err) {
      refusals.push_back(err.what());
      je["rig_update"] = {{"refused", err.what()}};
    }
    j[std::string(SwingExperimentName(e))] = je;
  }
  out << fmt::format(
      "onto the rig (the bottom-locked swing first; it gives I2 = J2 - m2 l2^2 and b2):\n"
      "  link2.inertia = {:.4g} kg m^2, link2.friction = {:.4g} N m s/rad\n"
      "  link1.friction = {:.4g} N m s/rad{}\n",
      updated.link2.inertia_kg_m2, updated.link2.friction_n_m_s_per_rad,
      updated.link1.friction_n_m_s_per_rad,
      refusals.empty() ? fmt::format(", link1.inertia = {:.4g} kg m^2", updated.link1.inertia_kg_m2)
                       : " (unchanged: the elbow-locked update was refused)");
  for (const std::string& r : refusals) out << "  refused: " << r << "\n";
  if (!refusals.empty()) {
    out << "the paper's J1 is smaller than this geometry's point masses alone put about the "
           "bottom pivot:\nits Lp1 (not printed; 0.32 m assumed) or its masses and centres of "
           "mass differ from the rig's.\n";
  }
  return j;
}

// stage 7: the design and the experiments on this rig and on the geometry
// that gives the paper's identified J1, J2 (rigs/identified.toml)
nlohmann::json StageGeometries(const Rig& rig, std::ostream& out) {
  out << "\n== Stage 7: this rig beside the geometry of the identified J1, J2 "
         "(rigs/identified.toml) ==\n";
  Rig identified;
  try {
    identified = IdentifiedRig(rig);
  } catch (const InputError& e) {
    out << "  " << e.what() << '\n';
    return {{"refused", e.what()}};
  }
  const std::vector<std::pair<std::string, const Rig*>> rigs = {{"this rig", &rig},
                                                                {"identified", &identified}};
  const std::vector<std::string> figs = {"fig6", "fig7", "fig8"};
  std::vector<SimulationConfig> runs;
  for (const auto& [name, r] : rigs) {
    for (const std::string& f : figs) {
      SimulationConfig c = Preset(f);
      c.rig = *r;
      c.record = false;
      runs.push_back(c);
    }
    SimulationConfig c3 = Preset("fig3");
    c3.rig = *r;
    c3.duration_s = 0.05;
    runs.push_back(c3);
  }
  const std::vector<SimulationResult> res = SimulateBatch(runs, 0);
  nlohmann::json j = nlohmann::json::object();
  const std::size_t per = figs.size() + 1;
  for (std::size_t i = 0; i < rigs.size(); ++i) {
    const Rig& r = *rigs[i].second;
    const EulerLagrangeModel model(r);
    const Linearization up = model.Linearize(Equilibrium::kUpright);
    std::vector<double> unstable;
    for (const auto& z : SortedEigenvalues(up.A)) {
      if (z.real() > 1e-9) unstable.push_back(z.real());
    }
    const Eigen::MatrixXd k_el = DesignGain(r, "el", paper::Q(), paper::R(), false, paper::kTs);
    const Pole worst = ClosedLoopPoles(up.A, up.B, paper::Eq31Gain()).front();
    out << fmt::format(
        "  {}: link1.length = {:.6g} m, link1.inertia = {:.4g}, link2.inertia = {:.4g} "
        "kg m^2\n",
        rigs[i].first, r.link1.length_m, r.link1.inertia_kg_m2, r.link2.inertia_kg_m2);
    out << fmt::format(
        "    unstable poles upright {:.4g} 1/s; K_el [{:.4g}]; eq 31's rightmost closed-loop "
        "pole {}\n",
        fmt::join(unstable, ", "),
        fmt::join(std::vector<double>(k_el.data(), k_el.data() + k_el.size()), ", "),
        ComplexText(worst.value));
    nlohmann::json jr = {
        {"link1_length_m", r.link1.length_m},
        {"link2_inertia_kg_m2", r.link2.inertia_kg_m2},
        {"unstable_poles", unstable},
        {"K_el", VectorJson(k_el.row(0).transpose())},
        {"eq31_rightmost_pole", {{"re", worst.value.real()}, {"im", worst.value.imag()}}}};
    for (std::size_t f = 0; f < figs.size(); ++f) {
      const SimulationResult& x = res[i * per + f];
      const SimulationSummary& m = x.summary;
      out << fmt::format(
          "    {:<5} x {:>6.1f} .. {:<6.1f} mm  th1 {:>6.2f} .. {:<6.2f} deg  th2 "
          "{:>6.2f} .. {:<6.2f} deg  {}\n",
          figs[f], m.x_min * 1e3, m.x_max * 1e3, m.th1_min * kDegPerRad, m.th1_max * kDegPerRad,
          m.th2_min * kDegPerRad, m.th2_max * kDegPerRad,
          x.fell ? fmt::format("FELL at {:.3f} s", *x.fell_at_s) : "balanced");
      jr[figs[f]] = {{"fell", x.fell},
                     {"x_mm", {m.x_min * 1e3, m.x_max * 1e3}},
                     {"th1_deg", {m.th1_min * kDegPerRad, m.th1_max * kDegPerRad}},
                     {"th2_deg", {m.th2_min * kDegPerRad, m.th2_max * kDegPerRad}}};
    }
    const SimulationResult& f3 = res[i * per + figs.size()];
    const nlohmann::json first = FirstMovement(f3.trajectory, runs[i * per + figs.size()].x0);
    if (!first.is_null()) {
      out << fmt::format("    fig3  first movement x {}, th1 {}, th2 {}\n",
                         first["x"].get<std::string>(), first["th1"].get<std::string>(),
                         first["th2"].get<std::string>());
    }
    jr["fig3_first_movement"] = first;
    j[i == 0 ? "this" : "identified"] = jr;
  }
  return j;
}

}  // namespace

nlohmann::json ReproduceDocument(const Rig& rig, std::ostream& text) {
  const EulerLagrangeModel model(rig);
  nlohmann::json doc;
  doc["paper"] = kPaperTitle;
  doc["stages"]["rig"] = StageRig(rig, text);
  text << std::flush;  // (a terminal or a pipe sees each stage as it is done)
  doc["stages"]["linearization"] = StageLinearization(model, text);
  text << std::flush;
  doc["stages"]["circuit"] = StageCircuit(rig, model, text);
  text << std::flush;
  doc["stages"]["controller"] = StageController(rig, text);
  text << std::flush;
  doc["stages"]["simulation"] = StageSimulation(rig, text);
  text << std::flush;
  doc["stages"]["identification"] = StageIdentification(rig, text);
  text << std::flush;
  doc["stages"]["geometries"] = StageGeometries(rig, text);
  text << std::flush;
  return doc;
}

}  // namespace cpdip::docs
