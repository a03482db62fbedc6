#include "planning/agent_planner.hpp"

namespace og {

AgentPlanner::AgentPlanner(const PlanningProblem& p)
    : s_(p.qmdp), games_(p.game), qmdp_(p.qmdp, games_.layout()),
      ginod_(games_.layout(), p.qmdp.ginod, p.qmdp.dt), probs_z_(games_.layout()),
      probs_zbar_(games_.layout()) {}

bool AgentPlanner::prepare(const JointState& x, const OpinionState& o) {
  if (x.allFinite()) {
    games_.solve_all(x, threads_);
  } else {
    games_.begin_step();  // nothing to solve from
  }
  return finish(x, o);
}

bool AgentPlanner::finish(const JointState& x, const OpinionState& o) {
  ok_ = x.allFinite() && games_.all_ok();
  input_.games = &games_;
  input_.x = x;
  input_.z = o.z;
  input_.zbar = o.zbar;
  input_.lambda = o.lambda;
  probs_z_.evaluate(o.z, false);
  probs_zbar_.evaluate(o.zbar, true);
  input_.probs_z = &probs_z_;
  input_.probs_zbar = &probs_zbar_;
  input_.reachable = qmdp_.reachable(x);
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

}  // namespace og
