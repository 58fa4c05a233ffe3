#pragma once
/// @file
/// UDP sockets for the network plant protocol (protocol.hpp): an address,
/// a non-blocking socket, and the runner's side of the link (UdpPlant).

#include <netinet/in.h>
#include <sys/socket.h>

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "cpdip/runtime/loop_plant.hpp"
#include "cpdip/runtime/protocol.hpp"

namespace cpdip::rt {

/// An IPv4 or IPv6 address and port.
struct Endpoint {
  sockaddr_storage addr{};
  socklen_t len = 0;
  std::string text;                                       ///< as given, for messages
  bool operator==(const Endpoint& other) const noexcept;  ///< same address and port
  bool loopback() const noexcept;
};

/// "HOST:PORT" or "[V6]:PORT" (numeric addresses or names, resolved now).
/// InputError naming `what` (the option) and the text otherwise.
Endpoint ParseEndpoint(std::string_view text, std::string_view what);

/// A non-blocking UDP socket; closed when destroyed.
class UdpSocket {
 public:
  /// Bound to `local` (port 0: any free port).
  explicit UdpSocket(const Endpoint& local);
  /// Bound to any free port of the family of `peer`.
  static UdpSocket ForPeer(const Endpoint& peer);
  ~UdpSocket();
  UdpSocket(UdpSocket&& other) noexcept;
  UdpSocket& operator=(UdpSocket&&) = delete;
  UdpSocket(const UdpSocket&) = delete;

  /// false when the send was refused or failed (a lost datagram, never an error).
  bool SendTo(const Endpoint& to, std::span<const std::uint8_t> bytes) noexcept;
  /// One queued datagram into `buffer`: its size, or -1 when none is queued.
  /// A datagram larger than the buffer is truncated (and will fail its size check).
  long Receive(std::span<std::uint8_t> buffer, Endpoint& from) noexcept;
  std::uint16_t local_port() const;
  int fd() const { return fd_; }

 private:
  UdpSocket() = default;
  int fd_ = -1;
};

/// The runner's side of a network plant: reads every queued measurement each
/// period (the newest valid one is used), sends one command per period.
class UdpPlant final : public LoopPlant {
 public:
  static constexpr int kMaxReadsPerPeriod = 256;
  /// The measurements arrive in counts (the controller's resolutions apply).
  explicit UdpPlant(const Endpoint& peer);
  void Begin(std::int64_t epoch_ns) override { epoch_ns_ = epoch_ns; }
  Measurement Read() noexcept override;
  void Write(double u_v) noexcept override;
  void SetArmed(bool armed) noexcept override { armed_ = armed; }
  bool fresh() const noexcept override { return fresh_; }
  std::uint32_t measurement_sequence() const noexcept override { return last_.sequence; }
  PacketCounts packets() const noexcept override;
  std::uint16_t local_port() const { return socket_.local_port(); }

 private:
  Endpoint peer_;
  UdpSocket socket_;
  std::int64_t epoch_ns_ = 0;
  protocol::SequenceWindow window_;
  protocol::MeasurementDatagram last_;
  Measurement measurement_;
  bool fresh_ = false, armed_ = false;
  std::uint32_t command_seq_ = 0;
  PacketCounts counts_;
};

}  // namespace cpdip::rt
