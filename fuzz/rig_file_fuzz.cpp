// libFuzzer target: any bytes given to the rig-file loader either parse into a
// valid rig or are refused with an InputError. Anything else (a crash, another
// exception, a sanitizer report, a rig that fails its own validation) is a bug.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "cpdip/core/error.hpp"
#include "cpdip/io/rig_file.hpp"
#include "cpdip/model/euler_lagrange.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const cpdip::Rig rig = cpdip::ParseRig(text, "fuzz.toml");
    if (!cpdip::Violations(rig).empty()) std::abort();  // accepted but invalid
    // what was accepted must also print and read back
    const cpdip::Rig again = cpdip::ParseRig(cpdip::FormatRig(rig), "formatted");
    if (again.name != rig.name) std::abort();
    // and it must give a usable model
    const cpdip::EulerLagrangeModel model(rig);
    if (!model.Derivative(cpdip::State::Zero(), 1.0).allFinite()) std::abort();
  } catch (const cpdip::InputError&) {
  }
  return 0;
}
