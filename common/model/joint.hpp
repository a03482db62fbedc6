// The N-player product system: joint state x = (x^1, ..., x^N), 4N entries,
// joint control u = (u^1, ..., u^N), 2N entries. Each vehicle moves on its
// own, so the joint Jacobians are block diagonal.
#pragma once

#include <Eigen/Core>

#include "model/vehicle.hpp"

namespace og {

using JointState = Eigen::VectorXd;
using JointControl = Eigen::VectorXd;

inline auto vehicle_state(const Eigen::Ref<const Eigen::VectorXd>& x, int i) {
  return x.segment<kNx>(kNx * i);
}
inline auto vehicle_control(const Eigen::Ref<const Eigen::VectorXd>& u, int i) {
  return u.segment<kNu>(kNu * i);
}

// x+ = f(x, u) for every vehicle; `out` may not alias `x`.
template <class XOut>
void joint_step(const VehicleParams& p, const Eigen::Ref<const Eigen::VectorXd>& x,
                const Eigen::Ref<const Eigen::VectorXd>& u, double dt, XOut&& out) {
  const int n = static_cast<int>(x.size()) / kNx;
  for (int i = 0; i < n; ++i) {
    out.template segment<kNx>(kNx * i) =
        vehicle_step(p, x.segment<kNx>(kNx * i), u.segment<kNu>(kNu * i), dt);
  }
}

inline JointState joint_step(const VehicleParams& p, const JointState& x, const JointControl& u,
                             double dt) {
  JointState out(x.size());
  joint_step(p, x, u, dt, out);
  return out;
}

}  // namespace og
