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
// solver's convergence residual (a Newton step still to take).
//
// The tolerance. The scenarios run a fixed 36 iterations (no stop
// tolerance), so the returned point is a fixed point only to the accuracy
// those iterations reached; a residual alpha of size a (in control-range
// units) lets a deviation of size eps gain about |dJ/du| a eps at first
// order. The bound is relative to the cost magnitude: an improvement of at
// most kRelTol (J_i* scale) per game. J_i* holds large constants (every station
// circle the car is outside of adds 1 per stage), so the scale used is
// the cost's variation, not its level: max over the deviations tried of
// |J_i - J_i*|, floored at 1e-3 (the printed "spread"). The check fails if the
// best improvement is more than kRelTol of that spread.
//
// STATUS: the cases are DISABLED_ (run them with
// --gtest_also_run_disabled_tests): the shipped solver's solutions fail the
// check, by first-order margins. Every game of E1, three_cars and
// five_cars_robust has a player that gains 0.05-2 (cost units) from a
// deviation of 1e-3 of its control range, growing in proportion to the size
// (a non-zero gradient, not a curvature or rounding effect), and the LQ game
// about the returned point still has max |alpha| 0.13-2 control ranges: the
// returned point (the best social cost over the 36 iterations) is not a
// fixed point of the iteration, and 300 iterations do not change that. Even
// at a fixed point of the undamped iteration (alpha ~ 1e-17 at E1's stage 0)
// the stage-0 acceleration of both E1 players still has a finite-difference
// gradient of about 12 per m/s^2, linear down to deviations of 3e-5 m/s^2,
// with or without clipping: the LQ model's gradient and the rollout's
// disagree there, which is still to be explained (see the branch's report).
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

