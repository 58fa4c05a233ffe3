// cpdip report: the paper's pipeline as one self-contained HTML page of
// figures beside their tables (DIR/report.html), with the CSV files its
// figures were drawn from.
//
// The page is a template (web/report.html) into which the build embeds uPlot
// (web/node_modules/uplot, fetched by scripts/deps.sh), the page's own script
// and styles, and this command writes the data as one JSON document. The page
// makes no request: every byte is inline and its Content-Security-Policy
// forbids fetching anything.

#include <fmt/format.h>

#include <Eigen/LU>
#include <chrono>
#include <complex>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <sstream>

#include "cpdip/control/analysis.hpp"
#include "cpdip/control/design.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/core/units.hpp"
#include "cpdip/docs/format.hpp"
#include "cpdip/docs/log_fit.hpp"
#include "cpdip/docs/reach.hpp"
#include "cpdip/docs/report.hpp"
#include "cpdip/docs/reproduce.hpp"
#include "cpdip/docs/simulation.hpp"
#include "cpdip/docs/study.hpp"
#include "cpdip/ident/pendulum_fit.hpp"
#include "cpdip/ident/rig_update.hpp"
#include "cpdip/io/csv_table.hpp"
#include "cpdip/io/decimate.hpp"
#include "cpdip/io/plan_file.hpp"
#include "cpdip/io/trajectory_file.hpp"
#include "cpdip/model/circuit.hpp"
#include "cpdip/numerics/spectral.hpp"
#include "cpdip/paper/paper.hpp"
#include "cpdip/paper/presets.hpp"
#include "cpdip/reach/reach.hpp"
#include "cpdip/reach/robustness.hpp"
#include "cpdip/swingup/setup.hpp"

