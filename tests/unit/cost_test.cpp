// Stage-cost terms (model.md section 3): every term's analytic gradient and
// Hessian (accumulate / quadratise) against central finite differences of
// its value(), at points where the term is active and away from its kinks;
// the values against the closed forms of model.md; and the full PlayerCost of
// the E1 scenario.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <map>
#include <random>
#include <string>

#include "cost/cost_terms.hpp"
#include "cost/player_cost.hpp"
#include "cost/stage_cost.hpp"
#include "episode/problem.hpp"
#include "scenario/scenario.hpp"

#include "support.hpp"

namespace og {
namespace {

using test::load_shipped;

using Eigen::MatrixXd;
using Eigen::VectorXd;
using Src = ScalarTerm::Source;

// player's cost for option l, as the subgames get it
PlayerCost player_cost(const Scenario& s, int player, int option) {
  return game_spec(s).option_costs.at(player).at(option);
}

// f as a function of the stacked y = (x, u).
using StackedFn = std::function<double(const VectorXd&)>;

VectorXd stack(const VectorXd& x, const VehControl& u) {
  VectorXd y(x.size() + kNu);
  y << x, u;
  return y;
}

VectorXd fd_gradient(const StackedFn& f, const VectorXd& y, double h) {
  VectorXd g(y.size());
  for (int i = 0; i < y.size(); ++i) {
    VectorXd yp = y, ym = y;
    yp(i) += h;
    ym(i) -= h;
    g(i) = (f(yp) - f(ym)) / (2.0 * h);
  }
  return g;
}

MatrixXd fd_hessian(const StackedFn& f, const VectorXd& y, double h) {
  const int n = static_cast<int>(y.size());
  MatrixXd H(n, n);
  const double f0 = f(y);
  for (int i = 0; i < n; ++i) {
    VectorXd yp = y, ym = y;
    yp(i) += h;
    ym(i) -= h;
    H(i, i) = (f(yp) - 2.0 * f0 + f(ym)) / (h * h);
    for (int j = i + 1; j < n; ++j) {
      VectorXd ypp = y, ypm = y, ymp = y, ymm = y;
      ypp(i) += h, ypp(j) += h;
      ypm(i) += h, ypm(j) -= h;
      ymp(i) -= h, ymp(j) += h;
      ymm(i) -= h, ymm(j) -= h;
      H(i, j) = H(j, i) = (f(ypp) - f(ypm) - f(ymp) + f(ymm)) / (4.0 * h * h);
    }
  }
  return H;
}

// Entry-wise comparison with a tolerance that accounts for the finite
// differences' truncation (relative) and roundoff (|f| eps / h^2).
void expect_matrix_near(const MatrixXd& analytic, const MatrixXd& fd, double rel, double abs,
                        const std::string& what) {
  ASSERT_EQ(analytic.rows(), fd.rows()) << what;
  ASSERT_EQ(analytic.cols(), fd.cols()) << what;
  for (int r = 0; r < fd.rows(); ++r) {
    for (int c = 0; c < fd.cols(); ++c) {
      EXPECT_NEAR(analytic(r, c), fd(r, c), rel * std::abs(fd(r, c)) + abs)
          << what << " entry (" << r << "," << c << ")";
    }
  }
}

struct FdCheck {
  double value = 0.0;
  VectorXd grad;  // analytic, stacked (x, u)
  MatrixXd hess;  // analytic, stacked, zero x-u block
};

// Compares an analytic stacked gradient and Hessian with finite differences of f.
void compare_with_fd(const StackedFn& f, const VectorXd& y, const VectorXd& grad,
                     const MatrixXd& hess, const std::string& what) {
  const double f0 = std::abs(f(y));
  const VectorXd g_fd = fd_gradient(f, y, 1e-6);
  const double gscale = 1.0 + g_fd.cwiseAbs().maxCoeff();
  expect_matrix_near(grad, g_fd, 1e-6, 1e-8 * gscale + 1e-9 * f0, what + " gradient");
  const double h = 1e-4;
  const MatrixXd H_fd = fd_hessian(f, y, h);
  const double hscale = 1.0 + H_fd.cwiseAbs().maxCoeff();
  expect_matrix_near(hess, H_fd, 1e-5, 1e-7 * hscale + 20.0 * 2.2e-16 * f0 / (h * h),
                     what + " Hessian");
}

// Checks one CostTerm at (x, u, self): accumulate ADDS w * gradient and
// w * Hessian and returns value(); both agree with finite differences.
void check_term(const CostTerm& term, const VectorXd& x, const VehControl& u, int self,
                const std::string& where, bool expect_active = true) {
  const int nx = static_cast<int>(x.size());
  const double w = 2.5;
  std::mt19937 gen(99);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  // pre-filled accumulators: accumulate must add to them, not overwrite them
  VectorXd lx0 = VectorXd::NullaryExpr(nx, [&] { return U(gen); });
  MatrixXd lxx0 = MatrixXd::NullaryExpr(nx, nx, [&] { return U(gen); });
  VehControl lu0(U(gen), U(gen));
  Mat2 luu0;
  luu0 << U(gen), U(gen), U(gen), U(gen);
  VectorXd lx = lx0;
  MatrixXd lxx = lxx0;
  VehControl lu = lu0;
  Mat2 luu = luu0;
  QuadRefs q{lx, lxx, lu, luu};
  const double v_acc = term.accumulate(x, u, self, w, q);
  const double v = term.value(x, u, self);
  EXPECT_DOUBLE_EQ(v_acc, v) << term.name() << " at " << where;

  VectorXd grad(nx + kNu);
  grad << (lx - lx0) / w, (lu - lu0) / w;
  MatrixXd hess = MatrixXd::Zero(nx + kNu, nx + kNu);
  hess.topLeftCorner(nx, nx) = (lxx - lxx0) / w;
  hess.bottomRightCorner(kNu, kNu) = (luu - luu0) / w;

  const StackedFn f = [&](const VectorXd& y) {
    return term.value(y.head(nx), VehControl(y.tail<kNu>()), self);
  };
  compare_with_fd(f, stack(x, u), grad, hess, term.name() + " at " + where);
  if (expect_active) {
    EXPECT_GT(grad.cwiseAbs().maxCoeff() + hess.cwiseAbs().maxCoeff(), 1e-6)
        << term.name() << " should be active at " << where;
  } else {
    EXPECT_EQ(grad.cwiseAbs().maxCoeff(), 0.0) << term.name() << " at " << where;
    EXPECT_EQ(hess.cwiseAbs().maxCoeff(), 0.0) << term.name() << " at " << where;
  }
}

VectorXd two_cars(double px1, double py1, double phi1, double v1, double px2, double py2,
                  double phi2, double v2) {
  VectorXd x(8);
  x << px1, py1, phi1, v1, px2, py2, phi2, v2;
  return x;
}

// ------------------------------------------------------------- scalar terms

TEST(SquareTerm, StateEntriesMatchFiniteDifferences) {
  const VectorXd x = two_cars(12.0, 4.3, 0.21, 2.4, 17.0, 1.1, -0.13, 3.6);
  const VehControl u(0.3, -0.04);
  const SquareTerm heading("heading", Src::State, PHI, 0.0);
  const SquareTerm speed("speed", Src::State, V, 3.0);
  for (int self = 0; self < 2; ++self) {
    check_term(heading, x, u, self, "self " + std::to_string(self));
    check_term(speed, x, u, self, "self " + std::to_string(self));
    const double phi = x(kNx * self + PHI), v = x(kNx * self + V);
    EXPECT_DOUBLE_EQ(heading.value(x, u, self), phi * phi);
    EXPECT_DOUBLE_EQ(speed.value(x, u, self), (v - 3.0) * (v - 3.0));
  }
}

TEST(SquareTerm, ControlEntriesMatchFiniteDifferences) {
  const VectorXd x = two_cars(12.0, 4.3, 0.21, 2.4, 17.0, 1.1, -0.13, 3.6);
  const SquareTerm steer("steer", Src::Control, STEER, 0.0);
  const SquareTerm accel("accel", Src::Control, ACC, 0.0);
  for (const VehControl& u : {VehControl(0.3, -0.04), VehControl(-1.7, 0.09)}) {
    for (int self = 0; self < 2; ++self) {
      check_term(steer, x, u, self, "u=" + std::to_string(u(0)));
      check_term(accel, x, u, self, "u=" + std::to_string(u(0)));
      EXPECT_DOUBLE_EQ(steer.value(x, u, self), u(STEER) * u(STEER));
      EXPECT_DOUBLE_EQ(accel.value(x, u, self), u(ACC) * u(ACC));
    }
  }
}

TEST(SquareTerm, GatedLaneTrackingSwitchesOnAtPxLb) {
  const SquareTerm lane("lane", Src::State, PY, 7.0, 30.0);
  const VehControl u(0.1, 0.02);
  // car 1 past px_lb, car 2 before it
  const VectorXd x = two_cars(34.0, 4.6, 0.05, 3.0, 26.0, 1.2, 0.0, 3.1);
  check_term(lane, x, u, 0, "px 34 (active)");
  EXPECT_DOUBLE_EQ(lane.value(x, u, 0), (4.6 - 7.0) * (4.6 - 7.0));
  check_term(lane, x, u, 1, "px 26 (inactive)", false);
  EXPECT_EQ(lane.value(x, u, 1), 0.0);
}

TEST(ExpBarrierTerm, TheLowerRoadEdgeCostsOnlyBelowTheLimit) {
  const ExpBarrierTerm lower("road_lower", Src::State, PY, -1.5, true);
  const VehControl u(0.0, 0.0);
  const VectorXd x = two_cars(10.0, -2.3, 0.1, 3.0, 14.0, 0.5, 0.0, 3.0);
  check_term(lower, x, u, 0, "py -2.3");
  EXPECT_NEAR(lower.value(x, u, 0), std::exp(0.8 * 0.8), 1e-12);
  // above the lower edge: exactly zero
  check_term(lower, x, u, 1, "py 0.5", false);
  EXPECT_EQ(lower.value(x, u, 1), 0.0);
}

TEST(ExpBarrierTerm, TheUpperRoadEdgeCostsOnlyAboveTheLimit) {
  const ExpBarrierTerm upper("road_upper", Src::State, PY, 8.5, false);
  const VehControl u(0.2, -0.03);
  const VectorXd x = two_cars(10.0, 7.0, 0.1, 3.0, 14.0, 9.6, -0.2, 3.0);
  check_term(upper, x, u, 1, "py 9.6");
  EXPECT_NEAR(upper.value(x, u, 1), std::exp(1.1 * 1.1), 1e-12);
  check_term(upper, x, u, 0, "py 7.0", false);
  EXPECT_EQ(upper.value(x, u, 0), 0.0);
}

TEST(ExpBarrierTerm, TheMinimumSpeedCostsOnlyBelowVmin) {
  const ExpBarrierTerm vmin("min_speed", Src::State, V, 2.0, true);
  const VehControl u(-0.5, 0.0);
  const VectorXd x = two_cars(10.0, 3.0, 0.1, 1.2, 14.0, 1.0, 0.0, 2.7);
  check_term(vmin, x, u, 0, "v 1.2");
  EXPECT_NEAR(vmin.value(x, u, 0), std::exp(0.8 * 0.8), 1e-12);
  check_term(vmin, x, u, 1, "v 2.7", false);
}

TEST(ControlBoxBarrierTerm, BothControlsMatchFiniteDifferences) {
  const ControlBoxBarrierTerm accel_box("accel_box", ACC, -2.0, 1.0, 1.0, 5.0);
  const ControlBoxBarrierTerm steer_box("steer_box", STEER, -0.1, 0.1, 1.0, 5.0);
  const VectorXd x = two_cars(10.0, 3.0, 0.1, 3.0, 14.0, 1.0, 0.0, 2.7);
  for (const VehControl& u : {VehControl(0.0, 0.0), VehControl(0.9, -0.095),
                              VehControl(-1.95, 0.08), VehControl(1.2, 0.13)}) {
    const std::string at = "u=(" + std::to_string(u(0)) + "," + std::to_string(u(1)) + ")";
    check_term(accel_box, x, u, 0, at);
    check_term(steer_box, x, u, 1, at);
    const double a = u(ACC), d = u(STEER);
    EXPECT_NEAR(accel_box.value(x, u, 0),
                (std::exp(5.0 * (a - 1.0)) - 1.0) + (std::exp(5.0 * (-2.0 - a)) - 1.0), 1e-12);
    EXPECT_NEAR(steer_box.value(x, u, 0),
                (std::exp(5.0 * (d - 0.1)) - 1.0) + (std::exp(5.0 * (-0.1 - d)) - 1.0), 1e-12);
  }
}

TEST(LaneRewardTerm, SmoothRewardMatchesFiniteDifferences) {
  const LaneRewardTerm reward("lane", 7.0, 1.5, 30.0);
  const VehControl u(0.0, 0.01);
  for (double py : {7.0, 6.2, 4.9, 8.8, 2.0}) {
    const VectorXd x = two_cars(40.0, py, 0.05, 3.0, 20.0, py, 0.0, 3.0);
    check_term(reward, x, u, 0, "py " + std::to_string(py));
    const double r = (py - 7.0) / 1.5;
    EXPECT_NEAR(reward.value(x, u, 0), -std::exp(-r * r), 1e-14);
    check_term(reward, x, u, 1, "px 20 (inactive)", false);
  }
}

// ------------------------------------------------------------- distance terms

// 2 sum_{j != self} min(exp(min(d - d_prox, 0)^2), cap), written out.
double proximity_closed_form(const VectorXd& x, int self, double d_prox, double cap) {
  const int n = static_cast<int>(x.size()) / kNx;
  double sum = 0.0;
  for (int j = 0; j < n; ++j) {
    if (j == self) continue;
    const double d = std::hypot(x(kNx * self) - x(kNx * j), x(kNx * self + 1) - x(kNx * j + 1));
    const double m = std::min(d - d_prox, 0.0);
    sum += 2.0 * std::min(std::exp(m * m), cap);
  }
  return sum;
}

TEST(ProximityTerm, TwoCarsCloserThanDproxMatchTheClosedFormAndCoupleTheCars) {
  const ProximityTerm prox(7.0, 1e5);
  const VehControl u(0.1, 0.0);
  // distance 5: inside d_prox, the capped region starts below about 3.6
  const VectorXd x = two_cars(20.0, 3.0, 0.1, 3.0, 24.0, 6.0, -0.1, 2.5);
  for (int self = 0; self < 2; ++self) {
    check_term(prox, x, u, self, "2 cars, self " + std::to_string(self));
    EXPECT_NEAR(prox.value(x, u, self), proximity_closed_form(x, self, 7.0, 1e5), 1e-9);
  }
  // the cross-car block of the Hessian is nonzero (the cost couples the cars)
  VectorXd lx = VectorXd::Zero(8);
  MatrixXd lxx = MatrixXd::Zero(8, 8);
  VehControl lu = VehControl::Zero();
  Mat2 luu = Mat2::Zero();
  QuadRefs q{lx, lxx, lu, luu};
  prox.accumulate(x, u, 0, 1.0, q);
  EXPECT_GT((lxx.block<2, 2>(0, 4).cwiseAbs().maxCoeff()), 1.0);
  // the proximity cost depends on the positions only
  EXPECT_EQ(lxx.col(PHI).cwiseAbs().maxCoeff() + lxx.col(V).cwiseAbs().maxCoeff(), 0.0);
}

TEST(ProximityTerm, ThreeCarsMatchTheClosedFormAndFarPairsAreInactive) {
  const ProximityTerm prox(7.0, 1e5);
  const VehControl u(0.0, 0.05);
  VectorXd x(12);
  // pairwise distances 4.27, 4.46, 3.68: every pair inside d_prox, none capped
  x << 0.0, 0.0, 0.1, 3.0, 4.0, 1.5, -0.2, 2.0, 1.5, 4.2, 0.3, 3.5;
  for (int self = 0; self < 3; ++self) {
    check_term(prox, x, u, self, "3 cars, self " + std::to_string(self));
    EXPECT_NEAR(prox.value(x, u, self), proximity_closed_form(x, self, 7.0, 1e5), 1e-6);
  }
  // one car far away: only the close pair contributes
  x.segment<2>(8) << 40.0, 4.0;
  for (int self = 0; self < 3; ++self) {
    check_term(prox, x, u, self, "3 cars, car 3 far, self " + std::to_string(self), self != 2);
  }
  EXPECT_NEAR(prox.value(x, u, 2), 4.0, 1e-12);  // two inactive pairs: 2 * 1 each
}

TEST(ProximityTerm, CappedPairIsConstant) {
  const ProximityTerm prox(7.0, 1e5);
  const VehControl u(0.0, 0.0);
  // distance 2.5: exp(4.5^2) > 1e5, the pair's value is the cap
  const VectorXd x = two_cars(20.0, 3.0, 0.0, 3.0, 22.5, 3.0, 0.0, 3.0);
  EXPECT_DOUBLE_EQ(prox.value(x, u, 0), 2.0e5);
  check_term(prox, x, u, 0, "capped", false);
}

TEST(ObstacleTerm, MatchesItsClosedFormInsideOneAndTwoCircles) {
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  const std::vector<Circle> circles = s.geometry.all_circles();
  ASSERT_EQ(circles.size(), 9u);
  const ObstacleTerm obs(circles);
  const VehControl u(0.2, 0.0);
  auto closed_form = [&](const VectorXd& x, int self) {
    double sum = 0.0;
    for (const Circle& c : circles) {
      const double d = std::hypot(x(kNx * self) - c.cx, x(kNx * self + 1) - c.cy);
      const double m = std::min(d - c.radius, 0.0);
      sum += std::exp(m * m);
    }
    return sum;
  };
  // car 1 at (52, 1.5): inside the circles at x = 50 and 53.5;
  // car 2 at (57.8, 5.9): inside the circle at x = 57 only
  const VectorXd x = two_cars(52.0, 1.5, 0.2, 2.0, 57.8, 5.9, -0.1, 2.5);
  for (int self = 0; self < 2; ++self) {
    check_term(obs, x, u, self, "inside, self " + std::to_string(self));
    EXPECT_NEAR(obs.value(x, u, self), closed_form(x, self), 1e-10);
  }
  // far from the station every circle contributes exactly 1
  const VectorXd far = two_cars(10.0, 3.5, 0.0, 3.0, 20.0, 0.0, 0.0, 3.0);
  EXPECT_DOUBLE_EQ(obs.value(far, u, 0), 9.0);
  check_term(obs, far, u, 0, "outside", false);
}

// -------------------------------------------------------- the full player cost

TEST(PlayerCost, E1TermsAndWeightsFollowModelMd) {
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  const PlayerCost pc = player_cost(s, 0, 1);
  std::map<std::string, double> w;
  int count = 0;
  for (const auto& [weight, term] : pc.terms()) {
    w[term->name()] += weight;
    ++count;
  }
  EXPECT_EQ(count, 12);
  EXPECT_DOUBLE_EQ(w["heading"], 1.0);
  EXPECT_DOUBLE_EQ(w["speed"], 1.0);
  EXPECT_DOUBLE_EQ(w["road_lower"], 50.0);
  EXPECT_DOUBLE_EQ(w["road_upper"], 50.0);
  EXPECT_DOUBLE_EQ(w["min_speed"], 50.0);
  EXPECT_DOUBLE_EQ(w["proximity"], 150.0);
  EXPECT_DOUBLE_EQ(w["obstacles"], 150.0);
  EXPECT_DOUBLE_EQ(w["steer"], 10.0);
  EXPECT_DOUBLE_EQ(w["accel"], 1.0);
  EXPECT_DOUBLE_EQ(w["accel_box"], 50.0);
  EXPECT_DOUBLE_EQ(w["steer_box"], 50.0);
  EXPECT_DOUBLE_EQ(w["lane"], 15.0);
}

TEST(PlayerCost, E1ValueAtAPointEqualsTheModelMdSum) {
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  // car 1 at (40, 5.5, 0.1, 2.6), car 2 at (44, 2, 0, 3.2): 5.32 m apart; no
  // edge, speed or obstacle term active; lane active (px >= 30)
  const VectorXd x = two_cars(40.0, 5.5, 0.1, 2.6, 44.0, 2.0, 0.0, 3.2);
  const VehControl u(0.4, -0.06);
  const double d = std::hypot(4.0, 3.5);
  auto box = [](double v, double lo, double hi) {
    return (std::exp(5.0 * (v - hi)) - 1.0) + (std::exp(5.0 * (lo - v)) - 1.0);
  };
  const double common = 0.1 * 0.1 + (2.6 - 3.0) * (2.6 - 3.0) + 50.0 * 0.0 + 50.0 * 0.0 +
                        50.0 * 0.0 + 150.0 * 2.0 * std::exp((d - 7.0) * (d - 7.0)) + 150.0 * 9.0 +
                        10.0 * 0.06 * 0.06 + 1.0 * 0.4 * 0.4 + 50.0 * box(0.4, -2.0, 1.0) +
                        50.0 * box(-0.06, -0.1, 0.1);
  EXPECT_NEAR(player_cost(s, 0, 0).value(x, u, 0), common + 15.0 * 1.5 * 1.5, 1e-9);
  EXPECT_NEAR(player_cost(s, 0, 1).value(x, u, 0), common + 15.0 * 5.5 * 5.5, 1e-9);
}

TEST(PlayerCost, E1QuadratiseMatchesFiniteDifferences) {
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  struct Case {
    VectorXd x;
    VehControl u;
    std::string what;
  };
  const std::vector<Case> cases{
      // car 1 inside two station circles, below v_min, lane active; car 2
      // below the lower road edge and 4.7 m from car 1
      {two_cars(52.0, 1.5, 0.15, 1.5, 56.0, -2.0, -0.2, 2.4), VehControl(0.5, -0.07),
       "inside circles / below road"},
      // car 2 above the upper road edge, both past px_lb, 5 m apart
      {two_cars(35.0, 6.0, -0.3, 3.4, 38.0, 10.0 - 0.9, 0.25, 1.7), VehControl(-1.2, 0.08),
       "above road"},
      // the initial E1 state: lane costs off, cars 5.83 m apart
      {two_cars(0.0, 5.0, 0.0, 3.0, 5.0, 2.0, 0.0, 3.0), VehControl(0.0, 0.0), "E1 x0"},
  };
  for (const Case& c : cases) {
    for (int self = 0; self < 2; ++self) {
      for (int option = 0; option < 2; ++option) {
        const PlayerCost pc = player_cost(s, self, option);
        const int nx = static_cast<int>(c.x.size());
        // garbage in the outputs: quadratise must SET them
        VectorXd lx = VectorXd::Constant(nx, 7.0);
        MatrixXd lxx = MatrixXd::Constant(nx, nx, -3.0);
        VehControl lu(5.0, 5.0);
        Mat2 luu = Mat2::Constant(9.0);
        const double v = pc.quadratise(c.x, c.u, self, QuadRefs{lx, lxx, lu, luu});
        EXPECT_NEAR(v, pc.value(c.x, c.u, self), 1e-10 * (1.0 + std::abs(v)));
        VectorXd grad(nx + kNu);
        grad << lx, lu;
        MatrixXd hess = MatrixXd::Zero(nx + kNu, nx + kNu);
        hess.topLeftCorner(nx, nx) = lxx;
        hess.bottomRightCorner(kNu, kNu) = luu;
        const StackedFn f = [&](const VectorXd& y) {
          return pc.value(y.head(nx), VehControl(y.tail<kNu>()), self);
        };
        compare_with_fd(
            f, stack(c.x, c.u), grad, hess,
            c.what + ", player " + std::to_string(self) + ", option " + std::to_string(option));
      }
    }
  }
}


TEST(PlayerCost, RewardFormAddsTheSameCentringTermForEveryBooth) {
  Scenario s = load_shipped("e1_homogeneous.yaml");
  auto centring = [](const PlayerCost& pc) {
    double w = 0.0;
    for (const auto& [weight, term] : pc.terms()) {
      if (term->name() == "lane_centering") w += weight;
    }
    return w;
  };
  // the authors' tracking form: no centring term, whatever the setting
  s.costs.lane_centering = 0.7;
  EXPECT_EQ(centring(player_cost(s, 0, 0)), 0.0);
  // the reward form: c (py - booth_y)^2 beside the reward, once px >= px_lb
  s.costs.lane_form = LaneCostForm::Reward;
  EXPECT_EQ(centring(player_cost(s, 0, 0)), 0.7);
  EXPECT_EQ(centring(player_cost(s, 1, 1)), 0.7);
  const VectorXd x = two_cars(40.0, 5.0, 0.0, 3.0, 44.0, 2.0, 0.0, 3.0);
  const VehControl u(0.0, 0.0);
  Scenario off = s;
  off.costs.lane_centering = 0.0;
  // booth 1 at y = 7: 2 m away
  EXPECT_NEAR(player_cost(s, 0, 0).value(x, u, 0) - player_cost(off, 0, 0).value(x, u, 0),
              0.7 * 4.0, 1e-9);
  // before px_lb the centring is off like the lane reward
  const VectorXd early = two_cars(10.0, 5.0, 0.0, 3.0, 14.0, 2.0, 0.0, 3.0);
  EXPECT_NEAR(player_cost(s, 0, 0).value(early, u, 0), player_cost(off, 0, 0).value(early, u, 0),
              1e-12);
}

}  // namespace
// ------------------------------------------------------------- StageCost

// Bitwise equality (== on every entry, so -0 == +0) of the flat StageCost
// with PlayerCost, at random states over the whole road and at points inside
// station circles and close to other cars, for every shipped cost form.
void expect_stage_cost_equals_player_cost(const Scenario& s, int samples, unsigned seed) {
  const int n = s.num_vehicles();
  const int nx = kNx * n;
  const GameSpec spec = game_spec(s);
  const std::vector<Circle> circles = s.geometry.all_circles();
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int t = 0; t < samples; ++t) {
    VectorXd x(nx);
    for (int i = 0; i < n; ++i) {
      x(kNx * i + PX) = -5.0 + 100.0 * U(gen);
      x(kNx * i + PY) = s.geometry.road_y_min - 2.0 +
                        (s.geometry.road_y_max - s.geometry.road_y_min + 4.0) * U(gen);
      x(kNx * i + PHI) = -0.6 + 1.2 * U(gen);
      x(kNx * i + V) = -0.5 + 5.0 * U(gen);
    }
    if (t % 3 == 1 && !circles.empty()) {  // car 0 inside (or at the rim of) a circle
      const Circle& c = circles[gen() % circles.size()];
      x(PX) = c.cx + c.radius * (2.0 * U(gen) - 1.0);
      x(PY) = c.cy + c.radius * (2.0 * U(gen) - 1.0);
    }
    if (t % 3 == 2 && n > 1) {  // car 1 close to car 0
      x(kNx + PX) = x(PX) + 3.0 * (2.0 * U(gen) - 1.0);
      x(kNx + PY) = x(PY) + 3.0 * (2.0 * U(gen) - 1.0);
    }
    if (t % 7 == 3 && !circles.empty()) x(PX) = circles[0].cx + circles[0].radius;  // a rim
    const VehControl u(-3.0 + 5.0 * U(gen), -0.2 + 0.4 * U(gen));
    for (int i = 0; i < n; ++i) {
      for (const PlayerCost& pc : spec.option_costs[i]) {
        const StageCost sc(pc);
        ASSERT_TRUE(sc.flat());
        EXPECT_EQ(sc.value(x, u, i), pc.value(x, u, i)) << s.name << " sample " << t;
        VectorXd lx = VectorXd::Constant(nx, 7.0), lx2 = lx;
        MatrixXd lxx = MatrixXd::Constant(nx, nx, -3.0), lxx2 = lxx;
        VehControl lu(5.0, 5.0), lu2 = lu;
        Mat2 luu = Mat2::Constant(9.0), luu2 = luu;
        const double v1 = pc.quadratise(x, u, i, QuadRefs{lx, lxx, lu, luu});
        const double v2 = sc.quadratise(x, u, i, lx2, lxx2, lu2, luu2);
        EXPECT_EQ(v1, v2) << s.name << " sample " << t;
        EXPECT_TRUE(lx == lx2) << s.name << " sample " << t;
        EXPECT_TRUE(lxx == lxx2) << s.name << " sample " << t;
        EXPECT_TRUE(lu == lu2) << s.name << " sample " << t;
        EXPECT_TRUE(luu == luu2) << s.name << " sample " << t;
        // the same from the exponentials value() kept at this (x, u)
        {
          StageCost::Kept kept{};
          EXPECT_EQ(sc.value(x, u, i, kept.data()), pc.value(x, u, i));
          VectorXd lx3 = lx;
          MatrixXd lxx3 = lxx;
          VehControl lu3 = lu;
          Mat2 luu3 = luu;
          EXPECT_EQ(sc.quadratise(x, u, i, lx3, lxx3, lu3, luu3, kept.data()), v1);
          EXPECT_TRUE(lx3 == lx && lxx3 == lxx && lu3 == lu && luu3 == luu)
              << s.name << " sample " << t;
        }
        // the same with the fixed-size types the solver uses
        if (n == 2) {
          const Eigen::Matrix<double, 8, 1> xf = x;
          Eigen::Matrix<double, 8, 1> lxf;
          Eigen::Matrix<double, 8, 8> lxxf;
          EXPECT_EQ(sc.value(xf, u, i), pc.value(x, u, i));
          EXPECT_EQ(sc.quadratise(xf, u, i, lxf, lxxf, lu2, luu2), v1);
          EXPECT_TRUE(lxf == lx && lxxf == lxx);
        }
      }
    }
  }
}

