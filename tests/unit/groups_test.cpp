// Interaction groups (solver.max_players, game/interaction_groups.hpp): how
// the cars are split, that a group's games are those of its cars alone, that
// a car's opinion and plan are its group's alone, that one group of every
// car is the exhaustive game to the bit, that a step's memory grows with the
// groups, and that five cars with groups of three are safe and live while
// solving 12 small games a step instead of 32 five-player ones.
#include <gtest/gtest.h>

#include <cstdio>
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

// A group's games are the games of those cars alone: the first group's
// solutions, combination by combination, are those of the exhaustive game
// of the first two cars by themselves, in the group's own coordinates; and
// a step holds no combination of every car's options.
TEST(GroupedSubgames, AGroupsGamesAreThoseOfItsCarsAlone) {
  const Scenario s = load_shipped("five_cars_robust.yaml");
  const JointState x = initial_state(s);
  SubgameSet grouped(game_spec(s));
  ASSERT_TRUE(grouped.solve_all(x));
  ASSERT_EQ(grouped.groups(), (Groups{{0, 1}, {2, 3, 4}}));
  EXPECT_EQ(grouped.group_games_solved(), 4 + 8);
  const std::vector<GroupGames> by = grouped.by_group();
  ASSERT_EQ(by.size(), 2u);
  EXPECT_EQ(by[1].members, (std::vector<int>{2, 3, 4}));
  EXPECT_EQ(by[1].num_combos(), 8);

  // the first group's cars alone, exhaustively
  Scenario front = s;
  front.vehicles.resize(2);
  front.solver.max_players = 0;
  SubgameSet alone(game_spec(front));
  ASSERT_TRUE(alone.solve_all(x.head(2 * kNx)));
  const GroupGames& g = by[0];
  ASSERT_EQ(g.members, (std::vector<int>{0, 1}));
  ASSERT_EQ(g.num_combos(), alone.num_combos());
  for (int c = 0; c < g.num_combos(); ++c) {
    const SubgameSolution& a = alone.solution(alone.layout().combo_index(g.layout.combo(c)));
    const SubgameSolution& gs = g.solution(c);
    ASSERT_EQ(gs.xs.size(), a.xs.size());
    for (std::size_t k = 0; k < a.xs.size(); ++k) {
      ASSERT_EQ(gs.xs[k], a.xs[k]) << "combination " << c << ", stage " << k;
    }
    for (int i = 0; i < 2; ++i) {
      EXPECT_EQ(gs.cost(i), a.cost(i));
      EXPECT_EQ(gs.Z0[i], a.Z0[i]);
      EXPECT_EQ(gs.zeta1[i], a.zeta1[i]);
    }
  }
  EXPECT_EQ(g.local(x), x.head(2 * kNx));
  EXPECT_THROW(grouped.solve(0, x), std::logic_error);
}

// One group of every car (max_players >= cars, a gap nobody exceeds) is the
// exhaustive game: the same episode to the bit; and a step solved as the
// agents solve it (begin_step, solve_step) is the step solve_all solves,
// on two threads, and the exhaustive game's.
TEST(GroupedSubgames, OneGroupOfEveryCarIsTheExhaustiveGame) {
  Scenario s = load_shipped("e3_l1_vs_l0_robust.yaml");
  s.steps = 40;
  const EpisodeResult exhaustive = Simulator(s).run();
  Scenario g = s;
  g.solver.max_players = 2;
  g.solver.group_gap = 1e4;
  const EpisodeResult grouped = Simulator(g).run();
  ASSERT_EQ(grouped.record.steps.size(), exhaustive.record.steps.size());
  for (std::size_t k = 0; k < exhaustive.record.steps.size(); ++k) {
    for (int i = 0; i < 2; ++i) {
      ASSERT_EQ(grouped.record.steps[k].x[i], exhaustive.record.steps[k].x[i]) << "step " << k;
      ASSERT_EQ(grouped.record.steps[k].z[i], exhaustive.record.steps[k].z[i]) << "step " << k;
      ASSERT_EQ(grouped.record.steps[k].u[i], exhaustive.record.steps[k].u[i]) << "step " << k;
    }
  }

  const JointState x = initial_state(s);
  SubgameSet one(game_spec(g)), all(game_spec(g)), full(game_spec(s));
  one.begin_step();
  ASSERT_TRUE(one.solve_step(x));
  ASSERT_TRUE(all.solve_all(x, 2));
  ASSERT_TRUE(full.solve_all(x));
  const GroupGames a = one.by_group()[0], b = all.by_group()[0];
  ASSERT_EQ(a.num_combos(), full.num_combos());
  for (int c = 0; c < full.num_combos(); ++c) {
    EXPECT_EQ(a.solution(c).xs.back(), b.solution(c).xs.back()) << "combination " << c;
    EXPECT_EQ(a.solution(c).xs.back(), full.solution(c).xs.back()) << "combination " << c;
    EXPECT_EQ(a.solution(c).Z1[1], full.solution(c).Z1[1]) << "combination " << c;
  }
}

