#pragma once
/// @file
/// The runtime's crash-safe log: append-only framed records, written off the
/// real-time thread from a lock-free ring, flushed with fdatasync at least
/// every 100 ms (docs/realtime.md#the-log). Each record, little-endian:
///
///    0 u32 magic "CPLG"
///    4 u32 payload length n (at most kMaxPayload)
///    8 u16 type: 1 header (JSON text), 2 cycle, 3 event, 4 parameter change
///   10 u16 0
///   12 u64 record sequence number, 0 for the header, then +1 per record
///   20 n   payload
///   20+n u32 CRC-32C (Castagnoli) of bytes 4 .. 20+n
///
/// A reader takes every whole record whose CRC holds, up to the first that
/// fails: a torn tail (the file ends inside a record, as after a crash during
/// a write) or damage. Nothing before that byte depends on anything after it.

#include <pthread.h>
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace cpdip::runlog {

inline constexpr std::uint32_t kMagic = 0x474C5043;  // "CPLG" as bytes in the file
inline constexpr std::size_t kFrameBytes = 24;       // magic, length, type, 0, seq, CRC
inline constexpr std::uint32_t kMaxPayload = 1u << 20;

enum class RecordType : std::uint16_t { kHeader = 1, kCycle = 2, kEvent = 3, kParam = 4 };

/// Flags of a cycle record.
enum CycleFlags : std::uint8_t {
  kCycleFresh = 1u << 0,      ///< a new measurement arrived this period
  kCyclePredicted = 1u << 1,  ///< the plant was silent: the controller ran on its prediction
  kCycleSaturated = 1u << 2,  ///< the command was at a limit
  kCycleOverrun = 1u << 3,    ///< the period ended after the next deadline
  kCycleTrueState = 1u << 4,  ///< `true_state` holds the simulated plant's state
};

/// One period of the loop (kCyclePayload = 167 bytes). SI units: m, rad, V, s.
struct CycleRecord {
  std::uint64_t cycle = 0;                 ///< the period's index from the start of the run
  double t_s = 0.0;                        ///< its deadline, from the start
  double measured[3] = {};                 ///< x, th1, th2 as the controller read them
  double estimate[6] = {};                 ///< [x, th1, th2, xd, th1d, th2d] hat
  double u_controller_v = 0.0;             ///< the controller's command
  double u_v = 0.0;                        ///< what was written (0 V unless running)
  double true_state[6] = {};               ///< the simulated plant's state, when kCycleTrueState
  float latency_us = 0.0f;                 ///< wake-up minus deadline
  float compute_us = 0.0f;                 ///< read, controller, supervisor, write
  std::uint32_t measurement_sequence = 0;  ///< the network plant's sequence number
  std::uint8_t supervisor = 0;             ///< SupervisorState
  std::uint8_t trip = 0;                   ///< TripReason (0: none)
  std::uint8_t flags = 0;                  ///< CycleFlags
};
inline constexpr std::uint32_t kCyclePayload = 8 + 8 + 24 + 48 + 8 + 8 + 48 + 4 + 4 + 4 + 3;

enum class EventKind : std::uint16_t {
  kArm = 1,      ///< the supervisor was armed
  kTrip = 2,     ///< it tripped (reason, value, limit)
  kOverrun = 3,  ///< a period ended late (value: periods skipped)
  kDropout = 4,  ///< the ring was full (value: records lost); or the plant fell silent
  kStop = 5,     ///< the run ended (reason: 0 duration, 1 signal, 2 trip)
  kSilence = 6,  ///< the plant fell silent (value: periods) or spoke again (value 0)
  /// a replanned schedule's period came (reason: PlannerThread::Outcome,
  /// 1 switched, 2 refused, 3 late, 4 no plan; value: that controller period)
  kReplan = 7,
};

struct EventRecord {
  std::uint64_t cycle = 0;
  double t_s = 0.0;
  EventKind kind = EventKind::kArm;
  std::uint16_t reason = 0;  ///< a TripReason for kTrip; see EventKind otherwise
  double value = 0.0;
  double limit = 0.0;
};
inline constexpr std::uint32_t kEventPayload = 8 + 8 + 2 + 2 + 8 + 8;

/// A running loop's parameter change (loop/tuning.hpp, docs/tuning.md):
/// proposed (accepted or refused, written by the tuner as it decides),
/// applied (by the loop, in the period it took effect) or reverted (by the
/// loop, at the trip that undid it). kParamPayload = 139 bytes.
struct ParamRecord {
  std::uint64_t cycle = 0;          ///< the loop's period then (proposals: the last it ran)
  double t_s = 0.0;                 ///< that period's time from the start
  std::uint32_t request = 0;        ///< the proposal's number (a set of several shares it)
  std::uint16_t parameter = 0;      ///< its index in TunableParameters(); 0xFFFF: unknown name
  std::uint8_t source = 0;          ///< TuningSource
  std::uint8_t verdict = 0;         ///< TuningVerdict
  std::uint16_t reason = 0;         ///< TuningReason
  std::uint8_t count = 0;           ///< the numbers in old and new (at most 6)
  double value = 0.0, limit = 0.0;  ///< the reason's figure and its floor or bound
  double old_value[6] = {}, new_value[6] = {};
};
inline constexpr std::uint32_t kParamPayload = 8 + 8 + 4 + 2 + 1 + 1 + 2 + 1 + 8 + 8 + 48 + 48;
inline constexpr std::uint16_t kUnknownParameter = 0xFFFF;

/// CRC-32C (Castagnoli, reflected, init and final xor 0xFFFFFFFF).
/// "123456789" gives 0xE3069283.
std::uint32_t Crc32c(std::span<const std::uint8_t> bytes) noexcept;

/// Appends one framed record to `out`.
void AppendRecord(std::vector<std::uint8_t>& out, RecordType type, std::uint64_t seq,
                  std::span<const std::uint8_t> payload);
void EncodePayload(const CycleRecord& c, std::uint8_t* out) noexcept;  ///< kCyclePayload bytes
void EncodePayload(const EventRecord& e, std::uint8_t* out) noexcept;  ///< kEventPayload bytes
void EncodePayload(const ParamRecord& e, std::uint8_t* out) noexcept;  ///< kParamPayload bytes

/// A single-producer single-consumer ring of records: the real-time thread
/// pushes, the writer thread pops. Push never blocks: a full ring refuses
/// (the caller counts a dropout). Storage is allocated and touched once, in
/// the constructor.
class Ring {
 public:
  struct Item {
    RecordType type = RecordType::kCycle;
    CycleRecord cycle;
    EventRecord event;
    ParamRecord param;
  };
  explicit Ring(std::size_t capacity_pow2);
  bool Push(const Item& item) noexcept;
  bool Pop(Item& item) noexcept;
  std::size_t capacity() const { return slots_.size(); }

 private:
  std::vector<Item> slots_;
  std::size_t mask_;
  alignas(64) std::atomic<std::size_t> head_{0};  ///< next to write (producer)
  alignas(64) std::atomic<std::size_t> tail_{0};  ///< next to read (consumer)
};

/// The log file and its writer thread.
class Writer {
 public:
  /// Creates (truncates) `path`, writes the header record (`header_json`)
  /// and fdatasyncs it, then starts the writer thread: SCHED_OTHER, on
  /// `cpus` (empty: wherever it is started). InputError when the file cannot
  /// be written.
  Writer(const std::filesystem::path& path, const std::string& header_json,
         std::vector<int> cpus = {}, std::size_t ring_capacity = 1u << 14,
         double sync_period_s = 0.05);
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// From the real-time thread: noexcept, no allocation, no lock, no I/O.
  void Push(const CycleRecord& c) noexcept;
  void Push(const EventRecord& e) noexcept;
  void Push(const ParamRecord& e) noexcept;
  /// From one thread besides the loop's at a time (the tuner, which holds
  /// its own lock): a ring of its own, drained by the writer as the loop's.
  void PushFromHelper(const ParamRecord& e) noexcept;

  /// Drains the ring, writes, fdatasyncs and closes (idempotent).
  void Close();

  struct Stats {
    std::uint64_t records = 0;  ///< written, the header included
    std::uint64_t bytes = 0;
    std::uint64_t dropped = 0;  ///< refused by a full ring
    std::uint64_t syncs = 0;
    std::uint64_t write_errors = 0;
    double max_sync_gap_s = 0.0;  ///< the longest time between two fdatasyncs
  };
  Stats stats() const;  ///< only after Close (asserted): the writer's thread keeps them
  const std::filesystem::path& path() const { return path_; }

 private:
  void Run();
  void PushParam(Ring& ring, const ParamRecord& e) noexcept;
  void Drain();
  void Write();
  void Sync();
  /// beyond this much unwritten (a file that refuses writes), records are dropped
  static constexpr std::size_t kMaxBuffered = 64u << 20;

  std::filesystem::path path_;
  std::vector<int> cpus_;
  int fd_ = -1;
  Ring ring_;
  Ring helper_ring_{256};
  double sync_period_s_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> dropped_{0};
  std::uint64_t dropped_logged_ = 0;
  std::uint64_t seq_ = 1;
  std::vector<std::uint8_t> buffer_;
  Stats stats_;
  pthread_t thread_{};
  bool running_ = false, closed_ = false;
};

/// What a reader found in a log.
struct Scan {
  std::string header_json;  ///< empty if the first record is not a header
  std::vector<CycleRecord> cycles;
  std::vector<EventRecord> events;
  std::vector<ParamRecord> params;  ///< parameter changes, in the order written
  std::uint64_t records = 0;        ///< whole records, the header included
  std::uint64_t valid_bytes = 0;    ///< the bytes of those records, from the start
  std::uint64_t file_bytes = 0;
  /// The first byte not part of a whole valid record; empty when the file is whole.
  std::optional<std::uint64_t> first_damaged_byte;
  bool torn_tail = false;  ///< the file ends inside the first damaged record
  std::string damage;      ///< what is wrong there ("bad magic", "CRC mismatch", ...)
  /// Record sequence numbers missing between whole records: {after, count}.
  std::vector<std::pair<std::uint64_t, std::uint64_t>> sequence_gaps;
  std::uint64_t skipped_cycles = 0;  ///< period indices missing between cycle records
};

/// Reads the bytes of a log. Never throws on content: damage is reported.
Scan ScanBytes(std::span<const std::uint8_t> bytes);
/// Reads a log file; InputError when it cannot be read or does not start
/// like a log (no magic at byte 0).
Scan ScanFile(const std::filesystem::path& path);
/// Writes the whole valid records of `in` to `out`; returns the scan of `in`.
Scan Recover(const std::filesystem::path& in, const std::filesystem::path& out);
/// The CSV of `cpdip log export`: trajectory.csv's columns (the true state
/// empty where the plant had none), then the runtime's.
std::string FormatCsv(const Scan& scan);
/// The cycle records by column (what `log export --mat` and the Python
/// module's read_log give): the CSV's numeric columns by name (the true
/// state only when every record has it; the flags as 0 and 1), and the
/// supervisor's state and trip reason by name.
struct CycleTable {
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;  ///< one per name, a value per record
  std::vector<std::string> supervisor, trip;
  bool true_state = false;
};
CycleTable Tabulate(const Scan& scan);
std::string_view CsvHeader();
/// The events beside the cycles (what `log export` writes as
/// FILE.events.csv): every event and parameter change in time order,
/// columns EventsCsvHeader().
std::string FormatEventsCsv(const Scan& scan);
std::string_view EventsCsvHeader();
/// The same by column (`log export --mat`'s event_* variables): numbers
/// NaN where a row has none, and the kind, detail, source, verdict and
/// reason as text.
struct EventTable {
  std::vector<double> t, cycle, request, value, limit;
  std::vector<std::array<double, 6>> old_value, new_value;
  std::vector<std::string> kind, detail, parameter, source, verdict, reason;
};
EventTable TabulateEvents(const Scan& scan);

}  // namespace cpdip::runlog
