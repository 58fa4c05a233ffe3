#pragma once
/// @file
/// UDP sockets for the network plant protocol (protocol.hpp): an address,
/// a non-blocking socket, and the runner's side of the link over one
/// (UdpPlant, a ProtocolPlant).

#include <netinet/in.h>
#include <sys/socket.h>

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "cpdip/runtime/protocol.hpp"
#include "cpdip/runtime/protocol_plant.hpp"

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

/// The runner's side of a network plant over UDP (ProtocolPlant): the
/// rig at `peer`, from any free local port; datagrams from another address
/// are rejected.
class UdpPlant final : public ProtocolPlant {
 public:
  explicit UdpPlant(const Endpoint& peer);
  std::uint16_t local_port() const;
};

}  // namespace cpdip::rt
