#pragma once
// What RunLoop does each period for a tuned run (loop/tuning.hpp), for the
// benchmarks that price it: the inbox polled, a set taken whole when one
// waits, the ramp's and the settling's due check; and a set published
// every `every`-th period (0: never; the publishing is the tuner's thread's
// work in a run, counted here): the run's own, then with x_ref moved 1 mm
// (so the ramp and the bumpless transfer run too), by turns.
#include <cstdint>

#include "cpdip/loop/tuning.hpp"
#include "cpdip/sim/simulator.hpp"

namespace cpdip_bench {

struct TuningHooks {
  TuningHooks(const cpdip::SimulationConfig& cfg, const cpdip::ControllerParams& p,
              std::int64_t every_periods)
      : model(cpdip::TuningModelFor(cfg, p, cpdip::EffectiveSupervisorLimits(cfg))),
        tuning(model.initial(), cfg.tuning, p.period_s),
        sets{model.initial(), model.initial()},
        every(every_periods) {
    sets[1].x_ref[0] = 1e-3;
  }
  [[gnu::always_inline]] void Period(std::int64_t k, cpdip::Controller& c,
                                     cpdip::Supervisor& sup) noexcept {
    if (every > 0 && k % every == 0) inbox.Publish(sets[(k / every) & 1]);
    if (const cpdip::TunedSet* next = inbox.Take()) [[unlikely]] {
      tuning.Apply(*next, k, c, sup);
    }
    tuning.BeginPeriod(k, c);
  }
  cpdip::TuningModel model;
  cpdip::LoopTuning tuning;
  cpdip::TuningInbox inbox;
  cpdip::TunedSet sets[2];
  std::int64_t every;
};

}  // namespace cpdip_bench
