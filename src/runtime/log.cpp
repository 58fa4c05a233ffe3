#include "cpdip/runtime/log.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <pthread.h>
#include <unistd.h>

#include <boost/crc.hpp>
#include <cassert>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <thread>

#include "cpdip/core/error.hpp"
#include "cpdip/loop/supervisor.hpp"
#include "cpdip/loop/tuning.hpp"
#include "cpdip/runtime/realtime.hpp"
#include "wire.hpp"

namespace cpdip::runlog {

std::uint32_t Crc32c(std::span<const std::uint8_t> bytes) noexcept {
  boost::crc_optimal<32, 0x1EDC6F41, 0xFFFFFFFF, 0xFFFFFFFF, true, true> crc;
  crc.process_bytes(bytes.data(), bytes.size());
  return crc.checksum();
}

void AppendRecord(std::vector<std::uint8_t>& out, RecordType type, std::uint64_t seq,
                  std::span<const std::uint8_t> payload) {
  const std::size_t at = out.size();
  out.resize(at + kFrameBytes + payload.size());
  std::uint8_t* p = out.data() + at;
  wire::Put32(p, kMagic);
  wire::Put32(p + 4, static_cast<std::uint32_t>(payload.size()));
  wire::Put16(p + 8, static_cast<std::uint16_t>(type));
  wire::Put16(p + 10, 0);
  wire::Put64(p + 12, seq);
  if (!payload.empty()) std::memcpy(p + 20, payload.data(), payload.size());
  const std::size_t body = 16 + payload.size();  // bytes 4 .. 20+n
  wire::Put32(p + 20 + payload.size(), Crc32c({p + 4, body}));
}

void EncodePayload(const CycleRecord& c, std::uint8_t* p) noexcept {
  wire::Put64(p, c.cycle);
  wire::PutF64(p + 8, c.t_s);
  std::uint8_t* q = p + 16;
  for (double v : c.measured) q = (wire::PutF64(q, v), q + 8);
  for (double v : c.estimate) q = (wire::PutF64(q, v), q + 8);
  wire::PutF64(q, c.u_controller_v);
  wire::PutF64(q + 8, c.u_v);
  q += 16;
  for (double v : c.true_state) q = (wire::PutF64(q, v), q + 8);
  wire::PutF32(q, c.latency_us);
  wire::PutF32(q + 4, c.compute_us);
  wire::Put32(q + 8, c.measurement_sequence);
  q[12] = c.supervisor;
  q[13] = c.trip;
  q[14] = c.flags;
}

void EncodePayload(const EventRecord& e, std::uint8_t* p) noexcept {
  wire::Put64(p, e.cycle);
  wire::PutF64(p + 8, e.t_s);
  wire::Put16(p + 16, static_cast<std::uint16_t>(e.kind));
  wire::Put16(p + 18, e.reason);
  wire::PutF64(p + 20, e.value);
  wire::PutF64(p + 28, e.limit);
}

void EncodePayload(const ParamRecord& e, std::uint8_t* p) noexcept {
  wire::Put64(p, e.cycle);
  wire::PutF64(p + 8, e.t_s);
  wire::Put32(p + 16, e.request);
  wire::Put16(p + 20, e.parameter);
  p[22] = e.source;
  p[23] = e.verdict;
  wire::Put16(p + 24, e.reason);
  p[26] = e.count;
  wire::PutF64(p + 27, e.value);
  wire::PutF64(p + 35, e.limit);
  for (int i = 0; i < 6; ++i) wire::PutF64(p + 43 + 8 * i, e.old_value[i]);
  for (int i = 0; i < 6; ++i) wire::PutF64(p + 91 + 8 * i, e.new_value[i]);
}

namespace {

ParamRecord DecodeParam(const std::uint8_t* p) noexcept {
  ParamRecord e;
  e.cycle = wire::Get64(p);
  e.t_s = wire::GetF64(p + 8);
  e.request = wire::Get32(p + 16);
  e.parameter = wire::Get16(p + 20);
  e.source = p[22];
  e.verdict = p[23];
  e.reason = wire::Get16(p + 24);
  e.count = std::min<std::uint8_t>(p[26], 6);
  e.value = wire::GetF64(p + 27);
  e.limit = wire::GetF64(p + 35);
  for (int i = 0; i < 6; ++i) e.old_value[i] = wire::GetF64(p + 43 + 8 * i);
  for (int i = 0; i < 6; ++i) e.new_value[i] = wire::GetF64(p + 91 + 8 * i);
  return e;
}

CycleRecord DecodeCycle(const std::uint8_t* p) noexcept {
  CycleRecord c;
  c.cycle = wire::Get64(p);
  c.t_s = wire::GetF64(p + 8);
  const std::uint8_t* q = p + 16;
  for (double& v : c.measured) q = (v = wire::GetF64(q), q + 8);
  for (double& v : c.estimate) q = (v = wire::GetF64(q), q + 8);
  c.u_controller_v = wire::GetF64(q);
  c.u_v = wire::GetF64(q + 8);
  q += 16;
  for (double& v : c.true_state) q = (v = wire::GetF64(q), q + 8);
  c.latency_us = wire::GetF32(q);
  c.compute_us = wire::GetF32(q + 4);
  c.measurement_sequence = wire::Get32(q + 8);
  c.supervisor = q[12];
  c.trip = q[13];
  c.flags = q[14];
  return c;
}

EventRecord DecodeEvent(const std::uint8_t* p) noexcept {
  EventRecord e;
  e.cycle = wire::Get64(p);
  e.t_s = wire::GetF64(p + 8);
  e.kind = static_cast<EventKind>(wire::Get16(p + 16));
  e.reason = wire::Get16(p + 18);
  e.value = wire::GetF64(p + 20);
  e.limit = wire::GetF64(p + 28);
  return e;
}

double SecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

// ---------------------------------------------------------------- the ring

Ring::Ring(std::size_t capacity_pow2) : slots_(capacity_pow2), mask_(capacity_pow2 - 1) {
  if (capacity_pow2 < 2 || (capacity_pow2 & mask_) != 0) {
    throw InputError(
        fmt::format("log ring: capacity {}: expected a power of two >= 2", capacity_pow2));
  }
  // touch every page now, so that the real-time thread never faults one in
  std::memset(static_cast<void*>(slots_.data()), 0, slots_.size() * sizeof(Item));
}

bool Ring::Push(const Item& item) noexcept {
  const std::size_t head = head_.load(std::memory_order_relaxed);
  if (head - tail_.load(std::memory_order_acquire) >= slots_.size()) return false;
  slots_[head & mask_] = item;
  head_.store(head + 1, std::memory_order_release);
  return true;
}

bool Ring::Pop(Item& item) noexcept {
  const std::size_t tail = tail_.load(std::memory_order_relaxed);
  if (tail == head_.load(std::memory_order_acquire)) return false;
  item = slots_[tail & mask_];
  tail_.store(tail + 1, std::memory_order_release);
  return true;
}

// ---------------------------------------------------------------- the writer

Writer::Writer(const std::filesystem::path& path, const std::string& header_json,
               std::vector<int> cpus, std::size_t ring_capacity, double sync_period_s)
    : path_(path), cpus_(std::move(cpus)), ring_(ring_capacity), sync_period_s_(sync_period_s) {
  if (header_json.size() > kMaxPayload) throw InputError("log: the header is too large");
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    throw InputError(
        fmt::format("--log {}: cannot create: {}", path.string(), std::strerror(errno)));
  }
  buffer_.reserve(1u << 20);
  AppendRecord(buffer_, RecordType::kHeader, 0,
               {reinterpret_cast<const std::uint8_t*>(header_json.data()), header_json.size()});
  stats_.records = 1;
  Write();
  Sync();
  if (stats_.write_errors > 0) {
    const std::string why = std::strerror(errno);
    ::close(fd_);
    fd_ = -1;
    throw InputError(fmt::format("--log {}: cannot write: {}", path.string(), why));
  }
  // an ordinary thread whatever the starting thread's policy and core
  const int e = rt::StartOrdinaryThread(
      thread_, cpus_,
      [](void* self) -> void* {
        static_cast<Writer*>(self)->Run();
        return nullptr;
      },
      this);
  if (e != 0) {
    ::close(fd_);
    fd_ = -1;
    throw InputError(
        fmt::format("--log {}: cannot start the writer: {}", path.string(), std::strerror(e)));
  }
  running_ = true;
}

Writer::~Writer() {
  try {
    Close();
  } catch (...) {
    // a destructor must not throw; Close reports its errors in stats()
  }
}

void Writer::Push(const CycleRecord& c) noexcept {
  Ring::Item item;
  item.type = RecordType::kCycle;
  item.cycle = c;
  if (!ring_.Push(item)) dropped_.fetch_add(1, std::memory_order_relaxed);
}

void Writer::Push(const EventRecord& e) noexcept {
  Ring::Item item;
  item.type = RecordType::kEvent;
  item.event = e;
  if (!ring_.Push(item)) dropped_.fetch_add(1, std::memory_order_relaxed);
}

void Writer::PushParam(Ring& ring, const ParamRecord& e) noexcept {
  Ring::Item item;
  item.type = RecordType::kParam;
  item.param = e;
  if (!ring.Push(item)) dropped_.fetch_add(1, std::memory_order_relaxed);
}

void Writer::Push(const ParamRecord& e) noexcept { PushParam(ring_, e); }

void Writer::PushFromHelper(const ParamRecord& e) noexcept { PushParam(helper_ring_, e); }

void Writer::Drain() {
  Ring::Item item;
  static_assert(kParamPayload <= kCyclePayload && kEventPayload <= kCyclePayload);
  std::uint8_t payload[kCyclePayload];
  // the tuner's records first: a proposal's is written before the loop's
  // record of it taking effect, which comes a period or more later
  while (helper_ring_.Pop(item)) {
    if (buffer_.size() > kMaxBuffered) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    EncodePayload(item.param, payload);
    AppendRecord(buffer_, RecordType::kParam, seq_++, {payload, kParamPayload});
    ++stats_.records;
  }
  std::uint64_t last_cycle = 0;
  double last_t = 0.0;
  while (ring_.Pop(item)) {
    if (buffer_.size() > kMaxBuffered) {
      // the file has refused our writes for long: what cannot be kept is dropped
      dropped_.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    if (item.type == RecordType::kCycle) {
      EncodePayload(item.cycle, payload);
      AppendRecord(buffer_, RecordType::kCycle, seq_++, {payload, kCyclePayload});
      last_cycle = item.cycle.cycle;
      last_t = item.cycle.t_s;
    } else if (item.type == RecordType::kParam) {
      EncodePayload(item.param, payload);
      AppendRecord(buffer_, RecordType::kParam, seq_++, {payload, kParamPayload});
    } else {
      EncodePayload(item.event, payload);
      AppendRecord(buffer_, RecordType::kEvent, seq_++, {payload, kEventPayload});
    }
    ++stats_.records;
  }
  // records the ring refused: one event saying how many
  const std::uint64_t dropped = dropped_.load(std::memory_order_relaxed);
  if (dropped > dropped_logged_ && buffer_.size() <= kMaxBuffered) {
    EventRecord e;
    e.cycle = last_cycle;
    e.t_s = last_t;
    e.kind = EventKind::kDropout;
    e.value = static_cast<double>(dropped - dropped_logged_);
    EncodePayload(e, payload);
    AppendRecord(buffer_, RecordType::kEvent, seq_++, {payload, kEventPayload});
    ++stats_.records;
    dropped_logged_ = dropped;
  }
}

// writes what is buffered; a short or failed write keeps the rest for the
// next try, so the file only ever grows by whole bytes in order (a failure
// leaves at worst a torn tail, never a hole)
void Writer::Write() {
  std::size_t done = 0;
  while (done < buffer_.size()) {
    const ssize_t n = ::write(fd_, buffer_.data() + done, buffer_.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      ++stats_.write_errors;
      break;
    }
    done += static_cast<std::size_t>(n);
  }
  stats_.bytes += done;
  buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(done));
}

void Writer::Sync() {
  if (::fdatasync(fd_) != 0) {
    ++stats_.write_errors;
  } else {
    ++stats_.syncs;
  }
}

void Writer::Run() {
  // every 5 ms the ring goes to the file (the page cache survives the
  // process: a SIGKILL loses only the ring); every sync period to the disk
  auto last_sync = std::chrono::steady_clock::now();
  while (!stop_.load(std::memory_order_acquire)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    Drain();
    Write();
    if (SecondsSince(last_sync) >= sync_period_s_) {
      Sync();
      stats_.max_sync_gap_s = std::max(stats_.max_sync_gap_s, SecondsSince(last_sync));
      last_sync = std::chrono::steady_clock::now();
    }
  }
}

void Writer::Close() {
  if (closed_) return;
  closed_ = true;
  stop_.store(true, std::memory_order_release);
  if (running_) pthread_join(thread_, nullptr);
  running_ = false;
  Drain();
  Write();
  Sync();
  if (fd_ >= 0 && ::close(fd_) != 0) ++stats_.write_errors;
  fd_ = -1;
}

Writer::Stats Writer::stats() const {
  assert(closed_ && "Writer::stats() is final only after Close()");
  Stats s = stats_;
  s.dropped = dropped_.load(std::memory_order_relaxed);
  return s;
}

// ---------------------------------------------------------------- the reader

Scan ScanBytes(std::span<const std::uint8_t> b) {
  Scan s;
  s.file_bytes = b.size();
  std::size_t at = 0;
  std::optional<std::uint64_t> last_seq;
  std::optional<std::uint64_t> last_cycle;
  const auto damaged = [&](std::string what, bool torn) {
    s.first_damaged_byte = at;
    s.damage = std::move(what);
    s.torn_tail = torn;
  };
  while (at < b.size()) {
    const std::size_t left = b.size() - at;
    const std::uint8_t* p = b.data() + at;
    if (left < 8) {
      // too short even for magic and length: a write cut short, if what is
      // there is the start of a frame
      const bool frame = left < 4 || wire::Get32(p) == kMagic;
      damaged(fmt::format("{} bytes, less than a record's frame", left), frame);
      break;
    }
    if (wire::Get32(p) != kMagic) {
      damaged("no record magic", false);
      break;
    }
    const std::uint32_t n = wire::Get32(p + 4);
    if (n > kMaxPayload) {
      damaged(fmt::format("payload length {} over the {} limit", n, kMaxPayload), false);
      break;
    }
    if (left < kFrameBytes + n) {
      damaged(fmt::format("the file ends {} bytes into a {}-byte record", left, kFrameBytes + n),
              true);
      break;
    }
    if (wire::Get32(p + 20 + n) != Crc32c({p + 4, 16u + n})) {
      damaged("CRC-32C mismatch", false);
      break;
    }
    const auto type = static_cast<RecordType>(wire::Get16(p + 8));
    const std::uint64_t seq = wire::Get64(p + 12);
    const std::uint8_t* payload = p + 20;
    if (type == RecordType::kHeader && at == 0) {
      s.header_json.assign(reinterpret_cast<const char*>(payload), n);
    } else if (type == RecordType::kCycle && n == kCyclePayload) {
      const CycleRecord c = DecodeCycle(payload);
      if (last_cycle && c.cycle > *last_cycle + 1) s.skipped_cycles += c.cycle - *last_cycle - 1;
      last_cycle = c.cycle;
      s.cycles.push_back(c);
    } else if (type == RecordType::kEvent && n == kEventPayload) {
      s.events.push_back(DecodeEvent(payload));
    } else if (type == RecordType::kParam && n == kParamPayload) {
      s.params.push_back(DecodeParam(payload));
    } else {
      damaged(fmt::format("record type {} with a {}-byte payload", static_cast<int>(type), n),
              false);
      break;
    }
    if (last_seq && seq != *last_seq + 1) {
      s.sequence_gaps.emplace_back(*last_seq, seq > *last_seq ? seq - *last_seq - 1 : 0);
    }
    last_seq = seq;
    ++s.records;
    at += kFrameBytes + n;
    s.valid_bytes = at;
  }
  return s;
}

namespace {
// the bytes of a file that starts like a log; InputError otherwise
std::vector<std::uint8_t> ReadLog(const std::filesystem::path& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(fmt::format("{}: cannot read", path.string()));
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(f)),
                                  std::istreambuf_iterator<char>());
  if (f.bad()) throw InputError(fmt::format("{}: cannot read", path.string()));
  if (bytes.size() < 4 || wire::Get32(bytes.data()) != kMagic) {
    throw InputError(
        fmt::format("{}: not a cpdip log (no \"CPLG\" record at byte 0)", path.string()));
  }
  return bytes;
}
}  // namespace

