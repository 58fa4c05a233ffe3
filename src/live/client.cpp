// cpdip param's HTTP client: Boost.Beast over a blocking tcp_stream with a
// deadline on every step.

#include "cpdip/live/client.hpp"

#include <fmt/format.h>

#include <utility>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <chrono>
#include <cstring>
#include <utility>

#include "cpdip/core/error.hpp"
#include "cpdip/runtime/udp.hpp"

namespace cpdip::live {

HttpAnswer Request(const std::string& address, const std::string& method, const std::string& path,
                   const std::string& body, const std::string& token, double timeout_s) {
  namespace asio = boost::asio;
  namespace beast = boost::beast;
  namespace http = beast::http;
  const rt::Endpoint e = rt::ParseEndpoint(address, "--live");
  asio::io_context io;
  beast::tcp_stream stream(io);
  asio::ip::tcp::endpoint ep;
  std::memcpy(ep.data(), &e.addr, e.len);
  ep.resize(e.len);
  const auto deadline = std::chrono::milliseconds(static_cast<long>(timeout_s * 1e3));
  beast::error_code ec;
  stream.expires_after(deadline);
  stream.connect(ep, ec);
  if (ec) {
    throw InputError(
        fmt::format("--live {}: cannot connect ({}); is a cpdip run with --live there?", address,
                    ec.message()));
  }
  http::request<http::string_body> req(method == "POST" ? http::verb::post : http::verb::get, path,
                                       11);
  req.set(http::field::host, address);
  req.set(http::field::user_agent, "cpdip param");
  if (!token.empty()) req.set("X-Cpdip-Token", token);
  if (!body.empty()) {
    req.set(http::field::content_type, "application/json");
    req.body() = body;
  }
  req.prepare_payload();
  stream.expires_after(deadline);
  http::write(stream, req, ec);
  beast::flat_buffer buffer;
  http::response<http::string_body> res;
  if (!ec) {
    stream.expires_after(deadline);
    http::read(stream, buffer, res, ec);
  }
  if (ec) {
    throw InputError(
        fmt::format("--live {}: no answer to {} {} ({})", address, method, path, ec.message()));
  }
  beast::error_code ignored;
  stream.socket().shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
  return {static_cast<int>(res.result_int()), res.body()};
}

}  // namespace cpdip::live
