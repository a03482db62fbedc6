// A player's stage cost: a weighted sum of cost terms (cost_terms.hpp),
// c_I + c_D(option) (model.md section 3), configured by the scenario.
//
// value() and quadratise() here are the reference sum: the terms in their
// order, each through term_value / term_accumulate on Eigen::Ref views. The
// solver evaluates the same terms through StageCost (stage_cost.hpp), which
// gives the same bits faster.
#pragma once

#include <string>
#include <vector>

#include "cost/cost_config.hpp"
#include "cost/cost_terms.hpp"

namespace og {

using XRef = Eigen::Ref<const Eigen::VectorXd>;

// Where a quadratisation goes: gradient and Hessian in the joint state and
// in the own control.
struct QuadRefs {
  Eigen::Ref<Eigen::VectorXd> lx;
  Eigen::Ref<Eigen::MatrixXd> lxx;
  VehControl& lu;
  Mat2& luu;
};

// One term of a player's cost with its weight and a name for reports and
// tests ("heading", "lane", ...).
struct WeightedTerm {
  double weight = 0.0;
  std::string name;
  CostTerm term;
};

class PlayerCost {
 public:
  // The most terms one player's cost may have (StageCost's fixed arrays).
  static constexpr int kMaxTerms = 64;

  // Appends a term; throws std::length_error beyond kMaxTerms.
  void add(double weight, std::string name, CostTerm term);

  double value(const XRef& x, const VehControl& u, int self) const;

  // Sets lx, lxx, lu, luu to the gradient and Hessian of the stage cost at
  // (x, u) and returns its value.
  double quadratise(const XRef& x, const VehControl& u, int self, QuadRefs q) const;

  const std::vector<WeightedTerm>& terms() const { return terms_; }

 private:
  std::vector<WeightedTerm> terms_;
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
