// The stage-cost terms of model.md section 3: one type per term, with named
// parameters and its value, analytic gradient and Hessian. A term is
// unweighted; PlayerCost holds the weights. `CostTerm` (at the end) is the
// closed list of the terms; PlayerCost (the reference sum) and StageCost (the
// solver's flat loops) both evaluate every term through the same members,
// so a term is written once and a type that is not a term does not compile.
//
// Every term sees the joint state x (4N) and the control u of the player
// whose cost it is (`self`); the players' costs do not depend on the other
// players' controls, so there are no cross-control terms.
//
// A term is one of two shapes (the concepts below):
//  - a scalar term, a function f(s) of one entry s of the player's own state
//    or control (`arg`), switched on only once px >= gate_px (the gate
//    itself carries no derivative, as in the authors' lane cost). It gives
//    value_at(s, keep) (the value, with the exponential it took, if any, into
//    `keep`) and derivs_at(s, kept) (f, f', f''; with `kept` from value_at at
//    the same s its exponential is used instead of taken again, the same
//    bits);
//  - a field term, a function of the positions: value(x, self) and
//    accumulate(x, self, w, lx, lxx), which ADDS w * gradient and
//    w * Hessian and returns the unweighted value.
// The arithmetic itself is in term_math.hpp.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <concepts>
#include <memory>
#include <variant>
#include <vector>

#include "cost/term_math.hpp"
#include "model/road.hpp"
#include "model/vehicle.hpp"

// The solver's inner loops rely on these being inlined into them.
#if defined(__GNUC__)
#define OG_COST_INLINE __attribute__((always_inline)) inline
#else
#define OG_COST_INLINE inline
#endif

namespace og {

using Mat2 = Eigen::Matrix2d;

// The entry of the player's own state (PX, PY, PHI, V) or control (ACC,
// STEER) a scalar term reads.
struct Entry {
  enum class Of { State, Control };
  Of of = Of::State;
  int index = 0;
  static constexpr Entry state(int i) { return {Of::State, i}; }
  static constexpr Entry control(int i) { return {Of::Control, i}; }
};

// gate_px of a scalar term that is always on
inline constexpr double kUngated = -1e300;

// ------------------------------------------------------------- scalar terms

// (s - ref)^2: heading (ref 0), speed tracking, lane tracking, a^2, delta^2.
struct Square {
  Entry arg;
  double ref = 0.0;
  double gate_px = kUngated;

  double value_at(double s, double&) const { return term_math::square(s, ref).f; }
  Scalar3 derivs_at(double s, const double*) const { return term_math::square(s, ref); }
};

// exp((s - limit)^2) while s is beyond `limit` (below it for Side::Below),
// else 0: the soft road edges and the minimum speed.
struct ExpBarrier {
  enum class Side { Below, Above };
  Entry arg;
  double limit = 0.0;
  Side beyond = Side::Above;
  double gate_px = kUngated;

  // r = s - limit beyond the limit (NaN counts as beyond, either way)
  bool active(double r) const { return beyond == Side::Below ? !(r >= 0.0) : !(r <= 0.0); }
  double value_at(double s, double& keep) const {
    const double r = s - limit;
    if (!active(r)) return 0.0;
    keep = std::exp(r * r);  // exp_barrier's value
    return keep;
  }
  Scalar3 derivs_at(double s, const double* kept) const {
    const double r = s - limit;
    if (!active(r)) return {};
    return term_math::exp_barrier_from(r, kept ? *kept : std::exp(r * r));
  }
};

// q1 (exp(q2 (s - hi)) - 1) + q1 (exp(q2 (lo - s)) - 1): the soft control
// box, on one entry of the control. (A class: it keeps box_span(lo, hi, q2).)
class ControlBox {
 public:
  struct Box {
    Entry arg;
    double lo = 0.0, hi = 0.0;  // the box
    double q1 = 1.0, q2 = 1.0;  // scale and steepness
    double gate_px = kUngated;
  };
  explicit ControlBox(const Box& b)
      : arg(b.arg), gate_px(b.gate_px), box_(b), span_(term_math::box_span(b.lo, b.hi, b.q2)) {}
  const Box& box() const { return box_; }

