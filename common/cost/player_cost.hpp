// A player's stage cost: a weighted sum of cost terms, c_I + c_D(option)
// (model.md section 3), configured by the scenario.
#pragma once

#include <memory>
#include <utility>
#include <vector>

#include "cost/cost_config.hpp"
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

// What a toll-station player's cost is made of: the shared weights, the road
// and station, the player's own control box, and how many cars share the road.
struct TollCostInputs {
  const CostConfig& costs;
  const Geometry& geometry;
  const VehicleParams& vehicle;  // the player's own dynamics (its control box)
  int num_vehicles = 1;
};

// c_I of model.md section 3 for one player.
PlayerCost make_independent_cost(const TollCostInputs& in);

// c_I + c_D: the player's cost when it goes for the booth lane at lane_y
// with lane weight `weight`.
PlayerCost make_player_cost(const TollCostInputs& in, double lane_y, double weight);

}  // namespace og
