// The arithmetic of the stage-cost terms (model.md section 3), written once:
// the term types (cost_terms.hpp) call these, and both the reference sum
// (player_cost.hpp) and the flat StageCost the solver evaluates
// (stage_cost.hpp) call the term types, so the two give the same bits.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace og {

// Value, first and second derivative of a function of one variable.
struct Scalar3 {
  double f = 0.0, df = 0.0, ddf = 0.0;
};

namespace term_math {

// (s - ref)^2
inline Scalar3 square(double s, double ref) {
  const double r = s - ref;
  return {r * r, 2.0 * r, 2.0};
}

// exp((s - limit)^2) while s is beyond `limit` (below it if `below`), else 0
// (exp_barrier_from: the same from r = s - limit beyond the limit and
// f = exp(r * r) already at hand)
inline Scalar3 exp_barrier_from(double r, double f) {
  return {f, 2.0 * r * f, (2.0 + 4.0 * r * r) * f};
}
inline Scalar3 exp_barrier(double s, double limit, bool below) {
  const double r = s - limit;
  if (below ? r >= 0.0 : r <= 0.0) return {};
  return exp_barrier_from(r, std::exp(r * r));
}

// exp(q2 (lo - hi)): the constant that turns one exponential of the control
// box into the other (control_box's `span`)
inline double box_span(double lo, double hi, double q2) { return std::exp(q2 * (lo - hi)); }

// q1 (exp(q2 (s - hi)) - 1) + q1 (exp(q2 (lo - s)) - 1), with span =
// box_span(lo, hi, q2): exp(q2 (lo - s)) = span / exp(q2 (s - hi)), one
// exponential instead of two (accurate to rounding while q2 |s - hi| < 700,
// far beyond any control the box lets through)
// (control_box_from: the same from eh = exp(q2 (s - hi)) already at hand)
inline Scalar3 control_box_from(double eh, double q1, double q2, double span) {
  const double el = span / eh;
  return {q1 * (eh - 1.0) + q1 * (el - 1.0), q1 * q2 * (eh - el), q1 * q2 * q2 * (eh + el)};
}
inline Scalar3 control_box(double s, double hi, double q1, double q2, double span) {
  return control_box_from(std::exp(q2 * (s - hi)), q1, q2, span);
}

// -exp(-((s - ref) / width)^2)
// (lane_reward_from: the same from r = (s - ref) / width and g = exp(-r^2)
// already at hand)
inline Scalar3 lane_reward_from(double r, double g, double width) {
  // f = -g, f' = 2 r g / width, f'' = (2 - 4 r^2) g / width^2
  return {-g, 2.0 * r * g / width, (2.0 - 4.0 * r * r) * g / (width * width)};
}
inline Scalar3 lane_reward(double s, double ref, double width) {
  const double r = (s - ref) / width;
  return lane_reward_from(r, std::exp(-r * r), width);
}

// exp(min(d - r, 0)^2) as a function of the distance d, capped at `cap`
// (a capped value is constant, so its derivatives are zero).
inline Scalar3 inside_penalty(double d, double r, double cap) {
  const double m = d - r;
  if (m >= 0.0) return {1.0, 0.0, 0.0};
  const double f = std::exp(m * m);
  if (f > cap) return {cap, 0.0, 0.0};
  return {f, 2.0 * m * f, (2.0 + 4.0 * m * m) * f};
}

struct DistanceDerivs {
  Eigen::Vector2d grad;  // d value / d p
  Eigen::Matrix2d hess;  // d^2 value / d p^2
};

// Chain rule from d = |p - c| to p for a function g(d).
inline DistanceDerivs through_distance(const Eigen::Vector2d& diff, double d, const Scalar3& g) {
  DistanceDerivs out{Eigen::Vector2d::Zero(), Eigen::Matrix2d::Zero()};
  if (d < 1e-12 || (g.df == 0.0 && g.ddf == 0.0)) return out;
  const Eigen::Vector2d n = diff / d;
  const Eigen::Matrix2d nn = n * n.transpose();
  out.grad = g.df * n;
  out.hess = g.ddf * nn + (g.df / d) * (Eigen::Matrix2d::Identity() - nn);
  return out;
}

}  // namespace term_math
}  // namespace og
