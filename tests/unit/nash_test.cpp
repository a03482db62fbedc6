// A numerical check that the iLQ solver's subgame solutions are local
// feedback Nash equilibria (model.md section 4), not only well-formed
// (ilq_test.cpp checks their form: the box, the rollout, the cost sums).
//
// What is checked. Take a solved game: the nominal path x*, u* and every
// player's total cost J_i* (the stage costs summed over k = 0..K-1, the cost
// the solver minimises). About that path the test forms the LQ game the
// solver's next iteration would form (the dynamics linearised, every cost
// quadratised, the library's own Jacobians and quadratisation) and solves it
// with the library's coupled Riccati recursion: the feedback gains P_j,k and
// the affine terms alpha_j,k. Then, for each player i on its own, it rolls
// out the nonlinear game with
//   player i:       u_i,k = clip(u*_i,k + delta_k)                 (a deviation)
//   every other j:  u_j,k = clip(u*_j,k - P_j,k (x_k - x*_k))      (its strategy)
// (clip: the control box at the car's state, as the solver's rollout clips)
// and asks whether i's total cost J_i falls below J_i*. The deviations delta
// are the ones a local check can make: every single (step, control entry)
// pushed up and down, and random directions over the whole sequence (both
// signs), each at sizes 1e-3, 1e-2 and 1e-1 of the control range.
//
// The equilibrium notion. A feedback Nash equilibrium asks that no player
// gain by changing its strategy while the others keep theirs as functions of
// the state; an open-loop control sequence is one of player i's strategies,
// and the others react to the state it causes through P_j (with P_j = 0 the
// check would be the open-loop Nash check, a different notion). The solver
// finds a LOCAL equilibrium of the iterated LQ approximation: its fixed
// point is where the LQ game about the path has alpha = 0, i.e. no player's
// quadratic model gains from a first-order change; the nonlinear costs
// (barriers, the proximity term's indefinite curvature) agree with that model
// only near the path. So the deviations are small and the check is local:
// no player may improve by more than a tolerance, at any of the sizes.
//
// The others' strategies leave out the affine term alpha_j: with it their
// nominal path would be the next iterate, not the solution under test;
// alpha is instead printed, as max |alpha| / control range, as the
// solver's convergence residual (a Newton step still to take), and once more
// with r_i kept (the "Nash residual": the first-order condition of every
// player's best response, whatever the game's keep_control_gradient).
//
// The tolerance. A local equilibrium is checked per deviation size eps: the
// largest improvement J_i* - J_i over the deviations tried at that size must
// be at most kRelTol = 1% of the spread max |J_i - J_i*| at that size. At a
// point where player i's gradient is g != 0 the best deviation gains about
// |g| eps and the worst loses as much, so the ratio is close to 1; at a local
// minimum of i's cost every deviation loses and the ratio is negative. (J_i*
// holds large constants, every station circle a car is outside of adds 1
// per stage, so the cost's level is no scale.)
//
// What passes and what does not (model.md section 9.11). The check passes
// on subgames the solver has converged on (kConverging below: the control
// gradient r_i kept, undamped steps, 200 iterations; max |alpha| 3e-9
// control ranges) from states of the shipped episodes: E1 after 20 steps,
// three cars after 10, five cars in groups after 20. No deviation there
// gains at all. (Convergence alone is not enough: from three cars' state
// after 5 steps the converged point is a saddle of player 1's cost, the
// proximity term's curvature, and deviations of 1e-2 gain; so the states
// are chosen, and the test says which.) It fails, as it must, on such a
// solution with one player's acceleration shifted by 5% of its range
// (CheckFindsTheGainOfAShiftedSolution). The shipped configuration's points
// from the scenarios' start states are measured and printed, not checked:
// their players gain at first order (ShippedConfigurationGainsAreMeasured).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "cost/player_cost.hpp"
#include "episode/problem.hpp"
#include "game/interaction_groups.hpp"
#include "game/lq_game.hpp"
#include "game/subgames.hpp"
#include "model/joint.hpp"
#include "scenario/scenario.hpp"
#include "sim/simulator.hpp"
#include "support.hpp"

