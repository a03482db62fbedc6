#include "cost/cost_terms.hpp"

#include <cmath>

namespace og {

// ---------------------------------------------------------------- scalar terms

double ScalarTerm::value(const XRef& x, const VehControl& u, int self) const {
  return active(x, self) ? eval(arg(x, u, self)).f : 0.0;
}

double ScalarTerm::accumulate(const XRef& x, const VehControl& u, int self, double w,
                              QuadRefs& q) const {
  if (!active(x, self)) return 0.0;
  const Scalar3 e = eval(arg(x, u, self));
  if (src_ == Source::State) {
    const int k = kNx * self + index_;
    q.lx(k) += w * e.df;
    q.lxx(k, k) += w * e.ddf;
  } else {
    q.lu(index_) += w * e.df;
    q.luu(index_, index_) += w * e.ddf;
  }
  return e.f;
}

Scalar3 SquareTerm::eval(double s) const { return term_math::square(s, ref_); }

Scalar3 ExpBarrierTerm::eval(double s) const {
  return term_math::exp_barrier(s, limit_, below_);
}

Scalar3 ControlBoxBarrierTerm::eval(double s) const {
  return term_math::control_box(s, hi_, q1_, q2_, span_);
}

Scalar3 LaneRewardTerm::eval(double s) const {
  return term_math::lane_reward(s, ref_, width_);
}

// ------------------------------------------------------------ distance terms

namespace {

using term_math::DistanceDerivs;
using term_math::inside_penalty;
using term_math::through_distance;

Eigen::Vector2d position(const XRef& x, int i) { return {x(kNx * i + PX), x(kNx * i + PY)}; }

}  // namespace

double ProximityTerm::value(const XRef& x, const VehControl&, int self) const {
  const int n = static_cast<int>(x.size()) / kNx;
  const Eigen::Vector2d pi = position(x, self);
  double sum = 0.0;
  for (int j = 0; j < n; ++j) {
    if (j == self) continue;
    sum += 2.0 * inside_penalty((pi - position(x, j)).norm(), d_prox_, cap_).f;
  }
  return sum;
}

double ProximityTerm::accumulate(const XRef& x, const VehControl&, int self, double w,
                                 QuadRefs& q) const {
  const int n = static_cast<int>(x.size()) / kNx;
  const Eigen::Vector2d pi = position(x, self);
  const int a = kNx * self;
  double sum = 0.0;
  for (int j = 0; j < n; ++j) {
    if (j == self) continue;
    const Eigen::Vector2d diff = pi - position(x, j);
    const double d = diff.norm();
    const Scalar3 g = inside_penalty(d, d_prox_, cap_);
    sum += 2.0 * g.f;
    const DistanceDerivs dd = through_distance(diff, d, g);
    const double ww = 2.0 * w;
    const int b = kNx * j;
    // value depends on p_i - p_j: +grad for p_i, -grad for p_j
    q.lx.segment<2>(a) += ww * dd.grad;
    q.lx.segment<2>(b) -= ww * dd.grad;
    q.lxx.block<2, 2>(a, a) += ww * dd.hess;
    q.lxx.block<2, 2>(b, b) += ww * dd.hess;
    q.lxx.block<2, 2>(a, b) -= ww * dd.hess;
    q.lxx.block<2, 2>(b, a) -= ww * dd.hess;
  }
  return sum;
}

double ObstacleTerm::value(const XRef& x, const VehControl&, int self) const {
  const Eigen::Vector2d p = position(x, self);
  double sum = 0.0;
  for (const Circle& c : circles_) {
    const double d2 = (p - Eigen::Vector2d(c.cx, c.cy)).squaredNorm();
    // outside the circle the term is the constant 1: skip the sqrt and exp
    sum += d2 >= c.radius * c.radius ? 1.0 : inside_penalty(std::sqrt(d2), c.radius, 1e300).f;
  }
  return sum;
}

double ObstacleTerm::accumulate(const XRef& x, const VehControl&, int self, double w,
                                QuadRefs& q) const {
  const Eigen::Vector2d p = position(x, self);
  const int a = kNx * self;
  double sum = 0.0;
  for (const Circle& c : circles_) {
    const Eigen::Vector2d diff = p - Eigen::Vector2d(c.cx, c.cy);
    const double d = diff.norm();
    const Scalar3 g = inside_penalty(d, c.radius, 1e300);
    sum += g.f;
    const DistanceDerivs dd = through_distance(diff, d, g);
    q.lx.segment<2>(a) += w * dd.grad;
    q.lxx.block<2, 2>(a, a) += w * dd.hess;
  }
  return sum;
}

}  // namespace og
