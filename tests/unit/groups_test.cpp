// Interaction groups (solver.max_players, game/interaction_groups.hpp): how
// the cars are split, that the subgames assembled from the groups' games are
// those games exactly, that one group of every car is the exhaustive game to
// the bit, and that five cars with groups of three are safe and live while
// solving 12 small games a step instead of 32 five-player ones.
#include <gtest/gtest.h>

#include <random>
#include <string>

#include "episode/problem.hpp"
#include "game/interaction_groups.hpp"
#include "planning/agent_planner.hpp"
#include "sim/simulator.hpp"

#include "support.hpp"

namespace og {
namespace {

using test::load_shipped;

using Groups = std::vector<std::vector<int>>;

JointState cars(const std::vector<std::pair<double, double>>& xy) {
  JointState x = JointState::Zero(kNx * static_cast<int>(xy.size()));
  for (std::size_t i = 0; i < xy.size(); ++i) {
    x(kNx * i + PX) = xy[i].first;
    x(kNx * i + PY) = xy[i].second;
    x(kNx * i + V) = 3.0;
  }
  return x;
}

TEST(InteractionGroups, OffIsOneGroupOfEveryCar) {
  const JointState x = cars({{0, 0}, {100, 0}, {200, 7}});
  EXPECT_EQ(interaction_groups(x, 0, 20.0), (Groups{{0, 1, 2}}));
}

TEST(InteractionGroups, CarsFurtherApartThanTheGapNeverShareAGame) {
  // in driving order: car 2 (x 60), car 0 (x 30), car 1 (x 25)
  const JointState x = cars({{30, 0}, {25, 7}, {60, 0}});
  EXPECT_EQ(interaction_groups(x, 3, 20.0), (Groups{{0, 1}, {2}}));
  EXPECT_EQ(interaction_groups(x, 3, 40.0), (Groups{{0, 1, 2}}));
}

TEST(InteractionGroups, ALongRunIsCutWhereTheCarsAreFurthestApart) {
  // five_cars' start: in driving order car 2, 1, 4, 3, 5 (0-based 1, 0, 3, 2,
  // 4), consecutive distances 5.83, 7.62, 5.83, 12; two pieces of at most
  // three: after the second car (cut 7.62) or after the third (cut 5.83)
  const Scenario s = load_shipped("five_cars_robust.yaml");
  EXPECT_EQ(interaction_groups(initial_state(s), 3, 20.0), (Groups{{0, 1}, {2, 3, 4}}));
  // groups of two: three pieces; the cuts 7.62 and 12 keep car 3 and car 4
  // (0-based 2, 3), 5.83 m apart, together
  EXPECT_EQ(interaction_groups(initial_state(s), 2, 20.0), (Groups{{0, 1}, {2, 3}, {4}}));
}

TEST(InteractionGroups, EveryCarIsInExactlyOneGroupOfAtMostMaxPlayers) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> px(-40.0, 60.0), py(-1.0, 8.0);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 2 + trial % 7, k = 1 + trial % 4;
    std::vector<std::pair<double, double>> xy;
    for (int i = 0; i < n; ++i) xy.emplace_back(px(rng), py(rng));
    const Groups g = interaction_groups(cars(xy), k, 15.0);
    std::vector<int> seen(n, 0);
    int pieces = 0;
    for (const auto& grp : g) {
      ASSERT_FALSE(grp.empty());
      EXPECT_LE(static_cast<int>(grp.size()), k);
      EXPECT_TRUE(std::is_sorted(grp.begin(), grp.end()));
      for (const int i : grp) ++seen[i];
      ++pieces;
    }
    for (int i = 0; i < n; ++i) EXPECT_EQ(seen[i], 1) << "car " << i << ", trial " << trial;
    EXPECT_GE(pieces, (n + k - 1) / k);
  }
}

TEST(InteractionGroups, AStateThatIsNotFiniteIsOneGroup) {
  JointState x = cars({{0, 0}, {100, 0}});
  x(PX) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(interaction_groups(x, 1, 20.0), (Groups{{0, 1}}));
}

// The subgame of each combination is the groups' games side by side: the
// nominal plans, costs and value models of a group's cars are those of the
// game of those cars alone, and a car's value model has no entry for the
// cars of other groups.
TEST(GroupedSubgames, AreTheGroupsGamesSideBySide) {
  const Scenario s = load_shipped("five_cars_robust.yaml");
  const JointState x = initial_state(s);
  SubgameSet grouped(game_spec(s));
  ASSERT_TRUE(grouped.solve_all(x));
  ASSERT_EQ(grouped.groups(), (Groups{{0, 1}, {2, 3, 4}}));
  EXPECT_EQ(grouped.group_games_solved(), 4 + 8);

  // the first group's cars alone, exhaustively
  Scenario front = s;
  front.vehicles.resize(2);
  front.solver.max_players = 0;
  SubgameSet alone(game_spec(front));
  ASSERT_TRUE(alone.solve_all(x.head(2 * kNx)));
  const OptionLayout& lay = grouped.layout();
  for (int c = 0; c < lay.num_combos(); ++c) {
    const std::vector<int>& l = lay.combo(c);
    const SubgameSolution& g = grouped.solution(c);
    const SubgameSolution& a = alone.solution(alone.layout().combo_index({l[0], l[1]}));
    for (std::size_t k = 0; k < a.xs.size(); ++k) {
      ASSERT_EQ(g.xs[k].head(2 * kNx), a.xs[k]) << "combination " << c << ", stage " << k;
    }
    for (int i = 0; i < 2; ++i) {
      EXPECT_EQ(g.cost(i), a.cost(i));
      EXPECT_EQ(g.Z0[i].topLeftCorner(2 * kNx, 2 * kNx), a.Z0[i]);
      EXPECT_EQ(g.zeta1[i].head(2 * kNx), a.zeta1[i]);
      // nothing of the rear group's cars in a front car's value model
      EXPECT_TRUE(g.Z0[i].rightCols(3 * kNx).isZero(0.0));
      EXPECT_TRUE(g.zeta0[i].tail(3 * kNx).isZero(0.0));
    }
  }
}