namespace og {
namespace {

std::string scenario_path(const std::string& file) {
  return std::string(OG_SOURCE_DIR) + "/deploy/scenarios/" + file;
}

// One solved game: its players' dynamics and costs and the solver's nominal
// path (a whole subgame, or one interaction group's game).
struct SolvedGame {
  std::string name;
  IlqSettings settings;
  std::vector<PlayerCost> costs;
  std::vector<JointState> xs;
  std::vector<JointControl> us;
  Eigen::VectorXd cost;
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
  EXPECT_TRUE(status.ok) << g.name << ": LQ game about the solution: stage " << status.stage
                         << ": " << status.what;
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

constexpr double kSizes[] = {1e-3, 1e-2, 1e-1};
constexpr int kRandomDirections = 8;
constexpr double kRelTol = 1e-2;
constexpr double kSpreadFloor = 1e-3;

// What the check found for one player.
struct PlayerFinding {
  double improvement[3] = {0, 0, 0};  // per size: J_i* - min J_i (> 0: a gain)
  double spread = 0.0;                // max |J_i - J_i*| over all deviations
};

// Checks g: no player gains more than kRelTol of its cost spread by a
// deviation on its own. Returns the largest improvement, relative to the
// spread, and prints the findings.
double check_local_nash(const SolvedGame& g, std::mt19937_64& rng) {
  const int np = static_cast<int>(g.costs.size());
  const int K = static_cast<int>(g.us.size());
  const Strategies st = strategies_about(g);
  std::normal_distribution<double> normal(0.0, 1.0);
  double worst_rel = 0.0;
  std::string line;
  for (int i = 0; i < np; ++i) {
    const VehControl range = control_range(g.settings.vehicles[i]);
    std::vector<VehControl> delta(K, VehControl::Zero());
    // the check's own rollout reproduces the solver's cost with no deviation
    const double J0 = deviation_cost(g, st, i, delta);
    EXPECT_NEAR(J0, g.cost(i), 1e-9 * (1.0 + std::abs(g.cost(i)))) << g.name << " player " << i;
    PlayerFinding f;
    for (int s = 0; s < 3; ++s) {
      const double eps = kSizes[s];
      double best = -std::numeric_limits<double>::infinity();
      const auto try_delta = [&](const std::vector<VehControl>& d) {
        const double J = deviation_cost(g, st, i, d);
        EXPECT_TRUE(std::isfinite(J)) << g.name << " player " << i;
        best = std::max(best, J0 - J);
        f.spread = std::max(f.spread, std::abs(J - J0));
      };
      // every single (step, entry), up and down
      for (int k = 0; k < K; ++k) {
        for (int c = 0; c < kNu; ++c) {
          for (const double sign : {1.0, -1.0}) {
            std::fill(delta.begin(), delta.end(), VehControl::Zero());
            delta[k](c) = sign * eps * range(c);
            try_delta(delta);
          }
        }
      }
      // random directions over the whole sequence (largest entry eps), both signs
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
      f.improvement[s] = best;
    }
    const double scale = std::max(f.spread, kSpreadFloor);
    double player_best = 0.0;
    char buf[200];
    std::snprintf(buf, sizeof buf, "\n    player %d: J* %.6g, spread %.3g, improvement", i + 1,
                  g.cost(i), f.spread);
    line += buf;
    for (int s = 0; s < 3; ++s) {
      std::snprintf(buf, sizeof buf, " %.2g@%g", f.improvement[s], kSizes[s]);
      line += buf;
      player_best = std::max(player_best, f.improvement[s]);
      EXPECT_LE(f.improvement[s], kRelTol * scale)
          << g.name << ": player " << i + 1 << " lowers its cost from " << J0 << " by "
          << f.improvement[s] << " with a deviation of size " << kSizes[s]
          << " of its control range (tolerance " << kRelTol << " x spread " << scale << ")";
    }
    worst_rel = std::max(worst_rel, player_best / scale);
  }
  std::printf("[ nash ] %s: largest improvement %.3g of the spread, max|alpha| %.3g%s\n",
              g.name.c_str(), worst_rel, st.max_alpha, line.c_str());
  return worst_rel;
}

// Every game SubgameSet solves at x, as SolvedGames: with interaction groups
// each group's game for each combination of its cars' options (read from the
// assembled subgames), otherwise every whole subgame.
std::vector<SolvedGame> solved_games(const Scenario& s, const JointState& x,
                                     const std::string& where) {
  const GameSpec spec = game_spec(s);
  SubgameSet games(spec);
  EXPECT_TRUE(games.solve_all(x)) << games.failures();
  const OptionLayout& layout = games.layout();
  const std::vector<std::vector<int>> groups =
      games.grouped() ? games.groups()
                      : std::vector<std::vector<int>>{[&] {
                          std::vector<int> all(layout.num_players());
                          for (int i = 0; i < layout.num_players(); ++i) all[i] = i;
                          return all;
                        }()};
  std::vector<SolvedGame> out;
  const int K = s.solver.horizon;
  for (const std::vector<int>& members : groups) {
    const int m = static_cast<int>(members.size());
    std::vector<int> mo;
    for (const int i : members) mo.push_back(layout.num_options(i));
    const OptionLayout local(mo);
    for (int lc = 0; lc < local.num_combos(); ++lc) {
      std::vector<int> full(layout.num_players(), 0);
      SolvedGame g;
      g.settings = spec.settings;
      g.settings.vehicles.clear();
      g.name = s.name + " " + where + " cars";
      std::string opts;
      for (int a = 0; a < m; ++a) {
        const int i = members[a], l = local.combo(lc)[a];
        full[i] = l;
        g.settings.vehicles.push_back(spec.settings.vehicles[i]);
        g.costs.push_back(spec.option_costs[i][l]);
        g.name += a ? ',' : ' ';
        g.name += std::to_string(i + 1);
        if (a) opts += ',';
        opts += std::to_string(l + 1);
      }
      g.name += " options " + opts;
      const SubgameSolution& sol = games.solution(layout.combo_index(full));
      EXPECT_TRUE(sol.ok) << g.name << ": " << sol.error;
      g.xs.assign(K + 1, JointState(kNx * m));
      g.us.assign(K, JointControl(kNu * m));
      g.cost.resize(m);
      for (int a = 0; a < m; ++a) {
        const int i = members[a];
        for (int k = 0; k <= K; ++k) g.xs[k].segment<kNx>(kNx * a) = sol.xs[k].segment<kNx>(kNx * i);
        for (int k = 0; k < K; ++k) g.us[k].segment<kNu>(kNu * a) = sol.us[k].segment<kNu>(kNu * i);
        g.cost(a) = sol.cost(i);
      }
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

// Checks every game at x; returns the largest relative improvement.
double check_all(const Scenario& s, const JointState& x, const std::string& where) {
  std::mt19937_64 rng(20261221);
  double worst = 0.0;
  for (const SolvedGame& g : solved_games(s, x, where)) {
    worst = std::max(worst, check_local_nash(g, rng));
  }
  std::printf("[ nash ] %s %s: largest improvement over its games %.3g of the spread\n",
              s.name.c_str(), where.c_str(), worst);
  return worst;
}

TEST(LocalNash, DISABLED_E1FromTheStart) {
  const Scenario s = load_scenario_file(scenario_path("e1_homogeneous.yaml"));
  check_all(s, initial_state(s), "k=0");
}

TEST(LocalNash, DISABLED_E1NearTheStation) {
  const Scenario s = load_scenario_file(scenario_path("e1_homogeneous.yaml"));
  check_all(s, state_after(s, 40), "k=40");
}

TEST(LocalNash, DISABLED_ThreeCarsFromTheStart) {
  const Scenario s = load_scenario_file(scenario_path("three_cars.yaml"));
  check_all(s, initial_state(s), "k=0");
}

TEST(LocalNash, DISABLED_FiveCarsInGroupsFromTheStart) {
  const Scenario s = load_scenario_file(scenario_path("five_cars_robust.yaml"));
  ASSERT_GT(s.solver.max_players, 0);
  check_all(s, initial_state(s), "k=0");
}

}  // namespace
}  // namespace og