TEST(StageCost, EqualsPlayerCostBitForBitOnEveryShippedScenario) {
  for (const char* f : {"e1_homogeneous.yaml", "e1_homogeneous_robust.yaml",
                        "e2_heterogeneous.yaml", "three_cars.yaml", "three_cars_robust.yaml"}) {
    expect_stage_cost_equals_player_cost(load_shipped(f), 600, 7);
  }
}

TEST(StageCost, RewardFormEqualsPlayerCostBitForBit) {
  Scenario s = load_shipped("e1_homogeneous.yaml");
  s.costs.lane_form = LaneCostForm::Reward;
  s.costs.lane_centering = 0.4;
  expect_stage_cost_equals_player_cost(s, 300, 11);
}

// A term without a flat form: StageCost falls back to the virtual calls.
class ConstantTerm : public CostTerm {
 public:
  std::string name() const override { return "constant"; }
  double value(const XRef&, const VehControl&, int) const override { return 2.0; }
  double accumulate(const XRef&, const VehControl&, int, double, QuadRefs&) const override {
    return 2.0;
  }
};

TEST(StageCost, FallsBackToTheVirtualTermsForAnUnknownTerm) {
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  PlayerCost pc = player_cost(s, 0, 0);
  pc.add(3.0, std::make_shared<ConstantTerm>());
  const StageCost sc(pc);
  EXPECT_FALSE(sc.flat());
  const VectorXd x = two_cars(52.0, 1.5, 0.15, 1.5, 56.0, -2.0, -0.2, 2.4);
  const VehControl u(0.5, -0.07);
  EXPECT_EQ(sc.value(x, u, 0), pc.value(x, u, 0));
  VectorXd lx(8);
  MatrixXd lxx(8, 8);
  VehControl lu;
  Mat2 luu;
  EXPECT_EQ(sc.quadratise(x, u, 0, lx, lxx, lu, luu), pc.value(x, u, 0));
}