// One group of every car (max_players >= cars, a gap nobody exceeds) is the
// exhaustive game: the same episode to the bit, one step solved through
// SubgameSet::solve as the agents do and the next through solve_all.
TEST(GroupedSubgames, OneGroupOfEveryCarIsTheExhaustiveGame) {
  Scenario s = load_shipped("e3_l1_vs_l0_robust.yaml");
  s.steps = 40;
  const EpisodeResult exhaustive = Simulator(s).run();
  s.solver.max_players = 2;
  s.solver.group_gap = 1e4;
  const EpisodeResult grouped = Simulator(s).run();
  ASSERT_EQ(grouped.record.steps.size(), exhaustive.record.steps.size());
  for (std::size_t k = 0; k < exhaustive.record.steps.size(); ++k) {
    for (int i = 0; i < 2; ++i) {
      ASSERT_EQ(grouped.record.steps[k].x[i], exhaustive.record.steps[k].x[i]) << "step " << k;
      ASSERT_EQ(grouped.record.steps[k].z[i], exhaustive.record.steps[k].z[i]) << "step " << k;
    }
  }

  const JointState x = initial_state(s);
  SubgameSet one(game_spec(s)), all(game_spec(s));
  one.begin_step();
  for (int c = 0; c < one.num_combos(); ++c) one.solve(c, x);
  ASSERT_TRUE(all.solve_all(x, 2));
  for (int c = 0; c < one.num_combos(); ++c) {
    EXPECT_EQ(one.solution(c).xs.back(), all.solution(c).xs.back()) << "combination " << c;
  }
}

// An L0 agent that solves only its own group's games (SubgameSet::set_needed,
// what the agents do with shared solving on) plans the same control and
// steps its opinion to the same bits as one that solves every group's,
// along an episode of five cars; and it solves fewer games.
TEST(GroupedSubgames, AnAgentNeedsOnlyItsOwnGroupsGames) {
  const Scenario s = load_shipped("five_cars_robust.yaml");
  const EpisodeResult r = Simulator(s).run();
  OpinionState o = initial_opinion_state(s);
  for (const int st : {0, 20, 45, 70, 100}) {
    JointState x = initial_state(s);
    for (int i = 0; i < 5; ++i) x.segment<kNx>(kNx * i) = r.record.steps[st].x[i];
    for (int i = 0; i < 5; ++i) {
      o.z.segment(2 * i, 2) = r.record.steps[st].z[i];
      o.lambda(i) = r.record.steps[st].lambda[i];
    }
    o.zbar = o.z;
    for (int ego = 0; ego < 5; ++ego) {
      AgentPlanner all(planning_problem(s)), own(planning_problem(s));
      std::vector<bool> need(5, false);
      need[ego] = true;
      own.subgames().set_needed(need);
      ASSERT_TRUE(all.prepare(x, o));
      ASSERT_TRUE(own.prepare(x, o));
      EXPECT_LT(own.games().group_games_solved(), all.games().group_games_solved());
      const PlanResult a = all.control(ego, Policy::L0), b = own.control(ego, Policy::L0);
      EXPECT_EQ(a.u, b.u) << "step " << st << ", car " << ego + 1;
      EXPECT_EQ(all.opinion(ego).z_next, own.opinion(ego).z_next)
          << "step " << st << ", car " << ego + 1;
    }
  }
}

// five_cars_robust.yaml: with groups of at most three cars the five cars take
// alternate booths in driving order, safely, and every car passes; a step
// never needs more than 2^3 + 2^2 games of at most three players (exhaustive
// enumeration: 32 of five).
TEST(GroupedSubgames, FiveCarsInGroupsOfThreeAreSafeAndLive) {
  const Scenario s = load_shipped("five_cars_robust.yaml");
  ASSERT_EQ(s.solver.max_players, 3);
  const EpisodeResult r = Simulator(s).run();
  const EpisodeSummary& sum = r.summary;
  EXPECT_FALSE(sum.collision);
  EXPECT_FALSE(sum.obstacle_entered);
  EXPECT_FALSE(sum.road_departure);
  EXPECT_TRUE(sum.passed_all);
  EXPECT_EQ(r.fallbacks, 0);
  // the upper lane's cars (1, 3, 5) take booth 1, the lower lane's booth 2
  for (int i = 0; i < 5; ++i) EXPECT_EQ(sum.vehicles[i].booth, i % 2 == 0 ? 1 : 2) << i;

  SubgameSet games(game_spec(s));
  JointState x = initial_state(s);
  for (const int st : {0, 30, 60, 90}) {
    for (int i = 0; i < 5; ++i) x.segment<kNx>(kNx * i) = r.record.steps[st].x[i];
    const int before = games.group_games_solved();
    games.begin_step();
    ASSERT_TRUE(games.solve_all(x));
    EXPECT_LE(games.group_games_solved() - before, 12) << "step " << st;
    for (const auto& g : games.groups()) EXPECT_LE(g.size(), 3u) << "step " << st;
  }
}

}  // namespace
}  // namespace og