  Entry arg;
  double gate_px;

  double value_at(double s, double& keep) const {
    keep = std::exp(box_.q2 * (s - box_.hi));  // control_box's exponential
    return term_math::control_box_from(keep, box_.q1, box_.q2, span_).f;
  }
  Scalar3 derivs_at(double s, const double* kept) const {
    return term_math::control_box_from(kept ? *kept : std::exp(box_.q2 * (s - box_.hi)), box_.q1,
                                       box_.q2, span_);
  }

 private:
  Box box_;
  double span_;
};

// -exp(-((py - ref) / width)^2) once px >= gate_px: a smooth form of the
// paper's target-region reward -1[x in T].
struct LaneReward {
  Entry arg = Entry::state(PY);
  double ref = 0.0;
  double width = 1.0;
  double gate_px = kUngated;

  double value_at(double s, double& keep) const {
    const double r = (s - ref) / width;
    keep = std::exp(-r * r);
    return term_math::lane_reward_from(r, keep, width).f;
  }
  Scalar3 derivs_at(double s, const double* kept) const {
    const double r = (s - ref) / width;
    return term_math::lane_reward_from(r, kept ? *kept : std::exp(-r * r), width);
  }
};

// -------------------------------------------------------------- field terms

// Sum over the other cars j of both ordered pairs (i,j), (j,i):
// 2 min(exp(min(d_ij - d_prox, 0)^2), cap).
struct Proximity {
  double d_prox = 0.0;
  double cap = 1e300;

  template <class X>
  double value(const X& x, int self) const {
    const int n = static_cast<int>(x.size()) / kNx;
    const Eigen::Vector2d pi(x(kNx * self + PX), x(kNx * self + PY));
    double v = 0.0;
    for (int j = 0; j < n; ++j) {
      if (j == self) continue;
      const Eigen::Vector2d pj(x(kNx * j + PX), x(kNx * j + PY));
      v += 2.0 * term_math::inside_penalty((pi - pj).norm(), d_prox, cap).f;
    }
    return v;
  }

  template <class X, class LX, class LXX>
  double accumulate(const X& x, int self, double w, LX& lx, LXX& lxx) const {
    const int n = static_cast<int>(x.size()) / kNx;
    const int a = kNx * self;
    const Eigen::Vector2d pi(x(a + PX), x(a + PY));
    double v = 0.0;
    for (int j = 0; j < n; ++j) {
      if (j == self) continue;
      const Eigen::Vector2d diff = pi - Eigen::Vector2d(x(kNx * j + PX), x(kNx * j + PY));
      const double d = diff.norm();
      const Scalar3 g = term_math::inside_penalty(d, d_prox, cap);
      v += 2.0 * g.f;
      const term_math::DistanceDerivs dd = term_math::through_distance(diff, d, g);
      const double ww = 2.0 * w;
      const int b = kNx * j;
      // value depends on p_i - p_j: +grad for p_i, -grad for p_j
      lx.template segment<2>(a) += ww * dd.grad;
      lx.template segment<2>(b) -= ww * dd.grad;
      lxx.template block<2, 2>(a, a) += ww * dd.hess;
      lxx.template block<2, 2>(b, b) += ww * dd.hess;
      lxx.template block<2, 2>(a, b) -= ww * dd.hess;
      lxx.template block<2, 2>(b, a) -= ww * dd.hess;
    }
    return v;
  }
};

// Sum over the station circles of exp(min(dist - r, 0)^2).
//
// A circle whose centre is farther than its radius from the car in x
// contributes the constant 1 and no derivative; such circles are found by a
// sorted-x search instead of being visited one by one, and their 1s are
// added in the circles' order (exactly: while every addend so far was 1 the
// sum is an integer), so the value is the same bits as the plain sum over
// all circles. (A class: it keeps the circles sorted by x, shared by its
// copies.)
class Obstacles {
 public:
  explicit Obstacles(std::vector<Circle> circles);
  const std::vector<Circle>& circles() const { return index_->circles; }

  template <class X>
  OG_COST_INLINE double value(const X& x, int self) const;
  template <class X, class LX, class LXX>
  OG_COST_INLINE double accumulate(const X& x, int self, double w, LX& lx, LXX& lxx) const;

