#include "cpdip/runtime/plant_server.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
#include "cpdip/control/controller.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/runtime/plant_faults.hpp"
#include "cpdip_fw/hal.h"
#include "serial.h"  // the firmware's host port (firmware/ports/host)
#include "udp.h"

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

// The simulated rig as the board's half of a hardware layer (hal.h): the
// encoders, the drive and the clock. The drive's command moves the rig
// through the period it is written in (held still by the operator's hand
// until the firmware's first armed command releases it); the encoders read
// it at the period's end.
class RigHal {
 public:
  RigHal(const PlantServerConfig& cfg, const cpdip_fw_plant& fw)
      : plant_(cfg.plant, cfg.x0), fw_(fw), period_s_(cfg.period_s) {
    // counts from the encoders' power-up zeros (the rig file's link1_zero, link2_zero)
    const ControllerParams encoders = ControllerParams::FromRig(cfg.plant.rig);
    res_ = encoders.resolution;
    zero_ = encoders.zero_counts;
    hal_.context = this;
    hal_.read_encoders = [](void* c, std::int32_t counts[3]) {
      return static_cast<RigHal*>(c)->Read(counts);
    };
    hal_.write_drive = [](void* c, float volts) {
      static_cast<RigHal*>(c)->Drive(volts);
      return CPDIP_FW_OK;
    };
    hal_.receive = nullptr;  // the link's (ports/host/udp.c)
    hal_.send = nullptr;
    hal_.now_ns = [](void* c) { return static_cast<RigHal*>(c)->time_ns_; };
  }
  RigHal(const RigHal&) = delete;
  RigHal& operator=(const RigHal&) = delete;

  const cpdip_fw_hal* hal() const { return &hal_; }
  const State& state() const { return plant_.state(); }
  // a period the serving loop passed over: the rig moves on the command held
  void Elapse() { Drive(fw_.drive_v); }

 private:
  void Drive(float volts) {
    plant_.Write(static_cast<double>(volts));
    if (fw_.released) {
      plant_.Advance(period_s_);
    } else {
      plant_.Hold(period_s_);
    }
  }
  int Read(std::int32_t counts[3]) {
    const Measurement m = plant_.Read();
    for (int i = 0; i < 3; ++i) {
      const double c = std::round(m.positions[i] / res_[i]) - zero_[i];
      counts[i] = static_cast<std::int32_t>(std::clamp(c, -2147483648.0, 2147483647.0));
    }
    time_ns_ = static_cast<std::uint64_t>(std::llround(m.t_s * 1e9));
    return CPDIP_FW_OK;
  }

