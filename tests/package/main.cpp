// Uses the installed library: the built-in rig's upright linearisation has two
// unstable poles (one per upright link).
#include <cpdip/model/euler_lagrange.hpp>

#include <Eigen/Eigenvalues>
#include <iostream>

int main() {
  const cpdip::EulerLagrangeModel model(cpdip::DefaultRig());
  const auto eig = model.Linearize(cpdip::Equilibrium::kUpright).A.eigenvalues();
  int unstable = 0;
  for (int i = 0; i < 6; ++i) unstable += eig[i].real() > 1e-9 ? 1 : 0;
  std::cout << "unstable poles: " << unstable << '\n';
  return unstable == 2 ? 0 : 1;
}
