// The documented safe control, used wherever no trustworthy control exists
// (a failed subgame, a non-finite plan, an agent that is missing or late):
// brake at `accel` but never below standstill within one step, and steer the
// heading back to zero with gain `heading_gain`, inside the vehicle's box.
#pragma once

#include <algorithm>

#include "model/vehicle.hpp"

namespace og {

struct SafeControlConfig {
  double accel = -1.0;        // m/s^2
  double heading_gain = 0.5;  // delta = -gain * phi
};

inline VehControl safe_control(const VehicleParams& p, const SafeControlConfig& c,
                               const VehState& x, double dt) {
  const double a = std::max(c.accel, -std::max(x(V), 0.0) / dt);
  const double d = -c.heading_gain * x(PHI);
  return p.clip(VehControl(a, d), x, dt);
}

}  // namespace og