Scan ScanFile(const std::filesystem::path& path) { return ScanBytes(ReadLog(path)); }

Scan Recover(const std::filesystem::path& in, const std::filesystem::path& out) {
  const std::vector<std::uint8_t> bytes = ReadLog(in);
  Scan s = ScanBytes(bytes);
  std::ofstream f(out, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(s.valid_bytes));
  f.close();
  if (!f) throw InputError(fmt::format("--out {}: cannot write", out.string()));
  return s;
}

std::string_view CsvHeader() {
  return "t,x,th1,th2,xd,th1d,th2d,u,x_meas,th1_meas,th2_meas,x_est,th1_est,th2_est,xd_est,"
         "th1d_est,th2d_est,cycle,u_controller,latency_us,compute_us,supervisor,trip,fresh,"
         "predicted,saturated,overrun,measurement_sequence";
}

std::string FormatCsv(const Scan& scan) {
  std::string out(CsvHeader());
  out += '\n';
  auto it = std::back_inserter(out);
  // a number, or an empty cell where there is none (never "nan" in a CSV)
  const auto cell = [&](double v, bool present = true) {
    if (present && std::isfinite(v)) {
      fmt::format_to(it, ",{:.17g}", v);
    } else {
      out += ',';
    }
  };
  for (const CycleRecord& c : scan.cycles) {
    fmt::format_to(it, "{:.6f}", c.t_s);
    for (double v : c.true_state) cell(v, (c.flags & kCycleTrueState) != 0);
    cell(c.u_v);
    for (double v : c.measured) cell(v);
    for (double v : c.estimate) cell(v);
    fmt::format_to(it, ",{}", c.cycle);
    cell(c.u_controller_v);
    fmt::format_to(it, ",{:.3f},{:.3f},{},{},{},{},{},{},{}\n", c.latency_us, c.compute_us,
                   ToString(static_cast<SupervisorState>(c.supervisor)),
                   ToString(static_cast<TripReason>(c.trip)), (c.flags & kCycleFresh) ? 1 : 0,
                   (c.flags & kCyclePredicted) ? 1 : 0, (c.flags & kCycleSaturated) ? 1 : 0,
                   (c.flags & kCycleOverrun) ? 1 : 0, c.measurement_sequence);
  }
  return out;
}

