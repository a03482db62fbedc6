// Stage-cost terms (model.md section 3): for every type in CostTerm (a typed
// test over its alternatives), the analytic gradient and Hessian
// (term_accumulate) against central finite differences of its value, at
// points where the term is active and away from its kinks, the value against
// the closed form of model.md, and the flat StageCost of the term alone
// against PlayerCost bit for bit; then the full PlayerCost of the E1
// scenario and its flat form.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <map>
#include <random>
#include <stdexcept>
#include <string>
#include <variant>

#include "cost/cost_terms.hpp"
#include "cost/player_cost.hpp"
#include "cost/stage_cost.hpp"
#include "episode/problem.hpp"
#include "scenario/scenario.hpp"
#include "support.hpp"

namespace og {
namespace {

using test::scenario_path;

using Eigen::MatrixXd;
using Eigen::VectorXd;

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

// One term's value on its own.
template <class T>
double value_of(const T& term, const VectorXd& x, const VehControl& u, int self) {
  double keep = 0.0;
  return term_value(term, x, u, self, keep);
}

// Checks one term at (x, u, self): term_accumulate ADDS w * gradient and
// w * Hessian and returns term_value; both agree with finite differences;
// the exponential term_value keeps gives the same bits; and the flat
// StageCost of a cost made of this term alone equals PlayerCost bit for bit.
template <class T>
void check_term(const T& term, const VectorXd& x, const VehControl& u, int self,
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
  const double v_acc = term_accumulate(term, x, u, self, w, lx, lxx, lu, luu, nullptr);
  double keep = 0.0;
  const double v = term_value(term, x, u, self, keep);
  EXPECT_DOUBLE_EQ(v_acc, v) << where;

  // from the kept exponential: the same bits
  {
    VectorXd lx2 = lx0;
    MatrixXd lxx2 = lxx0;
    VehControl lu2 = lu0;
    Mat2 luu2 = luu0;
    EXPECT_EQ(term_accumulate(term, x, u, self, w, lx2, lxx2, lu2, luu2, &keep), v_acc) << where;
    EXPECT_TRUE(lx2 == lx && lxx2 == lxx && lu2 == lu && luu2 == luu) << where;
  }

  VectorXd grad(nx + kNu);
  grad << (lx - lx0) / w, (lu - lu0) / w;
  MatrixXd hess = MatrixXd::Zero(nx + kNu, nx + kNu);
  hess.topLeftCorner(nx, nx) = (lxx - lxx0) / w;
  hess.bottomRightCorner(kNu, kNu) = (luu - luu0) / w;

  const StackedFn f = [&](const VectorXd& y) {
    return value_of(term, y.head(nx), VehControl(y.tail<kNu>()), self);
  };
  compare_with_fd(f, stack(x, u), grad, hess, where);
  if (expect_active) {
    EXPECT_GT(grad.cwiseAbs().maxCoeff() + hess.cwiseAbs().maxCoeff(), 1e-6)
        << "should be active at " << where;
  } else {
    EXPECT_EQ(grad.cwiseAbs().maxCoeff(), 0.0) << where;
    EXPECT_EQ(hess.cwiseAbs().maxCoeff(), 0.0) << where;
  }

  // the term alone, weighted, through PlayerCost and through StageCost
  PlayerCost pc;
  pc.add(w, "alone", term);
  const StageCost sc(pc);
  EXPECT_EQ(pc.value(x, u, self), w * v) << where;
  EXPECT_EQ(sc.value(x, u, self), pc.value(x, u, self)) << where;
  VectorXd plx(nx), slx(nx);
  MatrixXd plxx(nx, nx), slxx(nx, nx);
  VehControl plu, slu;
  Mat2 pluu, sluu;
  const double pv = pc.quadratise(x, u, self, QuadRefs{plx, plxx, plu, pluu});
  EXPECT_EQ(sc.quadratise(x, u, self, slx, slxx, slu, sluu), pv) << where;
  EXPECT_TRUE(plx == slx && plxx == slxx && plu == slu && pluu == sluu) << where;
}

VectorXd two_cars(double px1, double py1, double phi1, double v1, double px2, double py2,
                  double phi2, double v2) {
  VectorXd x(8);
  x << px1, py1, phi1, v1, px2, py2, phi2, v2;
  return x;
}

// ---------------------------------------------------------- every term type

// A term type's test cases: the term, a point (x, u) and player `self`,
// whether the term is active there (the points lie away from its kinks),
// and its closed-form value (model.md section 3) with a tolerance. Every
// CostTerm alternative needs a specialisation: the typed test below runs
// over the alternatives and does not compile without one.
template <class T>
struct Case {
  T term;
  VectorXd x;
  VehControl u;
  int self;
  std::string where;
  bool active;
  double expected;
  double tol;
};
template <class T>
struct TermCases;

template <>
struct TermCases<Square> {
  static constexpr const char* kName = "Square";
  static std::vector<Case<Square>> cases() {
    std::vector<Case<Square>> out;
    const Square heading{.arg = Entry::state(PHI), .ref = 0.0};
    const Square speed{.arg = Entry::state(V), .ref = 3.0};
    const Square steer{.arg = Entry::control(STEER), .ref = 0.0};
    const Square accel{.arg = Entry::control(ACC), .ref = 0.0};
    const VectorXd x = two_cars(12.0, 4.3, 0.21, 2.4, 17.0, 1.1, -0.13, 3.6);
    for (int self = 0; self < 2; ++self) {
      const std::string at = " self " + std::to_string(self);
      const double phi = x(kNx * self + PHI), v = x(kNx * self + V);
      const VehControl u(0.3, -0.04);
      out.push_back({heading, x, u, self, "heading" + at, true, phi * phi, 1e-15});
      out.push_back({speed, x, u, self, "speed" + at, true, (v - 3.0) * (v - 3.0), 1e-15});
      for (const VehControl& uc : {VehControl(0.3, -0.04), VehControl(-1.7, 0.09)}) {
        const std::string atu = at + " u=" + std::to_string(uc(0));
        out.push_back({steer, x, uc, self, "steer" + atu, true, uc(STEER) * uc(STEER), 1e-15});
        out.push_back({accel, x, uc, self, "accel" + atu, true, uc(ACC) * uc(ACC), 1e-15});
      }
    }
    // gated lane tracking: car 1 past px_lb, car 2 before it
    const Square lane{.arg = Entry::state(PY), .ref = 7.0, .gate_px = 30.0};
    const VectorXd xl = two_cars(34.0, 4.6, 0.05, 3.0, 26.0, 1.2, 0.0, 3.1);
    const VehControl ul(0.1, 0.02);
    out.push_back(
        {lane, xl, ul, 0, "lane, px 34 (active)", true, (4.6 - 7.0) * (4.6 - 7.0), 1e-14});
    out.push_back({lane, xl, ul, 1, "lane, px 26 (inactive)", false, 0.0, 0.0});
    return out;
  }
};

template <>
struct TermCases<ExpBarrier> {
  static constexpr const char* kName = "ExpBarrier";
  static std::vector<Case<ExpBarrier>> cases() {
    using Side = ExpBarrier::Side;
    const ExpBarrier lower{.arg = Entry::state(PY), .limit = -1.5, .beyond = Side::Below};
    const ExpBarrier upper{.arg = Entry::state(PY), .limit = 8.5, .beyond = Side::Above};
    const ExpBarrier vmin{.arg = Entry::state(V), .limit = 2.0, .beyond = Side::Below};
    const VectorXd xl = two_cars(10.0, -2.3, 0.1, 3.0, 14.0, 0.5, 0.0, 3.0);
    const VectorXd xu = two_cars(10.0, 7.0, 0.1, 3.0, 14.0, 9.6, -0.2, 3.0);
    const VectorXd xv = two_cars(10.0, 3.0, 0.1, 1.2, 14.0, 1.0, 0.0, 2.7);
    return {
        {lower, xl, VehControl(0.0, 0.0), 0, "road_lower, py -2.3", true, std::exp(0.8 * 0.8),
         1e-12},
        // above the lower edge: exactly zero
        {lower, xl, VehControl(0.0, 0.0), 1, "road_lower, py 0.5", false, 0.0, 0.0},
        {upper, xu, VehControl(0.2, -0.03), 1, "road_upper, py 9.6", true, std::exp(1.1 * 1.1),
         1e-12},
        {upper, xu, VehControl(0.2, -0.03), 0, "road_upper, py 7.0", false, 0.0, 0.0},
        {vmin, xv, VehControl(-0.5, 0.0), 0, "min_speed, v 1.2", true, std::exp(0.8 * 0.8), 1e-12},
        {vmin, xv, VehControl(-0.5, 0.0), 1, "min_speed, v 2.7", false, 0.0, 0.0},
    };
  }
};

template <>
struct TermCases<ControlBox> {
  static constexpr const char* kName = "ControlBox";
  static std::vector<Case<ControlBox>> cases() {
    const ControlBox accel_box(
        {.arg = Entry::control(ACC), .lo = -2.0, .hi = 1.0, .q1 = 1.0, .q2 = 5.0});
    const ControlBox steer_box(
        {.arg = Entry::control(STEER), .lo = -0.1, .hi = 0.1, .q1 = 1.0, .q2 = 5.0});
    const VectorXd x = two_cars(10.0, 3.0, 0.1, 3.0, 14.0, 1.0, 0.0, 2.7);
    std::vector<Case<ControlBox>> out;
    for (const VehControl& u : {VehControl(0.0, 0.0), VehControl(0.9, -0.095),
                                VehControl(-1.95, 0.08), VehControl(1.2, 0.13)}) {
      const std::string at = " u=(" + std::to_string(u(0)) + "," + std::to_string(u(1)) + ")";
      const double a = u(ACC), d = u(STEER);
      out.push_back({accel_box, x, u, 0, "accel_box" + at, true,
                     (std::exp(5.0 * (a - 1.0)) - 1.0) + (std::exp(5.0 * (-2.0 - a)) - 1.0),
                     1e-12});
      out.push_back({steer_box, x, u, 1, "steer_box" + at, true,
                     (std::exp(5.0 * (d - 0.1)) - 1.0) + (std::exp(5.0 * (-0.1 - d)) - 1.0),
                     1e-12});
    }
    return out;
  }
};

template <>
struct TermCases<LaneReward> {
  static constexpr const char* kName = "LaneReward";
  static std::vector<Case<LaneReward>> cases() {
    const LaneReward reward{.arg = Entry::state(PY), .ref = 7.0, .width = 1.5, .gate_px = 30.0};
    const VehControl u(0.0, 0.01);
    std::vector<Case<LaneReward>> out;
    for (double py : {7.0, 6.2, 4.9, 8.8, 2.0}) {
      const VectorXd x = two_cars(40.0, py, 0.05, 3.0, 20.0, py, 0.0, 3.0);
      const double r = (py - 7.0) / 1.5;
      const std::string at = "py " + std::to_string(py);
      out.push_back({reward, x, u, 0, at, true, -std::exp(-r * r), 1e-14});
      out.push_back({reward, x, u, 1, at + ", px 20 (inactive)", false, 0.0, 0.0});
    }
    return out;
  }
};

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

template <>
struct TermCases<Proximity> {
  static constexpr const char* kName = "Proximity";
  static std::vector<Case<Proximity>> cases() {
    const Proximity prox{.d_prox = 7.0, .cap = 1e5};
    std::vector<Case<Proximity>> out;
    // two cars at distance 5: inside d_prox, the capped region starts below about 3.6
    const VectorXd x2 = two_cars(20.0, 3.0, 0.1, 3.0, 24.0, 6.0, -0.1, 2.5);
    for (int self = 0; self < 2; ++self) {
      out.push_back({prox, x2, VehControl(0.1, 0.0), self, "2 cars, self " + std::to_string(self),
                     true, proximity_closed_form(x2, self, 7.0, 1e5), 1e-9});
    }
    // three cars, pairwise distances 4.27, 4.46, 3.68: every pair inside
    // d_prox, none capped
    VectorXd x3(12);
    x3 << 0.0, 0.0, 0.1, 3.0, 4.0, 1.5, -0.2, 2.0, 1.5, 4.2, 0.3, 3.5;
    // the same with car 3 far away: only the close pair contributes
    VectorXd far = x3;
    far.segment<2>(8) << 40.0, 4.0;
    for (int self = 0; self < 3; ++self) {
      const std::string at = ", self " + std::to_string(self);
      out.push_back({prox, x3, VehControl(0.0, 0.05), self, "3 cars" + at, true,
                     proximity_closed_form(x3, self, 7.0, 1e5), 1e-6});
      // car 3 itself: two inactive pairs, 2 * 1 each
      out.push_back({prox, far, VehControl(0.0, 0.05), self, "3 cars, car 3 far" + at, self != 2,
                     self == 2 ? 4.0 : proximity_closed_form(far, self, 7.0, 1e5), 1e-9});
    }
    // distance 2.5: exp(4.5^2) > 1e5, the pair's value is the cap
    out.push_back({prox, two_cars(20.0, 3.0, 0.0, 3.0, 22.5, 3.0, 0.0, 3.0), VehControl(0.0, 0.0),
                   0, "capped", false, 2.0e5, 0.0});
    return out;
  }
};

std::vector<Circle> e1_circles() {
  return load_scenario_file(scenario_path("e1_homogeneous.yaml")).geometry.all_circles();
}

// sum over the circles of exp(min(dist - radius, 0)^2), written out
double obstacles_closed_form(const std::vector<Circle>& circles, const VectorXd& x, int self) {
  double sum = 0.0;
  for (const Circle& c : circles) {
    const double d = std::hypot(x(kNx * self) - c.cx, x(kNx * self + 1) - c.cy);
    const double m = std::min(d - c.radius, 0.0);
    sum += std::exp(m * m);
  }
  return sum;
}

template <>
struct TermCases<Obstacles> {
  static constexpr const char* kName = "Obstacles";
  static std::vector<Case<Obstacles>> cases() {
    const std::vector<Circle> circles = e1_circles();
    const Obstacles obs(circles);
    const VehControl u(0.2, 0.0);
    // car 1 at (52, 1.5): inside the circles at x = 50 and 53.5;
    // car 2 at (57.8, 5.9): inside the circle at x = 57 only
    const VectorXd x = two_cars(52.0, 1.5, 0.2, 2.0, 57.8, 5.9, -0.1, 2.5);
    // far from the station every circle contributes exactly 1
    const VectorXd far = two_cars(10.0, 3.5, 0.0, 3.0, 20.0, 0.0, 0.0, 3.0);
    return {
        {obs, x, u, 0, "inside two, self 0", true, obstacles_closed_form(circles, x, 0), 1e-10},
        {obs, x, u, 1, "inside one, self 1", true, obstacles_closed_form(circles, x, 1), 1e-10},
        {obs, far, u, 0, "outside", false, static_cast<double>(circles.size()), 0.0},
    };
  }
};

template <class V>
struct GtestTypesOf;
template <class... Ts>
struct GtestTypesOf<std::variant<Ts...>> {
  using type = ::testing::Types<Ts...>;
};
struct TermTypeName {
  template <class T>
  static std::string GetName(int) {
    return TermCases<T>::kName;
  }
};

template <class T>
class EveryCostTerm : public ::testing::Test {};
TYPED_TEST_SUITE(EveryCostTerm, GtestTypesOf<CostTerm>::type, TermTypeName);

TYPED_TEST(EveryCostTerm, MatchesFiniteDifferencesAndItsClosedForm) {
  const auto cases = TermCases<TypeParam>::cases();
  ASSERT_FALSE(cases.empty());
  int active = 0;
  for (const auto& c : cases) {
    check_term(c.term, c.x, c.u, c.self, c.where, c.active);
    EXPECT_NEAR(value_of(c.term, c.x, c.u, c.self), c.expected, c.tol) << c.where;
    active += c.active;
  }
  EXPECT_GT(active, 0) << "no case where the term is active";
}

// ---------------------------------------------------- properties of one term

TEST(Proximity, CouplesTheCarsThroughTheirPositionsOnly) {
  const Proximity prox{.d_prox = 7.0, .cap = 1e5};
  const VectorXd x = two_cars(20.0, 3.0, 0.1, 3.0, 24.0, 6.0, -0.1, 2.5);
  const VehControl u(0.1, 0.0);
  VectorXd lx = VectorXd::Zero(8);
  MatrixXd lxx = MatrixXd::Zero(8, 8);
  VehControl lu = VehControl::Zero();
  Mat2 luu = Mat2::Zero();
  term_accumulate(prox, x, u, 0, 1.0, lx, lxx, lu, luu, nullptr);
  // the cross-car block of the Hessian is nonzero (the cost couples the cars)
  EXPECT_GT((lxx.block<2, 2>(0, 4).cwiseAbs().maxCoeff()), 1.0);
  // the proximity cost depends on the positions only
  EXPECT_EQ(lxx.col(PHI).cwiseAbs().maxCoeff() + lxx.col(V).cwiseAbs().maxCoeff(), 0.0);
}

// The sorted-x search of Obstacles against the plain sum over every circle,
// bit for bit: the value (1 outside a circle, no sqrt or exp) and the
// derivatives (each circle through inside_penalty and through_distance).
TEST(Obstacles, SortedSearchEqualsThePlainSumBitForBit) {
  const std::vector<Circle> circles = e1_circles();
  ASSERT_EQ(circles.size(), 9u);
  const Obstacles obs(circles);
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int t = 0; t < 2000; ++t) {
    VectorXd x = two_cars(-5.0 + 100.0 * U(gen), -2.0 + 11.0 * U(gen), 0.0, 3.0,
                          -5.0 + 100.0 * U(gen), -2.0 + 11.0 * U(gen), 0.0, 3.0);
    if (t % 2 == 1) {  // car 0 inside (or at the rim of) a circle
      const Circle& c = circles[gen() % circles.size()];
      x(PX) = c.cx + c.radius * (2.0 * U(gen) - 1.0);
      x(PY) = c.cy + c.radius * (2.0 * U(gen) - 1.0);
    }
    if (t % 7 == 3) x(PX) = circles[0].cx + circles[0].radius;  // a rim
    double value = 0.0, acc = 0.0;
    Eigen::Vector2d grad = Eigen::Vector2d::Zero();
    Eigen::Matrix2d hess = Eigen::Matrix2d::Zero();
    const Eigen::Vector2d p(x(PX), x(PY));
    for (const Circle& c : circles) {
      const Eigen::Vector2d diff = p - Eigen::Vector2d(c.cx, c.cy);
      const double d2 = diff.squaredNorm();
      value += d2 >= c.radius * c.radius
                   ? 1.0
                   : term_math::inside_penalty(std::sqrt(d2), c.radius, 1e300).f;
      const double d = diff.norm();
      const Scalar3 g = term_math::inside_penalty(d, c.radius, 1e300);
      acc += g.f;
      const term_math::DistanceDerivs dd = term_math::through_distance(diff, d, g);
      grad += 3.0 * dd.grad;
      hess += 3.0 * dd.hess;
    }
    EXPECT_EQ(obs.value(x, 0), value) << "sample " << t;
    VectorXd lx = VectorXd::Zero(8);
    MatrixXd lxx = MatrixXd::Zero(8, 8);
    EXPECT_EQ(obs.accumulate(x, 0, 3.0, lx, lxx), acc) << "sample " << t;
    EXPECT_TRUE((lx.head<2>() == grad && lxx.topLeftCorner<2, 2>() == hess)) << "sample " << t;
  }
}

// A type that is neither a scalar nor a field term is not a cost term (the
// CostTerm list refuses it at compile time).
struct NotATerm {
  double value_at(double) const { return 0.0; }
};
static_assert(!ScalarCostTerm<NotATerm> && !FieldCostTerm<NotATerm>);
static_assert(ScalarCostTerm<Square> && FieldCostTerm<Obstacles>);

TEST(PlayerCost, RefusesMoreTermsThanTheFlatFormHolds) {
  PlayerCost pc;
  for (int k = 0; k < PlayerCost::kMaxTerms; ++k) {
    pc.add(1.0, std::to_string(k), Square{.arg = Entry::state(V), .ref = 3.0});
  }
  EXPECT_THROW(pc.add(1.0, "one too many", Square{}), std::length_error);
  EXPECT_EQ(static_cast<int>(pc.terms().size()), PlayerCost::kMaxTerms);
}

// -------------------------------------------------------- the full player cost

TEST(PlayerCost, E1TermsAndWeightsFollowModelMd) {
  const Scenario s = load_scenario_file(scenario_path("e1_homogeneous.yaml"));
  const PlayerCost pc = player_cost(s, 0, 1);
  std::map<std::string, double> w;
  int count = 0;
  for (const WeightedTerm& t : pc.terms()) {
    w[t.name] += t.weight;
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
  const Scenario s = load_scenario_file(scenario_path("e1_homogeneous.yaml"));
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
  const Scenario s = load_scenario_file(scenario_path("e1_homogeneous.yaml"));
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
  Scenario s = load_scenario_file(scenario_path("e1_homogeneous.yaml"));
  auto centring = [](const PlayerCost& pc) {
    double w = 0.0;
    for (const WeightedTerm& t : pc.terms()) {
      if (t.name == "lane_centering") w += t.weight;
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
    expect_stage_cost_equals_player_cost(load_scenario_file(scenario_path(f)), 600, 7);
  }
}

TEST(StageCost, RewardFormEqualsPlayerCostBitForBit) {
  Scenario s = load_scenario_file(scenario_path("e1_homogeneous.yaml"));
  s.costs.lane_form = LaneCostForm::Reward;
  s.costs.lane_centering = 0.4;
  expect_stage_cost_equals_player_cost(s, 300, 11);
}

// The flat form's gradient and Hessian against finite differences of its own
// value, at the E1 points of the PlayerCost test and inside station circles
// of the three-car station.
TEST(StageCost, QuadratiseMatchesFiniteDifferences) {
  for (const char* f : {"e1_homogeneous.yaml", "three_cars.yaml"}) {
    const Scenario s = load_scenario_file(scenario_path(f));
    const int n = s.num_vehicles();
    const int nx = kNx * n;
    const std::vector<Circle> circles = s.geometry.all_circles();
    std::mt19937 gen(5);
    std::uniform_real_distribution<double> U(-1.0, 1.0);
    for (int t = 0; t < 6; ++t) {
      VectorXd x(nx);
      for (int i = 0; i < n; ++i) {
        x.segment<kNx>(kNx * i) << 35.0 + 5.0 * i + U(gen), 3.0 + 2.0 * i + U(gen), 0.2 * U(gen),
            1.5 + 0.3 * U(gen);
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
        compare_with_fd(
            fn, stack(x, u), grad, hess,
            std::string(f) + " sample " + std::to_string(t) + " player " + std::to_string(self));
      }
    }
  }
}

}  // namespace og
