// Vehicle dynamics (model.md section 1): the kinematic model the authors
// simulated, integrated by forward Euler.
//   px' = v cos(phi), py' = v sin(phi), phi' = v tan(delta) / L, v' = a
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "util/fields.hpp"

namespace og {

inline constexpr int kNx = 4;  // per-vehicle state (px, py, phi, v)
inline constexpr int kNu = 2;  // per-vehicle control (a, delta)

using VehState = Eigen::Matrix<double, kNx, 1>;
using VehControl = Eigen::Matrix<double, kNu, 1>;
using VehA = Eigen::Matrix<double, kNx, kNx>;
using VehB = Eigen::Matrix<double, kNx, kNu>;

enum StateIndex { PX = 0, PY = 1, PHI = 2, V = 3 };
enum ControlIndex { ACC = 0, STEER = 1 };

// One vehicle's dynamics parameters: wheelbase and control box. Every
// vehicle has its own (a truck beside a car); the scenario's top-level
// `vehicle` section is the default each vehicle's `dynamics` starts from.
struct VehicleParams {
  double wheelbase = 3.0;
  double a_min = -2.0;
  double a_max = 1.0;
  double delta_min = -0.1;
  double delta_max = 0.1;
  // Robust option (off = the authors' model, whose Euler step takes v below
  // zero when a car brakes at a standstill): braking stops the car and never
  // sets it rolling backwards. At a state with speed v the acceleration box
  // starts at max(a_min, -v / dt), so that v + a dt >= 0 (and at a_max when
  // even that is below -v / dt, a car given a negative speed).
  bool no_reverse = true;

  // The static box: what a control must lie in to be a control at all.
  VehControl lower() const { return {a_min, delta_min}; }
  VehControl upper() const { return {a_max, delta_max}; }
  VehControl clip(const VehControl& u) const { return u.cwiseMax(lower()).cwiseMin(upper()); }
  // The box at state x for a step of dt: the static box, with no_reverse
  // its lower acceleration raised as above. What the world applies and
  // what the planners choose from.
  VehControl lower(const VehState& x, double dt) const {
    if (!no_reverse) return lower();
    return {std::min(std::max(a_min, -x(V) / dt), a_max), delta_min};
  }
  VehControl clip(const VehControl& u, const VehState& x, double dt) const {
    return u.cwiseMax(lower(x, dt)).cwiseMin(upper());
  }

  // How far sideways (m, along the side phi points to) a full-lock turn back
  // to heading 0 takes the car from heading phi: (1 - cos phi) / kappa, with
  // kappa = tan(delta_max) / L turning up (phi < 0) or -tan(delta_min) / L
  // turning down. It is the path's shape, whatever the speed; infinite where
  // the box cannot turn that way at all.
  double turn_back_offset(double phi) const {
    const double kappa =
        phi > 0.0 ? -std::tan(delta_min) / wheelbase : std::tan(delta_max) / wheelbase;
    if (phi == 0.0) return 0.0;
    if (!(kappa > 0.0)) {
      return phi > 0.0 ? std::numeric_limits<double>::infinity()
                       : -std::numeric_limits<double>::infinity();
    }
    return phi > 0.0 ? (1.0 - std::cos(phi)) / kappa : -(1.0 - std::cos(phi)) / kappa;
  }

  // The steering of the quickest lane change toward a lane `offset` metres
  // to the side (positive: up) at heading phi and speed v: full lock toward
  // the lane until turning back at full lock (turn_back_offset) covers what
  // is left, then full lock back, so that the car arrives level with the
  // lane; within 5 cm of that switching curve it takes out this step's
  // heading instead.
  double lane_change_steer(double offset, double phi, double v, double dt) const {
    const double left = offset - turn_back_offset(phi);  // still to cover once level
    constexpr double kLevel = 0.05;
    if (left > kLevel) return delta_max;
    if (left < -kLevel) return delta_min;
    const double delta = std::atan(-phi * wheelbase / std::max(v * dt, 1e-9));
    return std::clamp(delta, delta_min, delta_max);
  }

  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v({"wheelbase", "wheelbase L (m)", positive(50.0)}, s.wheelbase);
    v({"a_min", "control box: lowest acceleration (m/s^2)", magnitude(50.0)}, s.a_min);
    v({"a_max", "control box: highest acceleration (m/s^2)", magnitude(50.0)}, s.a_max);
    v({"delta_min", "control box: lowest steering angle (rad)", magnitude(1.5)}, s.delta_min);
    v({"delta_max", "control box: highest steering angle (rad)", magnitude(1.5)}, s.delta_max);
    v({"no_reverse",
       "robust: braking stops the car (a >= -v / dt), it never rolls backwards; false = the "
       "authors' Euler step, which reverses a car braking at a standstill"},
      s.no_reverse);
  }
  template <class Report>
  void check(Report& r) const {
    if (!(a_min < a_max)) {
      r("a_min", "control box: a_min must be less than a_max, got a_min = " + r.number(a_min) +
                     ", a_max = " + r.number(a_max));
    }
    if (!(delta_min < delta_max)) {
      r("delta_min", "control box: delta_min must be less than delta_max, got delta_min = " +
                         r.number(delta_min) + ", delta_max = " + r.number(delta_max));
    }
  }
};

// The step's trigonometric values, cos(phi), sin(phi) and tan(delta): the
// step and its Jacobians at the same (x, u) share them (the iLQ solver
// keeps them from the rollout for the linearisation).
struct VehTrig {
  double c, s, t;
};
inline VehTrig vehicle_trig(const VehState& x, const VehControl& u) {
  return {std::cos(x(PHI)), std::sin(x(PHI)), std::tan(u(STEER))};
}

// One Euler step x+ = x + dt f(x, u), with g = vehicle_trig(x, u).
inline VehState vehicle_step(const VehicleParams& p, const VehState& x, const VehControl& u,
                             double dt, const VehTrig& g) {
  VehState n;
  n(PX) = x(PX) + dt * x(V) * g.c;
  n(PY) = x(PY) + dt * x(V) * g.s;
  n(PHI) = x(PHI) + dt * x(V) * g.t / p.wheelbase;
  n(V) = x(V) + dt * u(ACC);
  return n;
}
inline VehState vehicle_step(const VehicleParams& p, const VehState& x, const VehControl& u,
                             double dt) {
  return vehicle_step(p, x, u, dt, vehicle_trig(x, u));
}

// Jacobians of the Euler step: A = d x+ / d x, B = d x+ / d u, with
// g = vehicle_trig(x, u).
inline void vehicle_step_jacobians(const VehicleParams& p, const VehState& x,
                                   const VehControl& /*u: through g*/, double dt, const VehTrig& g,
                                   VehA& A, VehB& B) {
  const double c = g.c, s = g.s, t = g.t;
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
inline void vehicle_step_jacobians(const VehicleParams& p, const VehState& x, const VehControl& u,
                                   double dt, VehA& A, VehB& B) {
  vehicle_step_jacobians(p, x, u, dt, vehicle_trig(x, u), A, B);
}

}  // namespace og