CycleTable Tabulate(const Scan& scan) {
  const std::size_t n = scan.cycles.size();
  bool all_true = n > 0;
  for (const auto& c : scan.cycles) all_true = all_true && (c.flags & kCycleTrueState) != 0;
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;
  const auto column = [&](std::string name, auto get) {
    std::vector<double> v(n);
    for (std::size_t i = 0; i < n; ++i) v[i] = get(scan.cycles[i]);
    names.push_back(std::move(name));
    columns.push_back(std::move(v));
  };
  using C = CycleRecord;
  column("t", [](const C& c) { return c.t_s; });
  if (all_true) {
    const std::array<const char*, 6> state = {"x", "th1", "th2", "xd", "th1d", "th2d"};
    for (int i = 0; i < 6; ++i) column(state[i], [i](const C& c) { return c.true_state[i]; });
  }
  column("u", [](const C& c) { return c.u_v; });
  const std::array<const char*, 3> meas = {"x_meas", "th1_meas", "th2_meas"};
  for (int i = 0; i < 3; ++i) column(meas[i], [i](const C& c) { return c.measured[i]; });
  const std::array<const char*, 6> est = {"x_est",  "th1_est",  "th2_est",
                                          "xd_est", "th1d_est", "th2d_est"};
  for (int i = 0; i < 6; ++i) column(est[i], [i](const C& c) { return c.estimate[i]; });
  column("cycle", [](const C& c) { return static_cast<double>(c.cycle); });
  column("u_controller", [](const C& c) { return c.u_controller_v; });
  column("latency_us", [](const C& c) { return static_cast<double>(c.latency_us); });
  column("compute_us", [](const C& c) { return static_cast<double>(c.compute_us); });
  column("fresh", [](const C& c) { return (c.flags & kCycleFresh) ? 1.0 : 0.0; });
  column("predicted", [](const C& c) { return (c.flags & kCyclePredicted) ? 1.0 : 0.0; });
  column("saturated", [](const C& c) { return (c.flags & kCycleSaturated) ? 1.0 : 0.0; });
  column("overrun", [](const C& c) { return (c.flags & kCycleOverrun) ? 1.0 : 0.0; });
  column("measurement_sequence",
         [](const C& c) { return static_cast<double>(c.measurement_sequence); });
  std::vector<std::string> supervisor(n), trip(n);
  for (std::size_t i = 0; i < n; ++i) {
    supervisor[i] = std::string(ToString(static_cast<SupervisorState>(scan.cycles[i].supervisor)));
    trip[i] = std::string(ToString(static_cast<TripReason>(scan.cycles[i].trip)));
  }
  CycleTable table;
  table.names = std::move(names);
  table.columns = std::move(columns);
  table.supervisor = std::move(supervisor);
  table.trip = std::move(trip);
  table.true_state = all_true;
  return table;
}

}  // namespace cpdip::runlog

