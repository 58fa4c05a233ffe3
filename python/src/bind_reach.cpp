// roa, montecarlo, tune (the answers as the program's JSON), the free-swing
// identification, the runtime log's reader and the swing-up planner.

#include <fmt/format.h>

#include <iostream>
#include <limits>

#include "common.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/core/units.hpp"
#include "cpdip/docs/identification.hpp"
#include "cpdip/docs/reach.hpp"
#include "cpdip/docs/report.hpp"
#include "cpdip/docs/reproduce.hpp"
#include "cpdip/docs/study.hpp"
#include "cpdip_version.hpp"

#include <sstream>
#include "cpdip/ident/pendulum_fit.hpp"
#ifdef CPDIP_HAVE_MPI
#include "cpdip/reach/mpi.hpp"
#endif
#include "cpdip/ident/rig_update.hpp"
#include "cpdip/io/swing_file.hpp"
#include "cpdip/runtime/log.hpp"
#include "cpdip/swingup/setup.hpp"

namespace cpdip::py {

namespace {

// the keyword arguments roa, montecarlo and tune share (the program's Common)
docs::ReachSetup Setup(const pyb::object& scenario, const pyb::object& params,
                       const pyb::object& gain, bool ideal, const pyb::object& horizon,
                       double fall_deg, double settle_deg, double settle_cart) {
  Scenario s = ToScenario(scenario);
  Prepare(s, params, gain, pyb::none(), pyb::none(), ideal, pyb::none());
  // (PrepareReach validates the criterion: finite, positive, within range)
  Criterion c;
  if (!horizon.is_none()) c.horizon_s = ToFinite(horizon, "horizon");
  c.fall_angle_rad = fall_deg * kRadPerDeg;
  c.settle_angle_rad = settle_deg * kRadPerDeg;
  c.settle_cart_m = settle_cart;
  return docs::PrepareReach(std::move(s), c, !horizon.is_none());
}

// runs `work(executor)` on all cores (or `threads`) with the GIL released,
// Ctrl-C stopping it; progress: None, True (a line on stderr) or a callable
template <class Work>
void WithExecutor(const docs::ReachSetup& p, int threads, const pyb::object& progress,
                  const char* label, Work&& work) {
  if (threads < 0 || threads > 1024) {
    throw InputError(fmt::format("threads = {}: expected 0 (all cores) to 1024", threads));
  }
  std::atomic<bool> stop{false};
  ProgressArg shown(progress, label);
  std::unique_ptr<Executor> owned;
#ifdef CPDIP_HAVE_MPI
  // under mpirun the ranks split the runs, every rank the same answer
  if (mpi::Active() && mpi::Size() > 1) {
    owned = std::make_unique<mpi::Executor>(p.criterion, threads, &stop, shown.Counter());
  }
#endif
  if (!owned) owned = std::make_unique<LocalExecutor>(p.criterion, threads, &stop, shown.Counter());
  Executor& exec = *owned;
  const bool interrupted = RunInterruptible([&] { work(exec); }, &stop, [&] { shown.Show(); });
  shown.Finish();
  if (interrupted) std::cerr << "cpdip: stopped: the answer is partial\n";
}

std::optional<State> OptionalState(const pyb::object& v, const char* what) {
  if (v.is_none()) return std::nullopt;
  return ToState(v, what);
}

std::vector<Uncertainty> Uncertainties(const pyb::object& u, const char* what) {
  // a dict {key: rel} (checked against the rig by the library), or the
  // program's text "key=rel,..."
  if (pyb::isinstance<pyb::dict>(u)) {
    std::vector<Uncertainty> out;
    for (const auto& [k, v] : u.cast<pyb::dict>()) {
      if (!pyb::isinstance<pyb::str>(k)) {
        throw InputError(fmt::format("{}: key {}: expected a rig key's name, e.g. 'cart.mass'",
                                     what, pyb::repr(k).cast<std::string>()));
      }
      Uncertainty x;
      x.key = k.cast<std::string>();
      x.rel = ToFinite(v, fmt::format("{}['{}']", what, x.key));
      out.push_back(x);
    }
    if (out.empty()) {
      throw InputError(
          fmt::format("{}: expected at least one rig key with its relative half-width, e.g. "
                      "{{'cart.mass': 0.05}}",
                      what));
    }
    return out;
  }
  if (pyb::isinstance<pyb::str>(u)) return ParseUncertainties(u.cast<std::string>(), what);
  throw InputError(fmt::format(
      "{} = {}: expected a dict {{'cart.mass': 0.05, ...}} of relative half-widths (or the "
      "program's text 'cart.mass=0.05,...')",
      what, pyb::repr(u).cast<std::string>()));
}

// roa's plane with its grids as numpy arrays: caught and ran (N, M) bool,
// fell_at_s (N, M) s (inf: did not fall; nan: not run), the axes' values
// (N,) and (M,) under their names, boundary (K, 2)
pyb::dict PlaneArrays(const PlaneResult& p, const pyb::handle& doc) {
  pyb::dict d = pyb::reinterpret_borrow<pyb::dict>(doc);
  const auto n = static_cast<pyb::ssize_t>(p.first.size()),
             k = static_cast<pyb::ssize_t>(p.second.size());
  pyb::array_t<bool> caught({n, k}), ran({n, k});
  pyb::array_t<double> fell({n, k});
  for (pyb::ssize_t i = 0; i < n; ++i) {
    for (pyb::ssize_t j = 0; j < k; ++j) {
      const Verdict& v = p.cell[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
      caught.mutable_at(i, j) = v.ran && v.caught;
      ran.mutable_at(i, j) = v.ran;
      fell.mutable_at(i, j) = !v.ran              ? std::numeric_limits<double>::quiet_NaN()
                              : v.fell_at_s < 0.0 ? std::numeric_limits<double>::infinity()
                                                  : v.fell_at_s;
    }
  }
  d["caught"] = caught;
  d["ran"] = ran;
  d["fell_at_s"] = fell;
  const std::string a = StateNames()[static_cast<std::size_t>(p.spec.axes[0])];
  const std::string b = StateNames()[static_cast<std::size_t>(p.spec.axes[1])];
  d[pyb::str(a)] = pyb::array_t<double>(n, p.first.data());
  d[pyb::str(b)] = pyb::array_t<double>(k, p.second.data());
  pyb::array_t<double> boundary({static_cast<pyb::ssize_t>(p.boundary.size()), pyb::ssize_t{2}});
  for (std::size_t i = 0; i < p.boundary.size(); ++i) {
    boundary.mutable_at(static_cast<pyb::ssize_t>(i), 0) = p.boundary[i][0];
    boundary.mutable_at(static_cast<pyb::ssize_t>(i), 1) = p.boundary[i][1];
  }
  d["boundary"] = boundary;
  return d;
}

}  // namespace

void BindReach(pyb::module_& m) {
#ifdef CPDIP_HAVE_MPI
  // started by mpirun or srun: join the job now, leave it at exit
  mpi::Init(nullptr, nullptr);
  if (mpi::Active()) {
    pyb::module_::import("atexit").attr("register")(pyb::cpp_function([] { mpi::Finalize(); }));
  }
  m.attr("mpi_built") = true;
#else
  m.attr("mpi_built") = false;
#endif
  m.def(
      "cluster",
      [] {
        pyb::dict d;
#ifdef CPDIP_HAVE_MPI
        d["rank"] = mpi::Rank();
        d["size"] = mpi::Size();
        d["mpi"] = mpi::Active();
#else
        d["rank"] = 0;
        d["size"] = 1;
        d["mpi"] = false;
#endif
        return d;
      },
      "This process' place in an MPI job: {'rank', 'size', 'mpi'} (0, 1, False alone). Under "
      "mpirun, roa, montecarlo and tune split their runs over the ranks, each rank returning "
      "the same answer.");

  m.def(
      "roa",
      [](const pyb::object& scenario, const pyb::object& ray, const pyb::object& plane,
         const pyb::object& range, const pyb::object& grid, double tolerance, int points,
         double max_scale, const pyb::object& params, const pyb::object& gain, bool ideal,
         const pyb::object& horizon, double fall_angle, double settle_angle, double settle_cart,
         int threads, const pyb::object& progress) {
        const docs::ReachSetup p =
            Setup(scenario, params, gain, ideal, horizon, fall_angle, settle_angle, settle_cart);
        docs::RoaRequest rq;
        rq.ray = OptionalState(ray, "ray");
        rq.ray_options.ray_name = "ray";
        if (plane.is_none() && (!range.is_none() || !grid.is_none())) {
          throw InputError("range and grid go with plane=('th1', 'th2')");
        }
        if (!plane.is_none()) {
          const std::vector<std::string> axes =
              ToStrings(plane, "plane", 2, "two state names, e.g. ('th1', 'th2')");
          PlaneSpec spec;
          spec.plane_name = "plane";
          spec.range_name = "range";
          spec.grid_name = "grid";
          spec.axes = {StateIndex(axes[0], "plane"), StateIndex(axes[1], "plane")};
          if (!range.is_none()) {
            const Eigen::MatrixXd r = ToMatrix(range, "range", 2, 2);
            spec.first = {r(0, 0), r(0, 1)};
            spec.second = {r(1, 0), r(1, 1)};
          }
          if (!grid.is_none()) {
            const std::vector<long> g =
                ToWholeNumbers(grid, "grid", 2, "(N, M), whole numbers from 1 to 2001");
            if (g[0] < 1 || g[1] < 1 || g[0] > 2001 || g[1] > 2001) {
              throw InputError(fmt::format(
                  "grid = ({}, {}): expected (N, M), whole numbers from 1 to 2001", g[0], g[1]));
            }
            spec.grid = {static_cast<int>(g[0]), static_cast<int>(g[1])};
          }
          rq.plane = spec;
        }
        rq.ray_options.tolerance = tolerance;
        rq.ray_options.points = points;
        rq.ray_options.max_scale = max_scale;
        docs::RoaAnswer a;
        WithExecutor(p, threads, progress, "roa", [&](Executor& e) { a = docs::Roa(p, rq, e); });
        pyb::dict out = FromJson(a.doc).cast<pyb::dict>();
        if (a.plane && out.contains("plane")) out["plane"] = PlaneArrays(*a.plane, out["plane"]);
        return out;
      },
      pyb::arg("scenario") = "fig6", pyb::kw_only(), pyb::arg("ray") = pyb::none(),
      pyb::arg("plane") = pyb::none(), pyb::arg("range") = pyb::none(),
      pyb::arg("grid") = pyb::none(), pyb::arg("tolerance") = 1e-3, pyb::arg("points") = 15,
      pyb::arg("max_scale") = 256.0, pyb::arg("params") = pyb::none(),
      pyb::arg("gain") = pyb::none(), pyb::arg("ideal") = false, pyb::arg("horizon") = pyb::none(),
      pyb::arg("fall_angle") = 90.0, pyb::arg("settle_angle") = 1.0, pyb::arg("settle_cart") = 0.05,
      pyb::arg("threads") = 0, pyb::arg("progress") = pyb::none(),
      "The basin of attraction as `cpdip roa --json` (a dict): the radius along a ray (a "
      "direction from upright [x, th1, th2, xd, th1d, th2d] in m, rad, m/s, rad/s) and/or a "
      "grid on a plane (two state names, range ((A, B), (C, D)) in the states' SI units, "
      "grid (N, M)), the plane's 'caught' (N, M) bool, 'ran' (N, M) bool, 'fell_at_s' (N, M) "
      "(inf: did not fall; nan: not run), the axes' values (N,) and (M,) under their names "
      "and 'boundary' (K, 2) as numpy arrays; the criterion: judged at horizon s (default "
      "10), fallen past fall_angle DEGREES, settled within settle_angle DEGREES and "
      "settle_cart m. Ctrl-C returns the partial answer (partial: True).");

  m.def(
      "montecarlo",
      [](const pyb::object& scenario, long samples, const pyb::object& uncertainty,
         std::uint64_t seed, const pyb::object& params, const pyb::object& gain, bool ideal,
         const pyb::object& horizon, double fall_angle, double settle_angle, double settle_cart,
         int threads, const pyb::object& progress) {
        if (samples < 1) throw InputError(fmt::format("samples = {}: expected 1 or more", samples));
        const docs::ReachSetup p =
            Setup(scenario, params, gain, ideal, horizon, fall_angle, settle_angle, settle_cart);
        MonteCarloOptions mo;
        mo.samples = samples;
        mo.uncertainties = Uncertainties(uncertainty, "uncertainty");
        mo.seed = seed;
        mo.samples_name = "samples";
        mo.uncertainty_name = "uncertainty";
        docs::MonteCarloAnswer a;
        WithExecutor(p, threads, progress, "montecarlo",
                     [&](Executor& e) { a = docs::RunMonteCarlo(p, mo, e); });
        return FromJson(a.doc);
      },
      pyb::arg("scenario") = "fig6", pyb::kw_only(), pyb::arg("samples"), pyb::arg("uncertainty"),
      pyb::arg("seed") = 1, pyb::arg("params") = pyb::none(), pyb::arg("gain") = pyb::none(),
      pyb::arg("ideal") = false, pyb::arg("horizon") = pyb::none(), pyb::arg("fall_angle") = 90.0,
      pyb::arg("settle_angle") = 1.0, pyb::arg("settle_cart") = 0.05, pyb::arg("threads") = 0,
      pyb::arg("progress") = pyb::none(),
      "Robustness as `cpdip montecarlo --json`: the success rate over `samples` rigs drawn "
      "uniformly within uncertainty {'cart.mass': 0.05, ...} (relative half-widths of rig "
      "keys, or 'noise.variance'), its 95% Wilson interval and the sensitivity ranking; the "
      "criterion's fall_angle and settle_angle in DEGREES, settle_cart m, horizon s.");

  m.def(
      "robustness",
      [](const pyb::object& scenario, const pyb::object& criteria, int points,
         const pyb::object& params, const pyb::object& gain, bool ideal, const pyb::object& horizon,
         double fall_angle, double settle_angle, double settle_cart, int threads,
         const pyb::object& progress) {
        const docs::ReachSetup p =
            Setup(scenario, params, gain, ideal, horizon, fall_angle, settle_angle, settle_cart);
        docs::RobustnessRequest rq;
        rq.criteria_name = "criteria";
        rq.points_name = "points";
        rq.points = points;
        if (pyb::isinstance<pyb::str>(criteria)) {
          rq.criteria = criteria.cast<std::string>();
        } else if (!criteria.is_none()) {
          std::string text;
          for (const pyb::handle& c : criteria) {
            if (!pyb::isinstance<pyb::str>(c)) {
              throw InputError(fmt::format(
                  "criteria: expected names (str), e.g. ['cart.mass', 'actuator.delay'], got {}",
                  pyb::str(pyb::type::of(c)).cast<std::string>()));
            }
            text += (text.empty() ? "" : ",") + c.cast<std::string>();
          }
          rq.criteria = text;
        }
        docs::RobustnessAnswer a;
        WithExecutor(p, threads, progress, "robustness",
                     [&](Executor& e) { a = docs::RunRobustness(p, rq, e); });
        return FromJson(a.doc);
      },
      pyb::arg("scenario") = "fig6", pyb::kw_only(), pyb::arg("criteria") = pyb::none(),
      pyb::arg("points") = 21, pyb::arg("params") = pyb::none(), pyb::arg("gain") = pyb::none(),
      pyb::arg("ideal") = false, pyb::arg("horizon") = pyb::none(), pyb::arg("fall_angle") = 90.0,
      pyb::arg("settle_angle") = 1.0, pyb::arg("settle_cart") = 0.05, pyb::arg("threads") = 0,
      pyb::arg("progress") = pyb::none(),
      "The robustness benchmark as `cpdip robustness --json`: each criterion (a list of "
      "names, or None for all: cpdip.robustness_criteria()) swept over its range at `points` "
      "values with the others nominal, the controller the nominal rig's; each criterion's "
      "values, caught (1, 0, None: not run) and score (the fraction caught), and 'overall' "
      "(the mean of the scores); the criterion's fall_angle and settle_angle in DEGREES, "
      "settle_cart m, horizon s.");

  m.def(
      "robustness_criteria", [] { return RobustnessCriterionNames(); },
      "The robustness benchmark's criteria, in its order (cpdip.robustness).");

  m.def(
      "tune",
      [](const pyb::object& scenario, const std::string& objective, int budget,
         const pyb::object& rays, double tolerance, long samples, const pyb::object& uncertainty,
         std::uint64_t seed, const pyb::object& params, const pyb::object& gain, bool ideal,
         const pyb::object& horizon, double fall_angle, double settle_angle, double settle_cart,
         int threads, const pyb::object& progress) {
        const docs::ReachSetup p =
            Setup(scenario, params, gain, ideal, horizon, fall_angle, settle_angle, settle_cart);
        docs::TuneRequest rq;
        rq.objective_name = "objective";
        rq.uncertainty_name = "uncertainty";
        rq.budget_name = "budget";
        rq.samples_name = "samples";
        rq.objective = objective;
        rq.budget = budget;
        if (!rays.is_none()) {
          const Eigen::MatrixXd r = ToMatrix(rays, "rays", -1, 6);
          for (Eigen::Index i = 0; i < r.rows(); ++i) rq.rays.push_back(r.row(i).transpose());
        }
        rq.tolerance = tolerance;
        rq.samples = samples;
        if (!uncertainty.is_none()) rq.uncertainties = Uncertainties(uncertainty, "uncertainty");
        rq.seed = seed;
        docs::TuneAnswer a;
        WithExecutor(p, threads, progress, "tune",
                     [&](Executor& e) { a = docs::RunTune(p, rq, e); });
        return FromJson(a.doc);
      },
      pyb::arg("scenario") = "fig6", pyb::kw_only(), pyb::arg("objective") = "roa",
      pyb::arg("budget") = 40, pyb::arg("rays") = pyb::none(), pyb::arg("tolerance") = 1e-2,
      pyb::arg("samples") = 100, pyb::arg("uncertainty") = pyb::none(), pyb::arg("seed") = 1,
      pyb::arg("params") = pyb::none(), pyb::arg("gain") = pyb::none(), pyb::arg("ideal") = false,
      pyb::arg("horizon") = pyb::none(), pyb::arg("fall_angle") = 90.0,
      pyb::arg("settle_angle") = 1.0, pyb::arg("settle_cart") = 0.05, pyb::arg("threads") = 0,
      pyb::arg("progress") = pyb::none(),
      "Bryson's allowed errors searched (NLopt's Sbplx) for the LQR that reaches furthest, as "
      "`cpdip tune --json`: objective 'roa' (the mean radius along rays, rows of 6 in m, rad, "
      "m/s, rad/s) or 'montecarlo' (the success rate over uncertainty); budget designs, the "
      "paper's first; the criterion's fall_angle and settle_angle in DEGREES.");

  m.def(
      "reproduce",
      [](const pyb::object& rig) {
        const Rig r = ToRig(rig);
        std::ostringstream text;
        nlohmann::json doc;
        {
          pyb::gil_scoped_release release;
          doc = docs::ReproduceDocument(r, text);
        }
        return pyb::make_tuple(FromJson(doc), text.str());
      },
      pyb::kw_only(), pyb::arg("rig") = pyb::none(),
      "The paper's pipeline stage by stage, as `cpdip reproduce`: (document, text), the "
      "document `cpdip reproduce --json`'s (the rig, the linearisation, the circuits, the LQR "
      "designs beside the paper's gains, Figs 3 and 6-8 simulated, the identification, the "
      "identified geometry) and the text it prints.");

  m.def(
      "report",
      [](const pyb::object& out, const pyb::object& rig, int basin_grid) {
        const Rig r = ToRig(rig);
        const std::string dir = pyb::module_::import("os").attr("fspath")(out).cast<std::string>();
        docs::ReportAnswer a;
        {
          pyb::gil_scoped_release release;
          a = docs::WriteReport(
              r, dir, basin_grid,
              "cpdip " CPDIP_VERSION " (revision " CPDIP_REVISION "), Python module", "basin_grid");
        }
        pyb::dict d;
        d["report"] = a.page.string();
        d["bytes"] = a.bytes;
        d["csv"] = a.csv;
        d["seconds"] = a.seconds;
        d["decimation"] = FromJson(a.decimation);
        return d;
      },
      pyb::arg("out") = "report", pyb::kw_only(), pyb::arg("rig") = pyb::none(),
      pyb::arg("basin_grid") = 41,
      "`cpdip report`: OUT/report.html, the pipeline as figures on one self-contained page "
      "that opens offline, and the CSV of every figure beside it; basin_grid initial angles "
      "per axis of the basin map (2 to 201). Returns what was written.");

  m.def(
      "study_drive",
      [](const pyb::object& rig) {
        const Rig r = ToRig(rig);
        nlohmann::json j;
        {
          pyb::gil_scoped_release release;
          j = docs::DriveStudy(r);
        }
        return FromJson(j);
      },
      pyb::kw_only(), pyb::arg("rig") = pyb::none(),
      "Which speed-mode drives (0.05-0.5 m/s/V, 2-50 Hz, 25-400 N) make the paper's "
      "observations hold together on the rig, as `cpdip study drive --json`: eq 31 stable, Fig "
      "3's first movement and catch, Fig 6's ranges; {'rows': [...], 'chosen', ...}.");

  m.def(
      "identify",
      [](const pyb::object& record, double period, const pyb::object& mass, const pyb::object& com,
         double g, const std::string& experiment, const pyb::object& rig, const std::string& units,
         std::int64_t counts_per_rev, double offset, int extra_starts) {
        SwingRecord rec;
        SwingCsvOptions co;
        co.unit = ParseAngleUnit(units, "units");
        co.counts_per_rev = counts_per_rev;
        co.offset_rad = offset;
        co.units_name = "units";
        co.counts_per_rev_name = "counts_per_rev";
        co.offset_name = "offset";
        if (pyb::isinstance<pyb::str>(record) || pyb::hasattr(record, "__fspath__")) {
          rec = LoadSwingCsv(pyb::module_::import("os").attr("fspath")(record).cast<std::string>(),
                             co);
        } else {
          // an array of angles in `units` (as a record's theta column), every `period` s
          const Eigen::MatrixXd a = ToMatrix(record, "record", -1, 1);
          if (!(period > 0.0) || !std::isfinite(period)) {
            throw InputError(fmt::format(
                "period = {}: an array of angles needs its sample period, s (> 0)", period));
          }
          if (co.unit == AngleUnit::kCounts && counts_per_rev <= 0) {
            throw InputError(fmt::format(
                "counts_per_rev = {}: angles in encoder counts need the counts per revolution "
                "(> 0)",
                counts_per_rev));
          }
          if (!std::isfinite(offset)) {
            throw InputError(fmt::format("offset = {}: expected a finite angle, rad", offset));
          }
          const double to_rad = AngleToRadians(co.unit, counts_per_rev);
          rec.period_s = period;
          rec.theta_rad.assign(a.data(), a.data() + a.rows());
          for (double& v : rec.theta_rad) v = v * to_rad + offset;
          rec.source = "record";
          CheckSwingRecord(rec);
        }
        PendulumFitOptions fo;
        fo.extra_starts = extra_starts;
        if (!experiment.empty()) {
          if (!mass.is_none() || !com.is_none()) {
            throw InputError(
                "give mass and com or experiment (which takes them from the rig), not both");
          }
          const SwingExperiment e = ParseSwingExperiment(experiment, "experiment");
          const PendulumFitOptions from = ExperimentFitOptions(ToRig(rig), e);
          fo.mass_kg = from.mass_kg;
          fo.com_m = from.com_m;
          fo.gravity_m_per_s2 = from.gravity_m_per_s2;
        } else {
          if (mass.is_none() || com.is_none()) {
            throw InputError(
                "identify needs the swinging body's mass and centre of mass: mass=M, com=LC, or "
                "experiment='elbow-locked'|'bottom-locked' to take them from the rig");
          }
          fo.mass_kg = ToFinite(mass, "mass");
          fo.com_m = ToFinite(com, "com");
          fo.gravity_m_per_s2 = g;
        }
        PendulumFit fit;
        {
          pyb::gil_scoped_release release;
          fit = FitPendulum(rec, fo);
        }
        pyb::dict out = FromJson(docs::FitJson(fit, fo)).cast<pyb::dict>();
        const std::vector<double> model = FittedSwing(fit, rec, fo);
        out["fitted"] = pyb::array_t<double>(static_cast<pyb::ssize_t>(model.size()), model.data());
        out["measured"] = pyb::array_t<double>(static_cast<pyb::ssize_t>(rec.theta_rad.size()),
                                               rec.theta_rad.data());
        Eigen::VectorXd t(static_cast<Eigen::Index>(rec.theta_rad.size()));
        for (Eigen::Index i = 0; i < t.size(); ++i)
          t[i] = rec.t0_s + static_cast<double>(i) * rec.period_s;
        out["t"] = t;
        return out;
      },
      pyb::arg("record"), pyb::kw_only(), pyb::arg("period") = 0.0, pyb::arg("mass") = pyb::none(),
      pyb::arg("com") = pyb::none(), pyb::arg("g") = 9.80665, pyb::arg("experiment") = "",
      pyb::arg("rig") = pyb::none(), pyb::arg("units") = "rad", pyb::arg("counts_per_rev") = 0,
      pyb::arg("offset") = 0.0, pyb::arg("extra_starts") = 1,
      "The free-swing fit of eq 24 as `cpdip identify --json`: J (kg m^2 about the pivot) and b "
      "(N m s/rad) with 95% intervals, from a swing record's CSV (t, theta) or an array of "
      "angles from hanging every `period` s, either in `units` ('rad', 'deg' or 'counts' with "
      "counts_per_rev) plus `offset` (rad); the body's mass (kg) and com (m), or "
      "experiment='elbow-locked'|'bottom-locked' on a rig. Adds 't', 'measured' and 'fitted' "
      "arrays (rad).");

  m.def(
      "synth_swing",
      [](const std::string& experiment, const pyb::object& rig, double release_deg, double delay,
         double duration, double rate, double noise_std, const pyb::object& counts_per_rev,
         const pyb::object& J, const pyb::object& b, std::uint64_t seed) {
        const SwingExperiment e = ParseSwingExperiment(experiment, "experiment");
        // the paper's J, b and the rig's m, lc, g and encoder; the record's
        // delay, noise and sampling from the arguments (as the program's options)
        SwingSynthesis s = PaperSwingSynthesis(ToRig(rig), e, seed);
        if (!J.is_none()) s.J = ToFinite(J, "J");
        if (!b.is_none()) s.b = ToFinite(b, "b");
        s.release_rad = ToFinite(pyb::float_(release_deg), "release_deg") * kRadPerDeg;
        s.record_delay_s = delay;
        s.duration_s = duration;
        s.rate_hz = rate;
        s.noise_std_rad = noise_std;
        if (!counts_per_rev.is_none()) {
          const long c = ToWholeNumber(counts_per_rev, "counts_per_rev",
                                       "a whole number of counts per revolution (0: none)");
          if (c < 0)
            throw InputError(fmt::format("counts_per_rev = {}: expected 0 (none) or more", c));
          s.counts_per_rev = c;
        }
        const SwingRecord r = SynthesizeSwing(s);
        pyb::dict out;
        out["period"] = r.period_s;
        out["t0"] = r.t0_s;
        out["theta"] =
            pyb::array_t<double>(static_cast<pyb::ssize_t>(r.theta_rad.size()), r.theta_rad.data());
        out["J"] = s.J;
        out["b"] = s.b;
        out["counts_per_rev"] = s.counts_per_rev;
        return out;
      },
      pyb::arg("experiment") = "elbow-locked", pyb::kw_only(), pyb::arg("rig") = pyb::none(),
      pyb::arg("release_deg") = 90.0, pyb::arg("delay") = 0.0, pyb::arg("duration") = 20.0,
      pyb::arg("rate") = 1000.0, pyb::arg("noise_std") = 0.0,
      pyb::arg("counts_per_rev") = pyb::none(), pyb::arg("J") = pyb::none(),
      pyb::arg("b") = pyb::none(), pyb::arg("seed") = 1,
      "A synthetic free swing as `cpdip identify synth --experiment` writes it: the paper's "
      "fitted J (kg m^2) and b (N m s/rad), or those given, on the rig's locked geometry, "
      "released at rest from release_deg, recorded from `delay` s after for `duration` s at "
      "`rate` Hz through the rig's encoder (counts_per_rev: another, 0 none) with Gaussian "
      "noise_std rad; {'period', 't0', 'theta' (rad from hanging), 'J', 'b', "
      "'counts_per_rev'}.");

  m.def(
      "read_log",
      [](const pyb::object& path) {
        const runlog::Scan s =
            runlog::ScanFile(pyb::module_::import("os").attr("fspath")(path).cast<std::string>());
        const runlog::CycleTable t = runlog::Tabulate(s);
        pyb::dict out;
        for (std::size_t i = 0; i < t.names.size(); ++i) {
          out[pyb::str(t.names[i])] = pyb::array_t<double>(
              static_cast<pyb::ssize_t>(t.columns[i].size()), t.columns[i].data());
        }
        out["supervisor"] = t.supervisor;
        out["trip"] = t.trip;
        out["header"] = s.header_json.empty()
                            ? pyb::object(pyb::none())
                            : pyb::module_::import("json").attr("loads")(s.header_json);
        out["damaged"] = s.first_damaged_byte.has_value();
        out["damage"] = s.damage;
        out["records"] = s.records;
        return out;
      },
      pyb::arg("path"),
      "A runtime log (`cpdip run --log`) as numpy arrays by the CSV's column names (t, x, ..., "
      "u, x_meas, ..., th2d_est, cycle, latency_us, ...; the true state only when the plant "
      "gave it), 'supervisor' and 'trip' as lists of names, the header as a dict, and whether "
      "the file is damaged (the whole records before the damage are read).");

  m.def(
      "swingup_plan",
      [](const pyb::object& rig, double duration, bool min_time, int intervals,
         double max_link_rate, const pyb::object& max_cart_speed, double rail_margin,
         double voltage_headroom) {
        swingup::SwingupSpec spec;
        spec.duration_s = duration;
        spec.min_time = min_time;
        spec.intervals = intervals;
        spec.max_link_rate_rad_s = max_link_rate;
        if (!max_cart_speed.is_none())
          spec.max_cart_speed_m_s = ToFinite(max_cart_speed, "max_cart_speed");
        spec.rail_margin_m = rail_margin;
        spec.voltage_headroom = voltage_headroom;
        const Rig r = ToRig(rig);
        swingup::Plan plan;
        {
          pyb::gil_scoped_release release;
          plan = swingup::PlanSwingUp(r, spec.Request(r));
        }
        pyb::dict out;
        out["feasible"] = plan.feasible;
        out["status"] = plan.solver.status;
        out["iterations"] = plan.solver.iterations;
        out["solve_time_s"] = plan.solver.time_s;
        out["duration_s"] = plan.duration_s;
        out["period_s"] = plan.period_s;
        const auto n = static_cast<Eigen::Index>(plan.x.size());
        Eigen::MatrixXd x(n, 6);
        for (Eigen::Index i = 0; i < n; ++i)
          x.row(i) = plan.x[static_cast<std::size_t>(i)].transpose();
        out["t"] = Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(
            plan.t.data(), static_cast<Eigen::Index>(plan.t.size())));
        out["x"] = x;
        out["u"] = Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(
            plan.u.data(), static_cast<Eigen::Index>(plan.u.size())));
        out["max_abs_u_v"] = plan.max_abs_u_v;
        out["max_abs_x_m"] = plan.max_abs_x_m;
        out["defect_max"] = plan.defect_max;
        out["energy_v2s"] = plan.energy_v2s;
        return out;
      },
      pyb::kw_only(), pyb::arg("rig") = pyb::none(), pyb::arg("duration") = 3.0,
      pyb::arg("min_time") = false, pyb::arg("intervals") = 150,
      pyb::arg("max_link_rate") = swingup::kTrackableLinkRate,
      pyb::arg("max_cart_speed") = pyb::none(), pyb::arg("rail_margin") = 0.1,
      pyb::arg("voltage_headroom") = 1.0,
      "The swing-up plan from hanging to upright within the rig's limits (`cpdip swingup "
      "plan`; IPOPT on a Hermite-Simpson collocation): {'feasible', 'status', 't' (N), 'x' "
      "(N, 6), 'u' (N, V held over each 1 ms), ...}; duration s, or min_time. The simulation "
      "of a swing-up is cpdip.simulate('swingup').");
}

}  // namespace cpdip::py
