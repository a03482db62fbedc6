#include "cost/stage_cost.hpp"

#include <numeric>

namespace og {

StageCost::StageCost(const PlayerCost& pc) {
  for (const auto& [w, term] : pc.terms()) {
    TermSpec s;
    if (!term->spec(s) || static_cast<int>(terms_.size()) == kMaxFlatTerms) {
      *this = StageCost();
      fallback_ = pc;
      return;
    }
    const int pos = static_cast<int>(terms_.size());
    using K = TermSpec::Kind;
    if (s.kind == K::Square && s.from_state) {
      square_state_.push_back({pos, s.index, s.a, s.gate_px, w});
    } else if (s.kind == K::Square) {
      square_control_.push_back({pos, s.index, s.a, s.gate_px, w});
    } else if (s.kind == K::ExpBarrier && s.from_state) {
      barrier_state_.push_back({pos, s.index, s.a, s.gate_px, w, s.below ? -1.0 : 1.0});
    } else if (s.kind == K::ControlBox && !s.from_state) {
      box_control_.push_back(
          {pos, s.index, s.b, s.c, s.d, term_math::box_span(s.a, s.b, s.d), s.gate_px, w});
    } else if (s.kind == K::Proximity) {
      proximity_.push_back({pos, s.a, s.b, w});
    } else if (s.kind == K::Obstacles) {
      obstacle_terms_.push_back({pos, static_cast<int>(obstacles_.size()), w});
    } else {
      other_.push_back(pos);
    }
    const double e = s.kind == K::ControlBox ? term_math::box_span(s.a, s.b, s.d) : 0.0;
    Term t{s.kind, w, s.from_state, s.index, s.gate_px, s.a, s.b, s.c, s.d, e, s.below, -1};
    if (s.kind == TermSpec::Kind::Obstacles) {
      Obstacles o;
      o.circles = *s.circles;
      const int n = static_cast<int>(o.circles.size());
      o.order.resize(n);
      std::iota(o.order.begin(), o.order.end(), 0);
      std::stable_sort(o.order.begin(), o.order.end(),
                       [&](int i, int j) { return o.circles[i].cx < o.circles[j].cx; });
      double rmax = 0.0;
      for (int i : o.order) {
        o.sorted_cx.push_back(o.circles[i].cx);
        rmax = std::max(rmax, std::abs(o.circles[i].radius));
      }
      // a relative and an absolute margin far above the rounding of the
      // distance test, so that a circle left out is surely not entered
      o.reach = rmax * (1.0 + 1e-9) + 1e-6;
      t.obstacles = static_cast<int>(obstacles_.size());
      obstacles_.push_back(std::move(o));
    }
    terms_.push_back(t);
  }
}

}  // namespace og
