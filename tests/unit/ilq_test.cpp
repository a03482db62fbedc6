// The iLQ feedback-Nash solver of one subgame (model.md section 4) on the
// shipped scenarios: the returned operating point is a consistent rollout in
// the control box, its costs are the players' stage costs summed along it,
// it is the best point over the iterations, and failures are reported.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "cost/player_cost.hpp"
#include "episode/problem.hpp"
#include "game/ilq_solver.hpp"
#include "model/joint.hpp"
#include "scenario/scenario.hpp"

#include "support.hpp"

namespace og {
namespace {

using test::load_shipped;

Scenario e1() { return load_shipped("e1_homogeneous.yaml"); }

IlqSettings settings(const Scenario& s) { return game_spec(s).settings; }

std::vector<PlayerCost> costs_for(const Scenario& s, const std::vector<int>& options) {
  const GameSpec g = game_spec(s);
  std::vector<PlayerCost> c;
  for (int i = 0; i < s.num_vehicles(); ++i) c.push_back(g.option_costs[i][options[i]]);
  return c;
}

// Solves the subgame `options` of s from x0 and returns a copy of the result.
SubgameSolution solve_subgame(const Scenario& s, const std::vector<int>& options,
                              const JointState& x0) {
  IlqSolver solver(settings(s), costs_for(s, options));
  return solver.solve(x0);
}

// Every property of a returned solution that can be recomputed independently.
void check_solution(const Scenario& s, const std::vector<int>& options, const JointState& x0,
                    const SubgameSolution& sol) {
  const int n = s.num_vehicles(), K = s.solver.horizon;
  ASSERT_TRUE(sol.ok) << sol.error;
  EXPECT_TRUE(sol.error.empty());
  ASSERT_EQ(static_cast<int>(sol.xs.size()), K + 1);
  ASSERT_EQ(static_cast<int>(sol.us.size()), K);
  EXPECT_EQ(sol.xs[0], x0);
  // controls inside the box
  for (int k = 0; k < K; ++k) {
    ASSERT_EQ(sol.us[k].size(), kNu * n);
    for (int i = 0; i < n; ++i) {
      const VehControl u = sol.us[k].segment<kNu>(kNu * i);
      EXPECT_GE(u(ACC), s.vehicle.a_min) << "k=" << k << " i=" << i;
      EXPECT_LE(u(ACC), s.vehicle.a_max) << "k=" << k << " i=" << i;
      EXPECT_GE(u(STEER), s.vehicle.delta_min) << "k=" << k << " i=" << i;
      EXPECT_LE(u(STEER), s.vehicle.delta_max) << "k=" << k << " i=" << i;
    }
  }
  // the states are the rollout of the controls
  for (int k = 0; k < K; ++k) {
    const JointState next = joint_step(s.dynamics(), sol.xs[k], sol.us[k], s.dt);
    EXPECT_LT((next - sol.xs[k + 1]).cwiseAbs().maxCoeff(), 1e-12) << "k=" << k;
  }
  // per-player cost = sum of its stage costs over k = 0..K-1, no terminal cost
  ASSERT_EQ(sol.cost.size(), n);
  double social = 0.0;
  for (int i = 0; i < n; ++i) {
    const PlayerCost pc = costs_for(s, options)[i];
    double c = 0.0;
    for (int k = 0; k < K; ++k) c += pc.value(sol.xs[k], sol.us[k].segment<kNu>(kNu * i), i);
    EXPECT_NEAR(sol.cost(i), c, 1e-10 * (1.0 + std::abs(c))) << "player " << i;
    social += c;
  }
  EXPECT_NEAR(sol.social_cost, sol.cost.sum(), 1e-12 * (1.0 + std::abs(social)));
  EXPECT_NEAR(sol.social_cost, social, 1e-10 * (1.0 + std::abs(social)));
  EXPECT_TRUE(std::isfinite(sol.social_cost));
  // value models: sizes, finite, symmetric quadratic parts
  ASSERT_EQ(static_cast<int>(sol.Z0.size()), n);
  ASSERT_EQ(static_cast<int>(sol.Z1.size()), n);
  ASSERT_EQ(static_cast<int>(sol.zeta0.size()), n);
  ASSERT_EQ(static_cast<int>(sol.zeta1.size()), n);
  for (int i = 0; i < n; ++i) {
    for (const Eigen::MatrixXd* Z : {&sol.Z0[i], &sol.Z1[i]}) {
      ASSERT_EQ(Z->rows(), kNx * n);
      ASSERT_EQ(Z->cols(), kNx * n);
      EXPECT_TRUE(Z->allFinite());
      EXPECT_LE((*Z - Z->transpose()).cwiseAbs().maxCoeff(),
                1e-9 * (1.0 + Z->cwiseAbs().maxCoeff()));
    }
    EXPECT_EQ(sol.zeta0[i].size(), kNx * n);
    EXPECT_TRUE(sol.zeta0[i].allFinite());
    EXPECT_TRUE(sol.zeta1[i].allFinite());
  }
}

TEST(IlqSolver, E1FromTheInitialStateIsConsistent) {
  const Scenario s = e1();
  const JointState x0 = initial_state(s);
  for (const std::vector<int>& options :
       {std::vector<int>{0, 1}, std::vector<int>{1, 0}, std::vector<int>{0, 0}}) {
    SCOPED_TRACE("options " + std::to_string(options[0]) + std::to_string(options[1]));
    const SubgameSolution sol = solve_subgame(s, options, x0);
    check_solution(s, options, x0, sol);
    EXPECT_EQ(sol.iterations, s.solver.iterations);  // stop_tolerance 0: no early stop
  }
}

TEST(IlqSolver, E1PastPxLbIsConsistent) {
  const Scenario s = e1();
  JointState x(8);
  x << 31.0, 4.8, 0.05, 3.1, 36.0, 2.2, -0.03, 2.9;  // both lane costs switched on
  for (const std::vector<int>& options : {std::vector<int>{0, 1}, std::vector<int>{1, 1}}) {
    const SubgameSolution sol = solve_subgame(s, options, x);
    check_solution(s, options, x, sol);
  }
  // the option changes the answer: booth 1 (y = 7) pulls car 1 up, booth 2 (y = 0) down
  const SubgameSolution up = solve_subgame(s, {0, 1}, x);
  const SubgameSolution down = solve_subgame(s, {1, 1}, x);
  EXPECT_GT(up.xs.back()(PY), down.xs.back()(PY));
}

TEST(IlqSolver, TextbookOptionsAreConsistentToo) {
  Scenario s = e1();
  s.options.keep_control_gradient = !s.options.keep_control_gradient;
  const JointState x0 = initial_state(s);
  check_solution(s, {0, 1}, x0, solve_subgame(s, {0, 1}, x0));
}

TEST(IlqSolver, AThreePlayerGameIsAConsistentRolloutInTheControlBox) {
  const Scenario s = load_shipped("three_cars.yaml");
  const JointState x0 = initial_state(s);
  check_solution(s, {0, 1, 2}, x0, solve_subgame(s, {0, 1, 2}, x0));
}

TEST(IlqSolver, ReturnsTheBestOperatingPointOverTheIterations) {
  // The iterates do not depend on the iteration budget, so running more
  // iterations can only keep or lower the best social cost seen.
  Scenario s = e1();
  JointState x(8);
  x << 28.0, 5.0, 0.0, 3.0, 33.0, 2.0, 0.0, 3.0;
  std::vector<double> social;
  for (int it = 1; it <= 36; ++it) {
    s.solver.iterations = it;
    const SubgameSolution sol = solve_subgame(s, {0, 1}, x);
    ASSERT_TRUE(sol.ok) << sol.error;
    EXPECT_EQ(sol.iterations, it);
    EXPECT_TRUE(std::isfinite(sol.social_cost));
    social.push_back(sol.social_cost);
  }
  for (int it = 1; it < 36; ++it) {
    EXPECT_LE(social[it], social[it - 1]) << "iterations " << it + 1 << " vs " << it;
  }
  EXPECT_LE(social.back(), social.front());
}

TEST(IlqSolver, StopToleranceStopsEarlier) {
  Scenario s = e1();
  const JointState x0 = initial_state(s);
  s.solver.stop_tolerance = 1e-3;
  const SubgameSolution sol = solve_subgame(s, {0, 1}, x0);
  check_solution(s, {0, 1}, x0, sol);
  EXPECT_LT(sol.iterations, 36);
  EXPECT_GE(sol.iterations, 1);
}

TEST(IlqSolver, NonFiniteInitialStateFails) {
  const Scenario s = e1();
  JointState x0 = initial_state(s);
  x0(5) = std::nan("");
  IlqSolver solver(settings(s), costs_for(s, {0, 1}));
  const SubgameSolution& sol = solver.solve(x0);
  EXPECT_FALSE(sol.ok);
  EXPECT_FALSE(sol.error.empty());
  // the solver recovers on the next valid call
  const SubgameSolution& again = solver.solve(initial_state(s));
  EXPECT_TRUE(again.ok) << again.error;
  EXPECT_TRUE(again.error.empty());
}

TEST(IlqSolver, AWarmStartIsConsistentChangesTheResultAndIsIgnoredWhenOff) {
  Scenario s = e1();
  s.solver.warm_start = true;
  const JointState x0 = initial_state(s);
  IlqSolver solver(settings(s), costs_for(s, {0, 1}));
  const SubgameSolution first = solver.solve(x0);
  ASSERT_TRUE(first.ok);
  const JointState x1 = first.xs[1];
  // from a copy of the previous solution
  const SubgameSolution warm = solver.solve(x1, &first);
  check_solution(s, {0, 1}, x1, warm);
  // from the solver's own last result
  const SubgameSolution& self = solver.solve(warm.xs[1], &solver.solve(x1, &first));
  ASSERT_TRUE(self.ok) << self.error;
  EXPECT_TRUE(std::isfinite(self.social_cost));
  for (const auto& u : self.us) EXPECT_TRUE(u.allFinite());

  // the warm start is used: with one iteration it changes the result ...
  Scenario s1 = s;
  s1.solver.iterations = 1;
  IlqSolver one(settings(s1), costs_for(s1, {0, 1}));
  const SubgameSolution w1 = one.solve(x1, &first);
  const SubgameSolution c1 = one.solve(x1, nullptr);
  ASSERT_TRUE(w1.ok);
  ASSERT_TRUE(c1.ok);
  EXPECT_NE(w1.us[0], c1.us[0]);
  // ... and without warm_start a given previous solution is ignored
  Scenario cold = s1;
  cold.solver.warm_start = false;
  IlqSolver cs(settings(cold), costs_for(cold, {0, 1}));
  const SubgameSolution ignored = cs.solve(x1, &first);
  const SubgameSolution plain = cs.solve(x1);
  for (int k = 0; k < s.solver.horizon; ++k) EXPECT_EQ(ignored.us[k], plain.us[k]);
  EXPECT_EQ(ignored.social_cost, plain.social_cost);
}

TEST(IlqSolver, ColdSolvesAreDeterministic) {
  const Scenario s = e1();
  const JointState x0 = initial_state(s);
  IlqSolver solver(settings(s), costs_for(s, {1, 0}));
  const SubgameSolution a = solver.solve(x0);
  const SubgameSolution b = solver.solve(x0);
  for (int k = 0; k <= s.solver.horizon; ++k) EXPECT_EQ(a.xs[k], b.xs[k]);
  EXPECT_EQ(a.social_cost, b.social_cost);
  EXPECT_EQ(a.Z0[0], b.Z0[0]);
  EXPECT_EQ(solver.num_players(), 2);
}

}  // namespace
}  // namespace og
