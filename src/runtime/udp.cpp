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

namespace {

// the socket, and the rig's address: datagrams from any other are foreign
class UdpLink final : public DatagramLink {
 public:
  explicit UdpLink(const Endpoint& peer) : peer_(peer), socket_(UdpSocket::ForPeer(peer)) {}
  bool Send(std::span<const std::uint8_t> datagram) noexcept override {
    return socket_.SendTo(peer_, datagram);
  }
  long Receive(std::span<std::uint8_t> buffer) noexcept override {
    Endpoint from;
    const long n = socket_.Receive(buffer, from);
    if (n < 0) return kNone;
    return from == peer_ ? n : kForeign;
  }
  const UdpSocket& socket() const { return socket_; }

 private:
  Endpoint peer_;
  UdpSocket socket_;
};

}  // namespace

UdpPlant::UdpPlant(const Endpoint& peer) : ProtocolPlant(std::make_unique<UdpLink>(peer)) {}

std::uint16_t UdpPlant::local_port() const {
  return static_cast<const UdpLink&>(link()).socket().local_port();
}

}  // namespace cpdip::rt
