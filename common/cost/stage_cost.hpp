// A player's stage cost in flat form for the solver's inner loops: the terms
// of a PlayerCost as plain records evaluated by a switch (no virtual call, no
// Eigen::Ref, no allocation), templated on the state vector and matrix types
// so the iLQ engine's fixed-size vectors are read directly.
//
// It gives the same bits as PlayerCost: the terms are visited in the same
// order, through the same arithmetic (term_math.hpp), with the same
// summation order. One shortcut is exact too: a station circle whose centre
// is farther than its radius from the car in x contributes the constant 1
// and no derivative; such circles are found by a sorted-x search instead of
// being visited one by one (their 1s are added in the same order).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "cost/player_cost.hpp"
#include "cost/term_math.hpp"

#if defined(__GNUC__)
#define OG_STAGE_INLINE __attribute__((always_inline)) inline
#else
#define OG_STAGE_INLINE inline
#endif

namespace og {

class StageCost {
 public:
  StageCost() = default;
  explicit StageCost(const PlayerCost& pc);

  static constexpr int kMaxFlatTerms = 64;
  // What value() keeps of its exponentials for a quadratise() at the same
  // (x, u): per term (by its place), the exponential of a barrier, control
  // box or lane reward that was active.
  using Kept = std::array<double, kMaxFlatTerms>;

  // PlayerCost::value. With `keep`, each term's exponential also goes there
  // (for quadratise at the same x, u and self).
  template <class X>
  double value(const X& x, const VehControl& u, int self, double* keep = nullptr) const;

  // PlayerCost::quadratise: sets lx, lxx, lu, luu to the gradient and
  // Hessian at (x, u) and returns the value. With `kept` from value() at
  // the same x, u and self, its exponentials are used instead of evaluated
  // again (the same bits: the same exp of the same argument).
  template <class X, class LX, class LXX>
  double quadratise(const X& x, const VehControl& u, int self, LX& lx, LXX& lxx, VehControl& lu,
                    Mat2& luu, const double* kept = nullptr) const;

  // false: some term has no flat form (or there are more than
  // kMaxFlatTerms) and the virtual calls are used
  bool flat() const { return fallback_.terms().empty(); }

 private:
  struct Term {
    TermSpec::Kind kind;
    double w;
    bool from_state;
    int index;
    double gate_px;
    double a, b, c, d;
    double e;  // ControlBox: box_span(a, b, d)
    bool below;
    int obstacles;  // index into obstacles_
  };
  struct Obstacles {
    std::vector<Circle> circles;  // in the term's order
    std::vector<double> sorted_cx;
    std::vector<int> order;  // circles[order[s]].cx = sorted_cx[s]
    double reach = 0.0;      // largest radius plus a margin
  };

