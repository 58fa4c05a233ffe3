#pragma once
/// @file
/// The runner's side of the network plant protocol (protocol.hpp) over any
/// link that carries its datagrams whole (DatagramLink): a UDP socket to the
/// rig's address (udp.hpp), a serial line (serial.hpp). Each period it reads
/// every queued measurement (the newest valid one is used) and sends one
/// command; what the link drops, the checks reject and the sequence window
/// misses is counted (PacketCounts).

#include <array>
#include <cstdint>
#include <memory>
#include <span>

#include "cpdip/runtime/loop_plant.hpp"
#include "cpdip/runtime/protocol.hpp"

namespace cpdip::rt {

/// What carries the protocol's datagrams between the runner and the rig.
class DatagramLink {
 public:
  /// Receive: none queued; one from another sender than the rig (rejected)
  static constexpr long kNone = -1, kForeign = -2;
  virtual ~DatagramLink() = default;
  /// false when the datagram did not go out (a lost one, never an error)
  virtual bool Send(std::span<const std::uint8_t> datagram) noexcept = 0;
  /// One queued datagram into `buffer`: its size (more than the buffer's:
  /// it was cut off, and fails its size check), kNone or kForeign. Never blocks.
  virtual long Receive(std::span<std::uint8_t> buffer) noexcept = 0;
  /// frames the link dropped as malformed before any check (a serial
  /// line's cut or oversize frames; a datagram link has none)
  virtual std::uint64_t framing_errors() const noexcept { return 0; }
  /// the link's own failures (a serial device gone: its reads in error)
  virtual std::uint64_t link_failures() const noexcept { return 0; }
};

/// The runner's side of the protocol over `link`.
class ProtocolPlant : public LoopPlant {
 public:
  static constexpr int kMaxReadsPerPeriod = 256;
  /// The measurements arrive in counts (the controller's resolutions apply).
  explicit ProtocolPlant(std::unique_ptr<DatagramLink> link);
  void Begin(std::int64_t epoch_ns) override { epoch_ns_ = epoch_ns; }
  Measurement Read() noexcept override;
  void Write(double u_v) noexcept override;
  void SetArmed(bool armed) noexcept override { armed_ = armed; }
  bool fresh() const noexcept override { return fresh_; }
  std::uint32_t measurement_sequence() const noexcept override { return last_.sequence; }
  PacketCounts packets() const noexcept override;
  const Histogram* measurement_age() const noexcept override { return &age_; }

 protected:
  DatagramLink& link() const noexcept { return *link_; }

 private:
  std::unique_ptr<DatagramLink> link_;
  std::int64_t epoch_ns_ = 0;
  protocol::SequenceWindow window_;
  protocol::MeasurementDatagram last_;
  Measurement measurement_;
  bool fresh_ = false, armed_ = false;
  std::uint32_t command_seq_ = 0;
  PacketCounts counts_;
  /// when each of the last 64 commands went out (by sequence, modulo 64)
  std::array<std::int64_t, 64> sent_ns_{};
  Histogram age_;
};

}  // namespace cpdip::rt
