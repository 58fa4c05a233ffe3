#pragma once
// Processor in the loop (`cpdip pil`, docs/codegen.md): the scenario's
// generated controller built into an image for an emulated MPS2 board, run
// under qemu with its UART on a socket, and the scenario's rig simulated on
// the host period by period with the target's commands applied. Every
// period's command is compared with the same generated C built for the host
// in the same loop (bit for bit) and with the C++ controller (double: bit for
// bit; float: within the a-priori bound of codegen/float_bound.hpp).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "cpdip/codegen/controller.hpp"
#include "cpdip/io/scenario_file.hpp"
#include "cpdip/loop/recorder.hpp"

namespace cpdip::cli {

struct PilRequest {
  Scenario scenario;
  codegen::ControllerSpec spec;  ///< the generated code's (docs::CodegenSpecFor)
  codegen::Precision precision = codegen::Precision::kFloat;
  std::string board =
      "mps2-an386";         ///< mps2-an386 (Cortex-M4F) or mps2-an500 (Cortex-M7, double FPU)
  double duration_s = 0.0;  ///< > 0
  /// more flags for the target's compiler, after the image's own (-O3, or
  /// -ffp-contract=fast to see what fused multiply-adds change)
  std::vector<std::string> target_cflags;
};

/// The first period where the target's result differs from what it is
/// compared with.
struct PilMismatch {
  long period = 0;
  std::string against;  ///< "host" or "cpp"
  std::string what;     ///< "u_v", "mode", ...
  double target = 0.0, want = 0.0;
  double bound = 0.0;  ///< the float bound for "cpp" (0: bit for bit)
};

struct PilResult {
  std::string board, precision, cpu;
  long periods = 0;     ///< periods the target answered
  long equal_host = 0;  ///< of them, bit for bit the host build's
  long equal_cpp = 0;   ///< of them, the C++'s (double: bit for bit; float: within the bound)
  std::optional<PilMismatch> first_mismatch;
  double instructions_max = 0.0, instructions_mean = 0.0;
  std::uint32_t stack_bytes = 0, stack_painted = 0, state_bytes = 0;
  std::uint32_t flash_bytes = 0;
  bool fell = false;
  std::string fell_reason;
  int trip = 0;  ///< the target's trip code after the last period (0: none)
  std::string trip_name;
  bool swingup = false, caught = false;
  bool balanced = false;  ///< not fallen and not tripped (a swing-up: caught as well)
  double wall_s = 0.0;
  std::vector<Sample> trajectory;
  SimulationSummary summary;
};

/// InputError (exit 2) for a board qemu does not have, a scenario that
/// reads no encoders, or arm-none-eabi-gcc, qemu-system-arm or cc missing
/// (the Debian package named); NumericalError-free: a target that stops
/// answering is an InputError naming the period and the emulator's output.
PilResult RunPil(const PilRequest& request);

}  // namespace cpdip::cli