  SimulatedPlant plant_;
  const cpdip_fw_plant& fw_;
  double period_s_;
  Eigen::Vector3d res_, zero_;
  std::uint64_t time_ns_ = 0;
  cpdip_fw_hal hal_{};
};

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
  // the firmware's plant side and its period (firmware/), over the host
  // port's link with the simulated rig as its encoders and drive, and the
  // faults wrapped around both: the protocol's rules live there once
  cpdip_fw_plant fw;
  const cpdip_fw_plant_config fw_config{static_cast<std::uint32_t>(cfg.watchdog_periods),
                                        static_cast<float>(cfg.plant.rig.actuator.max_voltage_v)};
  if (cpdip_fw_plant_init(&fw, &fw_config) != CPDIP_FW_OK) {
    throw InputError(fmt::format(
        "plant serve: max_voltage {} V of the rig: expected a range a float holds (> 1e-38 V)",
        cfg.plant.rig.actuator.max_voltage_v));
  }
  // the host port's link: a UDP socket, or a serial line
  struct Link {
    cpdip_fw_udp udp{-1};
    cpdip_fw_serial serial{};
    cpdip_fw_joined joined{};
    bool on_serial = false;
    ~Link() {
      if (on_serial) {
        cpdip_fw_serial_close(&serial);
      } else {
        cpdip_fw_udp_close(&udp);
      }
    }
  } link;
  RigHal rig(cfg, fw);
  cpdip_fw_hal host;
  if (cfg.serial) {
    link.on_serial = true;
    const int e = cpdip_fw_serial_open(&link.serial, cfg.serial->path.c_str(), cfg.serial->baud);
    if (e != 0) throw InputError(SerialOpenError(*cfg.serial, e));
    cpdip_fw_hal_join(&link.joined, cpdip_fw_serial_as_link(&link.serial), rig.hal(), &host);
  } else {
    if (const int e = cpdip_fw_udp_open(&link.udp, &cfg.listen.addr, cfg.listen.len); e != 0) {
      throw InputError(fmt::format("cannot bind {}: {}", cfg.listen.text, std::strerror(-e)));
    }
    r.port = cpdip_fw_udp_port(&link.udp);
    cpdip_fw_hal_join(&link.joined, cpdip_fw_udp_as_link(&link.udp), rig.hal(), &host);
  }
  FaultyHal faulty(cfg.faults, host, cfg.period_s);
  r.realtime = ApplyRealtime(cfg.realtime);
  announce(context, r.port);

  const auto period_ns = static_cast<std::int64_t>(std::llround(cfg.period_s * 1e9));
  const std::int64_t t0 = NowNs() + period_ns;
  const std::uint64_t periods =
      cfg.duration_s > 0.0 ? static_cast<std::uint64_t>(std::llround(cfg.duration_s / cfg.period_s))
                           : UINT64_MAX;
  std::uint64_t k = 0, prev_k = 0;
  while (k < periods) {
    if (stop != nullptr && stop->load(std::memory_order_relaxed)) break;
    const std::int64_t deadline = t0 + static_cast<std::int64_t>(k) * period_ns;
    SleepUntilNs(deadline);
    const double t_s = static_cast<double>(k) * cfg.period_s;
    ++r.periods;
    // after a stall the rig has gone on through the missed periods, the
    // command held (it is a rig: time does not wait)
    for (std::uint64_t j = prev_k + 1; j < k; ++j) rig.Elapse();
    faulty.BeginPeriod(t_s);
    if (faulty.crashed() && !r.crashed_at_s) r.crashed_at_s = t_s;

    // the firmware's period: the commands, the watchdog, the drive (the rig
    // moves through the period), the encoders out to the peer
    const std::uint64_t applied_before = fw.counts.applied, trips_before = fw.counts.watchdog_trips;
    const bool armed_before = fw.armed != 0, released_before = fw.released != 0;
    // (each failure of the layer is counted in fw.counts, reported below)
    r.last_period_error = cpdip_fw_serve_period(&fw, faulty.hal(), k, nullptr);
    if (!released_before && fw.released) r.first_armed_at_s = t_s;
    if (fw.counts.watchdog_trips > trips_before) {
      r.watchdog_latest_at_s = t_s;
      r.watchdog_latest_last_command_at_s =
          static_cast<double>(fw.last_command_period) * cfg.period_s;
      if (!r.watchdog_at_s) {
        r.watchdog_at_s = r.watchdog_latest_at_s;
        r.watchdog_last_command_at_s = r.watchdog_latest_last_command_at_s;
      }
    }
    if (armed_before && fw.armed && fw.counts.applied == applied_before) ++r.commands.held;
    if (fw.armed) {
      const State& x = rig.state();
      r.x_m.Add(x[0]);
      r.th1_rad.Add(x[1]);
      r.th2_rad.Add(x[2]);
      r.u_v.Add(static_cast<double>(fw.drive_v));
    }
    r.commands.received = fw.counts.received;
    r.commands.applied = fw.counts.applied;
    r.commands.late = fw.counts.late;
    r.commands.rejected = fw.counts.rejected;
    r.commands.truncated = fw.counts.truncated;
    r.commands.receive_failed = fw.counts.receive_failed;
    r.commands.dropped = faulty.counts().commands_dropped;
    r.measurements.sent = faulty.counts().measurements_sent;
    r.measurements.dropped = faulty.counts().measurements_dropped;
    r.measurements.duplicated = faulty.counts().measurements_duplicated;
    r.measurements.send_failed = fw.counts.send_failed;
    r.watchdog_trips = fw.counts.watchdog_trips;
    if (link.on_serial) {
      r.framing_errors = static_cast<std::uint64_t>(link.serial.deframer.truncated) +
                         link.serial.deframer.oversize;
      r.link_failures = link.serial.receive_failed;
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
