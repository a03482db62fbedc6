// One agent's planning step, callable on its own (model.md section 7): given
// the joint state x_k, the opinions z_k and z_{k-1} and the attentions
// lambda_k, solve the subgames, compute the agent's control with its QMDP
// policy and step any agent's opinion and attention. The single-process
// simulator runs this for every agent; an agent process runs it for itself
// (and for agents that publish no opinion of their own).
#pragma once

#include <memory>

#include "opinion/opinion_state.hpp"
#include "planning/qmdp.hpp"

namespace og {

// Everything one agent's step needs: the subgames and the planners' settings
// (episode/problem.hpp builds it from a scenario).
struct PlanningProblem {
  GameSpec game;
  QmdpSettings qmdp;
};

class AgentPlanner {
 public:
  explicit AgentPlanner(const PlanningProblem& p);

  // Solves every subgame at x and prepares the opinion quantities of this
  // step. Returns false if a subgame failed (failures() says which); the
  // control is then the safe one and the opinions hold.
  bool prepare(const JointState& x, const OpinionState& o);
  // prepare() solves the subgames on this many threads (default 1): the
  // same result, sooner, where cores are free (og_sim --threads).
  void set_threads(int threads) { threads_ = threads < 1 ? 1 : threads; }

  // The same in two parts, for agents that share the subgames: solve or
  // install each of them at x through subgames() (after begin_step()), then
  // finish() prepares the step from them. prepare() is solve_all + finish.
  SubgameSet& subgames() { return games_; }
  bool finish(const JointState& x, const OpinionState& o);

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
  QmdpSettings s_;
  SubgameSet games_;
  QmdpPlanner qmdp_;
  Ginod ginod_;
  CombinationProbabilities probs_z_, probs_zbar_;
  PlanningInput input_;
  Eigen::MatrixXd values_;
  bool ok_ = false;
  int threads_ = 1;
};

}  // namespace og