namespace og {
namespace {

using test::scenario_path;

// One solved game: its players' dynamics and costs and the solver's nominal
// path (a whole subgame, or one interaction group's game).
struct SolvedGame {
  std::string name;
  IlqSettings settings;
  std::vector<PlayerCost> costs;
  std::vector<JointState> xs;
  std::vector<JointControl> us;
  Eigen::VectorXd cost;
  int iterations = 0;  // the solver's iterations
};

using Lq = LqGameDyn<kNu>;

// The feedback strategies about the game's nominal path: the LQ game the
// solver forms about an operating point, solved by its recursion.
struct Strategies {
  std::vector<Lq::Solution> sol;
  double max_alpha = 0.0;  // max |alpha| over players, steps, entries, per control range
};

VehControl control_range(const VehicleParams& v) { return v.upper() - v.lower(); }

Strategies strategies_about(const SolvedGame& g) {
  const int np = static_cast<int>(g.costs.size()), nx = kNx * np;
  const int K = static_cast<int>(g.us.size());
  std::vector<Lq::Stage> stages(K);
  Eigen::VectorXd lx(nx);
  Eigen::MatrixXd lxx(nx, nx);
  VehControl lu;
  Mat2 luu;
  for (int k = 0; k < K; ++k) {
    Lq::resize_stage(stages[k], nx, np);
    for (int i = 0; i < np; ++i) {
      const VehState xi = g.xs[k].segment<kNx>(kNx * i);
      const VehControl ui = g.us[k].segment<kNu>(kNu * i);
      VehA A;
      VehB B;
      vehicle_step_jacobians(g.settings.vehicles[i], xi, ui, g.settings.dt, A, B);
      stages[k].A.block<kNx, kNx>(kNx * i, kNx * i) = A;
      stages[k].B[i].block<kNx, kNu>(kNx * i, 0) = B;
      g.costs[i].quadratise(g.xs[k], ui, i, QuadRefs{lx, lxx, lu, luu});
      stages[k].Q[i] = lxx;
      stages[k].l[i] = lx;
      stages[k].R[i] = luu;
      stages[k].r[i] = lu;
    }
  }
  Strategies s;
  s.sol.resize(K);
  for (auto& so : s.sol) Lq::resize_solution(so, nx, np);
  Lq::Workspace ws(nx, np);
  const LqStatus status = Lq::solve(stages, s.sol, g.settings.keep_control_gradient, ws);
  EXPECT_TRUE(status.ok) << g.name << ": LQ game about the solution: stage " << status.stage << ": "
                         << status.what;
  for (int k = 0; k < K; ++k) {
    for (int i = 0; i < np; ++i) {
      const VehControl a =
          s.sol[k].alpha[i].cwiseAbs().cwiseQuotient(control_range(g.settings.vehicles[i]));
      s.max_alpha = std::max(s.max_alpha, a.maxCoeff());
    }
  }
  return s;
}

// Player i's total cost when it plays u*_i + delta_k (clipped) and every
// other player its feedback strategy about the nominal path.
double deviation_cost(const SolvedGame& g, const Strategies& st, int i,
                      const std::vector<VehControl>& delta) {
  const int np = static_cast<int>(g.costs.size());
  const int K = static_cast<int>(g.us.size());
  const double dt = g.settings.dt;
  JointState x = g.xs[0], next(x.size());
  JointControl u(kNu * np);
  double J = 0.0;
  for (int k = 0; k < K; ++k) {
    const JointState dx = x - g.xs[k];
    for (int j = 0; j < np; ++j) {
      VehControl uj = g.us[k].segment<kNu>(kNu * j);
      if (j == i) {
        uj += delta[k];
      } else {
        uj -= st.sol[k].P[j] * dx;
      }
      u.segment<kNu>(kNu * j) = g.settings.vehicles[j].clip(uj, x.segment<kNx>(kNx * j), dt);
    }
    J += g.costs[i].value(x, u.segment<kNu>(kNu * i), i);
    joint_step(g.settings.vehicles, x, u, dt, next);
    x = next;
  }
  return J;
}

constexpr int kNumSizes = 3;
constexpr double kSizes[kNumSizes] = {1e-3, 1e-2, 1e-1};
constexpr int kRandomDirections = 8;
constexpr double kRelTol = 1e-2;
constexpr double kSpreadFloor = 1e-9;

// What the check found for one game: per deviation size, the largest
// improvement J_i* - J_i over its players and deviations (> 0: a gain), the
// spread max |J_i - J_i*| at that size, and their ratio, maximised over the
// players and sizes.
struct GameFinding {
  double worst_rel = -std::numeric_limits<double>::infinity();  // max improvement / spread
  double worst_abs = -std::numeric_limits<double>::infinity();  // max improvement (cost units)
  double max_alpha = 0.0;   // with the game's keep_control_gradient
  double nash_alpha = 0.0;  // with r_i kept: the first-order Nash residual
  int iterations = 0;
};

// Player i's central finite-difference gradient of J_i with respect to its
// own control at step k (others on their strategies), per control entry.
VehControl fd_gradient(const SolvedGame& g, const Strategies& st, int i, int k) {
  const int K = static_cast<int>(g.us.size());
  const VehControl range = control_range(g.settings.vehicles[i]);
  std::vector<VehControl> delta(K, VehControl::Zero());
  VehControl grad;
  for (int c = 0; c < kNu; ++c) {
    const double h = 1e-6 * range(c);
    delta[k](c) = h;
    const double up = deviation_cost(g, st, i, delta);
    delta[k](c) = -h;
    const double dn = deviation_cost(g, st, i, delta);
    delta[k](c) = 0.0;
    grad(c) = (up - dn) / (2.0 * h);
  }
  return grad;
}

// Player i's own-control cost gradient r_i,k at the nominal point.
VehControl control_gradient(const SolvedGame& g, int i, int k) {
  const int nx = kNx * static_cast<int>(g.costs.size());
  Eigen::VectorXd lx(nx);
  Eigen::MatrixXd lxx(nx, nx);
  VehControl lu;
  Mat2 luu;
  g.costs[i].quadratise(g.xs[k], g.us[k].segment<kNu>(kNu * i), i, QuadRefs{lx, lxx, lu, luu});
  return lu;
}

// Checks g: every player, on its own, deviates from u*_i (every single
// (step, entry) up and down, random directions over the whole sequence),
// the others on their feedback strategies. Returns and prints the findings.
GameFinding check_local_nash(const SolvedGame& g, std::mt19937_64& rng, bool diagnose = false) {
  const int np = static_cast<int>(g.costs.size());
  const int K = static_cast<int>(g.us.size());
  const Strategies st = strategies_about(g);
  GameFinding out;
  out.max_alpha = st.max_alpha;
  out.iterations = g.iterations;
  {
    SolvedGame kept = g;
    kept.settings.keep_control_gradient = true;
    out.nash_alpha = strategies_about(kept).max_alpha;
  }
  std::normal_distribution<double> normal(0.0, 1.0);
  std::string line;
  char buf[240];
  for (int i = 0; i < np; ++i) {
    const VehControl range = control_range(g.settings.vehicles[i]);
    std::vector<VehControl> delta(K, VehControl::Zero());
    // the check's own rollout reproduces the solver's cost with no deviation
    const double J0 = deviation_cost(g, st, i, delta);
    EXPECT_NEAR(J0, g.cost(i), 1e-9 * (1.0 + std::abs(g.cost(i)))) << g.name << " player " << i;
    std::snprintf(buf, sizeof buf, "\n    player %d: J* %.6g; improvement/spread by size:", i + 1,
                  g.cost(i));
    line += buf;
    for (int s = 0; s < kNumSizes; ++s) {
      const double eps = kSizes[s];
      double best = -std::numeric_limits<double>::infinity(), spread = 0.0;
      const auto try_delta = [&](const std::vector<VehControl>& d) {
        const double J = deviation_cost(g, st, i, d);
        EXPECT_TRUE(std::isfinite(J)) << g.name << " player " << i;
        best = std::max(best, J0 - J);
        spread = std::max(spread, std::abs(J - J0));
      };
      for (int k = 0; k < K; ++k) {
        for (int c = 0; c < kNu; ++c) {
          for (const double sign : {1.0, -1.0}) {
            std::fill(delta.begin(), delta.end(), VehControl::Zero());
            delta[k](c) = sign * eps * range(c);
            try_delta(delta);
          }
        }
      }
      for (int r = 0; r < kRandomDirections; ++r) {
        double top = 0.0;
        for (int k = 0; k < K; ++k) {
          for (int c = 0; c < kNu; ++c) {
            delta[k](c) = normal(rng);
            top = std::max(top, std::abs(delta[k](c)));
          }
        }
        for (int k = 0; k < K; ++k) delta[k] = (eps / top) * delta[k].cwiseProduct(range);
        try_delta(delta);
        for (auto& d : delta) d = -d;
        try_delta(delta);
      }
      const double rel = best / std::max(spread, kSpreadFloor);
      out.worst_rel = std::max(out.worst_rel, rel);
      out.worst_abs = std::max(out.worst_abs, best);
      std::snprintf(buf, sizeof buf, " %.3g/%.3g@%g", best, spread, eps);
      line += buf;
    }
    if (diagnose) {
      const VehControl fd = fd_gradient(g, st, i, 0), r = control_gradient(g, i, 0);
      std::snprintf(buf, sizeof buf,
                    "\n      stage 0: u* (%.4g, %.4g), fd dJ/du (%.4g, %.4g), r_i (%.4g, %.4g), "
                    "alpha (%.3g, %.3g)",
                    g.us[0](kNu * i), g.us[0](kNu * i + 1), fd(0), fd(1), r(0), r(1),
                    st.sol[0].alpha[i](0), st.sol[0].alpha[i](1));
      line += buf;
    }
  }
  std::printf(
      "[ nash ] %s: %d iterations, max|alpha| %.3g (Nash residual %.3g), largest "
      "improvement %.3g = %.3g of the spread%s\n",
      g.name.c_str(), g.iterations, out.max_alpha, out.nash_alpha, out.worst_abs, out.worst_rel,
      line.c_str());
  return out;
}

// Every game SubgameSet solves at x, as SolvedGames: with interaction groups
// each group's game for each combination of its cars' options, otherwise
// every whole subgame (SubgameSet::by_group either way).
std::vector<SolvedGame> solved_games(const Scenario& s, const JointState& x,
                                     const std::string& where) {
  const GameSpec spec = game_spec(s);
  SubgameSet games(spec);
  EXPECT_TRUE(games.solve_all(x)) << games.failures();
  std::vector<SolvedGame> out;
  for (const GroupGames& gg : games.by_group()) {
    const std::vector<int>& members = gg.members;
    const int m = static_cast<int>(members.size());
    for (int lc = 0; lc < gg.num_combos(); ++lc) {
      SolvedGame g;
      g.settings = spec.settings;
      g.settings.vehicles.clear();
      g.name = s.name + " " + where + " cars";
      std::string opts;
      for (int a = 0; a < m; ++a) {
        const int i = members[a], l = gg.layout.combo(lc)[a];
        g.settings.vehicles.push_back(spec.settings.vehicles[i]);
        g.costs.push_back(spec.option_costs[i][l]);
        g.name += a ? ',' : ' ';
        g.name += std::to_string(i + 1);
        if (a) opts += ',';
        opts += std::to_string(l + 1);
      }
      g.name += " options " + opts;
      const SubgameSolution& sol = gg.solution(lc);
      EXPECT_TRUE(sol.ok) << g.name << ": " << sol.error;
      g.iterations = sol.iterations;
      g.xs = sol.xs;
      g.us = sol.us;
      g.cost = sol.cost;
      out.push_back(std::move(g));
    }
  }
  return out;
}

// The state after `steps` steps of the single-process simulator (og_sim).
JointState state_after(Scenario s, int steps) {
  s.steps = steps;
  const EpisodeResult r = Simulator(s).run();
  const StepRecord& last = r.record.steps.back();
  JointState x(kNx * s.num_vehicles());
  for (int i = 0; i < s.num_vehicles(); ++i) x.segment<kNx>(kNx * i) = last.x[i];
  return x;
}

// A broken solution: player i's nominal controls moved by `frac` of its
// control range in entry c at every step, the path and the costs rolled out
// again with every player's nominal controls.
SolvedGame shifted(SolvedGame g, int i, int c, double frac) {
  const int np = static_cast<int>(g.costs.size());
  const int K = static_cast<int>(g.us.size());
  const double dt = g.settings.dt;
  const VehControl range = control_range(g.settings.vehicles[i]);
  g.name += " (player " + std::to_string(i + 1) + "'s controls shifted)";
  g.cost.setZero();
  for (int k = 0; k < K; ++k) {
    g.us[k](kNu * i + c) += frac * range(c);
    for (int j = 0; j < np; ++j) {
      g.us[k].segment<kNu>(kNu * j) = g.settings.vehicles[j].clip(
          VehControl(g.us[k].segment<kNu>(kNu * j)), g.xs[k].segment<kNx>(kNx * j), dt);
      g.cost(j) += g.costs[j].value(g.xs[k], g.us[k].segment<kNu>(kNu * j), j);
    }
    joint_step(g.settings.vehicles, g.xs[k], g.us[k], dt, g.xs[k + 1]);
  }
  return g;
}

// A solver configuration overriding the scenario's.
struct SolverOverride {
  int iterations;
  std::vector<double> step_scalings;
  double stop_tolerance;
  bool keep_control_gradient;
};

Scenario overridden(Scenario s, const SolverOverride& o) {
  s.solver.iterations = o.iterations;
  s.solver.step_scalings = o.step_scalings;
  s.solver.stop_tolerance = o.stop_tolerance;
  s.options.keep_control_gradient = o.keep_control_gradient;
  return s;
}

// Checks every game at x; returns the worst finding over them.
GameFinding check_all(const Scenario& s, const JointState& x, const std::string& where,
                      bool diagnose = false) {
  std::mt19937_64 rng(20261221);
  GameFinding worst;
  worst.iterations = 0;
  for (const SolvedGame& g : solved_games(s, x, where)) {
    const GameFinding f = check_local_nash(g, rng, diagnose);
    worst.worst_rel = std::max(worst.worst_rel, f.worst_rel);
    worst.worst_abs = std::max(worst.worst_abs, f.worst_abs);
    worst.max_alpha = std::max(worst.max_alpha, f.max_alpha);
    worst.nash_alpha = std::max(worst.nash_alpha, f.nash_alpha);
    worst.iterations = std::max(worst.iterations, f.iterations);
  }
  std::printf(
      "[ nash ] %s %s: over its games: largest improvement %.3g = %.3g of the spread, "
      "max|alpha| %.3g, Nash residual %.3g, most iterations %d\n",
      s.name.c_str(), where.c_str(), worst.worst_abs, worst.worst_rel, worst.max_alpha,
      worst.nash_alpha, worst.iterations);
  return worst;
}

// The configuration under which the subgames the tests check converge:
// the control gradient r_i kept in the LQ affine terms (departure 2 off:
// without r_i the iteration's fixed point is not a stationary point of any
// player's cost; at it a player's finite-difference gradient dJ_i/du_i,k is
// r_i,k itself), undamped steps (s = 1, no line search: a step scaling chosen
// by the SUM of the costs need not move towards any player's best response),
// and iterations enough for max |alpha| to fall below 1e-6 control ranges.
const SolverOverride kConverging{/*iterations=*/200, /*step_scalings=*/{1.0},
                                 /*stop_tolerance=*/0.0, /*keep_control_gradient=*/true};
// The convergence the checked games must reach first (control ranges).
constexpr double kConverged = 1e-6;

// A state from which the check's subgames converge: the shipped episode's
// state after `steps` steps (the cars apart and past their start
// transients), its games solved with kConverging.
GameFinding check_converged(const std::string& file, int steps) {
  const Scenario shipped = load_scenario_file(scenario_path(file));
  const JointState x = state_after(shipped, steps);
  const Scenario s = overridden(shipped, kConverging);
  const GameFinding f = check_all(s, x, "k=" + std::to_string(steps));
  EXPECT_LT(f.nash_alpha, kConverged) << s.name << ": the solve did not converge";
  return f;
}

TEST(LocalNash, ConvergedE1SubgamesAreLocalFeedbackNashEquilibria) {
  const GameFinding f = check_converged("e1_homogeneous.yaml", 20);
  EXPECT_LE(f.worst_rel, kRelTol) << "a player gains " << f.worst_abs << " on its own";
}

TEST(LocalNash, ConvergedFiveCarGroupSubgamesAreLocalFeedbackNashEquilibria) {
  const GameFinding f = check_converged("five_cars_robust.yaml", 20);
  EXPECT_LE(f.worst_rel, kRelTol) << "a player gains " << f.worst_abs << " on its own";
}

TEST(LocalNash, ConvergedThreeCarSubgamesAreLocalFeedbackNashEquilibria) {
  const GameFinding f = check_converged("three_cars.yaml", 10);
  EXPECT_LE(f.worst_rel, kRelTol) << "a player gains " << f.worst_abs << " on its own";
}

// The check can fail: the converged E1 solution with player 1's nominal
// acceleration raised by 5% of its range at every step is no equilibrium,
// and the check must find player 1's gain.
TEST(LocalNash, CheckFindsTheGainOfAShiftedSolution) {
  const Scenario shipped = load_scenario_file(scenario_path("e1_homogeneous.yaml"));
  const JointState x = state_after(shipped, 20);
  const Scenario s = overridden(shipped, kConverging);
  const std::vector<SolvedGame> games = solved_games(s, x, "k=20");
  ASSERT_FALSE(games.empty());
  std::mt19937_64 rng(20261221);
  const GameFinding good = check_local_nash(games[0], rng);
  ASSERT_LT(good.nash_alpha, kConverged);
  ASSERT_LE(good.worst_rel, kRelTol);
  const GameFinding bad = check_local_nash(shifted(games[0], 0, 0, 0.05), rng);
  EXPECT_GT(bad.worst_rel, kRelTol) << "the check misses the shifted player's gain";
  EXPECT_GT(bad.worst_abs, 0.0);
}

// Measured, not a pass mark: the shipped configuration (36 iterations, the
// line search over s up to 2 by the social cost, E1 without r_i) from the
// scenarios' start states. Its points are not local equilibria (model.md
// section 9.11); what is asserted is only the check's own consistency (its
// rollout reproduces the solver's costs, every deviation's cost finite).
TEST(LocalNash, ShippedConfigurationGainsAreMeasured) {
  for (const char* file : {"e1_homogeneous.yaml", "three_cars.yaml", "five_cars_robust.yaml"}) {
    const Scenario s = load_scenario_file(scenario_path(file));
    const GameFinding f = check_all(s, initial_state(s), "k=0 (shipped solver)", true);
    std::printf(
        "[ nash ] shipped %s: largest unilateral improvement %.3g (%.3g of the spread), "
        "max|alpha| %.3g\n",
        s.name.c_str(), f.worst_abs, f.worst_rel, f.nash_alpha);
  }
}

}  // namespace
}  // namespace og
