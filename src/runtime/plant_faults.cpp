#include "cpdip/runtime/plant_faults.hpp"

#include <algorithm>
#include <climits>
#include <cmath>

#include "cpdip/runtime/realtime.hpp"

namespace cpdip::rt {

namespace {
bool Reached(double at_s, double t_s) { return at_s >= 0.0 && t_s >= at_s; }
}  // namespace

FaultyHal::FaultyHal(const PlantFaults& faults, const cpdip_fw_hal& inner, double period_s)
    : faults_(faults), inner_(inner), rng_(faults.seed) {
  faults_.Validate();
  hal_.context = this;
  hal_.read_encoders = &FaultyHal::ReadEncoders;
  hal_.write_drive = &FaultyHal::WriteDrive;
  hal_.receive = &FaultyHal::Receive;
  hal_.send = &FaultyHal::Send;
  hal_.now_ns = &FaultyHal::Now;
  // room for every measurement in flight through the delay, twice over
  // (duplicates), so that a delay is never a loss
  pending_.reserve(static_cast<std::size_t>(2.0 * (faults_.delay_s + faults_.jitter_s) / period_s) +
                   64);
}

void FaultyHal::BeginPeriod(double t_s) noexcept {
  t_s_ = t_s;
  crashed_ = Reached(faults_.crash_at_s, t_s);
}

int FaultyHal::ReadEncoders(void* c, std::int32_t counts[3]) {
  FaultyHal& h = *static_cast<FaultyHal*>(c);
  const int rc = h.inner_.read_encoders(h.inner_.context, counts);
  if (Reached(h.faults_.freeze_at_s, h.t_s_)) {
    if (!h.frozen_taken_) {
      std::copy(counts, counts + 3, h.frozen_.begin());
      h.frozen_taken_ = true;
    }
    std::copy(h.frozen_.begin(), h.frozen_.end(), counts);
  }
  if (Reached(h.faults_.jump_at_s, h.t_s_)) {
    counts[1] = static_cast<std::int32_t>(std::clamp<std::int64_t>(
        std::int64_t{counts[1]} + h.faults_.jump_counts, INT32_MIN, INT32_MAX));
  }
  return rc;
}

int FaultyHal::WriteDrive(void* c, float volts) {
  FaultyHal& h = *static_cast<FaultyHal*>(c);
  return h.inner_.write_drive(h.inner_.context, volts);
}

std::uint64_t FaultyHal::Now(void* c) {
  FaultyHal& h = *static_cast<FaultyHal*>(c);
  return h.inner_.now_ns(h.inner_.context);
}

long FaultyHal::Receive(void* c, std::uint8_t* buf, std::size_t cap, cpdip_fw_peer* from) {
  FaultyHal& h = *static_cast<FaultyHal*>(c);
  if (h.crashed_) return CPDIP_FW_E_EMPTY;  // it reads nothing: the queue fills
  for (;;) {
    const long n = h.inner_.receive(h.inner_.context, buf, cap, from);
    if (n < 0 || !(h.uniform_(h.rng_) < h.faults_.loss)) return n;
    ++h.counts_.commands_dropped;
  }
}

int FaultyHal::Send(void* c, const cpdip_fw_peer* to, const std::uint8_t* buf, std::size_t n) {
  FaultyHal& h = *static_cast<FaultyHal*>(c);
  if (h.crashed_) return CPDIP_FW_OK;  // it answers no more (not a failure of its link)
  if (n != CPDIP_FW_MEASUREMENT_SIZE) return CPDIP_FW_E_INVALID;
  const int copies = h.uniform_(h.rng_) < h.faults_.duplicate ? 2 : 1;
  if (copies == 2) ++h.counts_.measurements_duplicated;
  for (int copy = 0; copy < copies; ++copy) {
    if (h.uniform_(h.rng_) < h.faults_.loss) {
      ++h.counts_.measurements_dropped;
      continue;
    }
    Pending p;
    p.release_ns =
        NowNs() + static_cast<std::int64_t>(
                      (h.faults_.delay_s + h.faults_.jitter_s * h.uniform_(h.rng_)) * 1e9);
    std::copy(buf, buf + n, p.bytes.begin());
    if (h.pending_.size() < h.pending_.capacity()) {
      h.pending_.push_back(p);
    } else {
      ++h.counts_.measurements_dropped;
    }
  }
  // what is due leaves now, in the order of its release times: with jitter a
  // later measurement may overtake an earlier one
  const std::int64_t now = NowNs();
  const auto due = std::partition(h.pending_.begin(), h.pending_.end(),
                                  [now](const Pending& q) { return q.release_ns <= now; });
  std::sort(h.pending_.begin(), due,
            [](const Pending& a, const Pending& b) { return a.release_ns < b.release_ns; });
  int result = CPDIP_FW_OK;
  for (auto it = h.pending_.begin(); it != due; ++it) {
    const int rc = h.inner_.send(h.inner_.context, to, it->bytes.data(), it->bytes.size());
    if (rc == CPDIP_FW_OK) {
      ++h.counts_.measurements_sent;
    } else if (result == CPDIP_FW_OK) {
      result = rc;  // the first failure, for the period's send_failed
    }
  }
  h.pending_.erase(h.pending_.begin(), due);
  return result;
}

}  // namespace cpdip::rt
