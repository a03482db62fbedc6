// A player's stage cost: a weighted sum of cost terms, c_I + c_D(option)
// (model.md section 3), configured by the scenario.
#pragma once

#include <memory>
#include <utility>
#include <vector>

#include "cost/cost_terms.hpp"

namespace og {

class PlayerCost {
 public:
  void add(double weight, std::shared_ptr<const CostTerm> term) {
    terms_.emplace_back(weight, std::move(term));
  }

  double value(const XRef& x, const VehControl& u, int self) const;

  // Sets lx, lxx, lu, luu to the gradient and Hessian of the stage cost at
  // (x, u) and returns its value.
  double quadratise(const XRef& x, const VehControl& u, int self, QuadRefs q) const;

  const std::vector<std::pair<double, std::shared_ptr<const CostTerm>>>& terms() const {
    return terms_;
  }

 private:
  std::vector<std::pair<double, std::shared_ptr<const CostTerm>>> terms_;
};

// c_I of model.md section 3 for one player, from the scenario's weights.
PlayerCost make_independent_cost(const Scenario& s);

// c_I + c_D: the cost of player `player` when it chooses option `option`.
PlayerCost make_player_cost(const Scenario& s, int player, int option);

}  // namespace og