// A car's opinion and plan are those of its group's game alone: in five
// cars with groups of at most three, each car's control (safety filter
// off: it is the one part that sees every car) and its next opinion and
// attention equal, to the bit, those of the same car in a scenario of its
// group's cars only, without groups. (Before, every car's opinion rows were
// standardised over every car's opinions, the other groups' zeros
// included, so a car's opinion moved with cars it does not play with.)
TEST(GroupedSubgames, ACarsOpinionAndPlanAreThoseOfItsGroupAlone) {
  Scenario s = load_shipped("five_cars_robust.yaml");
  s.planner.safety.enabled = false;
  const EpisodeResult r = Simulator(s).run();
  for (const int st : {0, 25, 50}) {
    JointState x = initial_state(s);
    OpinionState o = initial_opinion_state(s);
    for (int i = 0; i < 5; ++i) {
      x.segment<kNx>(kNx * i) = r.record.steps[st].x[i];
      o.z.segment(2 * i, 2) = r.record.steps[st].z[i];
      o.lambda(i) = r.record.steps[st].lambda[i];
    }
    o.zbar = o.z;
    o.zbar(0) += 0.01;  // a z_{k-1} apart from z_k
    AgentPlanner planner(planning_problem(s));
    ASSERT_TRUE(planner.prepare(x, o)) << planner.failures();
    for (const std::vector<int>& members : planner.games().groups()) {
      Scenario alone = s;
      alone.vehicles.clear();
      alone.solver.max_players = 0;
      for (const int i : members) alone.vehicles.push_back(s.vehicles[i]);
      const int m = static_cast<int>(members.size());
      JointState xa(kNx * m);
      OpinionState oa{Eigen::VectorXd(2 * m), Eigen::VectorXd(2 * m), Eigen::VectorXd(m)};
      for (int a = 0; a < m; ++a) {
        xa.segment<kNx>(kNx * a) = x.segment<kNx>(kNx * members[a]);
        oa.z.segment(2 * a, 2) = o.z.segment(2 * members[a], 2);
        oa.zbar.segment(2 * a, 2) = o.zbar.segment(2 * members[a], 2);
        oa.lambda(a) = o.lambda(members[a]);
      }
      AgentPlanner own(planning_problem(alone));
      ASSERT_TRUE(own.prepare(xa, oa)) << own.failures();
      for (int a = 0; a < m; ++a) {
        const int i = members[a];
        const OpinionUpdate u = planner.opinion(i), v = own.opinion(a);
        EXPECT_EQ(u.z_next, v.z_next) << "step " << st << ", car " << i + 1;
        EXPECT_EQ(u.lambda_next, v.lambda_next) << "step " << st << ", car " << i + 1;
        EXPECT_EQ(u.poi, v.poi) << "step " << st << ", car " << i + 1;
        for (const Policy pol : {Policy::L0, Policy::L1}) {
          EXPECT_EQ(planner.control(i, pol).u, own.control(a, pol).u)
              << "step " << st << ", car " << i + 1;
        }
      }
    }
  }
}

// What a step keeps in memory grows with the groups, not with the
// combinations of every car's options: twenty cars in the same groups of
// two and three as ten (the same five-car pattern repeated, 60 m apart,
// farther than solver.group_gap) hold about twice the bytes, and a step of
// forty cars (2^40 combinations) can be planned at all.
TEST(GroupedSubgames, AStepsMemoryGrowsWithTheGroups) {
  const Scenario five = load_shipped("five_cars_robust.yaml");
  auto repeated = [&](int copies) {
    Scenario s = five;
    s.vehicles.clear();
    for (int c = 0; c < copies; ++c) {
      for (const auto& v : five.vehicles) {
        auto w = v;
        w.name = v.name + "_" + std::to_string(c);
        w.x0(PX) -= 60.0 * c;
        s.vehicles.push_back(w);
      }
    }
    return s;
  };
  auto bytes = [&](int copies) {
    const Scenario s = repeated(copies);
    AgentPlanner p(planning_problem(s));
    EXPECT_TRUE(p.prepare(initial_state(s), initial_opinion_state(s))) << p.failures();
    EXPECT_EQ(static_cast<int>(p.games().groups().size()), 2 * copies);
    for (int i = 0; i < s.num_vehicles(); ++i) {
      EXPECT_FALSE(p.control(i, s.vehicles[i].policy).fallback) << "car " << i + 1;
    }
    return static_cast<double>(p.state_bytes());
  };
  const double b2 = bytes(2), b4 = bytes(4);
  std::printf("[ memory ] a step's state: %.0f bytes at 10 cars, %.0f at 20\n", b2, b4);
  EXPECT_GT(b4, 1.9 * b2);
  EXPECT_LT(b4, 2.1 * b2);
  EXPECT_GT(bytes(8), 0.0);  // 40 cars
}

