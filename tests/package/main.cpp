// Uses the installed library: the built-in rig's upright linearisation has two
// unstable poles (one per upright link), and the README's loop of one's own
// (plant, controller, supervisor, StepPeriod) balances fig6 for a second.
#include <cpdip/loop/period.hpp>
#include <cpdip/model/euler_lagrange.hpp>
#include <cpdip/paper/presets.hpp>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <iostream>

int main() {
  const cpdip::EulerLagrangeModel model(cpdip::DefaultRig());
  const auto eig = model.Linearize(cpdip::Equilibrium::kUpright).A.eigenvalues();
  int unstable = 0;
  for (int i = 0; i < 6; ++i) unstable += eig[i].real() > 1e-9 ? 1 : 0;
  std::cout << "unstable poles: " << unstable << '\n';

  const cpdip::SimulationConfig c = cpdip::Preset("fig6");
  cpdip::SimulatedPlant plant(cpdip::EffectivePlantParams(c), c.x0);
  cpdip::Controller controller(cpdip::EffectiveControllerParams(c));
  cpdip::Supervisor supervisor(cpdip::EffectiveSupervisorLimits(c));
  supervisor.Arm();
  for (long k = 0; k < 1000; ++k) {
    cpdip::StepPeriod(plant, controller, supervisor, k == 0, static_cast<double>(k) * 1e-3);
    plant.Advance(1e-3);
  }
  const double th1 = plant.state()[1];
  std::cout << "th1 after 1 s: " << th1 << " rad, supervisor "
            << cpdip::ToString(supervisor.state()) << '\n';
  const bool balanced =
      std::abs(th1) < 0.05 && supervisor.state() == cpdip::SupervisorState::kRunning;
  return unstable == 2 && balanced ? 0 : 1;
}