namespace cpdip::docs {
namespace {

namespace fs = std::filesystem;

// A CSV the report wrote, read back as a user's script would read it, and its
// columns decimated for the page (io/decimate.hpp) over `peaks`.
nlohmann::json PageSeries(const fs::path& csv, const std::vector<std::string>& columns,
                          const std::vector<std::string>& peaks, std::size_t* rows = nullptr) {
  const CsvColumns table = ReadCsvColumns(csv, columns);
  std::vector<std::span<const double>> peak_columns;
  for (const std::string& p : peaks) {
    for (std::size_t c = 0; c < columns.size(); ++c) {
      if (columns[c] == p) peak_columns.emplace_back(table.values[c]);
    }
  }
  const std::vector<std::size_t> keep =
      MinMaxDecimate(table.values[0], peak_columns, kReportBuckets);
  nlohmann::json series = nlohmann::json::object();
  for (std::size_t c = 0; c < columns.size(); ++c) {
    nlohmann::json v = nlohmann::json::array();
    for (std::size_t i : keep) v.push_back(table.values[c][i]);
    series[columns[c]] = std::move(v);
  }
  if (rows != nullptr) *rows = table.values[0].size();
  return series;
}

struct ExperimentRun {
  std::string group, id, label;
  SimulationConfig config;
};

nlohmann::json Experiments(const Rig& rig, const fs::path& dir, std::vector<std::string>& files) {
  std::vector<ExperimentRun> runs;
  const auto add = [&](const std::string& group, const std::string& id, const std::string& label,
                       const std::string& preset, bool ideal) {
    SimulationConfig c = Preset(preset);
    c.rig = rig;
    c.ideal = ideal;
    c.record = true;
    runs.push_back({group, id, label, c});
  };
  add("fig3", "fig3", "the rig model (+-10 V at the drive)", "fig3", false);
  add("fig3", "fig3-ideal", "the unsaturated full-state loop (--ideal)", "fig3", true);
  add("fig6", "fig6", "simulated", "fig6", false);
  add("fig7", "fig7", "simulated", "fig7", false);
  add("fig7-literal", "fig7-literal", "simulated", "fig7-literal", false);
  add("fig8", "fig8", "simulated", "fig8", false);
  // the swing-up for this rig (docs/swingup.md); none when no plan exists
  // within its limits (the section is left out)
  std::optional<swingup::Plan> plan;
  {
    // the swing-up preset's chain (its noise, its estimator), this rig
    SimulationConfig c = Preset("swingup", rig, false);
    try {
      plan = swingup::ApplySwingup(c, swingup::SwingupSpec{});
      c.record = true;
      runs.push_back({"swingup", "swingup", "simulated (Fig 7's noise)", c});
    } catch (const InputError&) {
      plan.reset();
    }
  }
  std::vector<SimulationConfig> configs;
  for (const ExperimentRun& r : runs) configs.push_back(r.config);
  const std::vector<SimulationResult> results = SimulateBatch(configs, 0);

  struct Group {
    const char* id;
    const char* figure;
    const char* title;
  };
  const std::vector<Group> groups = {
      {"fig3", "Fig. 3", "the first movement from [0, -0.3, 0.5, 0, 0, 0]"},
      {"fig6", "Fig. 6", "balancing with the eq 31 gains"},
      {"fig7", "Fig. 7", "balancing with noise added to the measurements"},
      {"fig7-literal", "Fig. 7 (literal)", "Fig. 7 with the cart noise as printed (erratum 11)"},
      {"fig8", "Fig. 8", "balancing under 1 V impulses every 4 s"},
      {"swingup", "Swing-up",
       "from hanging: the plan within the rig's limits beside the simulated run"},
  };
  // a run's page data from its CSV: the series and the animation's frames
  const auto view = [&](nlohmann::json& jr, const std::string& name) {
    std::size_t rows = 0;
    jr["series"] =
        PageSeries(dir / name, {"t", "x", "th1", "th2", "u"}, {"x", "th1", "th2", "u"}, &rows);
    jr["rows"] = rows;
    // the animation's frames: every kFrameStride-th whole sample
    const CsvColumns f =
        ReadCsvColumns(dir / name, std::vector<std::string>{"t", "x", "th1", "th2"});
    nlohmann::json frames = {{"t", nlohmann::json::array()},
                             {"x", nlohmann::json::array()},
                             {"th1", nlohmann::json::array()},
                             {"th2", nlohmann::json::array()}};
    for (std::size_t k = 0; k < f.values[0].size(); k += kFrameStride) {
      for (std::size_t c = 0; c < 4; ++c) frames[f.names[c]].push_back(f.values[c][k]);
    }
    jr["frames"] = std::move(frames);
  };
  nlohmann::json out = nlohmann::json::array();
  for (const Group& g : groups) {
    if (std::string(g.id) == "swingup" && !plan) continue;
    nlohmann::json jg = {{"id", g.id}, {"figure", g.figure}, {"title", g.title}};
    jg["bands"] = nlohmann::json::object();
    if (std::string(g.id) == "fig6") {
      jg["bands"] = {
          {"x", {paper::kFig6CartMm.min * 1e-3, paper::kFig6CartMm.max * 1e-3}},
          {"th1", {paper::kFig6Th1Deg.min * kRadPerDeg, paper::kFig6Th1Deg.max * kRadPerDeg}},
          {"th2", {paper::kFig6Th2Deg.min * kRadPerDeg, paper::kFig6Th2Deg.max * kRadPerDeg}}};
      jg["band_labels"] = {"paper, measured (max)", "paper, measured (min)"};
    }
    if (std::string(g.id) == "swingup") {
      // the cart's travel against the rail
      jg["bands"] = {{"x", {-rig.rail.half_travel_m, rig.rail.half_travel_m}}};
      jg["band_caption"] =
          "grey band: the rail's travel (rail.half_travel); the plan keeps 0.1 m inside it";
      // (the paper has no swing-up: nothing of it in the legend)
      jg["band_labels"] = {"rail's end (+)", "rail's end (-)"};
    }
    jg["runs"] = nlohmann::json::array();
    for (std::size_t i = 0; i < runs.size(); ++i) {
      if (runs[i].group != g.id) continue;
      const SimulationResult& r = results[i];
      const std::string name = runs[i].id + ".csv";
      WriteTrajectoryCsv(dir / name, r.trajectory);
      files.push_back(name);
      nlohmann::json jr = {{"id", runs[i].id},
                           {"label", runs[i].label},
                           {"csv", name},
                           {"fell", r.fell},
                           {"fell_at_s", r.fell_at_s ? nlohmann::json(*r.fell_at_s) : nullptr},
                           {"fell_reason", r.fell_reason},
                           {"tripped", r.tripped},
                           {"trip_reason", r.trip_reason},
                           {"duration_s", runs[i].config.duration_s}};
      view(jr, name);
      if (runs[i].group == "swingup" && r.tracking_error_max) {
        const State& e = *r.tracking_error_max;
        jr["tracking_error_max"] = {{"x_m", e[0]}, {"th1_rad", e[1]}, {"th2_rad", e[2]}};
      }
      if (runs[i].group == "fig3") {
        jr["first_movement"] = FirstMovement(r.trajectory, runs[i].config.x0);
      }
      jg["runs"].push_back(std::move(jr));
    }
    if (std::string(g.id) == "swingup") {
      // the plan itself, at the loop's 1 ms (plan.csv's columns)
      const std::string name = "swingup-plan.csv";
      WritePlanCsv(dir / name, *plan);
      files.push_back(name);
      nlohmann::json jr = {{"id", "swingup-plan"},
                           {"label", "the plan"},
                           {"csv", name},
                           {"fell", false},
                           {"fell_at_s", nullptr},
                           {"fell_reason", ""},
                           {"tripped", false},
                           {"trip_reason", ""},
                           {"duration_s", plan->duration_s},
                           {"max_abs_u_v", plan->max_abs_u_v},
                           {"max_abs_x_m", plan->max_abs_x_m}};
      view(jr, name);
      jg["runs"].push_back(std::move(jr));
    }
    out.push_back(std::move(jg));
  }
  return out;
}

// L(jw) = K (jwI - A)^{-1} B: the loop broken at the plant input
nlohmann::json Frequency(const Rig& rig) {
  const DesignModel el = MakeDesignModel(rig, "el");
  const Eigen::MatrixXd k = paper::Eq31Gain() * el.to_mechanical;
  const Margins m = LoopMargins(el.A, el.B, k);
  const int n = 600;
  nlohmann::json j = {{"gain", "K_eq31"}, {"model", "el"}};
  nlohmann::json w = nlohmann::json::array(), mag = nlohmann::json::array(),
                 ph = nlohmann::json::array(), re = nlohmann::json::array(),
                 im = nlohmann::json::array();
  const Eigen::Index dim = el.A.rows();
  double previous = 0.0, unwrap = 0.0;
  for (int i = 0; i < n; ++i) {
    const double omega = std::pow(10.0, -2.0 + 5.0 * i / (n - 1));
    const Eigen::MatrixXcd s =
        std::complex<double>(0.0, omega) * Eigen::MatrixXcd::Identity(dim, dim) -
        el.A.cast<std::complex<double>>();
    const Eigen::VectorXcd x = s.partialPivLu().solve(el.B.cast<std::complex<double>>());
    const std::complex<double> l = (k.cast<std::complex<double>>() * x)(0, 0);
    double phase = std::arg(l) * kDegPerRad;
    if (i > 0) {
      while (phase + unwrap - previous > 180.0) unwrap -= 360.0;
      while (phase + unwrap - previous < -180.0) unwrap += 360.0;
    }
    phase += unwrap;
    previous = phase;
    w.push_back(omega);
    mag.push_back(20.0 * std::log10(std::abs(l)));
    ph.push_back(phase);
    re.push_back(l.real());
    im.push_back(l.imag());
  }
  j["omega_rad_s"] = w;
  j["mag_db"] = mag;
  j["phase_deg"] = ph;
  j["re"] = re;
  j["im"] = im;
  const auto opt = [](const std::optional<double>& v) {
    return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
  };
  j["margins"] = {{"closed_loop_stable", m.closed_loop_stable},
                  {"gain_upper", opt(m.gain_upper)},
                  {"gain_lower", opt(m.gain_lower)},
                  {"phase_deg", opt(m.phase_deg)},
                  {"gain_crossover_rad_s", opt(m.gain_crossover_rad_s)},
                  {"phase_crossovers_rad_s", m.phase_crossovers_rad_s},
                  {"min_return_difference", m.min_return_difference}};
  return j;
}

// The swing-up of before this release, for the robustness section: a 4 s
// plan, R = 1, the cart's tracking bound 0.15 m, eq 32's filters throughout
// (docs/swingup.md, "How robust").
constexpr const char* kSwingupBefore =
    "name = \"swingup-before\"\npreset = \"swingup\"\n[estimator]\nkind = \"filters\"\n"
    "[swingup]\nduration = 4.0\nr = 1.0\ntracking_bound = [0.15, 0.5, 0.5, 1.5, 6.0, 6.0]\n";

// the robustness benchmark (`cpdip robustness`, docs/reach.md) of the
// swing-up of this release beside the one before and fig6's balance, each
// criterion at 21 values with the others nominal; a case whose swing-up has
// no plan on this rig is left out
nlohmann::json RobustnessView(const Rig& rig) {
  struct Case {
    const char* id;
    const char* label;
    std::function<Scenario()> scenario;
  };
  const std::vector<Case> cases = {
      {"swingup", "swing-up (this release)", [&] { return PresetScenario("swingup", rig); }},
      {"swingup-before", "swing-up (before: 4 s, R = 1, 0.15 m, filters)",
       [&] {
         Scenario s = ParseScenario(kSwingupBefore, "the report's swing-up of before", ".");
         ReplaceRig(s, rig);
         return s;
       }},
      {"fig6", "fig6 (balance)", [&] { return PresetScenario("fig6", rig); }},
  };
  constexpr int kPoints = 21;
  nlohmann::json out = {{"points", kPoints}, {"cases", nlohmann::json::array()}};
  for (const Case& c : cases) {
    try {
      const ReachSetup setup = PrepareReach(c.scenario(), Criterion(), false);
      LocalExecutor executor(setup.criterion, 0);
      const RobustnessResult r =
          Robustness(setup.base, SelectCriteria(setup.base, ""), kPoints, executor);
      nlohmann::json j = RobustnessJson(c.id, r, kPoints);
      j["id"] = c.id;
      j["label"] = c.label;
      j["criterion"] = setup.criterion.Describe();
      out["cases"].push_back(std::move(j));
    } catch (const InputError&) {
      // (no plan within this rig's limits: that swing-up is left out)
    }
  }
  return out;
}

// the basin map: `cpdip roa --plane th1,th2` for the eq 31 gains on fig6's
// full signal chain, by roa's criterion (reach/reach.hpp)
nlohmann::json Basin(const Rig& rig, int grid, const fs::path& dir,
                     std::vector<std::string>& files) {
  const double half = 0.25;
  SimulationConfig base = Preset("fig6");
  base.rig = rig;
  const Criterion criterion;
  base = JudgedConfig(base, criterion);
  PlaneSpec spec;
  spec.axes = {1, 2};
  spec.first = spec.second = {-half, half};
  spec.grid = {grid, grid};
  LocalExecutor executor(criterion, 0);
  const PlaneResult p = PlaneBasin(base, spec, executor);
  nlohmann::json fell = nlohmann::json::array(), caught = nlohmann::json::array();
  std::ofstream csv(dir / "basin.csv");
  csv << "th1_0,th2_0,caught,fell,fell_at_s\n";
  long standing = 0;
  for (std::size_t i = 0; i < p.first.size(); ++i) {
    nlohmann::json row = nlohmann::json::array(), crow = nlohmann::json::array();
    for (std::size_t j = 0; j < p.second.size(); ++j) {
      const Verdict& v = p.cell[i][j];
      const bool fallen = v.fell_at_s >= 0.0;
      row.push_back(fallen ? nlohmann::json(v.fell_at_s) : nlohmann::json(nullptr));
      crow.push_back(v.caught ? 1 : 0);
      standing += fallen ? 0 : 1;
      csv << fmt::format("{},{},{},{},{}\n", p.first[i], p.second[j], v.caught ? 1 : 0,
                         fallen ? 1 : 0, fallen ? fmt::format("{}", v.fell_at_s) : "");
    }
    fell.push_back(std::move(row));
    caught.push_back(std::move(crow));
  }
  if (!csv) throw InputError(fmt::format("{}: cannot write", (dir / "basin.csv").string()));
  files.push_back("basin.csv");
  return {{"scenario", "fig6"},
          {"duration_s", criterion.horizon_s},
          {"criterion", criterion.Describe()},
          {"csv", "basin.csv"},
          {"th1", p.first},
          {"th2", p.second},
          {"fell_at_s", fell},
          {"caught", caught},
          {"fraction_caught", p.fraction_caught},
          {"fraction_balanced", static_cast<double>(standing) / (grid * grid)}};
}

nlohmann::json Identification(const Rig& rig, const fs::path& dir,
                              std::vector<std::string>& files) {
  nlohmann::json out = nlohmann::json::array();
  for (SwingExperiment e : {SwingExperiment::kBottomLocked, SwingExperiment::kElbowLocked}) {
    const SwingRecord record = SynthesizeSwing(PaperSwingSynthesis(rig, e, 1));
    const PendulumFitOptions fo = ExperimentFitOptions(rig, e);
    const PendulumFit f = FitPendulum(record, fo);
    const std::vector<double> fitted = FittedSwing(f, record, fo);
    const std::string name = fmt::format("swing_{}.csv", SwingExperimentName(e));
    std::ofstream csv(dir / name);
    csv << "t,measured,fitted,residual\n";
    for (std::size_t i = 0; i < record.theta_rad.size(); ++i) {
      csv << fmt::format("{:.6f},{:.17g},{:.17g},{:.17g}\n",
                         record.t0_s + static_cast<double>(i) * record.period_s,
                         record.theta_rad[i], fitted[i], record.theta_rad[i] - fitted[i]);
    }
    if (!csv) throw InputError(fmt::format("{}: cannot write", (dir / name).string()));
    csv.close();
    files.push_back(name);
    const SwingValues paper = PaperSwingFit(e);
    out.push_back({{"experiment", SwingExperimentName(e)},
                   {"csv", name},
                   {"J", f.J},
                   {"b", f.b},
                   {"J_ci", f.J_ci},
                   {"b_ci", f.b_ci},
                   {"paper", {{"J", paper.J}, {"b", paper.b}}},
                   {"rms_residual_rad", f.rms_residual_rad},
                   {"series", PageSeries(dir / name, {"t", "measured", "fitted", "residual"},
                                         {"measured", "fitted", "residual"})}});
  }
  return out;
}

// a calibration: each fitted period's reading as logged, as the fitted
// rig and the start rig simulate it (each window from its own start), and
// the residual (logged - fitted); a reading that came late is left out
nlohmann::json CalibrationView(const ReportCalibration& c, const fs::path& dir,
                               std::vector<std::string>& files) {
  const RunRecord& run = *c.run;
  const LogFitSeries& ser = c.fit->series;
  if (ser.fitted.size() != ser.period.size() || ser.start.size() != ser.period.size()) {
    throw NumericalError("report: the calibration's fit was made without its series");
  }
  const std::string name = "calibration.csv";
  std::ofstream csv(dir / name);
  csv << "t,window,x,th1,th2,x_fitted,th1_fitted,th2_fitted,x_start,th1_start,th2_start,"
         "x_residual,th1_residual,th2_residual\n";
  for (std::size_t i = 0; i < ser.period.size(); ++i) {
    const std::size_t k = ser.period[i];
    if (!run.Fresh(k)) continue;
    const Eigen::Vector3d& y = run.measured[k];
    const Eigen::Vector3d& f = ser.fitted[i];
    const Eigen::Vector3d& st = ser.start[i];
    const Eigen::Vector3d e = y - f;
    csv << fmt::format(
        "{:.6f},{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},"
        "{:.17g},{:.17g},{:.17g},{:.17g}\n",
        run.t_s[k], ser.window[i], y[0], y[1], y[2], f[0], f[1], f[2], st[0], st[1], st[2], e[0],
        e[1], e[2]);
  }
  if (!csv) throw InputError(fmt::format("{}: cannot write", (dir / name).string()));
  csv.close();
  files.push_back(name);
  const std::vector<std::string> columns = {
      "t",           "x",       "th1",       "th2",       "x_fitted",   "th1_fitted",
      "th2_fitted",  "x_start", "th1_start", "th2_start", "x_residual", "th1_residual",
      "th2_residual"};
  nlohmann::json out = LogFitJson(*c.fit, run.source, c.skipped);
  out["csv"] = name;
  out["series"] =
      PageSeries(dir / name, columns, std::vector<std::string>(columns.begin() + 1, columns.end()));
  if (!c.ranges.is_null()) out["calibration"] = c.ranges;
  out["events"] = c.events.is_null() ? nlohmann::json::array() : c.events;
  return out;
}

nlohmann::json CircuitView(const Circuit& c) {
  nlohmann::json elements = nlohmann::json::array();
  for (const CircuitElement& e : c.elements) {
    elements.push_back({{"name", e.name},
                        {"expression", e.expression},
                        {"value", e.value ? nlohmann::json(*e.value) : nullptr},
                        {"unit", e.unit},
                        {"meaning", e.meaning},
                        {"active", e.value && *e.value < 0.0 && e.name[0] == 'C'}});
  }
  return {{"mode", ToString(c.mode)},
          {"shared_resistor", c.resistance(1, 2) != 0.0},
          {"source_sign", c.source_sign},
          {"elements", elements},
          {"warnings", c.warnings}};
}

}  // namespace

nlohmann::json CalibrationEvents(const runlog::Scan& scan) {
  nlohmann::json out = nlohmann::json::array();
  const runlog::EventTable t = runlog::TabulateEvents(scan);
  for (std::size_t i = 0; i < t.t.size(); ++i) {
    std::string kind = t.kind[i];
    std::string text;
    if (kind == "param") {
      if (t.verdict[i] == "accepted") continue;  // (its applied record marks it)
      kind = t.verdict[i];
      text = fmt::format("{} {}{}", t.parameter[i], t.verdict[i],
                         t.verdict[i] == "applied" ? "" : " (" + t.reason[i] + ")");
      text += " by " + t.source[i];
    } else if (kind == "trip") {
      text = "trip: " + t.detail[i];
    } else if (kind == "arm") {
      text = "armed";
    } else {
      continue;
    }
    out.push_back({{"t", t.t[i]}, {"kind", kind}, {"text", text}});
  }
  return out;
}

ReportAnswer WriteReport(const Rig& rig, const std::filesystem::path& dir, int basin_grid,
                         const std::string& version, const std::string& basin_grid_name,
                         const ReportCalibration* calibration) {
  if (basin_grid < 2 || basin_grid > 201) {
    throw InputError(
        fmt::format("{} {}: expected 2 to 201 points per axis", basin_grid_name, basin_grid));
  }
  const auto start = std::chrono::steady_clock::now();
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    throw InputError(fmt::format("--out {}: cannot create the folder ({})", dir.string(),
                                 ec ? ec.message() : "not a folder"));
  }
  std::ostringstream text;
  nlohmann::json data;
  data["title"] = "cpdip report: " + rig.name;
  data["version"] = version;
  data["reproduce"] = ReproduceDocument(rig, text);
  data["reproduce_text"] = text.str();
  nlohmann::json units = nlohmann::json::object();
  for (const SectionSpec& section : RigSchema()) {
    for (const FieldSpec& field : section.fields) {
      if (field.kind != FieldKind::kNumber) continue;
      units[QualifiedKey(section, field)] = {{"symbol", field.symbol}, {"unit", field.unit}};
    }
  }
  data["rig_fields"] = units;
  const EulerLagrangeModel model(rig);
  data["circuits"] = {{"paper", CircuitView(PaperCircuit(rig))},
                      {"exact", CircuitView(ExactCircuit(model, Equilibrium::kUpright))}};
  data["geometry"] = {{"link1_length_m", rig.link1.length_m},
                      {"link2_length_m", rig.link2.length_m},
                      {"rail_limit_m", rig.rail.half_travel_m}};
  std::vector<std::string> files;
  data["experiments"] = Experiments(rig, dir, files);
  data["frequency"] = Frequency(rig);
  data["basin"] = Basin(rig, basin_grid, dir, files);
  data["estimators"] = EstimatorStudy(rig);
  data["robustness"] = RobustnessView(rig);
  data["identification"] = Identification(rig, dir, files);
  if (calibration != nullptr) data["calibration"] = CalibrationView(*calibration, dir, files);
  data["decimation"] = {{"method", "minmax"},
                        {"buckets", kReportBuckets},
                        {"frame_stride", kFrameStride},
                        {"description", kDecimationText}};
  CheckFinite(data, "report");  // the page never shows a NaN (nlohmann would write null)
  const fs::path page = dir / "report.html";
  const std::string html = ReportHtml(data);
  std::ofstream f(page, std::ios::binary);
  f << html;
  f.close();
  if (!f) throw InputError(fmt::format("{}: cannot write", page.string()));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ReportAnswer a;
  a.page = page;
  a.bytes = html.size();
  a.csv = files;
  a.seconds = seconds;
  a.decimation = data["decimation"];
  return a;
}

std::string ReplaceOnce(std::string text, std::string_view marker, std::string_view with) {
  const std::size_t at = text.find(marker);
  if (at == std::string::npos) {
    throw NumericalError(fmt::format("report template: no {} marker", marker));
  }
  return text.replace(at, marker.size(), with);
}

std::string ReportHtml(const nlohmann::json& data) {
  // '<' escaped inside the JSON so that no "</script>" can end its element
  std::string json = data.dump();
  std::string safe;
  safe.reserve(json.size());
  for (char ch : json) {
    if (ch == '<') {
      safe += "\\u003c";
    } else {
      safe += ch;
    }
  }
  std::string html(ReportAsset("report_html"));
  html = ReplaceOnce(html, "/*{{UPLOT_CSS}}*/", ReportAsset("uplot_css"));
  html = ReplaceOnce(html, "/*{{REPORT_CSS}}*/", ReportAsset("report_css"));
  html = ReplaceOnce(html, "{{DATA}}", safe);
  html = ReplaceOnce(html, "/*{{UPLOT_JS}}*/", ReportAsset("uplot_js"));
  html = ReplaceOnce(html, "/*{{REPORT_JS}}*/", ReportAsset("report_js"));
  return html;
}

}  // namespace cpdip::docs
