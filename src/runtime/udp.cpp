#include "cpdip/runtime/udp.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <fmt/format.h>
#include <netdb.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "cpdip/core/error.hpp"
#include "cpdip/runtime/realtime.hpp"

namespace cpdip::rt {

bool Endpoint::operator==(const Endpoint& o) const noexcept {
  if (addr.ss_family != o.addr.ss_family) return false;
  if (addr.ss_family == AF_INET) {
    const auto& a = reinterpret_cast<const sockaddr_in&>(addr);
    const auto& b = reinterpret_cast<const sockaddr_in&>(o.addr);
    return a.sin_port == b.sin_port && a.sin_addr.s_addr == b.sin_addr.s_addr;
  }
  if (addr.ss_family == AF_INET6) {
    const auto& a = reinterpret_cast<const sockaddr_in6&>(addr);
    const auto& b = reinterpret_cast<const sockaddr_in6&>(o.addr);
    return a.sin6_port == b.sin6_port &&
           std::memcmp(&a.sin6_addr, &b.sin6_addr, sizeof(a.sin6_addr)) == 0;
  }
  return false;
}

bool Endpoint::loopback() const noexcept {
  if (addr.ss_family == AF_INET) {
    const auto& a = reinterpret_cast<const sockaddr_in&>(addr);
    return (ntohl(a.sin_addr.s_addr) >> 24) == 127;
  }
  if (addr.ss_family == AF_INET6) {
    const auto& a = reinterpret_cast<const sockaddr_in6&>(addr);
    return IN6_IS_ADDR_LOOPBACK(&a.sin6_addr);
  }
  return false;
}

Endpoint ParseEndpoint(std::string_view text, std::string_view what) {
  const auto bad = [&](std::string_view why) {
    return InputError(
        fmt::format("{} {}: {}; expected HOST:PORT (127.0.0.1:9000, [::1]:9000)", what, text, why));
  };
  std::string host, port;
  if (text.starts_with('[')) {
    const std::size_t close = text.find(']');
    if (close == std::string_view::npos || close + 1 >= text.size() || text[close + 1] != ':') {
      throw bad("an IPv6 address needs [ADDR]:PORT");
    }
    host = std::string(text.substr(1, close - 1));
    port = std::string(text.substr(close + 2));
  } else {
    const std::size_t colon = text.rfind(':');
    if (colon == std::string_view::npos) throw bad("no port");
    host = std::string(text.substr(0, colon));
    port = std::string(text.substr(colon + 1));
    if (host.find(':') != std::string::npos) throw bad("write an IPv6 address in brackets");
  }
  if (host.empty()) throw bad("no host");
  char* end = nullptr;
  const long p = port.empty() ? -1 : std::strtol(port.c_str(), &end, 10);
  if (port.empty() || *end != '\0' || p < 0 || p > 65535) throw bad("the port must be 0 to 65535");
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  hints.ai_flags = AI_NUMERICSERV;
  addrinfo* res = nullptr;
  const int e = getaddrinfo(host.c_str(), port.c_str(), &hints, &res);
  if (e != 0 || res == nullptr) throw bad(fmt::format("cannot resolve: {}", gai_strerror(e)));
  // a name with both kinds of address: IPv4 first, as `plant serve` binds
  // 127.0.0.1 by default (localhost may resolve to ::1 first)
  const addrinfo* pick = res;
  for (const addrinfo* a = res; a != nullptr; a = a->ai_next) {
    if (a->ai_family == AF_INET) {
      pick = a;
      break;
    }
  }
  Endpoint ep;
  std::memcpy(&ep.addr, pick->ai_addr, pick->ai_addrlen);
  ep.len = static_cast<socklen_t>(pick->ai_addrlen);
  ep.text = std::string(text);
  freeaddrinfo(res);
  return ep;
}

UdpSocket::UdpSocket(const Endpoint& local) {
  fd_ = ::socket(local.addr.ss_family, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw InputError(fmt::format("socket: {}", std::strerror(errno)));
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&local.addr), local.len) != 0) {
    const int e = errno;
    ::close(fd_);
    fd_ = -1;
    throw InputError(fmt::format("cannot bind {}: {}", local.text, std::strerror(e)));
  }
}