namespace cpdip::runlog {
namespace {

std::string_view EventName(EventKind k) {
  switch (k) {
    case EventKind::kArm:
      return "arm";
    case EventKind::kTrip:
      return "trip";
    case EventKind::kOverrun:
      return "overrun";
    case EventKind::kDropout:
      return "dropout";
    case EventKind::kStop:
      return "stop";
    case EventKind::kSilence:
      return "silence";
    case EventKind::kReplan:
      return "replan";
  }
  return "unknown";
}

std::string EventDetail(const EventRecord& e) {
  switch (e.kind) {
    case EventKind::kTrip:
      return std::string(ToString(static_cast<TripReason>(e.reason)));
    case EventKind::kStop:
      return e.reason == 0 ? "duration" : e.reason == 1 ? "signal" : "trip";
    default:
      return "";
  }
}

std::string ParamName(std::uint16_t index) {
  const auto all = TunableParameters();
  return index < all.size() ? std::string(all[index].name) : "(unknown name)";
}

// the rows of both kinds, in the log's order of periods (a proposal before
// what the loop did in the same period)
template <class F>
void EachRow(const Scan& scan, F row) {
  std::size_t i = 0, j = 0;
  while (i < scan.events.size() || j < scan.params.size()) {
    const bool event = j == scan.params.size() ||
                       (i < scan.events.size() && scan.events[i].cycle < scan.params[j].cycle);
    if (event) {
      row(&scan.events[i++], nullptr);
    } else {
      row(nullptr, &scan.params[j++]);
    }
  }
}

}  // namespace

std::string_view EventsCsvHeader() {
  return "t,cycle,kind,detail,parameter,source,verdict,reason,request,value,limit,old_1,old_2,"
         "old_3,old_4,old_5,old_6,new_1,new_2,new_3,new_4,new_5,new_6";
}

EventTable TabulateEvents(const Scan& scan) {
  EventTable t;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EachRow(scan, [&](const EventRecord* e, const ParamRecord* p) {
    std::array<double, 6> none;
    none.fill(nan);
    if (e != nullptr) {
      t.t.push_back(e->t_s);
      t.cycle.push_back(static_cast<double>(e->cycle));
      t.kind.emplace_back(EventName(e->kind));
      t.detail.push_back(EventDetail(*e));
      t.parameter.emplace_back();
      t.source.emplace_back();
      t.verdict.emplace_back();
      t.reason.emplace_back();
      t.request.push_back(nan);
      t.value.push_back(e->value);
      t.limit.push_back(e->limit);
      t.old_value.push_back(none);
      t.new_value.push_back(none);
      return;
    }
    t.t.push_back(p->t_s);
    t.cycle.push_back(static_cast<double>(p->cycle));
    t.kind.emplace_back("param");
    t.parameter.push_back(ParamName(p->parameter));
    t.detail.push_back(t.parameter.back());
    t.source.emplace_back(ToString(static_cast<TuningSource>(p->source)));
    t.verdict.emplace_back(ToString(static_cast<TuningVerdict>(p->verdict)));
    t.reason.emplace_back(ToString(static_cast<TuningReason>(p->reason)));
    t.request.push_back(static_cast<double>(p->request));
    t.value.push_back(p->value);
    t.limit.push_back(p->limit);
    std::array<double, 6> o = none, n = none;
    for (int i = 0; i < p->count; ++i) {
      o[static_cast<std::size_t>(i)] = p->old_value[i];
      n[static_cast<std::size_t>(i)] = p->new_value[i];
    }
    t.old_value.push_back(o);
    t.new_value.push_back(n);
  });
  return t;
}

std::string FormatEventsCsv(const Scan& scan) {
  const EventTable t = TabulateEvents(scan);
  std::string out(EventsCsvHeader());
  out += '\n';
  auto it = std::back_inserter(out);
  const auto cell = [&](double v) {
    if (std::isfinite(v)) {
      fmt::format_to(it, ",{:.17g}", v);
    } else {
      out += ',';
    }
  };
  for (std::size_t r = 0; r < t.t.size(); ++r) {
    fmt::format_to(it, "{:.6f},{}", t.t[r], static_cast<std::uint64_t>(t.cycle[r]));
    fmt::format_to(it, ",{},{},{},{},{},{}", t.kind[r], t.detail[r], t.parameter[r], t.source[r],
                   t.verdict[r], t.kind[r] == "param" ? t.reason[r] : "");
    cell(t.request[r]);
    cell(t.value[r]);
    cell(t.limit[r]);
    for (double v : t.old_value[r]) cell(v);
    for (double v : t.new_value[r]) cell(v);
    out += '\n';
  }
  return out;
}

}  // namespace cpdip::runlog
