#pragma once
// `--live [HOST:PORT]` of `cpdip simulate` and `cpdip run`: the options, the
// live server started with the page and the rig's geometry, its counters.

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <atomic>
#include <functional>
#include <memory>
#include <string>

#include "cpdip/live/server.hpp"
#include "cpdip/model/rig.hpp"

namespace cpdip::cli {

struct LiveRequest {
  std::string address = "127.0.0.1:8765";
  double rate_hz = 50.0;  ///< a connection's default rate
  double wait_s = 0.0;    ///< wait this long for a viewer of /cpdip/state before starting
  bool on(const CLI::App& app) const { return app.count("--live") > 0; }
};

/// Adds --live [HOST:PORT], --live-rate HZ and --live-wait S to `cmd`.
void AddLiveOptions(CLI::App* cmd, LiveRequest& request);

/// Starts the server (InputError for a bad address or option), prints on
/// stderr where it serves and the control token, and waits up to wait_s for
/// a subscriber of /cpdip/state. `swingup`: the run starts hanging (the
/// page draws room below the rail).
/// `tuner` (optional): makes the run's tuner for the token the server
/// prints; the server then offers its parameters (docs/tuning.md).
std::unique_ptr<live::Server> StartLive(
    const LiveRequest& request, const std::string& command, const Rig& rig, double rail_limit_m,
    double period_s, bool control, std::atomic<bool>* stop, bool swingup = false,
    const std::function<std::shared_ptr<rt::Tuner>(const std::string&)>& tuner = {});

/// The server's counters for a command's JSON.
nlohmann::json LiveJson(const live::Server& server);

}  // namespace cpdip::cli