UdpSocket UdpSocket::ForPeer(const Endpoint& peer) {
  Endpoint any;
  any.addr.ss_family = peer.addr.ss_family;
  any.len = peer.addr.ss_family == AF_INET6 ? sizeof(sockaddr_in6) : sizeof(sockaddr_in);
  any.text = peer.addr.ss_family == AF_INET6 ? "[::]:0" : "0.0.0.0:0";
  return UdpSocket(any);
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) ::close(fd_);
}

UdpSocket::UdpSocket(UdpSocket&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }

bool UdpSocket::SendTo(const Endpoint& to, std::span<const std::uint8_t> bytes) noexcept {
  const ssize_t n = ::sendto(fd_, bytes.data(), bytes.size(), MSG_DONTWAIT,
                             reinterpret_cast<const sockaddr*>(&to.addr), to.len);
  return n == static_cast<ssize_t>(bytes.size());
}

long UdpSocket::Receive(std::span<std::uint8_t> buffer, Endpoint& from) noexcept {
  from.len = sizeof(from.addr);
  const ssize_t n = ::recvfrom(fd_, buffer.data(), buffer.size(), MSG_DONTWAIT | MSG_TRUNC,
                               reinterpret_cast<sockaddr*>(&from.addr), &from.len);
  if (n < 0) return -1;
  return static_cast<long>(n);
}

std::uint16_t UdpSocket::local_port() const {
  sockaddr_storage a{};
  socklen_t len = sizeof(a);
  if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len) != 0) return 0;
  if (a.ss_family == AF_INET6) return ntohs(reinterpret_cast<const sockaddr_in6&>(a).sin6_port);
  return ntohs(reinterpret_cast<const sockaddr_in&>(a).sin_port);
}

// ---------------------------------------------------------------- UdpPlant

UdpPlant::UdpPlant(const Endpoint& peer) : peer_(peer), socket_(UdpSocket::ForPeer(peer)) {
  measurement_.healthy = false;  // nothing heard yet
  measurement_.in_counts = true;
}

Measurement UdpPlant::Read() noexcept {
  fresh_ = false;
  std::array<std::uint8_t, 256> buffer;
  Endpoint from;
  // every queued datagram, up to a bound: a flood must not hold the loop
  // (what is left waits for the next period)
  for (int reads = 0; reads < kMaxReadsPerPeriod; ++reads) {
    const long n = socket_.Receive(buffer, from);
    if (n < 0) break;
    protocol::MeasurementDatagram d;
    const bool sized = n <= static_cast<long>(buffer.size());
    if (!sized || !(from == peer_) ||
        protocol::Decode(std::span<const std::uint8_t>(buffer.data(), static_cast<std::size_t>(n)),
                         d) != protocol::DecodeError::kNone) {
      ++counts_.rejected;
      continue;
    }
    switch (window_.Accept(d.sequence)) {
      case protocol::SequenceWindow::Verdict::kNewest:
        ++counts_.received;
        last_ = d;
        fresh_ = true;
        break;
      case protocol::SequenceWindow::Verdict::kLate:
        ++counts_.received;
        ++counts_.late;
        break;
      default:
        ++counts_.rejected;
        break;
    }
  }
  if (fresh_) {
    measurement_.t_s = static_cast<double>(NowNs() - epoch_ns_) * 1e-9;
    for (int i = 0; i < 3; ++i) measurement_.positions[i] = last_.counts[i];
    measurement_.in_counts = true;
    measurement_.healthy = (last_.status & protocol::kStatusHealthy) != 0;
  }
  return measurement_;
}

void UdpPlant::Write(double u_v) noexcept {
  protocol::CommandDatagram c;
  c.sequence = ++command_seq_;
  c.flags = armed_ ? protocol::kFlagArm : 0u;
  c.runner_time_ns = static_cast<std::uint64_t>(NowNs() - epoch_ns_);
  c.command_v = static_cast<float>(u_v);
  std::array<std::uint8_t, protocol::kCommandSize> bytes;
  protocol::Encode(c, bytes);
  if (socket_.SendTo(peer_, bytes)) {
    ++counts_.sent;
  } else {
    ++counts_.send_failed;
  }
}

PacketCounts UdpPlant::packets() const noexcept {
  PacketCounts c = counts_;
  const std::uint64_t unique = c.received;  // newest and late ones are each seen once
  c.lost_measurements = window_.span() > unique ? window_.span() - unique : 0;
  c.lost = c.lost_measurements + c.send_failed;
  return c;
}

}  // namespace cpdip::rt
