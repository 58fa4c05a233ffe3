#pragma once
/// @file
/// The tuner of a running loop (docs/tuning.md): the one mechanism behind
/// the three ways in (Foxglove's setParameters, the live page's panel,
/// `cpdip param set`) and the Python handle. It checks a proposal with the
/// run's TuningModel (loop/tuning.hpp) on the caller's thread, logs its
/// verdict, and hands an accepted set to the loop through the TuningLink's
/// lock-free inbox; the loop takes it before its next Step and logs when.
/// Thread-safe: proposals are serialised by a lock the loop never takes.

#include <atomic>
#include <cstdint>
#include <map>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "cpdip/loop/tuning.hpp"
#include "cpdip/runtime/log.hpp"

namespace cpdip::rt {

/// What the tuner and the loop share: the inbox, and what the loop tells
/// back (its clock, the set in force, the last set a trip undid).
struct TuningLink {
  TuningInbox inbox;
  /// the run's t = 0 on CLOCK_MONOTONIC and its period (ns; 0: not begun):
  /// the tuner reads the loop's period off the clock, so that the loop
  /// writes nothing for it each period
  std::atomic<std::int64_t> epoch_ns{0}, period_ns{0};
  std::atomic<std::uint32_t> in_force{0};
  std::atomic<std::uint32_t> reverted{0};
  std::atomic<bool> started{false};  ///< the loop runs (a set proposed before waits in the inbox)
  std::atomic<bool> ended{false};    ///< the loop has ended: no set is taken any more
};

/// One parameter's value (a get, or the answer to a set): the same name,
/// numbers and boolean flag as a proposal's assignment.
using ParameterValue = ParameterAssignment;

class Tuner {
 public:
  /// `token`: what every set must carry (empty: no set is accepted).
  Tuner(TuningModel model, std::string token);
  Tuner(const Tuner&) = delete;
  Tuner& operator=(const Tuner&) = delete;

  TuningLink& link() { return link_; }
  const TuningModel& model() const { return model_; }
  /// The run's log (null: none); proposals are written to it as decided.
  void SetLog(runlog::Writer* log);

  struct SetResult {
    TuningOutcome outcome;
    std::uint32_t request = 0;  ///< the proposal's number (0: refused before one was given)
    std::vector<ParameterValue> values;  ///< every parameter as in force after it
  };
  /// Checks `changes` (after the token), logs the verdict for each name and,
  /// when accepted, hands the new set to the loop.
  SetResult Set(std::span<const ParameterAssignment> changes, TuningSource source,
                std::string_view token);
  /// Every parameter as in force (the newest accepted set, or the last good
  /// one after a trip undid it).
  std::vector<ParameterValue> Get() const;
  /// The set in force (as Get) and the history of requests: accepted,
  /// refused, and which a trip reverted (the run's JSON).
  TunedSet InForce() const;
  struct Counts {
    std::uint64_t accepted = 0, refused = 0, reverted = 0;
  };
  Counts counts() const;

 private:
  std::uint32_t BaseLocked() const;
  void LogLocked(const TuningOutcome& o, std::span<const ParameterAssignment> changes,
                 const TunedSet& before, TuningSource source, std::uint32_t request);

  TuningModel model_;
  std::string token_;
  TuningLink link_;
  mutable std::mutex mutex_;
  std::map<std::uint32_t, TunedSet> accepted_;  ///< by request (0: the start)
  std::uint32_t last_accepted_ = 0, next_request_ = 1;
  Counts counts_;
  runlog::Writer* log_ = nullptr;
  // proposals before the log exists, written once it does (at most so many)
  static constexpr std::size_t kEarlyRecords = 200;
  std::vector<runlog::ParamRecord> early_;
};

/// Whether two tokens are the same, in time independent of where they
/// differ (an empty one is never the same).
bool SameToken(std::string_view a, std::string_view b) noexcept;

/// A set's values as the fronts show them.
std::vector<ParameterValue> ValuesOf(const TunedSet& s);

}  // namespace cpdip::rt
