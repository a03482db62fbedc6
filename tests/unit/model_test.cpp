// Vehicle dynamics (model.md section 1): the Euler step, its Jacobians and the
// N-player product system.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "model/joint.hpp"
#include "model/vehicle.hpp"

namespace og {
namespace {

constexpr double kDt = 0.2;

// Random state and control: nonzero heading and steering on purpose.
struct Sample {
  VehState x;
  VehControl u;
};

Sample random_sample(std::mt19937& gen) {
  std::uniform_real_distribution<double> pos(-50.0, 80.0), head(-1.2, 1.2), speed(0.2, 6.0),
      acc(-2.0, 1.0), steer(-0.1, 0.1);
  Sample s;
  s.x << pos(gen), pos(gen) / 10.0, head(gen), speed(gen);
  s.u << acc(gen), steer(gen);
  return s;
}

TEST(VehicleStep, MatchesTheEulerFormula) {
  const VehicleParams p;
  EXPECT_DOUBLE_EQ(p.wheelbase, 3.0);
  const VehState x(1.0, 2.0, 0.3, 4.0);
  const VehControl u(0.5, 0.05);
  const VehState n = vehicle_step(p, x, u, kDt);
  EXPECT_DOUBLE_EQ(n(PX), 1.0 + kDt * 4.0 * std::cos(0.3));
  EXPECT_DOUBLE_EQ(n(PY), 2.0 + kDt * 4.0 * std::sin(0.3));
  EXPECT_DOUBLE_EQ(n(PHI), 0.3 + kDt * 4.0 * std::tan(0.05) / 3.0);
  EXPECT_DOUBLE_EQ(n(V), 4.0 + kDt * 0.5);
}

TEST(VehicleStep, ZeroControlDrivesStraightAndSteeringTurnsAtTheBicycleRate) {
  const VehicleParams p;
  // zero control, zero heading: straight along +x at constant speed
  VehState x(0.0, 1.0, 0.0, 3.0);
  for (int k = 0; k < 10; ++k) x = vehicle_step(p, x, VehControl::Zero(), kDt);
  EXPECT_NEAR(x(PX), 10 * kDt * 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(x(PY), 1.0);
  EXPECT_DOUBLE_EQ(x(PHI), 0.0);
  EXPECT_DOUBLE_EQ(x(V), 3.0);
  // constant speed and steering: the heading grows by dt v tan(delta) / L per step
  x << 0.0, 0.0, 0.1, 2.0;
  const double delta = 0.07;
  for (int k = 0; k < 7; ++k) x = vehicle_step(p, x, VehControl(0.0, delta), kDt);
  EXPECT_NEAR(x(PHI), 0.1 + 7 * kDt * 2.0 * std::tan(delta) / p.wheelbase, 1e-12);
}

TEST(VehicleParams, ClipToTheControlBox) {
  const VehicleParams p;
  EXPECT_EQ(p.clip(VehControl(5.0, -1.0)), VehControl(1.0, -0.1));
  EXPECT_EQ(p.clip(VehControl(-3.0, 0.2)), VehControl(-2.0, 0.1));
  EXPECT_EQ(p.clip(VehControl(0.3, 0.05)), VehControl(0.3, 0.05));
}

TEST(VehicleParams, NoReverseRaisesTheBrakingBoundBelowStandstillSpeed) {
  VehicleParams p;  // a_min -2, a_max 1, no_reverse on (the robust default)
  const double dt = 0.2;
  auto at = [](double v) { return VehState(0.0, 0.0, 0.0, v); };
  // fast enough to brake at a_min for a whole step: the static box
  EXPECT_EQ(p.lower(at(3.0), dt), p.lower());
  EXPECT_EQ(p.lower(at(0.4), dt), p.lower());
  // slower: brake exactly to a standstill
  EXPECT_DOUBLE_EQ(p.lower(at(0.1), dt)(ACC), -0.5);
  EXPECT_DOUBLE_EQ(p.lower(at(0.0), dt)(ACC), 0.0);
  EXPECT_EQ(p.lower(at(0.1), dt)(STEER), p.delta_min);
  // a car given a negative speed may speed up forward at most at a_max
  EXPECT_DOUBLE_EQ(p.lower(at(-1.0), dt)(ACC), p.a_max);
  EXPECT_EQ(p.clip(VehControl(-2.0, 0.3), at(0.1), dt), VehControl(-0.5, 0.1));
  // whatever the control, the clipped step never leaves the speed below zero
  for (double v = 0.0; v <= 1.0; v += 0.05) {
    for (double a = -2.0; a <= 1.0; a += 0.25) {
      const VehState n = vehicle_step(p, at(v), p.clip(VehControl(a, 0.0), at(v), dt), dt);
      EXPECT_GE(n(V), 0.0) << "v " << v << ", a " << a;
    }
  }
  // off (the authors' model): the static box at any state, and braking at a
  // standstill reverses
  p.no_reverse = false;
  EXPECT_EQ(p.lower(at(0.1), dt), p.lower());
  EXPECT_LT(vehicle_step(p, at(0.1), p.clip(VehControl(-2.0, 0.0), at(0.1), dt), dt)(V), 0.0);
}

TEST(VehicleStepJacobians, MatchCentralFiniteDifferences) {
  const VehicleParams p;
  std::mt19937 gen(12345);
  const double h = 1e-6;
  for (int trial = 0; trial < 25; ++trial) {
    const Sample s = random_sample(gen);
    VehA A;
    VehB B;
    vehicle_step_jacobians(p, s.x, s.u, kDt, A, B);
    for (int c = 0; c < kNx; ++c) {
      VehState xp = s.x, xm = s.x;
      xp(c) += h;
      xm(c) -= h;
      const VehState fd = (vehicle_step(p, xp, s.u, kDt) - vehicle_step(p, xm, s.u, kDt)) / (2 * h);
      for (int r = 0; r < kNx; ++r) {
        EXPECT_NEAR(A(r, c), fd(r), 1e-7 * (1.0 + std::abs(fd(r))))
            << "A(" << r << "," << c << ") trial " << trial;
      }
    }
    for (int c = 0; c < kNu; ++c) {
      VehControl up = s.u, um = s.u;
      up(c) += h;
      um(c) -= h;
      const VehState fd = (vehicle_step(p, s.x, up, kDt) - vehicle_step(p, s.x, um, kDt)) / (2 * h);
      for (int r = 0; r < kNx; ++r) {
        EXPECT_NEAR(B(r, c), fd(r), 1e-7 * (1.0 + std::abs(fd(r))))
            << "B(" << r << "," << c << ") trial " << trial;
      }
    }
  }
}

TEST(VehicleStepJacobians, MatchFiniteDifferencesWithANonDefaultWheelbase) {
  VehicleParams p;
  p.wheelbase = 2.2;
  const VehState x(3.0, -1.0, -0.7, 5.0);
  const VehControl u(0.4, -0.09);
  VehA A;
  VehB B;
  vehicle_step_jacobians(p, x, u, kDt, A, B);
  const double h = 1e-6;
  VehControl up = u, um = u;
  up(STEER) += h;
  um(STEER) -= h;
  const VehState fd = (vehicle_step(p, x, up, kDt) - vehicle_step(p, x, um, kDt)) / (2 * h);
  EXPECT_NEAR(B(PHI, STEER), fd(PHI), 1e-8);
  VehState xp = x, xm = x;
  xp(V) += h;
  xm(V) -= h;
  const VehState fdv = (vehicle_step(p, xp, u, kDt) - vehicle_step(p, xm, u, kDt)) / (2 * h);
  EXPECT_NEAR(A(PHI, V), fdv(PHI), 1e-8);
}

TEST(JointStep, EqualsPerVehicleSteps) {
  const VehicleParams p;
  std::mt19937 gen(777);
  for (int n = 1; n <= 4; ++n) {
    JointState x(kNx * n);
    JointControl u(kNu * n);
    for (int i = 0; i < n; ++i) {
      const Sample s = random_sample(gen);
      x.segment<kNx>(kNx * i) = s.x;
      u.segment<kNu>(kNu * i) = s.u;
    }
    const std::vector<VehicleParams> ps(n, p);
    const JointState out = joint_step(ps, x, u, kDt);
    ASSERT_EQ(out.size(), kNx * n);
    JointState out2(kNx * n);
    joint_step(ps, x, u, kDt, out2);  // the template overload
    for (int i = 0; i < n; ++i) {
      const VehState xi = x.segment<kNx>(kNx * i);
      const VehControl ui = u.segment<kNu>(kNu * i);
      const VehState expect = vehicle_step(p, xi, ui, kDt);
      EXPECT_EQ(VehState(out.segment<kNx>(kNx * i)), expect) << "vehicle " << i << " of " << n;
      EXPECT_EQ(VehState(out2.segment<kNx>(kNx * i)), expect) << "vehicle " << i << " of " << n;
    }
  }
}

TEST(JointStep, VehiclesDoNotInteract) {
  // changing one car's state or control leaves every other car's next state alone
  const std::vector<VehicleParams> p(3);
  JointState x(12);
  x << 0, 5, 0.1, 3, 5, 2, -0.2, 3.5, 10, 1, 0.05, 2;
  JointControl u(6);
  u << 0.5, 0.02, -1.0, -0.05, 0.1, 0.08;
  const JointState base = joint_step(p, x, u, kDt);
  JointState x2 = x;
  x2.segment<kNx>(kNx * 1) << 20, 20, 1, 1;
  JointControl u2 = u;
  u2.segment<kNu>(kNu * 1) << 1.0, -0.1;
  const JointState moved = joint_step(p, x2, u2, kDt);
  EXPECT_EQ(VehState(moved.segment<kNx>(0)), VehState(base.segment<kNx>(0)));
  EXPECT_EQ(VehState(moved.segment<kNx>(8)), VehState(base.segment<kNx>(8)));
  EXPECT_NE(VehState(moved.segment<kNx>(4)), VehState(base.segment<kNx>(4)));
}

TEST(JointStep, EachVehicleHasItsOwnParameters) {
  // a truck (long wheelbase) beside a car: the same steering turns it less
  std::vector<VehicleParams> p(2);
  p[1].wheelbase = 6.0;
  JointState x(8);
  x << 0, 0, 0, 3, 0, 5, 0, 3;
  JointControl u(4);
  u << 0.0, 0.1, 0.0, 0.1;
  const JointState next = joint_step(p, x, u, kDt);
  EXPECT_NEAR(next(PHI), kDt * 3.0 * std::tan(0.1) / 3.0, 1e-15);
  EXPECT_NEAR(next(kNx + PHI), kDt * 3.0 * std::tan(0.1) / 6.0, 1e-15);
}

}  // namespace
}  // namespace og