  // the value of scalar term t at s, with the exponential it took (if any)
  // into `e`
  OG_STAGE_INLINE static double scalar_value(const Term& t, double s, double& e) {
    switch (t.kind) {
      case TermSpec::Kind::Square: return term_math::square(s, t.a).f;
      case TermSpec::Kind::ExpBarrier: {
        const double r = s - t.a;
        if (t.below ? r >= 0.0 : r <= 0.0) return 0.0;
        e = std::exp(r * r);
        return e;
      }
      case TermSpec::Kind::ControlBox:
        e = std::exp(t.d * (s - t.b));
        return term_math::control_box_from(e, t.c, t.d, t.e).f;
      default: {
        const double r = (s - t.a) / t.b;
        e = std::exp(-r * r);
        return term_math::lane_reward_from(r, e, t.b).f;
      }
    }
  }
  // Calls f(i) for the circles that may hold px, in ascending i; every other
  // circle has |px - cx| > radius (by a margin far above rounding), so the
  // car is outside it. Visits them all if px is not a number or too many
  // circles are near.
  template <class F>
  static void for_each_near(const Obstacles& o, double px, F&& f) {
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
  double obstacles_value(const Obstacles& o, const X& x, int self) const;
  template <class X, class LX, class LXX>
  double obstacles_accumulate(const Obstacles& o, const X& x, int self, double w, LX& lx,
                              LXX& lxx) const;

  // value(): the terms by kind (pos = the term's place in terms_)
  // (w: the term's weight; value() forms w * value in the kind's loop)
  struct SquareOnState {
    int pos, index;
    double ref, gate_px, w;
  };
  struct SquareOnControl {
    int pos, index;
    double ref, gate_px, w;
  };
  struct BarrierOnState {
    int pos, index;
    double limit, gate_px, w;
    double sign;  // -1 for a limit from below, +1 from above
  };
  struct BoxOnControl {
    int pos, index;
    double hi, q1, q2, span, gate_px, w;
  };
  std::vector<SquareOnState> square_state_;
  std::vector<SquareOnControl> square_control_;
  std::vector<BarrierOnState> barrier_state_;
  struct ProximityOnState {
    int pos;
    double d_prox, cap, w;
  };
  struct ObstaclesOnState {
    int pos, obstacles;  // obstacles: index into obstacles_
    double w;
  };
  std::vector<BoxOnControl> box_control_;
  std::vector<ProximityOnState> proximity_;
  std::vector<ObstaclesOnState> obstacle_terms_;
  std::vector<int> other_;  // every other term (scalar terms)

  std::vector<Term> terms_;
  std::vector<Obstacles> obstacles_;
  PlayerCost fallback_;               // the whole cost when a term is not flat
};

// ------------------------------------------------------------ implementation

// Adds `ones` circles that each contribute exactly 1 to `sum`: while every
// addend so far was 1 the sum is an exact integer and adding them at once is
// exact; afterwards each 1 is added on its own, as the term-by-term loop does.
inline void add_unit_values(double& sum, bool& integral, int ones) {
  if (integral) {
    sum += static_cast<double>(ones);
  } else {
    for (int k = 0; k < ones; ++k) sum += 1.0;
  }
}

template <class X>
double StageCost::obstacles_value(const Obstacles& o, const X& x, int self) const {
  const Eigen::Vector2d p(x(kNx * self + PX), x(kNx * self + PY));
  double sum = 0.0;
  bool integral = true;
  int next = 0;
  for_each_near(o, p(0), [&](int i) {
    const Circle& c = o.circles[i];
    add_unit_values(sum, integral, i - next);
    next = i + 1;
    const double d2 = (p - Eigen::Vector2d(c.cx, c.cy)).squaredNorm();
    if (d2 >= c.radius * c.radius) {
      add_unit_values(sum, integral, 1);
    } else {
      sum += term_math::inside_penalty(std::sqrt(d2), c.radius, 1e300).f;
      integral = false;
    }
  });
  add_unit_values(sum, integral, static_cast<int>(o.circles.size()) - next);
  return sum;
}

template <class X, class LX, class LXX>
double StageCost::obstacles_accumulate(const Obstacles& o, const X& x, int self, double w,
                                       LX& lx, LXX& lxx) const {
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
  for_each_near(o, p(0), [&](int i) {
    const Circle& c = o.circles[i];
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
  outside(static_cast<int>(o.circles.size()) - next);
  return sum;
}

template <class X>
double StageCost::value(const X& x, const VehControl& u, int self, double* keep) const {
  if (!flat()) return fallback_.value(x, u, self);
  // Every term's weighted value w * value into wv[] (kind by kind, the
  // commonest in tight loops), then their sum in the terms' order. The
  // loops read the player's own state through a pointer and its px once,
  // and without `keep` the exponentials go to a scratch array, so that no
  // loop tests for `keep`.
  double wv[kMaxFlatTerms];
  double scratch[kMaxFlatTerms];
  double* const kept = keep ? keep : scratch;
  const double* const xs = x.data() + kNx * self;
  const double px = xs[PX];
  for (const SquareOnState& t : square_state_) {
    wv[t.pos] = t.w * (px >= t.gate_px ? term_math::square(xs[t.index], t.ref).f : 0.0);
  }
  for (const SquareOnControl& t : square_control_) {
    wv[t.pos] = t.w * (px >= t.gate_px ? term_math::square(u(t.index), t.ref).f : 0.0);
  }
  for (const BarrierOnState& t : barrier_state_) {
    double v = 0.0;
    if (px >= t.gate_px) {
      const double r = xs[t.index] - t.limit;
      // beyond the limit: !(r >= 0) below it, !(r <= 0) above it, both as
      // !(sign r <= 0) (the negation is exact; NaN is beyond either way)
      if (!(t.sign * r <= 0.0)) {
        v = std::exp(r * r);  // exp_barrier's value
        kept[t.pos] = v;
      }
    }
    wv[t.pos] = t.w * v;
  }
  for (const BoxOnControl& t : box_control_) {
    double v = 0.0;
    if (px >= t.gate_px) {
      const double eh = std::exp(t.q2 * (u(t.index) - t.hi));  // control_box's exponential
      kept[t.pos] = eh;
      v = term_math::control_box_from(eh, t.q1, t.q2, t.span).f;
    }
    wv[t.pos] = t.w * v;
  }
  for (const ProximityOnState& t : proximity_) {
    const int n = static_cast<int>(x.size()) / kNx;
    const Eigen::Vector2d pi(px, xs[PY]);
    double v = 0.0;
    for (int j = 0; j < n; ++j) {
      if (j == self) continue;
      const Eigen::Vector2d pj(x(kNx * j + PX), x(kNx * j + PY));
      v += 2.0 * term_math::inside_penalty((pi - pj).norm(), t.d_prox, t.cap).f;
    }
    wv[t.pos] = t.w * v;
  }
  for (const ObstaclesOnState& t : obstacle_terms_) {
    wv[t.pos] = t.w * obstacles_value(obstacles_[t.obstacles], x, self);
  }
  for (int pos : other_) {
    const Term& t = terms_[pos];
    double v = 0.0;
    if (px >= t.gate_px) {
      double e = 0.0;
      v = scalar_value(t, t.from_state ? xs[t.index] : u(t.index), e);
      kept[pos] = e;
    }
    wv[pos] = t.w * v;
  }
  double sum = 0.0;
  const int n = static_cast<int>(terms_.size());
  int t = 0;
  for (; t + 4 <= n; t += 4) {
    sum += wv[t];
    sum += wv[t + 1];
    sum += wv[t + 2];
    sum += wv[t + 3];
  }
  for (; t < n; ++t) sum += wv[t];
  return sum;
}

template <class X, class LX, class LXX>
double StageCost::quadratise(const X& x, const VehControl& u, int self, LX& lx, LXX& lxx,
                             VehControl& lu, Mat2& luu, const double* kept) const {
  if (!flat()) {
    Eigen::Ref<Eigen::VectorXd> rx(lx);
    Eigen::Ref<Eigen::MatrixXd> rxx(lxx);
    return fallback_.quadratise(x, u, self, QuadRefs{rx, rxx, lu, luu});
  }
  lx.setZero();
  lxx.setZero();
  lu.setZero();
  luu.setZero();
  double sum = 0.0;
  const int a = kNx * self;
  const double* const xs = x.data() + a;
  const double px = xs[PX];
  // a scalar term's derivatives into its state or control entry
  const auto add = [&](const Term& t, const Scalar3& e) {
    const double w = t.w;
    if (t.from_state) {
      lx(a + t.index) += w * e.df;
      lxx(a + t.index, a + t.index) += w * e.ddf;
    } else {
      lu(t.index) += w * e.df;
      luu(t.index, t.index) += w * e.ddf;
    }
  };
  const int nt = static_cast<int>(terms_.size());
  for (int pos = 0; pos < nt; ++pos) {
    const Term& t = terms_[pos];
    const double w = t.w;
    double v = 0.0;
    switch (t.kind) {
      case TermSpec::Kind::Proximity: {
        const int n = static_cast<int>(x.size()) / kNx;
        const Eigen::Vector2d pi(px, xs[PY]);
        for (int j = 0; j < n; ++j) {
          if (j == self) continue;
          const Eigen::Vector2d diff = pi - Eigen::Vector2d(x(kNx * j + PX), x(kNx * j + PY));
          const double d = diff.norm();
          const Scalar3 g = term_math::inside_penalty(d, t.a, t.b);
          v += 2.0 * g.f;
          const term_math::DistanceDerivs dd = term_math::through_distance(diff, d, g);
          const double ww = 2.0 * w;
          const int b = kNx * j;
          lx.template segment<2>(a) += ww * dd.grad;
          lx.template segment<2>(b) -= ww * dd.grad;
          lxx.template block<2, 2>(a, a) += ww * dd.hess;
          lxx.template block<2, 2>(b, b) += ww * dd.hess;
          lxx.template block<2, 2>(a, b) -= ww * dd.hess;
          lxx.template block<2, 2>(b, a) -= ww * dd.hess;
        }
        break;
      }
      case TermSpec::Kind::Obstacles:
        v = obstacles_accumulate(obstacles_[t.obstacles], x, self, w, lx, lxx);
        break;
      default: {
        if (!(px >= t.gate_px)) break;
        const double s = t.from_state ? xs[t.index] : u(t.index);
        // (each kind on its own: the exponential kept or taken here)
        Scalar3 e;
        switch (t.kind) {
          case TermSpec::Kind::Square: e = term_math::square(s, t.a); break;
          case TermSpec::Kind::ExpBarrier: {
            const double r = s - t.a;
            if (t.below ? r >= 0.0 : r <= 0.0) break;
            e = term_math::exp_barrier_from(r, kept ? kept[pos] : std::exp(r * r));
            break;
          }
          case TermSpec::Kind::ControlBox:
            e = term_math::control_box_from(kept ? kept[pos] : std::exp(t.d * (s - t.b)), t.c,
                                            t.d, t.e);
            break;
          default: {
            const double r = (s - t.a) / t.b;
            e = term_math::lane_reward_from(r, kept ? kept[pos] : std::exp(-r * r), t.b);
          }
        }
        add(t, e);
        v = e.f;
      }
    }
    sum += w * v;
  }
  return sum;
}

}  // namespace og
