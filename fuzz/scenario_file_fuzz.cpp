// libFuzzer target: any bytes given to the scenario-file parser either parse
// into a scenario that validates, prints and reads back to the same
// configuration, or are refused with an InputError. Anything else (a crash,
// another exception, a sanitizer report) is a bug. The rig key is not
// followed (base_dir is a folder that does not exist), and the run itself is
// not simulated (a fuzzed duration can be a million seconds).

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "cpdip/core/error.hpp"
#include "cpdip/io/scenario_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const cpdip::Scenario s = cpdip::ParseScenario(text, "fuzz.toml", "/nonexistent-fuzz-dir");
    cpdip::ValidateSimulation(s.config);  // accepted means valid
    const cpdip::Scenario again =
        cpdip::ParseScenario(cpdip::FormatScenario(s), "printed.toml", "/nonexistent-fuzz-dir");
    const cpdip::SimulationConfig &a = s.config, &b = again.config;
    if (a.controller.K != b.controller.K || a.x0 != b.x0 || a.duration_s != b.duration_s ||
        a.controller.period_s != b.controller.period_s || a.seed != b.seed ||
        a.angle_limit_rad != b.angle_limit_rad || a.noise_variance != b.noise_variance) {
      std::abort();  // the printed file must read back to the same run
    }
  } catch (const cpdip::InputError&) {
  }
  return 0;
}
