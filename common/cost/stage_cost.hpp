// A player's stage cost in flat form for the solver's inner loops: the terms
// of a PlayerCost kept by type (no virtual call, no Eigen::Ref, no
// allocation), templated on the state vector and matrix types so the iLQ
// engine's fixed-size vectors are read directly.
//
// Every term is evaluated by the same members as in PlayerCost
// (term_value / term_accumulate of cost_terms.hpp), so it gives the same
// bits: value() forms each term's weighted value in a loop over the terms of
// one type (scalar terms split by whether they read the state or the
// control) and sums them in the terms' order; quadratise() visits the terms
// in their order, as PlayerCost does. A type in CostTerm is taken by both
// loops or does not compile.
#pragma once

#include <Eigen/Core>
#include <array>
#include <tuple>
#include <variant>
#include <vector>

#include "cost/player_cost.hpp"

namespace og {

class StageCost {
 public:
  StageCost() = default;
  explicit StageCost(const PlayerCost& pc);

  static constexpr int kMaxFlatTerms = PlayerCost::kMaxTerms;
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

 private:
  // a term with its weight and its place in the player's cost
  template <class T>
  struct Placed {
    int pos;
    double w;
    T term;
  };
  // value(): the terms of one type; a scalar term by the vector it reads,
  // a field term in on_state
  template <class T>
  struct Bucket {
    std::vector<Placed<T>> on_state, on_control;
  };
  template <class V>
  struct BucketsOf;
  template <class... Ts>
  struct BucketsOf<std::variant<Ts...>> {
    using type = std::tuple<Bucket<Ts>...>;
  };

  // wv[pos] = w * value of every term of bucket b; the scalar terms read
  // entry `index` of xs (the player's own state) or us (its control)
  template <class T, class X>
  static void weighted_values(const Bucket<T>& b, const X& x, int self, const double* xs,
                              const double* us, double* wv, double* kept) {
    if constexpr (ScalarCostTerm<T>) {
      const double px = xs[PX];
      for (const Placed<T>& p : b.on_state) {
        double v = 0.0;
        if (px >= p.term.gate_px) v = p.term.value_at(xs[p.term.arg.index], kept[p.pos]);
        wv[p.pos] = p.w * v;
      }
      for (const Placed<T>& p : b.on_control) {
        double v = 0.0;
        if (px >= p.term.gate_px) v = p.term.value_at(us[p.term.arg.index], kept[p.pos]);
        wv[p.pos] = p.w * v;
      }
    } else {
      for (const Placed<T>& p : b.on_state) wv[p.pos] = p.w * p.term.value(x, self);
    }
  }

  typename BucketsOf<CostTerm>::type by_type_;
  std::vector<Placed<CostTerm>> in_order_;  // every term, in the cost's order
};

// ------------------------------------------------------------ implementation

template <class X>
double StageCost::value(const X& x, const VehControl& u, int self, double* keep) const {
  // Every term's weighted value w * value into wv[] (type by type), then
  // their sum in the terms' order. Without `keep` the exponentials go to a
  // scratch array, so that no loop tests for `keep`.
  double wv[kMaxFlatTerms];
  double scratch[kMaxFlatTerms];
  double* const kept = keep ? keep : scratch;
  const double* const xs = x.data() + kNx * self;
  const double* const us = u.data();
  std::apply([&](const auto&... b) { (weighted_values(b, x, self, xs, us, wv, kept), ...); },
             by_type_);
  double sum = 0.0;
  const int n = static_cast<int>(in_order_.size());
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
  lx.setZero();
  lxx.setZero();
  lu.setZero();
  luu.setZero();
  double sum = 0.0;
  for (const Placed<CostTerm>& p : in_order_) {
    const double* const k = kept ? kept + p.pos : nullptr;
    const double v = std::visit(
        [&](const auto& t) { return term_accumulate(t, x, u, self, p.w, lx, lxx, lu, luu, k); },
        p.term);
    sum += p.w * v;
  }
  return sum;
}

}  // namespace og
