#pragma once
/// @file
/// `cpdip excite`: the amplitude of a scenario's [excitation] that keeps the
/// cart within a share of the rail on the model (docs/identification.md).

#include <nlohmann/json.hpp>

#include <string>

#include "cpdip/io/scenario_file.hpp"

namespace cpdip::docs {

struct ExcitationDesign {
  double rail_fraction = 0.3;  ///< as asked
  double half_travel_m = 0.5;  ///< the rig's rail.half_travel
  double amplitude_v = 0.0;    ///< the amplitude picked, V
  /// on the model at that amplitude (the scenario without its noise): the
  /// largest |x - x_ref| while the excitation runs, m, and the largest |u|
  /// written, V
  double cart_peak_m = 0.0;
  double command_peak_v = 0.0;
  /// the command, not the rail, bounds it: the command reached 90% of its
  /// limit (past which it would saturate) before the cart reached its share
  bool limited_by_voltage = false;
  int simulations = 0;  ///< how many runs it took
};

/// Scales the excitation's amplitude until, on the model, the cart's
/// excursion is the share `rail_fraction` (0 < f <= 1) of the rail's half
/// travel or the command reaches 90% of its limit, whichever comes first,
/// from below (within 2%); the closed loop is linear near upright, so the
/// first scaling lands near it and a few more settle it. InputError when the
/// scenario has no [excitation], the fraction is out of range, or the loop
/// falls or trips at every amplitude tried.
ExcitationDesign DesignExcitation(const Scenario& scenario, double rail_fraction);

nlohmann::json ExcitationDesignJson(const ExcitationDesign& d);
std::string ExcitationDesignText(const ExcitationDesign& d);

}  // namespace cpdip::docs