// An agent that solves only its own group's games (SubgameSet::set_needed,
// what the agents do with shared solving on) plans the same control, L0 or
// L1, and steps its opinion to the same bits as one that solves every group's,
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
      for (const Policy pol : {Policy::L0, Policy::L1}) {
        const PlanResult a = all.control(ego, pol), b = own.control(ego, pol);
        EXPECT_EQ(a.u, b.u) << "step " << st << ", car " << ego + 1;
      }
      EXPECT_EQ(all.opinion(ego).z_next, own.opinion(ego).z_next)
          << "step " << st << ", car " << ego + 1;
    }
  }
}

// planner.reachable_games (eight_cars_every_booth_robust.yaml, every booth an
// option of every car): car 1 just before the station in the top lane can
// reach booth 1 only, so its games have that booth alone, while the cars far
// behind keep all four. Each game is the one of the same booths without the
// option, to the bit; a car's opinion keeps the entries of the booths out of
// its games; off, every car has every booth in every game.
TEST(GroupedSubgames, ACarsGamesHaveOnlyTheBoothsItCanStillReach) {
  const Scenario s = load_shipped("eight_cars_every_booth_robust.yaml");
  ASSERT_TRUE(s.planner.reach.games);
  Scenario every = s;
  every.planner.reach.games = false;
  // car 1 (0-based 0) 5 m before the station in booth 1's lane, car 2 beside
  // it in booth 2's; the others 100 m and more behind
  JointState x = initial_state(s);
  const std::vector<std::pair<double, double>> xy = {{45, 18},   {44, 12},   {-60, 6},  {-61, 0},
                                                     {-100, 18}, {-101, 12}, {-102, 6}, {-103, 0}};
  for (int i = 0; i < 8; ++i) {
    x(kNx * i + PX) = xy[i].first;
    x(kNx * i + PY) = xy[i].second;
  }
  SubgameSet reach(game_spec(s)), all(game_spec(every));
  ASSERT_TRUE(reach.solve_all(x));
  ASSERT_TRUE(all.solve_all(x));
  ASSERT_EQ(reach.groups(), all.groups());
  const std::vector<GroupGames> r = reach.by_group(), a = all.by_group();
  ASSERT_EQ(r[0].members, (std::vector<int>{0, 1}));
  EXPECT_EQ(r[0].options, (std::vector<std::vector<int>>{{0}, {1}}));
  EXPECT_EQ(r[0].num_combos(), 1);
  int solved = 0;
  for (std::size_t g = 0; g < r.size(); ++g) {
    solved += r[g].num_combos();
    EXPECT_EQ(a[g].num_combos(), 1 << (2 * static_cast<int>(a[g].members.size())));
    if (g == 0) continue;
    for (const auto& o : r[g].options) EXPECT_EQ(o, (std::vector<int>{0, 1, 2, 3}));
  }
  EXPECT_EQ(reach.group_games_solved(), solved);
  EXPECT_LT(reach.group_games_solved(), all.group_games_solved());
  for (std::size_t g = 0; g < r.size(); ++g) {
    for (int c = 0; c < r[g].num_combos(); ++c) {
      const SubgameSolution& mine = r[g].solution(c);
      const SubgameSolution& full = a[g].solution(a[g].layout.combo_index(r[g].scenario_combo(c)));
      ASSERT_EQ(mine.xs.size(), full.xs.size());
      for (std::size_t k = 0; k < full.xs.size(); ++k) {
        ASSERT_EQ(mine.xs[k], full.xs[k]) << "group " << g << ", combination " << c;
      }
    }
  }

  // the opinions: car 1's entries of booths 2 to 4 held, over all four
  OpinionState o = initial_opinion_state(s);
  o.z.segment(0, 4) << 0.3, -0.2, 0.1, 0.05;
  o.z.segment(4, 4) << -0.1, 0.4, 0.2, 0.0;
  o.zbar = o.z;
  AgentPlanner pr(planning_problem(s)), pa(planning_problem(every));
  ASSERT_TRUE(pr.prepare(x, o));
  ASSERT_TRUE(pa.prepare(x, o));
  const OpinionUpdate ur = pr.opinion(0), ua = pa.opinion(0);
  ASSERT_EQ(ur.z_next.size(), 4);
  EXPECT_EQ(ur.z_next.tail(3), o.z.segment(1, 3));
  EXPECT_NE(ua.z_next.tail(3), o.z.segment(1, 3));
  EXPECT_TRUE(ur.z_next.allFinite());
  // a car far behind has the same games either way, and so the same opinion
  // and plan as without the option
  EXPECT_EQ(pr.opinion(4).z_next, pa.opinion(4).z_next);
  EXPECT_EQ(pr.control(4, Policy::L0).u, pa.control(4, Policy::L0).u);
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
