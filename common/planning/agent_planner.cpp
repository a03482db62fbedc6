#include "planning/agent_planner.hpp"

#include "util/rng.hpp"

namespace og {

AgentPlanner::AgentPlanner(const Scenario& s)
    : s_(s), games_(s), qmdp_(s), ginod_(games_.layout(), s.ginod, s.dt),
      probs_z_(games_.layout()), probs_zbar_(games_.layout()) {}

bool AgentPlanner::prepare(const JointState& x, const OpinionState& o) {
  ok_ = x.allFinite() && games_.solve_all(x);
  input_.games = &games_;
  input_.x = x;
  input_.z = o.z;
  input_.zbar = o.zbar;
  input_.lambda = o.lambda;
  probs_z_.evaluate(o.z, false);
  probs_zbar_.evaluate(o.zbar, true);
  input_.probs_z = &probs_z_;
  input_.probs_zbar = &probs_zbar_;
  if (ok_) {
    values_ = subgame_values(games_, x, s_.ginod.lookahead, s_.options.value_half);
    ok_ = values_.allFinite();
  }
  return ok_;
}

PlanResult AgentPlanner::control(int ego, Policy policy) const {
  return qmdp_.plan(ego, policy, input_);
}

OpinionUpdate AgentPlanner::opinion(int j) const {
  if (ok_) {
    OpinionUpdate u = ginod_.step(j, probs_zbar_, values_, input_.z, input_.lambda(j));
    if (u.z_next.allFinite() && std::isfinite(u.lambda_next)) return u;
  }
  // no trustworthy values this step: hold the opinion and the attention
  const OptionLayout& lay = games_.layout();
  OpinionUpdate held;
  held.z_next = input_.z.segment(lay.offset(j), lay.num_options(j));
  held.lambda_next = input_.lambda(j);
  held.poi = 1.0;
  return held;
}

Eigen::VectorXd initial_opinions(const Scenario& s) {
  const OptionLayout lay = OptionLayout::from(s);
  Eigen::VectorXd z(lay.total());
  PortableNormal normal(s.symmetry.seed);
  for (int i = 0; i < s.num_vehicles(); ++i) {
    for (int l = 0; l < lay.num_options(i); ++l) {
      const double n = normal();
      z(lay.offset(i) + l) = s.vehicles[i].z0[l] + s.symmetry.sigma * n;
    }
  }
  return z;
}

}  // namespace og
