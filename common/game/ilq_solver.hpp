// Subroutine S of the paper: the iterative LQ feedback-Nash game solver
// (model.md section 4). Per iteration: linearise the dynamics and quadratise
// every player's cost about the operating point, solve the LQ game by the
// coupled Riccati recursion (lq_game.hpp), then roll out the updated strategies
//   u_i,k = clip(ubar_i,k - P_i,k (x_k - xbar_k) - s alpha_i,k)
// for each step scaling s and move to the rollout with the lowest social cost.
// The best operating point over all iterations is returned.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "cost/player_cost.hpp"
#include "game/solver_config.hpp"
#include "model/joint.hpp"

namespace og {

struct SubgameSolution {
  bool ok = false;
  std::string error;             // why ok is false
  int iterations = 0;            // iLQ iterations run
  std::vector<JointState> xs;    // nominal states x_0 .. x_K (x_0 = the initial state)
  std::vector<JointControl> us;  // nominal controls u_0 .. u_{K-1}
  Eigen::VectorXd cost;          // per player: total nominal stage cost over k = 0..K-1
  double social_cost = 0.0;      // sum of cost
  // Per player: value model 1/2 e'Z e + zeta'e of the cost-to-go from stage
  // k = 0 and k = 1, from the LQ solve that produced the returned operating point.
  std::vector<Eigen::MatrixXd> Z0, Z1;
  std::vector<Eigen::VectorXd> zeta0, zeta1;
};

struct IlqSettings {
  SolverConfig solver;
  std::vector<VehicleParams> vehicles;  // one per player, in player order
  double dt = 0.2;
  bool keep_control_gradient = true;
};

class IlqSolver {
 public:
  // One cost per player (the subgame fixes every player's option).
  IlqSolver(const IlqSettings& settings, std::vector<PlayerCost> costs);
  ~IlqSolver();
  IlqSolver(IlqSolver&&) noexcept;
  IlqSolver& operator=(IlqSolver&&) noexcept;

  // Solves the game from x0. With settings.solver.warm_start and a previous
  // solution, its controls shifted by one step form the first operating point;
  // otherwise the first operating point is the zero-control rollout.
  // The returned reference stays valid until the next solve().
  const SubgameSolution& solve(const JointState& x0, const SubgameSolution* warm = nullptr);

  int num_players() const;

  struct Engine;  // fixed-size implementation for the player count

 private:
  std::unique_ptr<Engine> engine_;
};

}  // namespace og
