#pragma once
/// @file
/// The live view of a running loop (docs/live.md): one TCP port that serves
/// a page over HTTP and the Foxglove WebSocket protocol (subprotocols
/// `foxglove.websocket.v1` and `foxglove.sdk.v1`, JSON encoding described by
/// JSON Schema), so that a browser, Foxglove or Lichtblick can watch it.
///
/// The loop hands each period's record to `Push` (noexcept, lock-free: a
/// single-producer single-consumer ring that drops when full); the server's
/// own thread drains the ring every 10 ms, decimates per connection (whole
/// samples: every N-th period), and queues the messages per connection,
/// dropping a slow client's oldest rather than ever blocking. Channels:
///
/// | id | topic | payload |
/// |---|---|---|
/// | 1 | /cpdip/state | {t, x, th1, th2, xd, th1d, th2d, u}: the simulated plant's true state (a
/// network plant's: the estimate), SI and V | | 2 | /cpdip/measurement | {t, x_meas, th1_meas,
/// th2_meas, x_est, th1_est, th2_est, xd_est, th1d_est, th2d_est, fresh, predicted} | | 3 |
/// /cpdip/supervisor | {t, state, trip}: also sent on every change | | 4 | /cpdip/timing | {t,
/// latency_us, compute_us, overrun} |
///
/// A message's timestamp is the sample's own time (ns), from the run's start
/// at `ServerOptions::epoch_ns`. HTTP: `GET /` the page, `GET /stats` the
/// counters as JSON, `POST /stop` with header `X-Cpdip-Token: TOKEN` asks the
/// loop to stop (when the command offers control); with a tuner, the
/// parameters (ServerOptions::tuner).

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "cpdip/runtime/log.hpp"
#include "cpdip/runtime/runner.hpp"
#include "cpdip/runtime/udp.hpp"

namespace cpdip::live {

struct ServerOptions {
  rt::Endpoint listen;             ///< the address to bind (port 0: any free port)
  double sample_rate_hz = 1000.0;  ///< the loop's rate, 1/Ts
  /// a connection's rate unless its URL asks `?rate=HZ` (up to the loop's)
  double stream_rate_hz = 50.0;
  std::string page;                         ///< the page served at `/`
  std::string token;                        ///< what POST /stop must carry
  bool control = false;                     ///< offer POST /stop (a `run`; not a `simulate`)
  std::size_t max_clients = 16;             ///< connections at once, HTTP and WebSocket
  std::size_t max_frame_bytes = 64 * 1024;  ///< a client's largest message
  std::size_t queue_limit = 1024;           ///< queued messages per client before dropping
  std::size_t ring_capacity = 1u << 14;     ///< records between the loop and the server
  std::int64_t epoch_ns = 0;                ///< wall-clock ns since 1970 of the run's t = 0
  std::string name = "cpdip";               ///< serverInfo's name
  /// serverInfo's metadata (strings): the command, the rig's link lengths ...
  std::vector<std::pair<std::string, std::string>> metadata;
  /// A run's tuner (docs/tuning.md; null: no parameters): the Foxglove
  /// capabilities `parameters` and `parametersSubscribe` (a client whose
  /// URL carries `?token=T` may set; the page adds `client=page`), and
  /// `GET /parameters`, `POST /parameters` with X-Cpdip-Token (`cpdip param`).
  std::shared_ptr<rt::Tuner> tuner;
};

/// What the server saw. Refusals and protocol errors are counted, never fatal.
struct ServerStats {
  std::uint64_t connections = 0;  ///< TCP connections accepted
  std::uint64_t refused = 0;      ///< over max_clients, or not loopback on a loopback bind
  std::uint64_t http_requests = 0;
  std::uint64_t websockets = 0;     ///< WebSocket sessions opened
  std::uint64_t bad_handshake = 0;  ///< upgrades without a supported subprotocol
  std::uint64_t messages_sent = 0;
  std::uint64_t dropped_slow = 0;  ///< messages a slow client did not get
  std::uint64_t dropped_ring = 0;  ///< records the ring had no room for
  std::uint64_t bad_json = 0, unknown_op = 0, unsupported_op = 0, bad_channel = 0;
  std::uint64_t oversized = 0, binary_refused = 0;
  std::uint64_t stop_accepted = 0, stop_refused = 0;
  std::uint64_t param_gets = 0, param_sets = 0, param_refused = 0;
  std::uint64_t max_clients_seen = 0;
};

class Server : public rt::CycleTap {
 public:
  /// Binds and starts serving on its own thread. `stop` (may be null) is
  /// set by an accepted POST /stop. InputError when the address cannot be
  /// bound (in use, not this machine's).
  Server(ServerOptions options, std::atomic<bool>* stop);
  ~Server() override;
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  std::uint16_t port() const;
  /// "HOST:PORT" as bound ("[::1]:PORT" for IPv6)
  std::string address() const;

  /// From the loop's thread: never blocks, locks or allocates.
  void Push(const runlog::CycleRecord& cycle) noexcept override;

  /// Moves the server's thread onto `cpus` (off the loop's core), with the
  /// ordinary time-sharing policy; no-op for an empty list.
  void PinTo(const std::vector<int>& cpus);

  /// Connections subscribed to /cpdip/state now.
  std::size_t state_subscribers() const;
  bool stop_requested() const;

  /// Sends what is queued (for up to `flush_s`), closes every connection and
  /// stops the thread (idempotent).
  void Close(double flush_s = 1.0);
  ServerStats stats() const;
  /// stats() as a JSON object, with "address" (what GET /stats answers).
  std::string stats_json() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cpdip::live
