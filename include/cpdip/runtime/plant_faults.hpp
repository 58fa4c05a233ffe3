#pragma once
/// @file
/// `cpdip plant serve`'s faults (`--loss`, `--delay-ms`, `--jitter-ms`,
/// `--duplicate`, `--freeze-at`, `--jump-at`, `--crash-at`) as a hardware
/// layer (firmware/include/cpdip_fw/hal.h) that wraps another: the
/// firmware's own period (cpdip_fw_serve_period) runs over it unchanged, and
/// the faults sit where a real rig's would, between it and the network or
/// the encoders.
///
///   receive        a crashed plant reads nothing; each datagram is dropped
///                  with probability `loss` (the network's)
///   send           a crashed plant sends nothing; each measurement is sent
///                  twice with probability `duplicate`, each copy dropped
///                  with probability `loss`, the rest held `delay` plus a
///                  uniform [0, jitter) and sent in the order of their
///                  release times (so: reordering)
///   read_encoders  the counts frozen from `freeze_at`, link 1's jumped by
///                  `jump_counts` from `jump_at`
///   write_drive, now_ns  the inner layer's

#include <array>
#include <cstdint>
#include <random>
#include <vector>

#include "cpdip/runtime/plant_server.hpp"
#include "cpdip_fw/hal.h"
#include "cpdip_fw/protocol.h"

namespace cpdip::rt {

class FaultyHal {
 public:
  struct Counts {
    std::uint64_t commands_dropped = 0;  ///< by the loss fault, on the way in
    std::uint64_t measurements_sent = 0;
    std::uint64_t measurements_dropped = 0;  ///< by the loss fault, or no room in flight
    std::uint64_t measurements_duplicated = 0;
  };

  /// `inner` (and its context) must outlive this layer. The measurements in
  /// flight through the delay have room for twice the delay's periods, so
  /// that a delay is never a loss. Throws InputError on faults out of range.
  FaultyHal(const PlantFaults& faults, const cpdip_fw_hal& inner, double period_s);
  FaultyHal(const FaultyHal&) = delete;
  FaultyHal& operator=(const FaultyHal&) = delete;

  /// The period's time, s, before its cpdip_fw_serve_period: the faults'
  /// times are against it.
  void BeginPeriod(double t_s) noexcept;
  /// The layer to serve over (its context is this object).
  const cpdip_fw_hal* hal() const noexcept { return &hal_; }
  bool crashed() const noexcept { return crashed_; }
  const Counts& counts() const noexcept { return counts_; }

 private:
  struct Pending {
    std::int64_t release_ns = 0;
    std::array<std::uint8_t, CPDIP_FW_MEASUREMENT_SIZE> bytes{};
  };
  static int ReadEncoders(void* c, std::int32_t counts[3]);
  static int WriteDrive(void* c, float volts);
  static long Receive(void* c, std::uint8_t* buf, std::size_t cap, cpdip_fw_peer* from);
  static int Send(void* c, const cpdip_fw_peer* to, const std::uint8_t* buf, std::size_t n);
  static std::uint64_t Now(void* c);

  PlantFaults faults_;
  cpdip_fw_hal inner_;
  cpdip_fw_hal hal_;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  std::vector<Pending> pending_;
  double t_s_ = 0.0;
  bool crashed_ = false;
  bool frozen_taken_ = false;
  std::array<std::int32_t, 3> frozen_{};
  Counts counts_;
};

}  // namespace cpdip::rt
