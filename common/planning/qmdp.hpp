// The opinion-weighted QMDP planners (model.md section 6; paper eqs. 13, 14).
//
// L0 (eq. 13), ego i, over u in the control box:
//   (u - ubar)'W(u - ubar) + sum_l P_l(z) [q e_l'Z^i_l e_l + zeta^i_l'e_l]
//   e_l = f(x, u, opponents' first controls in subgame l) - xbar_l[L]
// L1 (eq. 14), ego i, over (u0, u1):
//   x1 = f(x, u0, opponents' first controls of the most likely subgame)
//   z1 = one opinion step from z evaluated at x1 (the ego predicts every agent)
//   x2_l = f(x1, u1, opponents' second controls of subgame l)
//   (u0 - ubar0)'W(u0 - ubar0) + (u1 - ubar1)'W(u1 - ubar1)
//     + sum_l P_l(z1) [q e_l'Z1^i_l e_l + zeta1^i_l'e_l],  e_l = x2_l - xbar_l[L+1]
// ubar: the ego's nominal controls in the subgame of everyone's most likely
// option. q = 1/2 or 1 as for the subgame values. Both objectives have
// analytic gradients; NLopt (SLSQP, several starts) minimises them.
#pragma once

#include <Eigen/Core>
#include <string>

#include "model/road.hpp"
#include "opinion/ginod.hpp"
#include "planning/planner_config.hpp"
#include "planning/reachability.hpp"
#include "planning/safety_filter.hpp"

namespace og {

// What the planners need beyond the solved subgames.
struct QmdpSettings {
  PlannerConfig planner;
  ModelOptions options;
  GinodConfig ginod;                    // lookahead, and the L1 planner's opinion step
  std::vector<VehicleParams> vehicles;  // every vehicle's dynamics, in order
  double dt = 0.2;
  // for the safety filter and the commitment near the station
  std::vector<Circle> circles;
  double road_y_min = -1.5, road_y_max = 8.5;
  double station_x_min = 50.0;
  // for the reachability check: each option's booth lane y, [player][option]
  std::vector<std::vector<double>> option_lanes;
};

// What an agent knows when it plans step k, on the game of its interaction
// group (without groups, of every car): the group's games, and the state,
// opinions and attentions of the group's cars, in member order.
struct PlanningInput {
  const GroupGames* games = nullptr;                     // solved at x
  JointState x;                                          // x_k
  Eigen::VectorXd z;                                     // z_k, stacked
  Eigen::VectorXd zbar;                                  // z_{k-1} (z_0 at k = 0)
  Eigen::VectorXd lambda;                                // lambda_k per agent
  const CombinationProbabilities* probs_z = nullptr;     // at z
  const CombinationProbabilities* probs_zbar = nullptr;  // at zbar, with Hessians
  // the options each car can still reach (QmdpPlanner::reachable); empty: all
  OptionMask reachable;
};

// The L1 planner's decision: the ego's controls u0 and u1, stacked.
using L1Decision = Eigen::Matrix<double, 2 * kNu, 1>;

struct PlanResult {
  VehControl u = VehControl::Zero();
  bool fallback = false;  // the safe control was used
  std::string error;      // why, if fallback
  double objective = 0.0;
  int evaluations = 0;
  // NLopt runs (one per start) that ended in an exception other than its
  // benign "roundoff limited"; the best point evaluated still counts.
  int solver_errors = 0;
  std::string solver_error;  // the first such message
  // what the safety filter did with the planned control (Kept: passed, or
  // no filter); filtered(): it replaced it
  SafetyAction safety = SafetyAction::Kept;
  bool filtered() const { return safety != SafetyAction::Kept; }
};

class QmdpPlanner {
 public:
  QmdpPlanner(const QmdpSettings& s, const OptionLayout& layout);

  // The ego's control: decide() and then the safety filter on in.x.
  PlanResult plan(int ego, Policy policy, const PlanningInput& in) const;
  // The opinion-weighted plan of the policy clipped to the control box, or
  // the safe control (fallback) when there is none: plan() without the
  // safety filter. A planner on an interaction group's game leaves the
  // filter to its caller, which sees every car (AgentPlanner::control).
  PlanResult decide(int ego, Policy policy, const PlanningInput& in) const;
  PlanResult plan_l0(int ego, const PlanningInput& in) const;
  PlanResult plan_l1(int ego, const PlanningInput& in) const;

  // The documented safe control of vehicle `ego` (model/safe_control.hpp).
  VehControl safe_control(int ego, const VehState& x) const;

  // The weights of the subgames in the ego's objective at opinions z: P_c(z),
  // or with planner.commit inside commit_distance of the station a one-hot of
  // the nominal subgame.
  bool committed(int ego, const JointState& x) const;

  // The y of the booth lane of the ego's option in the nominal subgame: the
  // lane the safety filter's lane backup steers for (NaN without lanes).
  double heading_lane(int ego, const PlanningInput& in) const;

  // The subgame whose controls are the ego's nominal ubar: everyone's most
  // likely option (ties to the lowest index) among the options `reachable`
  // allows (empty: all); with options.swap_nominal_index, two players with
  // equal option counts and ego = player 2, the indices swapped.
  int nominal_combo(int ego, const Eigen::VectorXd& z,
                    const OptionMask& reachable = OptionMask()) const;

  // With planner.reachable_only, the options each car can still reach from x
  // (planning/reachability.hpp); otherwise empty (all of them).
  OptionMask reachable(const JointState& x) const;

  // The mixture weights P restricted to the combinations of options that
  // `reachable` allows and renormalised, with their gradient G (total x
  // combos) if given; unchanged when it allows every combination.
  void restrict_mixture(const OptionMask& reachable, Eigen::VectorXd& P, Eigen::MatrixXd* G) const;

  // The objectives, exposed for tests; grad may be null.
  double l0_objective(int ego, const PlanningInput& in, const VehControl& u,
                      VehControl* grad) const;
  double l1_objective(int ego, const PlanningInput& in, const L1Decision& u01,
                      L1Decision* grad) const;

  // The opinions one step ahead as the L1 planner predicts them at the joint
  // state x1, and their Jacobian with respect to the ego's state in x1.
  Eigen::VectorXd predict_opinions(int ego, const PlanningInput& in, const JointState& x1,
                                   Eigen::MatrixXd* dz1_dy) const;

 private:
  struct L0Model;
  L0Model l0_model(int ego, const PlanningInput& in) const;
  double l0_eval(const L0Model& m, const VehControl& u, VehControl* grad) const;
  template <int N, class F>
  PlanResult minimise(int ego, const VehState& xe, const F& f,
                      const std::vector<Eigen::Matrix<double, N, 1>>& starts) const;
  // x+ for every vehicle but the ego under the controls of step k of g; the
  // ego's block is left as in `x`.
  JointState step_others(const JointState& x, const SubgameSolution& g, int k, int ego) const;

  QmdpSettings s_;
  OptionLayout layout_;
  SafetyFilter safety_;
  Ginod ginod_;
  double q_;  // 1/2 or 1
};

}  // namespace og
