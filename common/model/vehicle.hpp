// Vehicle dynamics (model.md section 1): the kinematic model the authors
// simulated, integrated by forward Euler.
//   px' = v cos(phi), py' = v sin(phi), phi' = v tan(delta) / L, v' = a
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace og {

inline constexpr int kNx = 4;  // per-vehicle state (px, py, phi, v)
inline constexpr int kNu = 2;  // per-vehicle control (a, delta)

using VehState = Eigen::Matrix<double, kNx, 1>;
using VehControl = Eigen::Matrix<double, kNu, 1>;
using VehA = Eigen::Matrix<double, kNx, kNx>;
using VehB = Eigen::Matrix<double, kNx, kNu>;

enum StateIndex { PX = 0, PY = 1, PHI = 2, V = 3 };
enum ControlIndex { ACC = 0, STEER = 1 };

struct VehicleParams {
  double wheelbase = 3.0;
  double a_min = -2.0;
  double a_max = 1.0;
  double delta_min = -0.1;
  double delta_max = 0.1;

  VehControl lower() const { return {a_min, delta_min}; }
  VehControl upper() const { return {a_max, delta_max}; }
  VehControl clip(const VehControl& u) const {
    return u.cwiseMax(lower()).cwiseMin(upper());
  }
};

// One Euler step x+ = x + dt f(x, u).
inline VehState vehicle_step(const VehicleParams& p, const VehState& x, const VehControl& u,
                             double dt) {
  VehState n;
  n(PX) = x(PX) + dt * x(V) * std::cos(x(PHI));
  n(PY) = x(PY) + dt * x(V) * std::sin(x(PHI));
  n(PHI) = x(PHI) + dt * x(V) * std::tan(u(STEER)) / p.wheelbase;
  n(V) = x(V) + dt * u(ACC);
  return n;
}

// Jacobians of the Euler step: A = d x+ / d x, B = d x+ / d u.
inline void vehicle_step_jacobians(const VehicleParams& p, const VehState& x,
                                   const VehControl& u, double dt, VehA& A, VehB& B) {
  const double c = std::cos(x(PHI)), s = std::sin(x(PHI));
  const double t = std::tan(u(STEER));
  A.setIdentity();
  A(PX, PHI) = -dt * x(V) * s;
  A(PX, V) = dt * c;
  A(PY, PHI) = dt * x(V) * c;
  A(PY, V) = dt * s;
  A(PHI, V) = dt * t / p.wheelbase;
  B.setZero();
  B(V, ACC) = dt;
  B(PHI, STEER) = dt * x(V) * (1.0 + t * t) / p.wheelbase;
}

}  // namespace og