 private:
  struct Index {
    std::vector<Circle> circles;  // in the given order
    std::vector<double> sorted_cx;
    std::vector<int> order;  // circles[order[s]].cx = sorted_cx[s]
    double reach = 0.0;      // largest radius plus a margin
  };
  // Calls f(i) for the circles that may hold px, in ascending i; every other
  // circle has |px - cx| > radius (by a margin far above rounding), so the
  // car is outside it. Visits them all if px is not a number or too many
  // circles are near.
  template <class F>
  OG_COST_INLINE void for_each_near(double px, F&& f) const;
  // Adds `ones` circles that each contribute exactly 1 to `sum` (see above).
  static void add_unit_values(double& sum, bool& integral, int ones) {
    if (integral) {
      sum += static_cast<double>(ones);
    } else {
      for (int k = 0; k < ones; ++k) sum += 1.0;
    }
  }
  std::shared_ptr<const Index> index_;
};

// ------------------------------------------------------------- the term list

// Every stage-cost term. A new term is one more alternative here (and its
// finite-difference cases in tests/unit/cost_test.cpp, which do not compile
// without them).
using CostTerm = std::variant<Square, ExpBarrier, ControlBox, LaneReward, Proximity, Obstacles>;

template <class T>
concept ScalarCostTerm = requires(const T& t, double s, double& keep, const double* kept) {
  { t.arg } -> std::convertible_to<Entry>;
  { t.gate_px } -> std::convertible_to<double>;
  { t.value_at(s, keep) } -> std::same_as<double>;
  { t.derivs_at(s, kept) } -> std::same_as<Scalar3>;
};

template <class T>
concept FieldCostTerm = requires(const T& t, const Eigen::Matrix<double, 8, 1>& x, double w,
                                 Eigen::Matrix<double, 8, 1>& lx,
                                 Eigen::Matrix<double, 8, 8>& lxx) {
  { t.value(x, 0) } -> std::same_as<double>;
  { t.accumulate(x, 0, w, lx, lxx) } -> std::same_as<double>;
};

template <class V>
inline constexpr bool kAllCostTerms = false;
template <class... Ts>
inline constexpr bool kAllCostTerms<std::variant<Ts...>> = ((ScalarCostTerm<Ts> ||
                                                             FieldCostTerm<Ts>)&&...);
static_assert(kAllCostTerms<CostTerm>,
              "every CostTerm alternative must be a scalar term (arg, gate_px, value_at, "
              "derivs_at) or a field term (value, accumulate): see the head of cost_terms.hpp");

// One term's unweighted value at (x, u). `keep`: where the term's
// exponential goes (for term_accumulate at the same x, u and self).
template <class T, class X>
inline double term_value(const T& t, const X& x, const VehControl& u, int self, double& keep) {
  if constexpr (ScalarCostTerm<T>) {
    if (!(x(kNx * self + PX) >= t.gate_px)) return 0.0;
    const double s = t.arg.of == Entry::Of::State ? x(kNx * self + t.arg.index) : u(t.arg.index);
    return t.value_at(s, keep);
  } else {
    return t.value(x, self);
  }
}

// Adds w * gradient and w * Hessian of one term at (x, u) into lx, lxx (the
// joint state) and lu, luu (the own control) and returns its unweighted
// value. `kept`: the term's exponential from term_value at the same x, u and
// self, or null.
template <class T, class X, class LX, class LXX>
inline double term_accumulate(const T& t, const X& x, const VehControl& u, int self, double w,
                              LX& lx, LXX& lxx, VehControl& lu, Mat2& luu, const double* kept) {
  if constexpr (ScalarCostTerm<T>) {
    const int a = kNx * self;
    if (!(x(a + PX) >= t.gate_px)) return 0.0;
    const int k = t.arg.index;
    if (t.arg.of == Entry::Of::State) {
      const Scalar3 e = t.derivs_at(x(a + k), kept);
      lx(a + k) += w * e.df;
      lxx(a + k, a + k) += w * e.ddf;
      return e.f;
    }
    const Scalar3 e = t.derivs_at(u(k), kept);
    lu(k) += w * e.df;
    luu(k, k) += w * e.ddf;
    return e.f;
  } else {
    return t.accumulate(x, self, w, lx, lxx);
  }
}

// ------------------------------------------------------------ implementation

template <class F>
OG_COST_INLINE void Obstacles::for_each_near(double px, F&& f) const {
  const Index& o = *index_;
  const int total = static_cast<int>(o.circles.size());
  const double reach = o.reach + 1e-12 * std::abs(px);
  const double lo = px - reach, hi = px + reach;
  if (total == 0 || hi < o.sorted_cx.front() || lo > o.sorted_cx.back()) return;  // none near
  constexpr int kMaxNear = 32;
  int idx[kMaxNear];
  int n = -1;
  if (lo == lo && hi == hi) {
    const auto b = std::lower_bound(o.sorted_cx.begin(), o.sorted_cx.end(), lo);
    const auto e = std::upper_bound(b, o.sorted_cx.end(), hi);
    if (e - b <= kMaxNear) {
      n = 0;
      for (auto it = b; it != e; ++it) idx[n++] = o.order[it - o.sorted_cx.begin()];
      std::sort(idx, idx + n);
    }
  }
  if (n < 0) {
    for (int i = 0; i < total; ++i) f(i);
  } else {
    for (int s = 0; s < n; ++s) f(idx[s]);
  }
}

template <class X>
OG_COST_INLINE double Obstacles::value(const X& x, int self) const {
  const std::vector<Circle>& circles = index_->circles;
  const Eigen::Vector2d p(x(kNx * self + PX), x(kNx * self + PY));
  double sum = 0.0;
  bool integral = true;
  int next = 0;
  for_each_near(p(0), [&](int i) {
    const Circle& c = circles[i];
    add_unit_values(sum, integral, i - next);
    next = i + 1;
    const double d2 = (p - Eigen::Vector2d(c.cx, c.cy)).squaredNorm();
    // outside the circle the term is the constant 1: skip the sqrt and exp
    if (d2 >= c.radius * c.radius) {
      add_unit_values(sum, integral, 1);
    } else {
      sum += term_math::inside_penalty(std::sqrt(d2), c.radius, 1e300).f;
      integral = false;
    }
  });
  add_unit_values(sum, integral, static_cast<int>(circles.size()) - next);
  return sum;
}

template <class X, class LX, class LXX>
OG_COST_INLINE double Obstacles::accumulate(const X& x, int self, double w, LX& lx,
                                            LXX& lxx) const {
  const std::vector<Circle>& circles = index_->circles;
  const Eigen::Vector2d p(x(kNx * self + PX), x(kNx * self + PY));
  const int a = kNx * self;
  double sum = 0.0;
  bool integral = true;
  int next = 0;
  // A circle the car is outside of adds w * 0 to the gradient and Hessian
  // entries: that changes nothing but the sign of a zero (-0 + 0 = +0), and
  // only the first of a run does even that.
  const auto outside = [&](int count) {
    add_unit_values(sum, integral, count);
    if (count > 0) {
      const Eigen::Vector2d zg = w * Eigen::Vector2d::Zero();
      const Eigen::Matrix2d zh = w * Eigen::Matrix2d::Zero();
      lx.template segment<2>(a) += zg;
      lxx.template block<2, 2>(a, a) += zh;
    }
  };
  for_each_near(p(0), [&](int i) {
    const Circle& c = circles[i];
    outside(i - next);
    next = i + 1;
    const Eigen::Vector2d diff = p - Eigen::Vector2d(c.cx, c.cy);
    const double d = diff.norm();
    const Scalar3 g = term_math::inside_penalty(d, c.radius, 1e300);
    if (g.f == 1.0 && g.df == 0.0 && g.ddf == 0.0) {
      outside(1);
      return;
    }
    sum += g.f;
    integral = false;
    const term_math::DistanceDerivs dd = term_math::through_distance(diff, d, g);
    lx.template segment<2>(a) += w * dd.grad;
    lxx.template block<2, 2>(a, a) += w * dd.hess;
  });
  outside(static_cast<int>(circles.size()) - next);
  return sum;
}

}  // namespace og
