// The live view's server: Boost.Beast (HTTP and WebSocket over Boost.Asio)
// on one thread with one io_context; the loop's records reach it through a
// lock-free ring (runlog::Ring) that a 10 ms timer drains.

#include "cpdip/live/server.hpp"

#include <fmt/format.h>
#include <pthread.h>
#include <sched.h>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cmath>
#include <cstring>
#include <deque>
#include <future>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "cpdip/core/error.hpp"
#include "cpdip/loop/supervisor.hpp"

namespace cpdip::live {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

enum Channel : std::uint32_t { kState = 1, kMeasurement = 2, kSupervisor = 3, kTiming = 4 };

struct ChannelSpec {
  Channel id;
  const char* topic;
  const char* schema_name;
  const char* schema;
};

// JSON Schema (draft 2020-12) of each channel's messages
const ChannelSpec kChannels[] = {
    {kState, "/cpdip/state", "cpdip.State",
     R"({"type":"object","title":"cpdip.State","description":"the plant's state (the simulated rig's true state; a network plant's estimate) and the command","properties":{"t":{"type":"number","description":"s, the sample's time from the run's start"},"x":{"type":"number","description":"cart position, m"},"th1":{"type":"number","description":"bottom link from upright, rad"},"th2":{"type":"number","description":"top link relative to the bottom one, rad"},"xd":{"type":"number","description":"m/s"},"th1d":{"type":"number","description":"rad/s"},"th2d":{"type":"number","description":"rad/s"},"u":{"type":"number","description":"command written, V"}},"required":["t","x","th1","th2","xd","th1d","th2d","u"]})"},
    {kMeasurement, "/cpdip/measurement", "cpdip.Measurement",
     R"({"type":"object","title":"cpdip.Measurement","description":"what the controller read (x m, angles rad) and its estimate","properties":{"t":{"type":"number"},"x_meas":{"type":"number"},"th1_meas":{"type":"number"},"th2_meas":{"type":"number"},"x_est":{"type":"number"},"th1_est":{"type":"number"},"th2_est":{"type":"number"},"xd_est":{"type":"number"},"th1d_est":{"type":"number"},"th2d_est":{"type":"number"},"fresh":{"type":"boolean"},"predicted":{"type":"boolean"}}})"},
    {kSupervisor, "/cpdip/supervisor", "cpdip.Supervisor",
     R"({"type":"object","title":"cpdip.Supervisor","properties":{"t":{"type":"number"},"state":{"type":"string","enum":["disarmed","armed","running","tripped"]},"trip":{"type":"string","description":"the trip's reason, none when none"}}})"},
    {kTiming, "/cpdip/timing", "cpdip.Timing",
     R"({"type":"object","title":"cpdip.Timing","properties":{"t":{"type":"number"},"latency_us":{"type":"number","description":"wake-up minus deadline"},"compute_us":{"type":"number","description":"one period's work"},"overrun":{"type":"boolean"}}})"},
};

// a finite double in full precision (shortest text that reads back to it), or null
std::string Num(double v) { return std::isfinite(v) ? fmt::format("{}", v) : "null"; }

std::string StatePayload(const runlog::CycleRecord& c) {
  const bool truth = (c.flags & runlog::kCycleTrueState) != 0;
  const double* x = truth ? c.true_state : c.estimate;
  return fmt::format(R"({{"t":{},"x":{},"th1":{},"th2":{},"xd":{},"th1d":{},"th2d":{},"u":{}}})",
                     Num(c.t_s), Num(x[0]), Num(x[1]), Num(x[2]), Num(x[3]), Num(x[4]), Num(x[5]),
                     Num(c.u_v));
}

std::string MeasurementPayload(const runlog::CycleRecord& c) {
  return fmt::format(
      R"({{"t":{},"x_meas":{},"th1_meas":{},"th2_meas":{},"x_est":{},"th1_est":{},"th2_est":{},"xd_est":{},"th1d_est":{},"th2d_est":{},"fresh":{},"predicted":{}}})",
      Num(c.t_s), Num(c.measured[0]), Num(c.measured[1]), Num(c.measured[2]), Num(c.estimate[0]),
      Num(c.estimate[1]), Num(c.estimate[2]), Num(c.estimate[3]), Num(c.estimate[4]),
      Num(c.estimate[5]), (c.flags & runlog::kCycleFresh) ? "true" : "false",
      (c.flags & runlog::kCyclePredicted) ? "true" : "false");
}

std::string SupervisorPayload(const runlog::CycleRecord& c) {
  return fmt::format(R"({{"t":{},"state":"{}","trip":"{}"}})", Num(c.t_s),
                     ToString(static_cast<SupervisorState>(c.supervisor)),
                     ToString(static_cast<TripReason>(c.trip)));
}

std::string TimingPayload(const runlog::CycleRecord& c) {
  return fmt::format(R"({{"t":{},"latency_us":{},"compute_us":{},"overrun":{}}})", Num(c.t_s),
                     Num(c.latency_us), Num(c.compute_us),
                     (c.flags & runlog::kCycleOverrun) ? "true" : "false");
}

bool Loopback(const asio::ip::address& a) {
  if (a.is_v4()) return a.to_v4().is_loopback();
  const auto v6 = a.to_v6();
  return v6.is_loopback() ||
         (v6.is_v4_mapped() && asio::ip::make_address_v4(asio::ip::v4_mapped, v6).is_loopback());
}

// the value of `key` in a request target's query ("" when absent)
std::string QueryValue(const std::string& target, const std::string& key) {
  const std::size_t q = target.find('?');
  if (q == std::string::npos) return "";
  std::size_t at = q + 1;
  while (at < target.size()) {
    const std::size_t end = std::min(target.find('&', at), target.size());
    const std::string pair = target.substr(at, end - at);
    const std::size_t eq = pair.find('=');
    if (pair.substr(0, eq) == key) return eq == std::string::npos ? "" : pair.substr(eq + 1);
    at = end + 1;
  }
  return "";
}

// a parameter's value as Foxglove's Parameter: a boolean, a number, or an
// array of numbers (float64_array); a value not known (the weights of a
// given gain) has no "value" (undefined)
nlohmann::json ParameterJson(const rt::ParameterValue& v, bool described) {
  nlohmann::json p = {{"name", v.name}};
  bool known = true;
  for (double x : v.numbers) known = known && std::isfinite(x);
  if (known) {
    if (v.boolean) {
      p["value"] = v.numbers[0] != 0.0;
    } else if (v.numbers.size() == 1) {
      p["value"] = v.numbers[0];
      p["type"] = "float64";
    } else {
      p["value"] = v.numbers;
      p["type"] = "float64_array";
    }
  }
  if (described) {
    const int i = FindTunableParameter(v.name);
    if (i >= 0) {
      const TunableParameter& t = TunableParameters()[static_cast<std::size_t>(i)];
      p["unit"] = std::string(t.unit);
      p["meaning"] = std::string(t.meaning);
      p["range"] = std::string(t.range);
    }
  }
  return p;
}

// a Foxglove Parameter (or the HTTP body's) as an assignment; a value of
// another type gives one with no numbers, which the check refuses as
// malformed, naming the parameter
ParameterAssignment AssignmentOf(const nlohmann::json& p) {
  ParameterAssignment a;
  a.name = p.contains("name") && p["name"].is_string() ? p["name"].get<std::string>() : "";
  if (!p.contains("value")) return a;
  const nlohmann::json& v = p["value"];
  if (v.is_boolean()) {
    a.boolean = true;
    a.numbers = {v.get<bool>() ? 1.0 : 0.0};
  } else if (v.is_number()) {
    a.numbers = {v.get<double>()};
  } else if (v.is_array()) {
    for (const auto& x : v) {
      if (!x.is_number()) {
        a.numbers.clear();
        return a;
      }
      a.numbers.push_back(x.get<double>());
    }
  }
  return a;
}

}  // namespace

struct Server::Impl {
  struct Session;

  ServerOptions o;
  std::atomic<bool>* stop_flag;
  asio::io_context io;
  tcp::acceptor acceptor{io};
  asio::steady_timer tick{io};
  runlog::Ring ring;
  std::thread thread;
  bool bound_loopback = true;
  std::uint16_t port = 0;
  std::string address;
  std::size_t open = 0;  // connections now, HTTP and WebSocket (server thread only)
  std::set<std::shared_ptr<Session>> sessions;
  std::atomic<std::uint64_t> dropped_ring{0};
  std::atomic<std::size_t> state_subscribers{0};
  std::atomic<bool> stop_requested{false};
  std::atomic<bool> closing{false};
  bool closed = false;
  std::uint8_t last_supervisor = 0xFF, last_trip = 0xFF;
  mutable std::mutex stats_mutex;
  ServerStats stats;

  Impl(ServerOptions options, std::atomic<bool>* stop)
      : o(std::move(options)), stop_flag(stop), ring(o.ring_capacity) {}

  void Count(std::uint64_t ServerStats::*field, std::uint64_t n = 1) {
    std::lock_guard<std::mutex> lock(stats_mutex);
    stats.*field += n;
  }

  std::string ServerInfo() const {
    nlohmann::json meta = nlohmann::json::object();
    for (const auto& [k, v] : o.metadata) meta[k] = v;
    meta["control"] = o.control ? "true" : "false";
    meta["sample_rate_hz"] = fmt::format("{}", o.sample_rate_hz);
    return nlohmann::json{
        {"op", "serverInfo"},
        {"name", o.name},
        {"capabilities", o.tuner ? nlohmann::json::array({"parameters", "parametersSubscribe"})
                                 : nlohmann::json::array()},
        {"supportedEncodings", nlohmann::json::array()},
        {"metadata", meta},
        {"sessionId", fmt::format("{}", o.epoch_ns)}}
        .dump();
  }

  std::string Advertise() const {
    nlohmann::json channels = nlohmann::json::array();
    for (const ChannelSpec& c : kChannels) {
      channels.push_back({{"id", c.id},
                          {"topic", c.topic},
                          {"encoding", "json"},
                          {"schemaName", c.schema_name},
                          {"schema", c.schema},
                          {"schemaEncoding", "jsonschema"}});
    }
    return nlohmann::json{{"op", "advertise"}, {"channels", channels}}.dump();
  }

  static std::string Status(int level, const std::string& message) {
    return nlohmann::json{{"op", "status"}, {"level", level}, {"message", message}}.dump();
  }

  // ---- a WebSocket session ----
  struct Session : std::enable_shared_from_this<Session> {
    Impl* server;
    websocket::stream<beast::tcp_stream> ws;
    beast::flat_buffer buffer;
    struct Frame {
      std::shared_ptr<const std::string> data;
      bool binary = false;
    };
    std::deque<Frame> queue;
    bool writing = false;
    bool gone = false;
    http::request<http::string_body> upgrade;              // kept while the handshake runs
    std::map<std::uint32_t, std::uint32_t> subscriptions;  // subscription id -> channel
    std::uint64_t every = 20;                              // send every N-th period
    std::string token;                              // the URL's ?token= (a set needs the run's)
    TuningSource source = TuningSource::kFoxglove;  // the page says client=page
    std::set<std::string> parameter_updates;        // names subscribed to

    Session(Impl* s, tcp::socket socket) : server(s), ws(std::move(socket)) {}

    void Start(http::request<http::string_body> req, std::string subprotocol, double rate) {
      const double loop = server->o.sample_rate_hz;
      every = static_cast<std::uint64_t>(
          std::max(1.0, std::round(loop / std::clamp(rate, 0.01, loop))));
      ws.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
      ws.set_option(websocket::stream_base::decorator([subprotocol](websocket::response_type& r) {
        r.set(http::field::sec_websocket_protocol, subprotocol);
        r.set(http::field::server, "cpdip live");
      }));
      ws.read_message_max(server->o.max_frame_bytes);
      upgrade = std::move(req);
      ws.async_accept(upgrade, [self = shared_from_this()](beast::error_code ec) {
        if (ec) return self->Gone();
        self->Send(self->server->ServerInfo(), false);
        self->Send(self->server->Advertise(), false);
        self->Read();
      });
    }

    void Send(std::string text, bool binary) {
      Send(std::make_shared<const std::string>(std::move(text)), binary);
    }
    void Send(std::shared_ptr<const std::string> data, bool binary) {
      if (gone) return;
      // a slow client loses its oldest queued messages, never the one being written
      while (queue.size() >= server->o.queue_limit && queue.size() > (writing ? 1u : 0u)) {
        queue.erase(queue.begin() + (writing ? 1 : 0));
        server->Count(&ServerStats::dropped_slow);
      }
      queue.push_back({std::move(data), binary});
      if (!writing) Write();
    }

    void Write() {
      writing = true;
      ws.binary(queue.front().binary);
      ws.async_write(asio::buffer(*queue.front().data),
                     [self = shared_from_this()](beast::error_code ec, std::size_t) {
                       self->writing = false;
                       if (ec) return self->Gone();
                       self->queue.pop_front();
                       self->server->Count(&ServerStats::messages_sent);
                       if (!self->queue.empty()) self->Write();
                     });
    }

    void Read() {
      ws.async_read(buffer, [self = shared_from_this()](beast::error_code ec, std::size_t) {
        if (ec == websocket::error::message_too_big) {
          self->server->Count(&ServerStats::oversized);
          self->ws.async_close(websocket::close_reason(websocket::close_code::too_big,
                                                       "message over the size limit"),
                               [self](beast::error_code) { self->Gone(); });
          return;
        }
        if (ec) return self->Gone();
        if (!self->ws.got_text()) {
          self->server->Count(&ServerStats::binary_refused);
          self->Send(Status(2,
                            "binary client messages need the clientPublish capability, which "
                            "this server does not offer"),
                     false);
        } else {
          self->Handle(beast::buffers_to_string(self->buffer.data()));
        }
        self->buffer.consume(self->buffer.size());
        self->Read();
      });
    }

    void Handle(const std::string& text) {
      nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
      if (j.is_discarded() || !j.is_object()) {
        server->Count(&ServerStats::bad_json);
        return Send(Status(2, "malformed message: expected a JSON object with an \"op\""), false);
      }
      const std::string op = j.value("op", std::string());
      if (op == "subscribe") {
        if (!j.contains("subscriptions") || !j["subscriptions"].is_array()) {
          server->Count(&ServerStats::bad_json);
          return Send(Status(2, "subscribe: expected \"subscriptions\": [{\"id\", \"channelId\"}]"),
                      false);
        }
        for (const auto& s : j["subscriptions"]) {
          if (!s.is_object() || !s.contains("id") || !s["id"].is_number_unsigned() ||
              !s.contains("channelId") || !s["channelId"].is_number_unsigned()) {
            server->Count(&ServerStats::bad_json);
            Send(Status(2, "subscribe: each subscription needs a whole \"id\" and \"channelId\""),
                 false);
            continue;
          }
          const auto id = s["id"].get<std::uint64_t>(), ch = s["channelId"].get<std::uint64_t>();
          if (ch < kState || ch > kTiming) {
            server->Count(&ServerStats::bad_channel);
            Send(Status(2, fmt::format("subscribe: no channel {} (the channels are 1 to 4: "
                                       "/cpdip/state, /cpdip/measurement, /cpdip/supervisor, "
                                       "/cpdip/timing)",
                                       ch)),
                 false);
            continue;
          }
          if (id > 0xFFFFFFFFu || subscriptions.count(static_cast<std::uint32_t>(id))) {
            server->Count(&ServerStats::bad_json);
            Send(Status(2, fmt::format("subscribe: subscription id {} is in use or too large", id)),
                 false);
            continue;
          }
          subscriptions[static_cast<std::uint32_t>(id)] = static_cast<std::uint32_t>(ch);
          if (ch == kState) ++server->state_subscribers;
        }
      } else if (op == "unsubscribe") {
        if (!j.contains("subscriptionIds") || !j["subscriptionIds"].is_array()) {
          server->Count(&ServerStats::bad_json);
          return Send(Status(2, "unsubscribe: expected \"subscriptionIds\": [ids]"), false);
        }
        for (const auto& id : j["subscriptionIds"]) {
          const auto it =
              id.is_number_unsigned()
                  ? subscriptions.find(static_cast<std::uint32_t>(id.get<std::uint64_t>()))
                  : subscriptions.end();
          if (it == subscriptions.end()) {
            Send(Status(1, fmt::format("unsubscribe: no subscription {}", id.dump())), false);
            continue;
          }
          if (it->second == kState) --server->state_subscribers;
          subscriptions.erase(it);
        }
      } else if (server->o.tuner &&
                 (op == "getParameters" || op == "setParameters" ||
                  op == "subscribeParameterUpdates" || op == "unsubscribeParameterUpdates")) {
        HandleParameters(op, j);
      } else if (op == "advertise" || op == "unadvertise" || op == "getParameters" ||
                 op == "setParameters" || op == "subscribeParameterUpdates" ||
                 op == "unsubscribeParameterUpdates" || op == "subscribeConnectionGraph" ||
                 op == "unsubscribeConnectionGraph" || op == "fetchAsset") {
        server->Count(&ServerStats::unsupported_op);
        Send(Status(2,
                    fmt::format("op \"{}\": not a capability of this server (it offers none)", op)),
             false);
      } else {
        server->Count(&ServerStats::unknown_op);
        Send(Status(2, fmt::format("unknown op \"{}\"", op.substr(0, 64))), false);
      }
    }

    // the parameters' ops (docs/tuning.md): a get answers with every
    // parameter asked (all for none), a set goes through the run's tuner
    // (token, check, log) and is answered with the values in force, a
    // refusal also by a status message naming the parameter and the reason
    void HandleParameters(const std::string& op, const nlohmann::json& j) {
      const std::string names_key = op == "setParameters" ? "parameters" : "parameterNames";
      if (!j.contains(names_key) || !j[names_key].is_array()) {
        server->Count(&ServerStats::bad_json);
        return Send(Status(2, fmt::format("{}: expected \"{}\": [...]", op, names_key)), false);
      }
      const std::vector<rt::ParameterValue> all = server->o.tuner->Get();
      const auto values = [&](const std::vector<rt::ParameterValue>& from,
                              const std::set<std::string>& names) {
        nlohmann::json list = nlohmann::json::array();
        for (const rt::ParameterValue& v : from) {
          if (names.empty() || names.count(v.name)) list.push_back(ParameterJson(v, true));
        }
        return list;
      };
      std::set<std::string> names;
      if (op != "setParameters") {
        for (const auto& n : j[names_key]) {
          if (n.is_string()) names.insert(n.get<std::string>());
        }
      }
      if (op == "getParameters") {
        server->Count(&ServerStats::param_gets);
        nlohmann::json reply = {{"op", "parameterValues"}, {"parameters", values(all, names)}};
        if (j.contains("id")) reply["id"] = j["id"];
        return Send(reply.dump(), false);
      }
      if (op == "subscribeParameterUpdates") {
        if (names.empty()) {
          for (const rt::ParameterValue& v : all) parameter_updates.insert(v.name);
        } else {
          parameter_updates.insert(names.begin(), names.end());
        }
        return;
      }
      if (op == "unsubscribeParameterUpdates") {
        for (const std::string& n : names) parameter_updates.erase(n);
        if (names.empty()) parameter_updates.clear();
        return;
      }
      std::vector<ParameterAssignment> changes;
      for (const auto& p : j["parameters"]) {
        changes.push_back(p.is_object() ? AssignmentOf(p) : ParameterAssignment{});
        names.insert(changes.back().name);
      }
      const rt::Tuner::SetResult r = server->o.tuner->Set(changes, source, token);
      server->Count(r.outcome.accepted ? &ServerStats::param_sets : &ServerStats::param_refused);
      if (!r.outcome.accepted) Send(Status(2, r.outcome.message), false);
      nlohmann::json reply = {{"op", "parameterValues"}, {"parameters", values(r.values, names)}};
      if (j.contains("id")) reply["id"] = j["id"];
      Send(reply.dump(), false);
      if (r.outcome.accepted) server->BroadcastParameters(r.values, names, this);
    }

    void Gone() {
      if (gone) return;
      gone = true;
      for (const auto& [id, ch] : subscriptions) {
        if (ch == kState) --server->state_subscribers;
      }
      subscriptions.clear();
      queue.clear();
      beast::error_code ec;
      beast::get_lowest_layer(ws).socket().close(ec);
      --server->open;
      server->sessions.erase(shared_from_this());
    }
  };

  // ---- HTTP ----
  struct HttpSession : std::enable_shared_from_this<HttpSession> {
    Impl* server;
    beast::tcp_stream stream;
    beast::flat_buffer buffer;
    http::request_parser<http::string_body> parser;
    http::response<http::string_body> response;
    bool counted = true;

    HttpSession(Impl* s, tcp::socket socket) : server(s), stream(std::move(socket)) {
      parser.header_limit(16 * 1024);
      parser.body_limit(16 * 1024);
    }

    void Start() {
      stream.expires_after(std::chrono::seconds(10));
      http::async_read(stream, buffer, parser,
                       [self = shared_from_this()](beast::error_code ec, std::size_t) {
                         if (ec) return self->Done();
                         self->Route();
                       });
    }

    void Reply(http::status status, std::string body, std::string type = "text/plain",
               std::string csp = "") {
      response = {};
      if (!csp.empty()) response.set("Content-Security-Policy", csp);
      response.version(11);
      response.result(status);
      response.set(http::field::server, "cpdip live");
      response.set(http::field::content_type, type);
      response.set(http::field::cache_control, "no-store");
      response.keep_alive(false);
      response.body() = std::move(body);
      response.prepare_payload();
      http::async_write(stream, response,
                        [self = shared_from_this()](beast::error_code, std::size_t) {
                          beast::error_code ignored;
                          self->stream.socket().shutdown(tcp::socket::shutdown_send, ignored);
                          self->Done();
                        });
    }

    void Route() {
      server->Count(&ServerStats::http_requests);
      http::request<http::string_body> req = parser.release();
      const std::string target(req.target());
      const std::string path = target.substr(0, target.find('?'));
      if (websocket::is_upgrade(req)) {
        const std::string offered(req[http::field::sec_websocket_protocol]);
        std::string chosen;
        std::size_t start = 0;
        while (start <= offered.size() && chosen.empty()) {
          std::size_t end = std::min(offered.find(',', start), offered.size());
          std::string p = offered.substr(start, end - start);
          p.erase(0, p.find_first_not_of(' '));
          p.erase(p.find_last_not_of(' ') + 1);
          if (p == "foxglove.websocket.v1" || p == "foxglove.sdk.v1") chosen = p;
          start = end + 1;
        }
        if (chosen.empty()) {
          server->Count(&ServerStats::bad_handshake);
          return Reply(http::status::bad_request,
                       "expected the WebSocket subprotocol foxglove.websocket.v1 or "
                       "foxglove.sdk.v1\n");
        }
        double rate = server->o.stream_rate_hz;
        const std::size_t q = target.find("rate=");
        if (q != std::string::npos) {
          try {
            rate = std::stod(target.substr(q + 5));
          } catch (const std::exception&) {
            rate = server->o.stream_rate_hz;
          }
          if (!std::isfinite(rate) || rate <= 0) rate = server->o.stream_rate_hz;
        }
        server->Count(&ServerStats::websockets);
        counted = false;  // the WebSocket session owns the connection now
        auto ws = std::make_shared<Session>(server, stream.release_socket());
        ws->token = QueryValue(target, "token");
        if (QueryValue(target, "client") == "page") ws->source = TuningSource::kPage;
        server->sessions.insert(ws);
        ws->Start(std::move(req), chosen, rate);
        return;
      }
      if (req.method() == http::verb::get && (path == "/" || path == "/index.html")) {
        // the page may talk to this server and nothing else
        return Reply(http::status::ok, server->o.page, "text/html; charset=utf-8",
                     "default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; "
                     "connect-src 'self' ws://" +
                         server->address);
      }
      if (req.method() == http::verb::get && path == "/stats") {
        return Reply(http::status::ok, server->StatsJson(), "application/json");
      }
      if (path == "/parameters") {
        if (!server->o.tuner) {
          return Reply(http::status::not_found,
                       "this run has no parameters to tune (cpdip run with --live)\n");
        }
        if (req.method() == http::verb::get) {
          server->Count(&ServerStats::param_gets);
          nlohmann::json list = nlohmann::json::array();
          for (const rt::ParameterValue& v : server->o.tuner->Get()) {
            list.push_back(ParameterJson(v, true));
          }
          return Reply(http::status::ok, nlohmann::json{{"parameters", list}}.dump(),
                       "application/json");
        }
        if (req.method() != http::verb::post) {
          return Reply(http::status::method_not_allowed,
                       "GET /parameters, or POST /parameters with X-Cpdip-Token\n");
        }
        const nlohmann::json body = nlohmann::json::parse(req.body(), nullptr, false);
        if (body.is_discarded() || !body.is_object() || !body.contains("parameters") ||
            !body["parameters"].is_array()) {
          server->Count(&ServerStats::bad_json);
          return Reply(http::status::bad_request,
                       "expected {\"parameters\": [{\"name\": ..., \"value\": ...}]}\n");
        }
        std::vector<ParameterAssignment> changes;
        std::set<std::string> names;
        for (const auto& p : body["parameters"]) {
          changes.push_back(p.is_object() ? AssignmentOf(p) : ParameterAssignment{});
          names.insert(changes.back().name);
        }
        // (the live page's panel posts here too, and says so)
        const TuningSource source =
            req["X-Cpdip-Client"] == "page" ? TuningSource::kPage : TuningSource::kCommandLine;
        const rt::Tuner::SetResult r =
            server->o.tuner->Set(changes, source, std::string(req["X-Cpdip-Token"]));
        server->Count(r.outcome.accepted ? &ServerStats::param_sets : &ServerStats::param_refused);
        nlohmann::json list = nlohmann::json::array();
        for (const rt::ParameterValue& v : r.values) {
          if (names.count(v.name)) list.push_back(ParameterJson(v, false));
        }
        nlohmann::json answer = {
            {"accepted", r.outcome.accepted}, {"request", r.request}, {"parameters", list}};
        if (!r.outcome.accepted) {
          answer["reason"] = std::string(ToString(r.outcome.reason));
          answer["parameter"] = r.outcome.name;
          answer["message"] = r.outcome.message;
        } else {
          server->BroadcastParameters(r.values, names, nullptr);
        }
        const bool token_refused = r.outcome.reason == TuningReason::kNoToken ||
                                   r.outcome.reason == TuningReason::kWrongToken ||
                                   r.outcome.reason == TuningReason::kNoControl;
        // (a refused set is a verdict, answered 200 with accepted false; a
        // missing or wrong token is 403)
        return Reply(token_refused ? http::status::forbidden : http::status::ok, answer.dump(),
                     "application/json");
      }
      if (path == "/stop") {
        if (req.method() != http::verb::post) {
          return Reply(http::status::method_not_allowed, "POST /stop with X-Cpdip-Token\n");
        }
        if (!server->o.control) {
          server->Count(&ServerStats::stop_refused);
          return Reply(http::status::forbidden, "this command offers no control (view only)\n");
        }
        if (!rt::SameToken(std::string(req["X-Cpdip-Token"]), server->o.token)) {
          server->Count(&ServerStats::stop_refused);
          return Reply(http::status::forbidden, "a wrong or missing token: view only\n");
        }
        server->Count(&ServerStats::stop_accepted);
        server->stop_requested = true;
        if (server->stop_flag) server->stop_flag->store(true, std::memory_order_relaxed);
        return Reply(http::status::ok, "stopping\n");
      }
      Reply(http::status::not_found, "not found\n");
    }

    void Done() {
      if (!counted) return;
      counted = false;
      --server->open;
    }
  };

  std::string StatsJson() const {
    const ServerStats s = Snapshot();
    return nlohmann::json{{"address", address},
                          {"connections", s.connections},
                          {"refused", s.refused},
                          {"http_requests", s.http_requests},
                          {"websockets", s.websockets},
                          {"bad_handshake", s.bad_handshake},
                          {"messages_sent", s.messages_sent},
                          {"dropped_slow", s.dropped_slow},
                          {"dropped_ring", s.dropped_ring},
                          {"bad_json", s.bad_json},
                          {"unknown_op", s.unknown_op},
                          {"unsupported_op", s.unsupported_op},
                          {"bad_channel", s.bad_channel},
                          {"oversized", s.oversized},
                          {"binary_refused", s.binary_refused},
                          {"stop_accepted", s.stop_accepted},
                          {"stop_refused", s.stop_refused},
                          {"param_gets", s.param_gets},
                          {"param_sets", s.param_sets},
                          {"param_refused", s.param_refused},
                          {"max_clients_seen", s.max_clients_seen}}
        .dump();
  }

  // the values a set changed, to every session subscribed to one of them
  // (the setter has had its answer)
  void BroadcastParameters(const std::vector<rt::ParameterValue>& values,
                           const std::set<std::string>& names, const Session* except) {
    for (const auto& s : std::vector<std::shared_ptr<Session>>(sessions.begin(), sessions.end())) {
      if (s.get() == except) continue;
      nlohmann::json list = nlohmann::json::array();
      for (const rt::ParameterValue& v : values) {
        if (names.count(v.name) && s->parameter_updates.count(v.name)) {
          list.push_back(ParameterJson(v, false));
        }
      }
      if (!list.empty()) {
        s->Send(nlohmann::json{{"op", "parameterValues"}, {"parameters", list}}.dump(), false);
      }
    }
  }

  ServerStats Snapshot() const {
    std::lock_guard<std::mutex> lock(stats_mutex);
    ServerStats s = stats;
    s.dropped_ring = dropped_ring.load();
    return s;
  }

  void Accept() {
    acceptor.async_accept([this](beast::error_code ec, tcp::socket socket) {
      if (ec) {
        if (ec != asio::error::operation_aborted && acceptor.is_open()) Accept();
        return;
      }
      Count(&ServerStats::connections);
      beast::error_code e2;
      const tcp::endpoint peer = socket.remote_endpoint(e2);
      if (e2 || open >= o.max_clients || (bound_loopback && !Loopback(peer.address()))) {
        Count(&ServerStats::refused);
        // over the limit: a short answer, then the connection closed
        static const std::string busy =
            "HTTP/1.1 503 Service Unavailable\r\nContent-Length: 0\r\nConnection: close\r\n\r\n";
        beast::error_code ignored;
        if (!e2 && Loopback(peer.address())) asio::write(socket, asio::buffer(busy), ignored);
        socket.close(ignored);
      } else {
        ++open;
        {
          std::lock_guard<std::mutex> lock(stats_mutex);
          stats.max_clients_seen = std::max<std::uint64_t>(stats.max_clients_seen, open);
        }
        std::make_shared<HttpSession>(this, std::move(socket))->Start();
      }
      Accept();
    });
  }

  // drains the ring, decimates and queues for every session
  void Drain() {
    runlog::Ring::Item item;
    while (ring.Pop(item)) {
      if (item.type != runlog::RecordType::kCycle) continue;
      const runlog::CycleRecord& c = item.cycle;
      const bool changed = c.supervisor != last_supervisor || c.trip != last_trip;
      last_supervisor = c.supervisor;
      last_trip = c.trip;
      std::shared_ptr<const std::string> payload[5];
      const auto message = [&](std::uint32_t sub, std::uint32_t ch) {
        if (!payload[ch]) {
          std::string p;
          switch (ch) {
            case kState:
              p = StatePayload(c);
              break;
            case kMeasurement:
              p = MeasurementPayload(c);
              break;
            case kSupervisor:
              p = SupervisorPayload(c);
              break;
            default:
              p = TimingPayload(c);
              break;
          }
          payload[ch] = std::make_shared<const std::string>(std::move(p));
        }
        const std::uint64_t ts = static_cast<std::uint64_t>(
            std::max<std::int64_t>(0, o.epoch_ns + std::llround(c.t_s * 1e9)));
        std::string frame(13 + payload[ch]->size(), '\0');
        frame[0] = 0x01;
        for (int b = 0; b < 4; ++b) frame[1 + b] = static_cast<char>((sub >> (8 * b)) & 0xFF);
        for (int b = 0; b < 8; ++b) frame[5 + b] = static_cast<char>((ts >> (8 * b)) & 0xFF);
        std::memcpy(frame.data() + 13, payload[ch]->data(), payload[ch]->size());
        return frame;
      };
      for (const auto& s :
           std::vector<std::shared_ptr<Session>>(sessions.begin(), sessions.end())) {
        const bool due = c.cycle % s->every == 0;
        for (const auto& [sub, ch] : s->subscriptions) {
          if (due || (ch == kSupervisor && changed)) s->Send(message(sub, ch), true);
        }
      }
    }
  }

  void Tick() {
    tick.expires_after(std::chrono::milliseconds(10));
    tick.async_wait([this](beast::error_code ec) {
      if (ec) return;
      Drain();
      Tick();
    });
  }
};

Server::Server(ServerOptions options, std::atomic<bool>* stop)
    : impl_(std::make_unique<Impl>(std::move(options), stop)) {
  Impl& m = *impl_;
  tcp::endpoint ep;
  std::memcpy(ep.data(), &m.o.listen.addr, m.o.listen.len);
  ep.resize(m.o.listen.len);
  m.bound_loopback = Loopback(ep.address());
  beast::error_code ec;
  m.acceptor.open(ep.protocol(), ec);
  if (!ec) m.acceptor.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) m.acceptor.bind(ep, ec);
  if (!ec) m.acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) {
    throw InputError(
        fmt::format("--live {}: cannot listen there ({})", m.o.listen.text, ec.message()));
  }
  const tcp::endpoint bound = m.acceptor.local_endpoint();
  m.port = bound.port();
  m.address = bound.address().is_v6() ? fmt::format("[{}]:{}", bound.address().to_string(), m.port)
                                      : fmt::format("{}:{}", bound.address().to_string(), m.port);
  m.Accept();
  m.Tick();
  m.thread = std::thread([&m] { m.io.run(); });
}

Server::~Server() { Close(0.0); }

std::uint16_t Server::port() const { return impl_->port; }
std::string Server::address() const { return impl_->address; }

void Server::Push(const runlog::CycleRecord& cycle) noexcept {
  runlog::Ring::Item item;
  item.type = runlog::RecordType::kCycle;
  item.cycle = cycle;
  if (!impl_->ring.Push(item)) impl_->dropped_ring.fetch_add(1, std::memory_order_relaxed);
}

void Server::PinTo(const std::vector<int>& cpus) {
  if (cpus.empty() || !impl_->thread.joinable()) return;
  cpu_set_t set;
  CPU_ZERO(&set);
  for (int c : cpus) CPU_SET(c, &set);
  pthread_setaffinity_np(impl_->thread.native_handle(), sizeof(set), &set);
  sched_param none{};
  pthread_setschedparam(impl_->thread.native_handle(), SCHED_OTHER, &none);
}

std::size_t Server::state_subscribers() const { return impl_->state_subscribers.load(); }
bool Server::stop_requested() const { return impl_->stop_requested.load(); }

void Server::Close(double flush_s) {
  Impl& m = *impl_;
  if (m.closed) return;
  m.closed = true;
  // the last records out, then until every queue is empty (or flush_s)
  asio::post(m.io, [&m] {
    beast::error_code ignored;
    m.acceptor.close(ignored);
    m.Drain();
  });
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(flush_s);
  while (std::chrono::steady_clock::now() < until) {
    std::promise<bool> empty;
    auto f = empty.get_future();
    asio::post(m.io, [&m, &empty] {
      bool e = true;
      for (const auto& s : m.sessions) e = e && s->queue.empty();
      empty.set_value(e);
    });
    if (f.get()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  asio::post(m.io, [&m] {
    m.tick.cancel();
    for (const auto& s :
         std::vector<std::shared_ptr<Impl::Session>>(m.sessions.begin(), m.sessions.end())) {
      beast::error_code ignored;
      beast::get_lowest_layer(s->ws).socket().shutdown(tcp::socket::shutdown_both, ignored);
    }
  });
  // the sessions' handlers finish with errors on the server's thread; then stop
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  asio::post(m.io, [&m] { m.io.stop(); });
  if (m.thread.joinable()) m.thread.join();
}

ServerStats Server::stats() const { return impl_->Snapshot(); }
std::string Server::stats_json() const { return impl_->StatsJson(); }

}  // namespace cpdip::live
