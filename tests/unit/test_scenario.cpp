// Scenario files: the schema drives the parser, the printer and the docs;
// a printed preset reads back to the same configuration and the same run.

#include <gtest/gtest.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>

#include "cpdip/control/design.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/io/rig_file.hpp"
#include "cpdip/io/scenario_file.hpp"
#include "cpdip/paper/paper.hpp"
#include "cpdip/paper/presets.hpp"
#include "cpdip/swingup/setup.hpp"

namespace cpdip {
namespace {

// every field of two configurations, bit for bit (the controller as it will
// run: the rig's filters and limits with the scenario's overrides)
void ExpectSameConfig(const SimulationConfig& a, const SimulationConfig& b, const std::string& w) {
  const ControllerParams pa = EffectiveControllerParams(a), pb = EffectiveControllerParams(b);
  EXPECT_EQ(pa.K, pb.K) << w;
  EXPECT_EQ(pa.x_ref, pb.x_ref) << w;
  EXPECT_EQ(pa.period_s, pb.period_s) << w;
  EXPECT_EQ(pa.filters.cart_cutoff_hz, pb.filters.cart_cutoff_hz) << w;
  EXPECT_EQ(pa.filters.link_cutoff_hz, pb.filters.link_cutoff_hz) << w;
  EXPECT_EQ(pa.filters.damping, pb.filters.damping) << w;
  EXPECT_EQ(pa.max_voltage_v, pb.max_voltage_v) << w;
  EXPECT_EQ(pa.max_slew_v_per_s, pb.max_slew_v_per_s) << w;
  EXPECT_EQ(pa.resolution, pb.resolution) << w;
  EXPECT_EQ(pa.full_state, pb.full_state) << w;
  EXPECT_EQ(pa.test_signal.impulse_amplitude_v, pb.test_signal.impulse_amplitude_v) << w;
  EXPECT_EQ(pa.test_signal.impulse_period_s, pb.test_signal.impulse_period_s) << w;
  EXPECT_EQ(pa.test_signal.impulse_width_s, pb.test_signal.impulse_width_s) << w;
  EXPECT_EQ(pa.test_signal.impulse_start_s, pb.test_signal.impulse_start_s) << w;
  // the estimator and the matrices designed for it
  EXPECT_EQ(pa.estimator, pb.estimator) << w;
  ASSERT_EQ(pa.estimator_model == nullptr, pb.estimator_model == nullptr) << w;
  if (pa.estimator_model) {
    EXPECT_EQ(pa.estimator_model->L, pb.estimator_model->L) << w;
    EXPECT_EQ(pa.estimator_model->Ad, pb.estimator_model->Ad) << w;
    EXPECT_EQ(pa.estimator_model->W, pb.estimator_model->W) << w;
  }
  // a swing-up's schedule: the same plan and gains, number for number
  ASSERT_EQ(pa.tracking == nullptr, pb.tracking == nullptr) << w;
  if (pa.tracking) {
    EXPECT_EQ(pa.tracking->x, pb.tracking->x) << w;
    EXPECT_EQ(pa.tracking->u, pb.tracking->u) << w;
    EXPECT_EQ(pa.tracking->K, pb.tracking->K) << w;
    EXPECT_EQ(pa.tracking->filter_tracking_error, pb.tracking->filter_tracking_error) << w;
    EXPECT_EQ(EffectiveSupervisorLimits(a).tracking_error,
              EffectiveSupervisorLimits(b).tracking_error)
        << w;
  }
  EXPECT_EQ(a.x0, b.x0) << w;
  EXPECT_EQ(a.duration_s, b.duration_s) << w;
  EXPECT_EQ(a.substeps, b.substeps) << w;
  EXPECT_EQ(a.ideal, b.ideal) << w;
  EXPECT_EQ(a.plant, b.plant) << w;
  EXPECT_EQ(a.integrator, b.integrator) << w;
  EXPECT_EQ(a.noise_variance, b.noise_variance) << w;
  EXPECT_EQ(a.force_pulse.force_n, b.force_pulse.force_n) << w;
  EXPECT_EQ(a.force_pulse.start_s, b.force_pulse.start_s) << w;
  EXPECT_EQ(a.force_pulse.duration_s, b.force_pulse.duration_s) << w;
  EXPECT_EQ(a.computation_delay_s, b.computation_delay_s) << w;
  EXPECT_EQ(a.drive_delay_s, b.drive_delay_s) << w;
  EXPECT_EQ(a.command_noise_v, b.command_noise_v) << w;
  EXPECT_EQ(a.seed, b.seed) << w;
  EXPECT_EQ(a.angle_limit_rad, b.angle_limit_rad) << w;
  EXPECT_EQ(a.rail_limit_m, b.rail_limit_m) << w;
  const SupervisorLimits sa = EffectiveSupervisorLimits(a), sb = EffectiveSupervisorLimits(b);
  EXPECT_EQ(sa.cart_travel_m, sb.cart_travel_m) << w;
  EXPECT_EQ(sa.angle_window_rad, sb.angle_window_rad) << w;
  EXPECT_EQ(sa.cart_rate_m_per_s, sb.cart_rate_m_per_s) << w;
  EXPECT_EQ(sa.link_rate_rad_per_s, sb.link_rate_rad_per_s) << w;
  EXPECT_EQ(sa.stale_after_s, sb.stale_after_s) << w;
}

// whether `text` has a line starting with `prefix`
bool HasLine(const std::string& text, const std::string& prefix) {
  return text.rfind(prefix, 0) == 0 || text.find("\n" + prefix) != std::string::npos;
}

// what ParseScenario says of `text` as the file `name`; "accepted" when nothing
std::string ParseMessage(const std::string& text, const char* name) {
  try {
    ParseScenario(text, name, ".");
  } catch (const InputError& e) {
    return std::string(e.what());
  }
  return std::string("accepted");
}

TEST(ScenarioFile, APrintedPresetGivesExactlyThePresetsRun) {
  for (const std::string& name : PresetNames()) {
    const Scenario preset = PresetScenario(name);
    const std::string text = FormatScenario(preset);
    const Scenario back = ParseScenario(text, name + ".toml", ".");
    ExpectSameConfig(preset.config, back.config, name);
    EXPECT_EQ(back.assumptions, preset.assumptions) << name;
    // and the run itself, sample by sample
    const SimulationResult a = Simulate(preset.config), b = Simulate(back.config);
    ASSERT_EQ(a.trajectory.size(), b.trajectory.size()) << name;
    for (std::size_t k = 0; k < a.trajectory.size(); ++k) {
      ASSERT_EQ(a.trajectory[k].x, b.trajectory[k].x) << name << " sample " << k;
      ASSERT_EQ(a.trajectory[k].u, b.trajectory[k].u) << name << " sample " << k;
    }
    // the plain printer (no comments) reads back the same too
    ExpectSameConfig(preset.config, ParseScenario(FormatScenario(preset, false), name, ".").config,
                     name + " plain");
  }
}

TEST(ScenarioFile, EveryKeyIsPrintedAndEveryNonDefaultValueReadsBack) {
  // a scenario that sets every key away from its default, incl. a design
  const std::string text =
      "name = \"everything\"\npreset = \"fig8\"\nduration = 1.5\nseed = 42\nperiod = 0.002\n"
      "substeps = 3\nplant = \"bm\"\nintegrator = \"dopri\"\nideal = false\n"
      "initial_state = [0.01, 0.02, -0.03, 0.0, 0.1, 0.0]\nreference = [0.02, 0, 0, 0, 0, 0]\n"
      "computation_delay = 0.0005\ndrive_delay = 0.004\nassumptions = [\"a\", \"b\"]\n"
      "[controller]\nmodel = \"exact-circuit\"\nactuator = \"speed\"\n"
      "bryson = [0.3, 0.1, 0.02, inf, 1, 1]\n"
      "umax = 12.0\ndiscrete = true\ncart_cutoff = 40.0\nlink_cutoff = 12.5\ndamping = 0.8\n"
      "max_voltage = 9.0\nslew_limit = 5000.0\n"
      "[noise]\nvariance = [1e-7, 2e-6, 3e-6]\ncommand = 0.3\n"
      "[estimator]\nkind = \"ekf\"\nprocess_noise = [1e-12, 1e-10, 1e-10, 1e-6, 1e-4, 2e-4]\n"
      "measurement_noise = [2e-7, 3e-6, 4e-6]\n"
      "[disturbance]\nimpulse_amplitude = 0.5\nimpulse_period = 3.0\nimpulse_width = 0.1\n"
      "impulse_start = 0.25\npulse_force = 1.5\npulse_start = 0.5\npulse_duration = 0.02\n"
      "[limits]\nangle_deg = 45.0\nrail = 0.7\n"
      "[supervisor]\ncart_travel = 0.65\nangle_window_deg = 50.0\ncart_rate = 3.0\n"
      "link_rate = 30.0\nstale_after = 0.01\n";
  const Scenario s = ParseScenario(text, "all.toml", ".");
  EXPECT_EQ(s.name, "everything");
  EXPECT_EQ(s.config.integrator, Integrator::kDormandPrince);  // documented, and accepted
  EXPECT_EQ(s.config.plant, PlantForm::kBraytonMoser);
  EXPECT_EQ(s.config.controller.period_s, 0.002);
  EXPECT_EQ(s.config.computation_delay_s, 0.0005);
  EXPECT_EQ(s.config.drive_delay_s, 0.004);
  EXPECT_EQ(DriveDelayPeriods(s.config), 2);  // at the file's 2 ms period
  EXPECT_EQ(s.config.command_noise_v, 0.3);
  EXPECT_EQ(*s.config.controller.link_cutoff_hz, 12.5);
  EXPECT_EQ(EffectiveControllerParams(s.config).filters.link_cutoff_hz, 12.5);
  EXPECT_EQ(s.config.controller.max_slew_v_per_s, 5000.0);
  EXPECT_EQ(s.config.force_pulse.duration_s, 0.02);
  EXPECT_EQ(*s.config.supervisor.stale_after_s, 0.01);
  EXPECT_EQ(s.assumptions, (std::vector<std::string>{"a", "b"}));
  ASSERT_TRUE(s.design);
  EXPECT_EQ(s.design->model, "exact-circuit");
  EXPECT_EQ(s.design->actuator, "speed");
  const std::string printed = FormatScenario(s);
  for (const ScenarioField& f : ScenarioSchema()) {
    // every key set above is printed as a key; its alternatives (a gain beside
    // a design, q and r beside Bryson's rule) and the absent rig as comments
    const std::string key(f.key);
    // (and no swing-up or excitation: their sections stay commented, below
    // they have tests)
    const bool alternative = key == "gain" || key == "q" || key == "r" || key == "rig" ||
                             f.section == "swingup" || f.section == "excitation";
    EXPECT_TRUE(HasLine(printed, (alternative ? "# " : "") + key + " = ")) << key;
  }
  // the designed gain is shown with its value
  const auto gain = s.config.controller.K;
  EXPECT_TRUE(HasLine(printed, fmt::format("# gain = [{}, {}", gain(0, 0), gain(0, 1)))) << printed;
  const Scenario back = ParseScenario(printed, "printed.toml", ".");
  ExpectSameConfig(s.config, back.config, "all keys");
  EXPECT_EQ(back.config.supervisor.link_rate_rad_per_s, s.config.supervisor.link_rate_rad_per_s);
  EXPECT_EQ(back.config.supervisor.stale_after_s, s.config.supervisor.stale_after_s);
}

// [swingup]: every key away from its default reads into the spec, the plan
// keeps the file's limits, and the printed file reads back to the same
// schedule; the start is hanging and the duration T + settle
TEST(ScenarioFile, TheSwingupSectionPlansTracksAndReadsBack) {
  const std::string text =
      "preset = \"fig7\"\n[swingup]\nfrom = \"down\"\nduration = 4.5\nmin_time = false\n"
      "intervals = 120\nmax_link_rate = 9.5\nmax_cart_speed = 2.5\nrail_margin = 0.08\n"
      "voltage_headroom = 0.85\n"
      "q = [10, 100, 2500, 1, 0.1, 0.1]\nr = 2.0\nestimator = \"tracking-error\"\nsettle = 4.0\n"
      "tracking_bound = [0.2, 0.6, 0.6, 2.0, 8.0, inf]\n";
  const Scenario s = ParseScenario(text, "swing.toml", ".");
  ASSERT_TRUE(s.swingup);
  const swingup::SwingupSpec& w = *s.swingup;
  EXPECT_EQ(w.duration_s, 4.5);
  EXPECT_EQ(w.intervals, 120);
  EXPECT_EQ(w.max_link_rate_rad_s, 9.5);
  EXPECT_EQ(w.max_cart_speed_m_s, 2.5);
  EXPECT_EQ(w.rail_margin_m, 0.08);
  EXPECT_EQ(w.voltage_headroom, 0.85);
  ASSERT_TRUE(w.q);
  EXPECT_EQ((*w.q)[3], 1.0);
  EXPECT_EQ(w.r, 2.0);
  EXPECT_TRUE(w.filter_tracking_error);
  EXPECT_EQ(w.settle_s, 4.0);
  EXPECT_TRUE(std::isinf(w.tracking_bound[5]));
  // the run: hanging at rest, T + settle, the plan within 85% of 10 V
  EXPECT_EQ(s.config.x0, (State{0, std::numbers::pi, 0, 0, 0, 0}));
  EXPECT_EQ(s.config.duration_s, 8.5);
  const auto& plan = s.config.controller.tracking;
  ASSERT_TRUE(plan);
  EXPECT_EQ(plan->samples(), 4500);
  for (double u : plan->u) ASSERT_LE(std::abs(u), 8.5);
  for (const State& x : plan->x) ASSERT_LE(std::abs(x[0]), 0.42 * (1 + 1e-3));
  EXPECT_EQ(EffectiveSupervisorLimits(s.config).tracking_error, w.tracking_bound);
  // printed and read back: the same spec, plan and gains
  const Scenario back = ParseScenario(FormatScenario(s), "printed.toml", ".");
  ExpectSameConfig(s.config, back.config, "swingup");
  // from = "down" alone is the preset's spec; a file's duration wins over
  // T + settle; an empty [swingup] (as printed without one) is none
  const Scenario down = ParseScenario("[swingup]\nfrom = \"down\"\n", "down.toml", ".");
  ASSERT_TRUE(down.swingup);
  EXPECT_EQ(down.config.duration_s, swingup::SwingupSpec{}.duration_s + 5.0);  // T + settle
  const Scenario longer =
      ParseScenario("duration = 12.0\n[swingup]\nfrom = \"down\"\n", "longer.toml", ".");
  EXPECT_EQ(longer.config.duration_s, 12.0);
  EXPECT_FALSE(ParseScenario("[swingup]\n", "empty.toml", ".").swingup);
  // refused with the file and line: no plan within 10% of the voltage, a
  // swing-up on the Brayton-Moser plant, a bad estimator
  for (const auto& [bad, words] : std::vector<std::pair<std::string, std::string>>{
           {"[swingup]\nvoltage_headroom = 0.1\n", "no plan within the rig's limits"},
           {"plant = \"bm\"\n[swingup]\nfrom = \"down\"\n", "Euler-Lagrange"},
           {"[swingup]\nestimator = \"kalman\"\n", "estimator"},
           {"[swingup]\nr = -1\n", "swingup.r"}}) {
    try {
      ParseScenario(bad, "bad.toml", ".");
      ADD_FAILURE() << bad;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << bad << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.toml:"), std::string::npos) << e.what();
    }
  }
}

TEST(ScenarioFile, EveryProblemIsListedWithItsLine) {
  const std::string text =
      "duraton = 3\n"            // 1: misspelt
      "seed = -1\n"              // 2: out of range
      "[controller]\n"           //
      "gain = [1, 2]\n"          // 4: too short
      "[noise]\n"                //
      "variance = [1, -1, 0]\n"  // 6: negative
      "[limitz]\n"               // 7: misspelt section
      "x = 1\n";
  try {
    ParseScenario(text, "bad.toml", ".");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("bad.toml:1: unknown key \"duraton\": did you mean \"duration\"?"),
              std::string::npos)
        << m;
    EXPECT_NE(m.find("bad.toml:2: seed = -1: expected a whole number >= 0"), std::string::npos)
        << m;
    EXPECT_NE(m.find("bad.toml:4: controller.gain = [ 1, 2 ]: expected an array of 6 numbers"),
              std::string::npos)
        << m;
    EXPECT_NE(m.find("bad.toml:6: noise.variance"), std::string::npos) << m;
    EXPECT_NE(m.find("bad.toml:7: unknown section \"limitz\": did you mean \"[limits]\"?"),
              std::string::npos)
        << m;
    EXPECT_EQ(std::count(m.begin(), m.end(), '\n'), 4) << m;  // five problems, five lines
  }
  // the Nyquist check of the controller, at the line of the period
  EXPECT_THROW(
      {
        try {
          ParseScenario("duration = 2\nperiod = 0.01\n", "p.toml", ".");
        } catch (const InputError& e) {
          EXPECT_NE(std::string(e.what()).find("p.toml:2: controller: cart filter cutoff 50 Hz"),
                    std::string::npos)
              << e.what();
          throw;
        }
      },
      InputError);
  // the delay must be shorter than the period
  EXPECT_THROW(ParseScenario("computation_delay = 0.001\n", "d.toml", "."), InputError);
}

// A file's problems in the order of its lines, whatever order the table
// keeps them in (toml++ sorts keys by name)
TEST(ScenarioFile, ProblemsComeInTheOrderOfTheirLines) {
  const std::string text =
      "zeta = 1\n"      // 1
      "alpha = 2\n"     // 2
      "[mid]\n"         // 3
      "x = 1\n"         //
      "[controller]\n"  //
      "bogus = 3\n";    // 6
  try {
    ParseScenario(text, "o.toml", ".");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    const std::string m = e.what();
    const std::size_t a = m.find("o.toml:1:"), b = m.find("o.toml:2:"), c = m.find("o.toml:3:"),
                      d = m.find("o.toml:6:");
    ASSERT_NE(a, std::string::npos) << m;
    ASSERT_NE(d, std::string::npos) << m;
    EXPECT_LT(a, b) << m;
    EXPECT_LT(b, c) << m;
    EXPECT_LT(c, d) << m;
  }
}

// A key written without its unit's suffix, or with another unit's, is
// pointed at the key it means; a key sharing only a first word is not
TEST(ScenarioFile, AKeyWithoutItsUnitIsPointedAtTheOneItMeans) {
  const auto message = [](const std::string& text) { return ParseMessage(text, "u.toml"); };
  EXPECT_NE(message("[supervisor]\nangle_window = 3\n").find("did you mean \"angle_window_deg\""),
            std::string::npos);
  EXPECT_NE(
      message("[supervisor]\nangle_window_rad = 3\n").find("did you mean \"angle_window_deg\""),
      std::string::npos);
  EXPECT_EQ(message("[supervisor]\nlink_foo = 3\n").find("did you mean"), std::string::npos);
}

// A rig file read as a scenario, and a scenario read as a rig: one line that
// names the file's kind and where it goes, not a line per section
TEST(ScenarioFile, AFileOfTheOtherKindIsNamedAsSuch) {
  const std::string rig_text = FormatRig(DefaultRig(), true);
  try {
    ParseScenario(rig_text, "rig.toml", ".");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_TRUE(m.starts_with("rig.toml: this looks like a rig file")) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
  const std::string scenario_text = FormatScenario(PresetScenario("fig8"), true);
  try {
    ParseRig(scenario_text, "scenario.toml");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_TRUE(m.starts_with("scenario.toml: this looks like a scenario file")) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
  // a file with marks of both kinds keeps the reader's own messages
  try {
    ParseScenario("duration = 2\n[cart]\nmass = 1\n", "both.toml", ".");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("both.toml:2: unknown section \"cart\""),
              std::string::npos)
        << e.what();
  }
}

// The assumption about the drive is the drive the scenario runs: the rig
// given replaces the preset's words (rigs/swingup.toml's 2 N/V)
TEST(ScenarioFile, TheDriveAssumptionFollowsTheRig) {
  Scenario s = PresetScenario("fig6");
  Rig rig = DefaultRig();
  rig.actuator.newton_per_volt = 2.0;
  rig.actuator.max_voltage_v = 7.5;
  ReplaceRig(s, rig);
  const auto has = [&s](std::string_view text) {
    return std::any_of(s.assumptions.begin(), s.assumptions.end(),
                       [&](const std::string& a) { return a.find(text) != std::string::npos; });
  };
  EXPECT_TRUE(has("actuator: force mode, 2 N per V, +-7.5 V"))
      << fmt::format("{}", fmt::join(s.assumptions, " | "));
  EXPECT_FALSE(has("1 N per V"));
  rig.actuator.model = ActuatorModel::kSpeed;
  ReplaceRig(s, rig);
  EXPECT_TRUE(has("actuator: speed mode, 0.1 m/s per V into a 30 N s/m speed loop"));
  EXPECT_EQ(std::count_if(s.assumptions.begin(), s.assumptions.end(),
                          [](const std::string& a) { return a.starts_with("actuator"); }),
            1);
}

TEST(ScenarioFile, ThePresetsPrintedFileShowsWhatAbsentKeysTake) {
  const std::string printed = FormatScenario(PresetScenario("fig6"));
  // the rig's filters and limit, the supervisor's automatic limits, as comments
  EXPECT_TRUE(HasLine(printed, "# cart_cutoff = 50.0  (absent: the rig's)")) << printed;
  EXPECT_TRUE(HasLine(printed, "# max_voltage = 10.0  (absent: the rig's)")) << printed;
  EXPECT_TRUE(HasLine(printed, "# cart_travel = 1.0  (absent: 2 x limits.rail)")) << printed;
  EXPECT_TRUE(
      HasLine(printed, "# angle_window_deg = 90.0  (absent: max(90, 2 x limits.angle_deg))"))
      << printed;
  EXPECT_TRUE(
      HasLine(printed, "gain = [31.6228, -152.298, -363.5368, 28.6113, -40.1372, -25.3043]"));
}

TEST(ScenarioFile, TheRigIsTheControllersOneSourceUnlessTheFileSetsIt) {
  // a rig file with its own filters and limit: the controller takes them
  const auto dir = std::filesystem::temp_directory_path() / "cpdip_scenario_rig";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "rig.toml")
      << "name = \"r\"\ngravity = 9.81\n[cart]\nmass = 1.0\nfriction = 0.0\n"
         "[link1]\nmass = 0.1\ncom = 0.15\nlength = 0.3\ninertia = 0.0\n"
         "friction = 0.0\n[link2]\nmass = 0.1\ncom = 0.15\nlength = 0.3\n"
         "inertia = 0.0\nfriction = 0.0\n[filters]\ncart_cutoff = 30.0\n"
         "link_cutoff = 8.0\ndamping = 0.7\n[actuator]\nmax_voltage = 5.0\n"
         "newton_per_volt = 1.0\nmodel = \"force\"\nspeed_per_volt = 0.1\n"
         "speed_loop_gain = 30.0\n";
  const Scenario a = ParseScenario("rig = \"rig.toml\"\n", "a.toml", dir);
  const ControllerParams pa = EffectiveControllerParams(a.config);
  EXPECT_EQ(pa.filters.cart_cutoff_hz, 30.0);
  EXPECT_EQ(pa.filters.damping, 0.7);
  EXPECT_EQ(pa.max_voltage_v, 5.0);
  // a key in [controller] overrides the rig's; the rest stays the rig's
  const Scenario b =
      ParseScenario("rig = \"rig.toml\"\n[controller]\nlink_cutoff = 9.0\n", "b.toml", dir);
  const ControllerParams pb = EffectiveControllerParams(b.config);
  EXPECT_EQ(pb.filters.link_cutoff_hz, 9.0);
  EXPECT_EQ(pb.filters.cart_cutoff_hz, 30.0);
  // cutoffs alone in [controller] keep the preset's gain; an empty table
  // designs the paper's LQR (Q, R of Section 3) on the mechanical model
  EXPECT_EQ(b.config.controller.K, PresetScenario("fig6").config.controller.K);
  EXPECT_FALSE(b.design);
  const Scenario c = ParseScenario("[controller]\n", "c.toml", dir);
  ASSERT_TRUE(c.design);
  EXPECT_EQ(c.config.controller.K,
            DesignGain(DefaultRig(), "el", paper::Q(), paper::R(), false, 1e-3));
  // a design on the rig of the file uses that rig's model
  const Scenario d =
      ParseScenario("rig = \"rig.toml\"\n[controller]\nmodel = \"el\"\n", "d.toml", dir);
  EXPECT_EQ(d.config.controller.K,
            DesignGain(d.config.rig, "el", paper::Q(), paper::R(), false, 1e-3));
  EXPECT_NE(d.config.controller.K, c.config.controller.K);
  // the assumptions say where the gain came from, once
  const auto gains = std::count_if(d.assumptions.begin(), d.assumptions.end(),
                                   [](const std::string& x) { return x.starts_with("gain"); });
  EXPECT_EQ(gains, 1);
  std::filesystem::remove_all(dir);
}

TEST(ScenarioFile, AnErrorNamesTheLineOfTheKeyAtFault) {
  const auto message = [](const std::string& text) { return ParseMessage(text, "e.toml"); };
  // the link filter above Nyquist: its own line, not the cart filter's
  EXPECT_NE(message("[controller]\ncart_cutoff = 40.0\nlink_cutoff = 600.0\n")
                .find("e.toml:3: controller: link filter cutoff 600 Hz"),
            std::string::npos);
  EXPECT_NE(message("duration = 0.0005\n").find("e.toml:1: sample period"), std::string::npos);
  // a drive delay of part of a period, on its own line
  EXPECT_NE(
      message("period = 0.001\ndrive_delay = 0.0025\n").find("e.toml:2: drive delay 0.0025 s"),
      std::string::npos)
      << message("period = 0.001\ndrive_delay = 0.0025\n");
}

// Reading is apart from what is made of the read: a swing-up IPOPT cannot
// plan (T = 0.3 s from hanging, far inside what +-10 V can do: the solver
// says Infeasible_Problem_Detected) reads, its spec as written and nothing
// planned (the swing-up preset's plan neither); the resolve step refuses it
// on [swingup]'s line
TEST(ScenarioFile, ASwingupIpoptCannotPlanStillReads) {
  const std::string text = "seed = 3\n[swingup]\nduration = 0.3\nintervals = 20\n";
  ScenarioRead read = ReadScenario(text, "s.toml", ".");
  ASSERT_TRUE(read.scenario.swingup.has_value());
  EXPECT_EQ(read.scenario.swingup->duration_s, 0.3);
  EXPECT_EQ(read.scenario.swingup->intervals, 20);
  EXPECT_EQ(read.scenario.config.controller.tracking, nullptr);  // nothing planned
  EXPECT_EQ(read.given.count("swingup.duration"), 1u);
  EXPECT_EQ(read.where.at("[swingup]"), "s.toml:2");
  EXPECT_EQ(read.where.at("swingup.intervals"), "s.toml:4");
  // nor does the swing-up preset's plan come with the read: the resolve
  // step makes it
  {
    const ScenarioRead preset = ReadScenario("preset = \"swingup\"\n", "p.toml", ".");
    ASSERT_TRUE(preset.scenario.swingup.has_value());
    EXPECT_EQ(preset.scenario.config.controller.tracking, nullptr);
    EXPECT_EQ(preset.preset.controller.tracking, nullptr);
  }
  try {
    (void)ResolveScenario(std::move(read));
    FAIL() << "a swing-up in 0.3 s was planned";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_TRUE(m.starts_with("s.toml:2: [swingup]: swing-up: no plan")) << m;
    EXPECT_NE(m.find("IPOPT: Infeasible_Problem_Detected"), std::string::npos) << m;
  }
}

// The checks of a whole configuration name the value they refuse
// (InputError::subject), which the resolve step maps to its key
TEST(ScenarioFile, AWholeConfigurationsCheckNamesTheValueAtFault) {
  const auto subject = [](SimulationConfig c) {
    try {
      ValidateSimulation(c);
    } catch (const InputError& e) {
      return e.subject();
    }
    return std::string("(accepted)");
  };
  SimulationConfig c = Preset("fig6");
  EXPECT_EQ(subject(c), "(accepted)");
  SimulationConfig d = c;
  d.drive_delay_s = 0.0015;  // half a period
  EXPECT_EQ(subject(d), "drive_delay_s");
  d = c;
  d.command_noise_v = -1.0;
  EXPECT_EQ(subject(d), "command_noise_v");
  d = c;
  d.computation_delay_s = 2e-3;  // two periods
  EXPECT_EQ(subject(d), "computation_delay_s");
  d = c;
  d.controller.link_cutoff_hz = 600.0;  // above 500 Hz, Nyquist at 1 ms
  EXPECT_EQ(subject(d), "filters.link_cutoff_hz");
  d = c;
  d.duration_s = -1.0;
  EXPECT_EQ(subject(d), "duration_s");
  // and the file's line is that key's, the other keys' lines before it
  EXPECT_NE(ParseMessage("seed = 1\nduration = 2.0\n[noise]\ncommand = 0.1\n"
                         "[controller]\nlink_cutoff = 600.0\n",
                         "e.toml")
                .find("e.toml:6: controller: link filter cutoff 600 Hz"),
            std::string::npos);
}

// A replanned swing-up's interval and latency: whole periods, the latency
// at least one and at most the interval; the horizon one of two policies
TEST(ScenarioFile, AReplanOfPartOfAPeriodNamesItsKey) {
  const auto message = [](const std::string& text) { return ParseMessage(text, "e.toml"); };
  const std::string head = "preset = \"swingup\"\n[swingup]\n";
  EXPECT_NE(
      message(head + "replan_interval = 0.0005\n").find("e.toml:3: [swingup] replan_interval"),
      std::string::npos)
      << message(head + "replan_interval = 0.0005\n");
  EXPECT_NE(message(head + "replan_interval = 0.2\nreplan_latency = 0.0015\n")
                .find("e.toml:4: [swingup] replan_latency = 0.0015 s: expected a whole number"),
            std::string::npos)
      << message(head + "replan_interval = 0.2\nreplan_latency = 0.0015\n");
  EXPECT_NE(message(head + "replan_interval = 0.2\nreplan_latency = 0.3\n")
                .find("e.toml:4: [swingup] replan_latency = 0.3 s: expected at most"),
            std::string::npos)
      << message(head + "replan_interval = 0.2\nreplan_latency = 0.3\n");
  EXPECT_NE(message(head + "replan_latency = 0\n").find("e.toml:3"), std::string::npos)
      << message(head + "replan_latency = 0\n");
  EXPECT_NE(message(head + "horizon = \"receding\"\n").find("e.toml:3"), std::string::npos)
      << message(head + "horizon = \"receding\"\n");
  EXPECT_NE(message(head + "replan_interval = -1\n").find("e.toml:3"), std::string::npos);
  // the early catch is on or off
  EXPECT_NE(message(head + "early_catch = 1\n").find("e.toml:3"), std::string::npos)
      << message(head + "early_catch = 1\n");
}

TEST(ScenarioFile, TheDocumentationShowsThePrintedScenario) {
  std::ifstream in(std::filesystem::path(CPDIP_SOURCE_DIR) / "docs" / "scenario-files.md");
  ASSERT_TRUE(in) << "docs/scenario-files.md";
  std::stringstream doc;
  doc << in.rdbuf();
  EXPECT_NE(doc.str().find(FormatScenario(PresetScenario("fig6"))), std::string::npos)
      << "regenerate the block: scripts/update-scenario-doc.sh";
}

}  // namespace
}  // namespace cpdip
