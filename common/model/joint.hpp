// The N-vehicle product system: joint state x = (x^1, ..., x^N), kNx N
// entries, joint control u = (u^1, ..., u^N), kNu N entries, each vehicle
// with its own parameters. Each vehicle moves on its own, so the joint
// Jacobians are block diagonal. The world, the games and the planners all
// step the joint system through joint_step().
#pragma once

#include <Eigen/Core>
#include <vector>

#include "model/vehicle.hpp"

namespace og {

using JointState = Eigen::VectorXd;
using JointControl = Eigen::VectorXd;

inline int vehicle_count(const Eigen::Ref<const Eigen::VectorXd>& x) {
  return static_cast<int>(x.size()) / kNx;
}

// x+ = f(x, u) for every vehicle i with params[i]; `out` may not alias `x`.
// Works for fixed-size and dynamic-size vectors alike.
template <class XIn, class UIn, class XOut>
void joint_step(const std::vector<VehicleParams>& params, const XIn& x, const UIn& u, double dt,
                XOut&& out) {
  const int n = static_cast<int>(x.size()) / kNx;
  for (int i = 0; i < n; ++i) {
    out.template segment<kNx>(kNx * i) = vehicle_step(params[i], x.template segment<kNx>(kNx * i),
                                                      u.template segment<kNu>(kNu * i), dt);
  }
}

// The same, keeping each vehicle's vehicle_trig(x^i, u^i) as column i of
// `trig` (3 x N: cos(phi), sin(phi), tan(delta)) for the Jacobians at (x, u).
template <class XIn, class UIn, class XOut, class Trig>
void joint_step(const std::vector<VehicleParams>& params, const XIn& x, const UIn& u, double dt,
                XOut&& out, Trig&& trig) {
  const int n = static_cast<int>(x.size()) / kNx;
  for (int i = 0; i < n; ++i) {
    const VehState xi = x.template segment<kNx>(kNx * i);
    const VehControl ui = u.template segment<kNu>(kNu * i);
    const VehTrig g = vehicle_trig(xi, ui);
    trig.col(i) << g.c, g.s, g.t;
    out.template segment<kNx>(kNx * i) = vehicle_step(params[i], xi, ui, dt, g);
  }
}
// Column i of such a `trig` as a VehTrig.
template <class Trig>
VehTrig trig_column(const Trig& trig, int i) {
  return {trig(0, i), trig(1, i), trig(2, i)};
}

inline JointState joint_step(const std::vector<VehicleParams>& params, const JointState& x,
                             const JointControl& u, double dt) {
  JointState out(x.size());
  joint_step(params, x, u, dt, out);
  return out;
}

}  // namespace og
