#pragma once
/// @file
/// `cpdip plant serve`: cpdip's stand-in for the rig's microcontroller: the
/// firmware's own period (firmware/src/serve.c) at real time (1 kHz,
/// absolute deadlines) over a hardware layer of the host's UDP link (or its
/// serial line) and the simulated rig, with the faults (plant_faults.hpp) a layer wrapped around
/// it. Each period:
///
///   every queued command is read; the newest valid one from the peer is applied
///   no valid command for `watchdog_periods`: the drive goes to 0 V, disarmed,
///     until an armed command comes again (the watchdog every firmware needs)
///   the rig advances by Ts with the drive's command held; until the first
///     armed command it is held still at the initial state (the operator's hand)
///   the encoders' counts go out as a measurement, through the faults
///
/// The peer is the first address that sends a valid command. Another sender
/// is rejected while the peer is live, and takes over only once the peer has
/// sent no valid command for `watchdog_periods`. After a stall (the process
/// held up past its deadlines) the rig moves through the missed periods with
/// the command held, and the schedule goes on at the next deadline ahead.

#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <type_traits>

#include "cpdip/plant/simulated_plant.hpp"
#include "cpdip/runtime/realtime.hpp"
#include "cpdip/runtime/serial.hpp"
#include "cpdip/runtime/udp.hpp"

namespace cpdip::rt {

/// Faults on the plant's side of the link. Probabilities in [0, 1], times in s
/// from the start (negative: never).
struct PlantFaults {
  double loss = 0.0;          ///< each datagram, either way, is dropped with this probability
  double delay_s = 0.0;       ///< each measurement leaves this much later
  double jitter_s = 0.0;      ///< plus a uniform extra delay in [0, jitter) (so: reordering)
  double duplicate = 0.0;     ///< a measurement is sent twice with this probability
  double freeze_at_s = -1.0;  ///< the encoders stop counting from here
  double jump_at_s = -1.0;    ///< the link-1 encoder jumps by `jump_counts` here
  std::int32_t jump_counts = 100;
  double crash_at_s = -1.0;  ///< the plant stops answering from here
  std::uint64_t seed = 1;
  void Validate() const;  ///< InputError naming the option
};

struct PlantServerConfig {
  SimulatedPlantParams plant;
  State x0 = State::Zero();
  Endpoint listen;
  /// a serial line instead of UDP (the firmware's host port on it; the
  /// rate checked by the caller: CheckSerialLine)
  std::optional<SerialLine> serial;
  double period_s = 1e-3;
  double duration_s = 0.0;  ///< 0: until a signal
  int watchdog_periods = 20;
  PlantFaults faults;
  RealtimeRequest realtime;
};

struct PlantServerResult {
  std::uint64_t periods = 0;
  std::uint64_t skipped = 0;  ///< periods passed over after a stall (the rig moved through them)
  struct {
    std::uint64_t received = 0, applied = 0, late = 0, rejected = 0, dropped = 0;
    /// armed periods in which no new command came in time: the drive held
    /// the last one a period more (the runner's dead time one period longer)
    std::uint64_t held = 0;
    /// longer than the firmware's buffer (also rejected); receives in error
    std::uint64_t truncated = 0, receive_failed = 0;
  } commands;  ///< late: older than one applied; dropped: by the loss fault
  struct {
    std::uint64_t sent = 0, dropped = 0, duplicated = 0;
    std::uint64_t send_failed = 0;  ///< periods whose send the socket refused
  } measurements;
  /// the last period's cpdip_fw_serve_period result: 0, or its first
  /// negative code (firmware/include/cpdip_fw/error.h)
  int last_period_error = 0;
  std::optional<double> first_armed_at_s;  ///< released from the hand
  std::uint64_t watchdog_trips = 0;
  std::optional<double> watchdog_at_s;               ///< the first trip
  std::optional<double> watchdog_last_command_at_s;  ///< the last valid command before it
  /// The latest trip (the first, when there was one): a runner held up for
  /// 20 periods trips the watchdog too, and a killed one trips it last.
  std::optional<double> watchdog_latest_at_s;
  std::optional<double> watchdog_latest_last_command_at_s;
  std::optional<double> crashed_at_s;
  Range x_m, th1_rad, th2_rad, u_v;  ///< the true state and the command, while armed
  RealtimeStatus realtime;
  std::uint16_t port = 0;  ///< UDP's bound port (0 on a serial line)
  /// a serial line's frames dropped as malformed (cut short, too long)
  /// before any check, and its reads in error (the device gone)
  std::uint64_t framing_errors = 0, link_failures = 0;
};

/// Serves until the duration or `stop`. `on_listening(port)` is called once
/// the socket is bound (to announce the port).
template <class F>
void ServePlant(const PlantServerConfig& config, const std::atomic<bool>* stop,
                PlantServerResult& result, F&& on_listening);

void ServePlantImpl(const PlantServerConfig& config, const std::atomic<bool>* stop,
                    PlantServerResult& result, void (*announce)(void*, std::uint16_t),
                    void* context);

template <class F>
void ServePlant(const PlantServerConfig& config, const std::atomic<bool>* stop,
                PlantServerResult& result, F&& on_listening) {
  ServePlantImpl(
      config, stop, result,
      [](void* c, std::uint16_t port) { (*static_cast<std::remove_reference_t<F>*>(c))(port); },
      &on_listening);
}

}  // namespace cpdip::rt
