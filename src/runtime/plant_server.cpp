#include "cpdip/runtime/plant_server.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "cpdip/control/controller.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip_fw/plant.h"
#include "udp.h"  // the firmware's host port (firmware/ports/host)

namespace cpdip::rt {

void PlantFaults::Validate() const {
  const auto prob = [](double p, const char* option) {
    if (!(p >= 0.0 && p <= 1.0)) {
      throw InputError(fmt::format("{} {}: expected a probability from 0 to 1", option, p));
    }
  };
  prob(loss, "--loss");
  prob(duplicate, "--duplicate");
  const auto ms = [](double s, const char* option) {
    if (!(s >= 0.0 && s <= 10.0)) {
      throw InputError(fmt::format("{} {}: expected 0 to 10000 ms", option, s * 1e3));
    }
  };
  ms(delay_s, "--delay-ms");
  ms(jitter_s, "--jitter-ms");
  for (const double t : {freeze_at_s, jump_at_s, crash_at_s}) {
    if (!std::isfinite(t)) throw InputError("fault times must be finite (negative: never)");
  }
}

namespace {

struct Pending {
  std::int64_t release_ns = 0;
  std::array<std::uint8_t, protocol::kMeasurementSize> bytes{};
};

bool Reached(double at_s, double t_s) { return at_s >= 0.0 && t_s >= at_s; }

}  // namespace

void ServePlantImpl(const PlantServerConfig& cfg, const std::atomic<bool>* stop,
                    PlantServerResult& r, void (*announce)(void*, std::uint16_t), void* context) {
  cfg.faults.Validate();
  if (!(cfg.period_s > 0.0 && cfg.period_s <= 1.0)) {
    throw InputError(fmt::format("plant period {} s: expected 0 < Ts <= 1 s", cfg.period_s));
  }
  if (!(cfg.duration_s >= 0.0) || !std::isfinite(cfg.duration_s)) {
    throw InputError(
        fmt::format("--duration {}: expected a finite duration >= 0 s (0: until a "
                    "signal)",
                    cfg.duration_s));
  }
  if (cfg.watchdog_periods < 1) {
    throw InputError(fmt::format("watchdog {} periods: expected at least 1", cfg.watchdog_periods));
  }
  SimulatedPlant plant(cfg.plant, cfg.x0);
  const ControllerParams encoders = ControllerParams::FromRig(cfg.plant.rig);
  // counts from the encoders' power-up zeros (the rig file's link1_zero, link2_zero)
  const Eigen::Vector3d res = encoders.resolution, zero = encoders.zero_counts;
  // the firmware's host port and its plant side (firmware/): the protocol's
  // rules live there once; this loop adds the simulated rig and the faults
  struct Socket {
    cpdip_fw_udp u{-1};
    ~Socket() { cpdip_fw_udp_close(&u); }
  } socket;
  if (const int e = cpdip_fw_udp_open(&socket.u, &cfg.listen.addr, cfg.listen.len); e != 0) {
    throw InputError(fmt::format("cannot bind {}: {}", cfg.listen.text, std::strerror(e)));
  }
  r.port = cpdip_fw_udp_port(&socket.u);
  cpdip_fw_plant fw;
  const cpdip_fw_plant_config fw_config{static_cast<std::uint32_t>(cfg.watchdog_periods),
                                        static_cast<float>(cfg.plant.rig.actuator.max_voltage_v)};
  if (cpdip_fw_plant_init(&fw, &fw_config) != 0) {
    throw InputError(fmt::format(
        "plant serve: max_voltage {} V of the rig: expected a range a float holds (> 1e-38 V)",
        cfg.plant.rig.actuator.max_voltage_v));
  }
  std::mt19937_64 rng(cfg.faults.seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  // room for every measurement in flight through the delay fault, twice over
  // (duplicates), so that a delay is never a loss
  std::vector<Pending> pending;
  pending.reserve(
      static_cast<std::size_t>(2.0 * (cfg.faults.delay_s + cfg.faults.jitter_s) / cfg.period_s) +
      64);
  r.realtime = ApplyRealtime(cfg.realtime);
  announce(context, r.port);

  const auto period_ns = static_cast<std::int64_t>(std::llround(cfg.period_s * 1e9));
  const std::int64_t t0 = NowNs() + period_ns;
  const std::uint64_t periods =
      cfg.duration_s > 0.0 ? static_cast<std::uint64_t>(std::llround(cfg.duration_s / cfg.period_s))
                           : UINT64_MAX;
  std::array<std::int32_t, 3> frozen{};
  bool frozen_taken = false;
  std::array<std::uint8_t, 256> buffer;
  const auto advance = [&] {
    plant.Write(static_cast<double>(fw.drive_v));
    if (fw.released) {
      plant.Advance(cfg.period_s);
    } else {
      plant.Hold(cfg.period_s);
    }
  };

  std::uint64_t k = 0, prev_k = 0;
  while (k < periods) {
    if (stop != nullptr && stop->load(std::memory_order_relaxed)) break;
    const std::int64_t deadline = t0 + static_cast<std::int64_t>(k) * period_ns;
    SleepUntilNs(deadline);
    const double t_s = static_cast<double>(k) * cfg.period_s;
    ++r.periods;
    // after a stall the rig has gone on through the missed periods, the
    // command held (it is a rig: time does not wait)
    for (std::uint64_t j = prev_k + 1; j < k; ++j) advance();
    const bool crashed = Reached(cfg.faults.crash_at_s, t_s);
    if (crashed && !r.crashed_at_s) r.crashed_at_s = t_s;

    // every queued command (up to a bound), through the loss fault (the
    // network's), to the firmware: the newest valid one from the peer counts
    cpdip_fw_peer from;
    long n = 0;
    const std::uint64_t applied_before = fw.counts.applied;
    const bool armed_before = fw.armed != 0;
    for (int reads = 0;
         !crashed && reads < 256 &&
         (n = cpdip_fw_udp_receive(&socket.u, buffer.data(), buffer.size(), &from)) >= 0;
         ++reads) {
      if (uniform(rng) < cfg.faults.loss) {
        ++r.commands.dropped;
        continue;
      }
      const bool was_released = fw.released != 0;
      // a datagram longer than the buffer was truncated: length 0 fails the size check
      const std::size_t len =
          n <= static_cast<long>(buffer.size()) ? static_cast<std::size_t>(n) : 0;
      cpdip_fw_plant_receive(&fw, buffer.data(), len, &from, k);
      if (!was_released && fw.released) r.first_armed_at_s = t_s;
    }
    // the watchdog: no valid command for `watchdog_periods` periods zeroes the drive
    if (cpdip_fw_plant_watchdog(&fw, k)) {
      r.watchdog_latest_at_s = t_s;
      r.watchdog_latest_last_command_at_s =
          static_cast<double>(fw.last_command_period) * cfg.period_s;
      if (!r.watchdog_at_s) {
        r.watchdog_at_s = r.watchdog_latest_at_s;
        r.watchdog_last_command_at_s = r.watchdog_latest_last_command_at_s;
      }
    }
    if (armed_before && fw.armed && fw.counts.applied == applied_before) ++r.commands.held;
    r.commands.received = fw.counts.received;
    r.commands.applied = fw.counts.applied;
    r.commands.late = fw.counts.late;
    r.commands.rejected = fw.counts.rejected;
    r.watchdog_trips = fw.counts.watchdog_trips;

    // the rig moves through the period with the drive's command held
    advance();
    if (fw.armed) {
      const State& x = plant.state();
      r.x_m.Add(x[0]);
      r.th1_rad.Add(x[1]);
      r.th2_rad.Add(x[2]);
      r.u_v.Add(static_cast<double>(fw.drive_v));
    }

    // the encoders at the period's end, through their faults, out to the peer
    const Measurement m = plant.Read();
    std::array<std::int32_t, 3> counts{};
    for (int i = 0; i < 3; ++i) {
      const double c = std::round(m.positions[i] / res[i]) - zero[i];
      counts[i] = static_cast<std::int32_t>(std::clamp(c, -2147483648.0, 2147483647.0));
    }
    if (Reached(cfg.faults.freeze_at_s, t_s)) {
      if (!frozen_taken) frozen = counts, frozen_taken = true;
      counts = frozen;
    }
    if (Reached(cfg.faults.jump_at_s, t_s)) {
      counts[1] = static_cast<std::int32_t>(std::clamp<std::int64_t>(
          std::int64_t{counts[1]} + cfg.faults.jump_counts, INT32_MIN, INT32_MAX));
    }
    if (!crashed && fw.has_peer) {
      std::array<std::uint8_t, protocol::kMeasurementSize> bytes{};
      cpdip_fw_plant_measure(&fw, counts.data(),
                             static_cast<std::uint64_t>(std::llround(m.t_s * 1e9)), 1,
                             bytes.data());
      const int copies = uniform(rng) < cfg.faults.duplicate ? 2 : 1;
      if (copies == 2) ++r.measurements.duplicated;
      for (int copy = 0; copy < copies; ++copy) {
        if (uniform(rng) < cfg.faults.loss) {
          ++r.measurements.dropped;
          continue;
        }
        Pending p;
        p.release_ns =
            NowNs() + static_cast<std::int64_t>(
                          (cfg.faults.delay_s + cfg.faults.jitter_s * uniform(rng)) * 1e9);
        p.bytes = bytes;
        if (pending.size() < pending.capacity()) {
          pending.push_back(p);
        } else {
          ++r.measurements.dropped;
        }
      }
      // what is due leaves now, in the order of its release times: with
      // jitter a later measurement may overtake an earlier one (reordering)
      const std::int64_t now = NowNs();
      const auto due = std::partition(pending.begin(), pending.end(),
                                      [now](const Pending& q) { return q.release_ns <= now; });
      std::sort(pending.begin(), due,
                [](const Pending& a, const Pending& b) { return a.release_ns < b.release_ns; });
      for (auto it = pending.begin(); it != due; ++it) {
        if (cpdip_fw_udp_send(&socket.u, &fw.peer, it->bytes.data(), it->bytes.size())) {
          ++r.measurements.sent;
        }
      }
      pending.erase(pending.begin(), due);
    }

    // the next deadline still ahead: a stall passes missed ones over
    prev_k = k;
    const std::int64_t done = NowNs();
    k = done > t0 + static_cast<std::int64_t>(k + 1) * period_ns
            ? static_cast<std::uint64_t>((done - t0) / period_ns) + 1
            : k + 1;
    r.skipped += k - prev_k - 1;
  }
}

}  // namespace cpdip::rt
