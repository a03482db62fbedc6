// One agent's planning step, callable on its own (model.md section 7): given
// the joint state x_k, the opinions z_k and z_{k-1} and the attentions
// lambda_k, solve the subgames, compute the agent's control with its QMDP
// policy and step any agent's opinion and attention. The single-process
// simulator runs this for every agent; an agent process runs it for itself
// (and for agents that publish no opinion of their own).
#pragma once

#include <memory>

#include "planning/qmdp.hpp"

namespace og {

struct OpinionState {
  Eigen::VectorXd z;       // z_k, stacked over agents
  Eigen::VectorXd zbar;    // z_{k-1}
  Eigen::VectorXd lambda;  // lambda_k per agent
};

class AgentPlanner {
 public:
  explicit AgentPlanner(const Scenario& s);

  // Solves every subgame at x and prepares the opinion quantities of this
  // step. Returns false if a subgame failed (failures() says which); the
  // control is then the safe one and the opinions hold.
  bool prepare(const JointState& x, const OpinionState& o);

  PlanResult control(int ego, Policy policy) const;
  // z^j_{k+1}, lambda^j_{k+1} and PoI^j_k of agent j.
  OpinionUpdate opinion(int j) const;

  const SubgameSet& games() const { return games_; }
  const QmdpPlanner& qmdp() const { return qmdp_; }
  const Ginod& ginod() const { return ginod_; }
  const OptionLayout& layout() const { return games_.layout(); }
  const Eigen::MatrixXd& values() const { return values_; }  // V(i, c) at x_k
  std::string failures() const { return games_.failures(); }

 private:
  Scenario s_;
  SubgameSet games_;
  QmdpPlanner qmdp_;
  Ginod ginod_;
  CombinationProbabilities probs_z_, probs_zbar_;
  PlanningInput input_;
  Eigen::MatrixXd values_;
  bool ok_ = false;
};

// The initial opinions z_0 of the scenario with the seeded symmetry breaking
// applied (model.md section 9.2): z_0 + sigma n, n ~ N(0, I) from
// PortableNormal(seed), drawn in agent then option order.
Eigen::VectorXd initial_opinions(const Scenario& s);

}  // namespace og
