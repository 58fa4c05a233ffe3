#pragma once
/// @file
/// The plant as the wall-clock loop drives it: the Plant of plant/plant.hpp
/// (Read, Write) plus what only a real-time loop needs: the run's epoch,
/// the arm flag that travels with the command, whether this period brought a
/// new measurement, the passage of time for a simulated rig, and the link's
/// packet counts.

#include <cstdint>

#include "cpdip/plant/plant.hpp"
#include "cpdip/plant/simulated_plant.hpp"
#include "cpdip/runtime/realtime.hpp"

namespace cpdip::rt {

/// The link's datagram counts (zero for an in-process plant).
struct PacketCounts {
  std::uint64_t sent = 0;      ///< commands sent
  std::uint64_t received = 0;  ///< valid measurements (newest or late)
  std::uint64_t lost = 0;      ///< measurements never received, plus failed sends
  std::uint64_t lost_measurements = 0;
  std::uint64_t send_failed = 0;
  std::uint64_t late = 0;      ///< valid but older than one already used
  std::uint64_t rejected = 0;  ///< bad size, magic, version, type, CRC, peer; replays
  /// frames a serial line dropped as malformed before the checks (cut
  /// short, too long); 0 over UDP
  std::uint64_t framing_errors = 0;
  std::uint64_t link_failures = 0;  ///< the link's own failures (a serial device gone)
};

class LoopPlant : public Plant {
 public:
  /// The run's t = 0 on CLOCK_MONOTONIC.
  virtual void Begin(std::int64_t epoch_ns) { (void)epoch_ns; }
  /// Before each Write: whether the supervisor lets the drive follow.
  virtual void SetArmed(bool armed) noexcept { (void)armed; }
  /// Whether the last Read brought a new measurement (false: the plant was silent).
  virtual bool fresh() const noexcept { return true; }
  /// A simulated rig advances by `periods` periods of `period_s` (more than
  /// one after an overrun), one at a time, with the last command held (held
  /// still by hand while `held`); a real one moves by itself.
  virtual void Elapse(int periods, double period_s, bool held) {
    (void)periods, (void)period_s, (void)held;
  }
  /// A tuning session re-arming after a trip: a simulated rig's operator
  /// puts the links back where the run began (a real rig's does it by hand).
  virtual void Lift() noexcept {}
  /// The simulated rig's true state; nullptr for a real one.
  virtual const State* true_state() const noexcept { return nullptr; }
  virtual std::uint32_t measurement_sequence() const noexcept { return 0; }
  virtual PacketCounts packets() const noexcept { return {}; }
  /// A link's measurement age: each period that brought a new measurement,
  /// the time since the runner sent the command that measurement reports
  /// applied (its `command_sequence`). The rig measured after that command
  /// reached it, so this bounds the measurement's age from above with no
  /// clock shared between the two ends. nullptr for an in-process plant.
  virtual const Histogram* measurement_age() const noexcept { return nullptr; }
  /// The end of a run: 0 V, disarmed, sent `times` times on a lossy link.
  void Disarm(int times) noexcept {
    SetArmed(false);
    for (int i = 0; i < times; ++i) Write(0.0);
  }
};

/// The simulated rig in process, advanced by the loop at real time.
class SimulatedLoopPlant final : public LoopPlant {
 public:
  SimulatedLoopPlant(const SimulatedPlantParams& params, const State& x0)
      : plant_(params, x0), x0_(x0) {}
  void Lift() noexcept override { plant_.Place(x0_); }
  Measurement Read() noexcept override { return plant_.Read(); }
  void Write(double u_v) noexcept override { plant_.Write(u_v); }
  void Elapse(int periods, double period_s, bool held) override {
    for (int i = 0; i < periods; ++i) {
      if (held) {
        plant_.Hold(period_s);
      } else {
        plant_.Advance(period_s);
      }
    }
  }
  const State* true_state() const noexcept override { return &plant_.state(); }
  const SimulatedPlant& plant() const { return plant_; }

 private:
  SimulatedPlant plant_;
  State x0_;
};

}  // namespace cpdip::rt
