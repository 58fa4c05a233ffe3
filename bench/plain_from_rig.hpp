#pragma once
// The plain-C baseline's parameters from a cpdip rig (physical friction).
#include "baseline_plain_c.h"
#include "cpdip/model/rig.hpp"

inline PlainCpdip PlainFromRig(const cpdip::Rig& r) {
  return {r.cart.mass_kg,
          r.link1.mass_kg,
          r.link2.mass_kg,
          r.link1.com_m,
          r.link2.com_m,
          r.link1.length_m,
          r.link1.inertia_kg_m2,
          r.link2.inertia_kg_m2,
          r.cart.friction_n_s_per_m,
          r.link1.friction_n_m_s_per_rad,
          r.link2.friction_n_m_s_per_rad,
          r.gravity_m_per_s2};
}