// The flat form's gradient and Hessian against finite differences of its own
// value, at the E1 points of the PlayerCost test and inside station circles
// of the three-car station.
TEST(StageCost, QuadratiseMatchesFiniteDifferences) {
  for (const char* f : {"e1_homogeneous.yaml", "three_cars.yaml"}) {
    const Scenario s = load_shipped(f);
    const int n = s.num_vehicles();
    const int nx = kNx * n;
    const std::vector<Circle> circles = s.geometry.all_circles();
    std::mt19937 gen(5);
    std::uniform_real_distribution<double> U(-1.0, 1.0);
    for (int t = 0; t < 6; ++t) {
      VectorXd x(nx);
      for (int i = 0; i < n; ++i) {
        x.segment<kNx>(kNx * i) << 35.0 + 5.0 * i + U(gen), 3.0 + 2.0 * i + U(gen),
            0.2 * U(gen), 1.5 + 0.3 * U(gen);
      }
      const Circle& c = circles[(3 * t) % circles.size()];
      x(PX) = c.cx + 0.6 * c.radius * U(gen);  // car 0 inside a circle
      x(PY) = c.cy + 0.6 * c.radius * U(gen);
      const VehControl u(0.5 * U(gen), 0.08 * U(gen));
      for (int self = 0; self < n; ++self) {
        const StageCost sc(game_spec(s).option_costs[self][t % 2]);
        VectorXd lx(nx);
        MatrixXd lxx(nx, nx);
        VehControl lu;
        Mat2 luu;
        sc.quadratise(x, u, self, lx, lxx, lu, luu);
        VectorXd grad(nx + kNu);
        grad << lx, lu;
        MatrixXd hess = MatrixXd::Zero(nx + kNu, nx + kNu);
        hess.topLeftCorner(nx, nx) = lxx;
        hess.bottomRightCorner(kNu, kNu) = luu;
        const StackedFn fn = [&](const VectorXd& y) {
          return sc.value(y.head(nx), VehControl(y.tail<kNu>()), self);
        };
        compare_with_fd(fn, stack(x, u), grad, hess,
                        std::string(f) + " sample " + std::to_string(t) + " player " +
                            std::to_string(self));
      }
    }
  }
}

}  // namespace og
