// One agent's planning step, callable on its own (model.md section 7): given
// the joint state x_k, the opinions z_k and z_{k-1} and the attentions
// lambda_k, solve the subgames, compute the agent's control with its QMDP
// policy and step any agent's opinion and attention. The single-process
// simulator runs this for every agent; an agent process runs it for itself
// (and for agents that publish no opinion of their own).
//
// Everything after the games is done group by group (model.md section 4,
// "Interaction groups"): a car's opinion, its QMDP objective and the values
// they read are those of the game of its interaction group's cars alone
// (GroupGames), so that a step costs what its groups cost and never touches
// the combinations of every car's options. Without groups there is one group
// of every car, and this is the paper's step. Only the safety filter sees
// every car.
#pragma once

#include <map>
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
  ~AgentPlanner();
  AgentPlanner(const AgentPlanner&) = delete;
  AgentPlanner& operator=(const AgentPlanner&) = delete;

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

  // One interaction group's part of the step (the one group of every car
  // without groups): its games, the planner and opinion dynamics of its
  // cars alone, and what they read, all in the group's own coordinates.
  struct Group {
    Group(const QmdpSettings& s, GroupGames g, double dt);
    GroupGames games;
    QmdpPlanner qmdp;
    Ginod ginod;
    CombinationProbabilities probs_z, probs_zbar;
    PlanningInput input;     // the group's x, z, zbar, lambda and reachable options
    Eigen::MatrixXd values;  // V(a, c) of its cars at x_k
    bool ok = false;
    int used = 0;  // the last step (count of finish()) it was part of
    // member a's opinion update u, over the options it has in these games,
    // as one over all of its scenario options (z_full: its opinion z_k)
    OpinionUpdate scenario_update(int a, OpinionUpdate u, const Eigen::VectorXd& z_full) const;
  };
  // Vehicle i's group this step, and i's index in it; nullptr where its
  // group's games were not solved (SubgameSet::set_needed).
  const Group* group_of(int vehicle, int* index = nullptr) const;

  const SubgameSet& games() const { return games_; }
  // The planner of the game of every car: the one control() uses where
  // there are no groups (its safety filter is always the one control() uses).
  const QmdpPlanner& qmdp() const { return qmdp_; }
  const OptionLayout& layout() const { return games_.layout(); }
  std::string failures() const { return games_.failures(); }
  // Bytes the step holds in memory: the games' solutions and warm starts
  // (SubgameSet::state_bytes) and every group's opinion and planning
  // quantities.
  std::size_t state_bytes() const;

 private:
  QmdpSettings s_;
  SubgameSet games_;
  QmdpPlanner qmdp_;
  SafetyFilter safety_;
  // the groups' parts, kept from step to step while a group stays (by its
  // vehicles and their options); this step's, and per vehicle its group and
  // index in it
  using GroupKey = std::pair<std::vector<int>, std::vector<std::vector<int>>>;
  std::map<GroupKey, std::unique_ptr<Group>> groups_;
  std::vector<Group*> of_vehicle_;
  std::vector<int> index_;
  OpinionState o_;
  JointState x_;
  int step_ = 0;
  int threads_ = 1;
};

}  // namespace og
