#include "live_view.hpp"

#include <fmt/format.h>

#include <chrono>
#include <iostream>
#include <random>
#include <thread>

#include "cpdip/core/error.hpp"
#include "cpdip/docs/report.hpp"

namespace cpdip::cli {
namespace {

std::string Token() {
  std::random_device rd;  // the kernel's generator (getrandom)
  std::string t;
  for (int i = 0; i < 4; ++i) t += fmt::format("{:08x}", rd());
  return t;
}

std::string LivePage() {
  std::string html(docs::ReportAsset("live_html"));
  html = docs::ReplaceOnce(html, "/*{{UPLOT_CSS}}*/", docs::ReportAsset("uplot_css"));
  html = docs::ReplaceOnce(html, "/*{{LIVE_CSS}}*/", docs::ReportAsset("live_css"));
  html = docs::ReplaceOnce(html, "/*{{UPLOT_JS}}*/", docs::ReportAsset("uplot_js"));
  return docs::ReplaceOnce(html, "/*{{LIVE_JS}}*/", docs::ReportAsset("live_js"));
}

}  // namespace

void AddLiveOptions(CLI::App* cmd, LiveRequest& r) {
  cmd->add_option("--live", r.address,
                  "serve a live view at HOST:PORT (default 127.0.0.1:8765; port 0: any free one): "
                  "a page at http://HOST:PORT/ and the Foxglove WebSocket protocol")
      ->expected(0, 1)
      ->default_str("127.0.0.1:8765");
  cmd->add_option("--live-rate", r.rate_hz,
                  "messages per second per channel to a viewer (default 50; a viewer's URL may "
                  "ask ?rate=HZ, up to the loop's 1000)");
  cmd->add_option("--live-wait", r.wait_s,
                  "wait up to S seconds for a viewer of /cpdip/state before starting (default 0)");
}

std::unique_ptr<live::Server> StartLive(
    const LiveRequest& q, const std::string& command, const Rig& rig, double rail_limit_m,
    double period_s, bool control, std::atomic<bool>* stop, bool swingup,
    const std::function<std::shared_ptr<rt::Tuner>(const std::string&)>& tuner) {
  if (!(q.rate_hz > 0.0) || q.rate_hz > 1.0 / period_s + 1e-9) {
    throw InputError(
        fmt::format("--live-rate {}: expected more than 0 and at most the loop's {} Hz", q.rate_hz,
                    1.0 / period_s));
  }
  if (!(q.wait_s >= 0.0) || q.wait_s > 3600.0) {
    throw InputError(fmt::format("--live-wait {}: expected 0 to 3600 s", q.wait_s));
  }
  live::ServerOptions o;
  o.listen = rt::ParseEndpoint(q.address.empty() ? "127.0.0.1:8765" : q.address, "--live");
  o.sample_rate_hz = 1.0 / period_s;
  o.stream_rate_hz = q.rate_hz;
  o.page = LivePage();
  o.control = control;
  o.token = Token();
  if (tuner) o.tuner = tuner(o.token);
  o.epoch_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                   std::chrono::system_clock::now().time_since_epoch())
                   .count();
  o.metadata = {{"command", command},
                {"link1_length_m", fmt::format("{}", rig.link1.length_m)},
                {"link2_length_m", fmt::format("{}", rig.link2.length_m)},
                {"rail_limit_m", fmt::format("{}", rail_limit_m)},
                {"swingup", swingup ? "true" : "false"},
                {"tunable", o.tuner && o.tuner->model().tunable() ? "true" : "false"},
                {"note", control ? "Stopping and tuning need the token the command printed "
                                   "(ws://HOST:PORT/?token=T)."
                                 : "A simulation: view only."}};
  auto server = std::make_unique<live::Server>(o, stop);
  std::cerr << fmt::format("live: http://{0}/ (Foxglove: ws://{0}){1}\n", server->address(),
                           control ? fmt::format(" token {}", o.token) : std::string());
  std::cerr.flush();
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(q.wait_s);
  while (server->state_subscribers() == 0 && std::chrono::steady_clock::now() < until &&
         !(stop != nullptr && stop->load())) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return server;
}

nlohmann::json LiveJson(const live::Server& server) {
  return nlohmann::json::parse(server.stats_json());
}

}  // namespace cpdip::cli
