// Scenario files: the schema drives the parser, the printer and the docs;
// a printed preset reads back to the same configuration and the same run.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "cpdip/core/error.hpp"
#include "cpdip/io/scenario_file.hpp"
#include "cpdip/paper/presets.hpp"

namespace cpdip {
namespace {

// every field of two configurations, bit for bit
void ExpectSameConfig(const SimulationConfig& a, const SimulationConfig& b, const std::string& w) {
  EXPECT_EQ(a.controller.K, b.controller.K) << w;
  EXPECT_EQ(a.controller.x_ref, b.controller.x_ref) << w;
  EXPECT_EQ(a.controller.period_s, b.controller.period_s) << w;
  EXPECT_EQ(a.controller.filters.cart_cutoff_hz, b.controller.filters.cart_cutoff_hz) << w;
  EXPECT_EQ(a.controller.filters.link_cutoff_hz, b.controller.filters.link_cutoff_hz) << w;
  EXPECT_EQ(a.controller.filters.damping, b.controller.filters.damping) << w;
  EXPECT_EQ(a.controller.max_voltage_v, b.controller.max_voltage_v) << w;
  EXPECT_EQ(a.controller.max_slew_v_per_s, b.controller.max_slew_v_per_s) << w;
  EXPECT_EQ(a.controller.test_signal.impulse_amplitude_v,
            b.controller.test_signal.impulse_amplitude_v)
      << w;
  EXPECT_EQ(a.controller.test_signal.impulse_period_s, b.controller.test_signal.impulse_period_s)
      << w;
  EXPECT_EQ(a.controller.test_signal.impulse_width_s, b.controller.test_signal.impulse_width_s)
      << w;
  EXPECT_EQ(a.controller.test_signal.impulse_start_s, b.controller.test_signal.impulse_start_s)
      << w;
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
  EXPECT_EQ(a.seed, b.seed) << w;
  EXPECT_EQ(a.angle_limit_rad, b.angle_limit_rad) << w;
  EXPECT_EQ(a.rail_limit_m, b.rail_limit_m) << w;
  EXPECT_EQ(a.supervisor.cart_travel_m, b.supervisor.cart_travel_m) << w;
  EXPECT_EQ(a.supervisor.angle_window_rad, b.supervisor.angle_window_rad) << w;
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
      "computation_delay = 0.0005\nassumptions = [\"a\", \"b\"]\n"
      "[controller]\nmodel = \"exact-circuit\"\nbryson = [0.3, 0.1, 0.02, inf, 1, 1]\n"
      "umax = 12.0\ndiscrete = true\ncart_cutoff = 40.0\nlink_cutoff = 12.5\ndamping = 0.8\n"
      "max_voltage = 9.0\nslew_limit = 5000.0\n"
      "[noise]\nvariance = [1e-7, 2e-6, 3e-6]\n"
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
  EXPECT_EQ(s.config.controller.filters.link_cutoff_hz, 12.5);
  EXPECT_EQ(s.config.controller.max_slew_v_per_s, 5000.0);
  EXPECT_EQ(s.config.force_pulse.duration_s, 0.02);
  EXPECT_EQ(*s.config.supervisor.stale_after_s, 0.01);
  EXPECT_EQ(s.assumptions, (std::vector<std::string>{"a", "b"}));
  ASSERT_TRUE(s.design);
  EXPECT_EQ(s.design->model, "exact-circuit");
  const std::string printed = FormatScenario(s);
  for (const ScenarioField& f : ScenarioSchema()) {
    EXPECT_NE(printed.find(std::string(f.key) + " = "), std::string::npos) << f.key;
  }
  const Scenario back = ParseScenario(printed, "printed.toml", ".");
  ExpectSameConfig(s.config, back.config, "all keys");
  EXPECT_EQ(back.config.supervisor.link_rate_rad_per_s, s.config.supervisor.link_rate_rad_per_s);
  EXPECT_EQ(back.config.supervisor.stale_after_s, s.config.supervisor.stale_after_s);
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
