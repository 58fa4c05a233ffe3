#include "cpdip/runtime/tuner.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "cpdip/runtime/realtime.hpp"

namespace cpdip::rt {

bool SameToken(std::string_view a, std::string_view b) noexcept {
  if (a.size() != b.size() || a.empty()) return false;
  unsigned char d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) d |= static_cast<unsigned char>(a[i] ^ b[i]);
  return d == 0;
}

std::vector<ParameterValue> ValuesOf(const TunedSet& s) {
  std::vector<ParameterValue> out;
  const auto all = TunableParameters();
  for (std::size_t i = 0; i < all.size(); ++i) {
    double n[6] = {};
    s.Numbers(static_cast<int>(i), n);
    ParameterValue v;
    v.name = std::string(all[i].name);
    v.boolean = all[i].boolean;
    v.numbers.assign(n, n + all[i].size);
    out.push_back(std::move(v));
  }
  return out;
}

Tuner::Tuner(TuningModel model, std::string token)
    : model_(std::move(model)), token_(std::move(token)) {
  accepted_[0] = model_.initial();
}

void Tuner::SetLog(runlog::Writer* log) {
  std::lock_guard<std::mutex> lock(mutex_);
  log_ = log;
  // what was proposed before the log existed (a viewer waited for, say)
  if (log_ != nullptr) {
    for (const runlog::ParamRecord& r : early_) log_->PushFromHelper(r);
    early_.clear();
  }
}

std::uint32_t Tuner::BaseLocked() const {
  // after a trip undid the newest accepted set, the loop runs the last good one
  const std::uint32_t reverted = link_.reverted.load(std::memory_order_acquire);
  if (reverted != 0 && reverted == last_accepted_) {
    const std::uint32_t now = link_.in_force.load(std::memory_order_acquire);
    if (accepted_.count(now)) return now;
  }
  return last_accepted_;
}

std::vector<ParameterValue> Tuner::Get() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return ValuesOf(accepted_.at(BaseLocked()));
}

TunedSet Tuner::InForce() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return accepted_.at(BaseLocked());
}

Tuner::Counts Tuner::counts() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counts_;
}

void Tuner::LogLocked(const TuningOutcome& o, std::span<const ParameterAssignment> changes,
                      const TunedSet& before, TuningSource source, std::uint32_t request) {
  // the loop's period now, off its clock (0 before it begins)
  const std::int64_t epoch = link_.epoch_ns.load(std::memory_order_acquire);
  const std::int64_t period = link_.period_ns.load(std::memory_order_acquire);
  const std::uint64_t k =
      epoch == 0 || period <= 0
          ? 0
          : static_cast<std::uint64_t>(std::max<std::int64_t>(0, (NowNs() - epoch) / period));
  for (const ParameterAssignment& a : changes) {
    runlog::ParamRecord r;
    r.cycle = k;
    r.t_s = static_cast<double>(k) * model_.period_s();
    r.request = request;
    const int i = FindTunableParameter(a.name);
    r.parameter = i < 0 ? runlog::kUnknownParameter : static_cast<std::uint16_t>(i);
    r.source = static_cast<std::uint8_t>(source);
    r.verdict =
        static_cast<std::uint8_t>(o.accepted ? TuningVerdict::kAccepted : TuningVerdict::kRefused);
    const bool blamed = o.parameter == i && (i >= 0 || o.name == a.name);
    r.reason = static_cast<std::uint16_t>(
        o.accepted ? TuningReason::kNone : (blamed ? o.reason : TuningReason::kWithAnother));
    if (blamed) {
      r.value = o.value;
      r.limit = o.limit;
    }
    if (i >= 0) {
      r.count = static_cast<std::uint8_t>(TunableParameters()[static_cast<std::size_t>(i)].size);
      before.Numbers(i, r.old_value);
      // the value proposed (a refused one too, as given)
      for (std::size_t j = 0; j < a.numbers.size() && j < 6; ++j) {
        r.new_value[j] = a.numbers[j];
      }
    }
    if (log_ != nullptr) {
      log_->PushFromHelper(r);
    } else if (early_.size() < kEarlyRecords) {
      early_.push_back(r);
    }
  }
}

Tuner::SetResult Tuner::Set(std::span<const ParameterAssignment> changes, TuningSource source,
                            std::string_view token) {
  std::lock_guard<std::mutex> lock(mutex_);
  SetResult r;
  const TunedSet& base = accepted_.at(BaseLocked());
  if (!SameToken(token, token_)) {
    TuningOutcome& o = r.outcome;
    o.accepted = false;
    o.reason = token.empty() ? TuningReason::kNoToken : TuningReason::kWrongToken;
    o.name = changes.empty() ? "(none)" : changes[0].name;
    o.parameter = changes.empty() ? -1 : FindTunableParameter(o.name);
    o.message =
        fmt::format("{}: {}", o.name,
                    token_.empty()  ? "this run accepts no change"
                    : token.empty() ? "a set needs the run's token (the one the command printed)"
                                    : "a wrong token: view only (nothing applied)");
    if (token_.empty()) o.reason = TuningReason::kNoControl;
    ++counts_.refused;
    LogLocked(o, changes, base, source, 0);
    r.values = ValuesOf(base);
    return r;
  }
  if (link_.ended.load(std::memory_order_acquire)) {
    TuningOutcome& o = r.outcome;
    o.reason = TuningReason::kNoControl;
    o.name = changes.empty() ? "(none)" : changes[0].name;
    o.parameter = changes.empty() ? -1 : FindTunableParameter(o.name);
    o.message = fmt::format("{}: the run has ended", o.name);
    ++counts_.refused;
    r.values = ValuesOf(base);
    return r;
  }
  r.outcome = model_.Check(base, changes);
  r.request = next_request_++;
  LogLocked(r.outcome, changes, base, source, r.request);
  if (!r.outcome.accepted) {
    ++counts_.refused;
    r.values = ValuesOf(base);
    return r;
  }
  ++counts_.accepted;
  TunedSet s = r.outcome.set;
  s.request = r.request;
  s.source = source;
  accepted_[r.request] = s;
  last_accepted_ = r.request;
  link_.inbox.Publish(s);
  r.values = ValuesOf(s);
  return r;
}

}  // namespace cpdip::rt
