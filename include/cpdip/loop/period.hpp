#pragma once
/// @file
/// One sample period of the loop, the same for every clock and every plant
/// (ros2_control's read -> update -> write):
///
///   1. m_k   = plant.Read()                    the measurement at t_k
///   2. out_k = controller.Step(m_k)            estimate, command, saturation
///   3. u_k   = supervisor.Update(m_k, out_k)   0 V unless running
///   4. plant.Write(u_k)                        held until the next write
///   5. controller.Applied(u_k)                 what a model-based estimator predicts with
///
/// The caller records the period and moves its clock (a simulator advances
/// the plant by Ts; a real-time loop sleeps to the next deadline).
/// Nothing here allocates, locks or does I/O beyond the plant's own.

#include "cpdip/control/controller.hpp"
#include "cpdip/loop/supervisor.hpp"

namespace cpdip {

struct PeriodResult {
  Measurement measurement;
  ControllerOutput output;
  double u_v = 0.0;  ///< what was written
};

/// `first`: the period the controller switches on in; its filters start at
/// rest on this measurement. `now_s`: the loop's clock, for staleness.
/// Forced inline: the caller reads a few fields of the result, and inlined
/// the rest of it is never stored (5% of a batch's time).
template <class PlantT>
[[gnu::always_inline]] inline PeriodResult StepPeriod(PlantT& plant, Controller& controller,
                                                      Supervisor& supervisor, bool first,
                                                      double now_s) {
  // each part built once, in place (not a default result overwritten)
  const Measurement m = plant.Read();
  if (first) controller.Reset(m);
  const ControllerOutput out = controller.Step(m);
  const double u = supervisor.Update(m, out, now_s);
  plant.Write(u);
  controller.Applied(u);
  return PeriodResult{m, out, u};
}

}  // namespace cpdip
