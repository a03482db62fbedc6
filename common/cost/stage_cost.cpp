#include "cost/stage_cost.hpp"

namespace og {

StageCost::StageCost(const PlayerCost& pc) {
  for (const WeightedTerm& wt : pc.terms()) {
    const int pos = static_cast<int>(in_order_.size());
    in_order_.push_back({pos, wt.weight, wt.term});
    std::visit(
        [&](const auto& term) {
          using T = std::decay_t<decltype(term)>;
          Bucket<T>& b = std::get<Bucket<T>>(by_type_);
          bool on_state = true;
          if constexpr (ScalarCostTerm<T>) on_state = term.arg.of == Entry::Of::State;
          (on_state ? b.on_state : b.on_control).push_back({pos, wt.weight, term});
        },
        wt.term);
  }
}

}  // namespace og
