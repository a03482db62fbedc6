// Shared subgame solving (episode/shared_solving.hpp): the split of the
// subgames, a solution through the protocol's flat form and back, the checks
// a received solution passes, and the agents' step built from their own and
// received solutions equal to one agent solving everything.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <set>

#include "episode/problem.hpp"
#include "episode/shared_solving.hpp"
#include "episode/stepper.hpp"

#include "support.hpp"

namespace og {
namespace {

using test::load_shipped;

template <class A, class B>
bool same_bits(const A& a, const B& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
}

// every member of two solutions, bit for bit
void expect_same(const SubgameSolution& a, const SubgameSolution& b) {
  EXPECT_EQ(a.ok, b.ok);
  EXPECT_EQ(a.iterations, b.iterations);
  ASSERT_EQ(a.xs.size(), b.xs.size());
  ASSERT_EQ(a.us.size(), b.us.size());
  ASSERT_EQ(a.Z0.size(), b.Z0.size());
  for (std::size_t k = 0; k < a.xs.size(); ++k) EXPECT_TRUE(same_bits(a.xs[k], b.xs[k])) << k;
  for (std::size_t k = 0; k < a.us.size(); ++k) EXPECT_TRUE(same_bits(a.us[k], b.us[k])) << k;
  EXPECT_TRUE(same_bits(a.cost, b.cost));
  EXPECT_EQ(std::memcmp(&a.social_cost, &b.social_cost, sizeof(double)), 0);
  for (std::size_t i = 0; i < a.Z0.size(); ++i) {
    EXPECT_TRUE(same_bits(a.Z0[i], b.Z0[i]));
    EXPECT_TRUE(same_bits(a.Z1[i], b.Z1[i]));
    EXPECT_TRUE(same_bits(a.zeta0[i], b.zeta0[i]));
    EXPECT_TRUE(same_bits(a.zeta1[i], b.zeta1[i]));
  }
}

TEST(SharedSolving, EverySubgameHasOneSolverAndTheSharesAreEven) {
  for (const std::vector<int>& sharers :
       {std::vector<int>{0}, std::vector<int>{0, 1}, std::vector<int>{0, 2, 3},
        std::vector<int>{1, 2, 3, 5}}) {
    for (const int games : {1, 4, 16, 27}) {
      std::multiset<int> seen;
      std::size_t smallest = 1000, largest = 0;
      for (const int v : sharers) {
        const std::vector<int> mine = share_of(v, sharers, games);
        smallest = std::min(smallest, mine.size());
        largest = std::max(largest, mine.size());
        for (const int c : mine) {
          seen.insert(c);
          EXPECT_EQ(solver_of(c, sharers), v);
        }
      }
      EXPECT_EQ(static_cast<int>(seen.size()), games);
      for (int c = 0; c < games; ++c) EXPECT_EQ(seen.count(c), 1u) << c;
      EXPECT_LE(largest - smallest, 1u);
    }
  }
  EXPECT_EQ(solver_of(0, {}), -1);
  EXPECT_TRUE(share_of(4, {0, 1}, 4).empty());  // not a sharer: no share
}

class SolutionCodec : public ::testing::Test {
 protected:
  void SetUp() override {
    s = load_shipped("three_cars.yaml");
    layout = std::make_unique<OptionLayout>(option_layout(s));
    games = std::make_unique<SubgameSet>(game_spec(s));
    games->solve_all(initial_state(s));
    ASSERT_TRUE(games->all_ok()) << games->failures();
  }
  Scenario s;
  std::unique_ptr<OptionLayout> layout;
  std::unique_ptr<SubgameSet> games;
};

TEST_F(SolutionCodec, ASolutionComesBackBitForBit) {
  for (const int c : {0, 13, 26}) {
    const SolutionMsg m = encode_solution(games->solution(c), *layout, c);
    EXPECT_EQ(m.subgame, c);
    EXPECT_EQ(m.options.size(), 3u);
    EXPECT_LE(m.xs.size(), static_cast<std::size_t>(kMaxSolutionDoubles));
    const DecodedSolution d = decode_solution(m, *layout, s.solver.horizon);
    ASSERT_TRUE(d.solution) << d.refused;
    expect_same(*d.solution, games->solution(c));
  }
}

TEST_F(SolutionCodec, AReceivedSolutionIsCheckedAgainstThisGame) {
  const SolutionMsg good = encode_solution(games->solution(5), *layout, 5);
  const int K = s.solver.horizon;
  auto refused = [&](SolutionMsg m, const std::string& why, int horizon) {
    const DecodedSolution d = decode_solution(m, *layout, horizon);
    EXPECT_FALSE(d.solution);
    EXPECT_NE(d.refused.find(why), std::string::npos) << d.refused;
  };
  SolutionMsg m = good;
  m.subgame = 27;
  refused(m, "no such subgame", K);
  m = good;
  m.subgame = -1;
  refused(m, "no such subgame", K);
  m = good;
  m.options[0] = m.options[0] == 1 ? 2 : 1;
  refused(m, "options", K);
  m = good;
  m.options.pop_back();
  refused(m, "options", K);
  refused(good, "horizon", K + 1);
  m = good;
  m.xs.pop_back();
  refused(m, "sizes", K);
  m = good;
  m.Z1.push_back(0.0);
  refused(m, "sizes", K);
  m = good;
  m.zeta0.clear();
  refused(m, "sizes", K);
  m = good;
  m.us[7] = std::nan("");
  refused(m, "not finite", K);
  m = good;
  m.Z0[3] = INFINITY;
  refused(m, "not finite", K);
  m = good;
  m.social_cost = std::nan("");
  refused(m, "social cost", K);
  // a failed solve carries no plan and fails at the receiver too
  m = good;
  m.ok = false;
  m.error = "diverged";
  m.xs.clear();
  const DecodedSolution d = decode_solution(m, *layout, K);
  ASSERT_TRUE(d.solution);
  EXPECT_FALSE(d.solution->ok);
  EXPECT_EQ(d.solution->error, "diverged");
}

TEST(SharedSolving, GamesPastTheProtocolsBoundsOrOfGroupsAreNotShared) {
  SolverConfig k15, longest;
  longest.horizon = kMaxHorizon;
  EXPECT_FALSE(cannot_share(OptionLayout({2, 2, 2, 2}), k15));
  EXPECT_FALSE(cannot_share(OptionLayout(std::vector<int>(kMaxSharedPlayers, 2)), longest));
  SolverConfig grouped;
  grouped.max_players = 3;
  const auto groups = cannot_share(OptionLayout({2, 2, 2, 2, 2}), grouped);
  ASSERT_TRUE(groups);
  EXPECT_NE(groups->find("interaction groups"), std::string::npos) << *groups;
  const auto seven = cannot_share(OptionLayout(std::vector<int>(kMaxSharedPlayers + 1, 2)), k15);
  ASSERT_TRUE(seven);
  EXPECT_NE(seven->find("7 players"), std::string::npos) << *seven;
}

// Agents that each solve their share and install the others' (through the
// flat form) end every step exactly where one agent solving all subgames
// ends: controls, opinions and the warm starts of the next step.
void expect_shared_equals_alone(Scenario s, int steps) {
  const PlanningProblem problem = planning_problem(s);
  const OptionLayout layout = option_layout(s);
  const int n = s.num_vehicles();
  std::vector<int> sharers(n);
  for (int v = 0; v < n; ++v) sharers[v] = v;
  AgentPlanner alone(problem);
  std::vector<std::unique_ptr<AgentPlanner>> agents;
  for (int v = 0; v < n; ++v) agents.push_back(std::make_unique<AgentPlanner>(problem));
  EpisodeStepper ep(s);
  for (int k = 0; k < steps; ++k) {
    SCOPED_TRACE("step " + std::to_string(k));
    ASSERT_TRUE(alone.prepare(ep.x(), ep.opinions())) << alone.failures();
    std::vector<std::vector<SolutionMsg>> published(n);
    for (int v = 0; v < n; ++v) {
      SubgameSet& g = agents[v]->subgames();
      g.begin_step();
      EXPECT_EQ(g.missing(), layout.num_combos());
      for (const int c : share_of(v, sharers, layout.num_combos())) {
        published[v].push_back(encode_solution(g.solve(c, ep.x()), layout, c));
      }
    }
    for (int v = 0; v < n; ++v) {
      SubgameSet& g = agents[v]->subgames();
      for (int w = 0; w < n; ++w) {
        if (w == v) continue;
        for (const SolutionMsg& m : published[w]) {
          const DecodedSolution d = decode_solution(m, layout, s.solver.horizon);
          ASSERT_TRUE(d.solution) << d.refused;
          g.install(m.subgame, *d.solution);
        }
      }
      EXPECT_EQ(g.missing(), 0);
      ASSERT_TRUE(agents[v]->finish(ep.x(), ep.opinions())) << agents[v]->failures();
      for (int c = 0; c < layout.num_combos(); ++c) {
        expect_same(g.solution(c), alone.games().solution(c));
      }
    }
    std::vector<VehicleInput> in(n);
    for (int v = 0; v < n; ++v) {
      const PlanResult a = alone.control(v, s.vehicles[v].policy);
      const PlanResult b = agents[v]->control(v, s.vehicles[v].policy);
      EXPECT_TRUE(same_bits(a.u, b.u)) << a.u.transpose() << " vs " << b.u.transpose();
      for (int j = 0; j < n; ++j) {
        const OpinionUpdate oa = alone.opinion(j), ob = agents[v]->opinion(j);
        EXPECT_TRUE(same_bits(oa.z_next, ob.z_next));
        EXPECT_EQ(std::memcmp(&oa.lambda_next, &ob.lambda_next, sizeof(double)), 0);
      }
      const OpinionUpdate o = alone.opinion(v);
      in[v].u = a.u;
      in[v].next = OpinionSample{o.z_next, o.lambda_next, o.poi};
    }
    ep.advance(in, 0.0);
  }
}

TEST(SharedSolving, TwoAgentsSharingEqualOneSolvingAll) {
  Scenario s = load_shipped("e3_l1_vs_l0.yaml");
  expect_shared_equals_alone(s, 6);
}

TEST(SharedSolving, WarmStartsFromReceivedSolutionsEqualOwnOnes) {
  Scenario s = load_shipped("e1_homogeneous.yaml");
  s.solver.warm_start = true;
  s.solver.iterations = 6;  // few: the warm start shows in the result
  expect_shared_equals_alone(s, 6);
}

TEST(SharedSolving, ThreeAgentsSharingEqualOneSolvingAll) {
  expect_shared_equals_alone(load_shipped("three_cars.yaml"), 2);
}

// og_sim --threads: the subgames of a step on several threads, the same bits
TEST(SharedSolving, SolvingOnThreadsGivesTheSameBits) {
  const Scenario s = load_shipped("three_cars.yaml");
  const JointState x = initial_state(s);
  SubgameSet one(game_spec(s)), three(game_spec(s));
  ASSERT_TRUE(one.solve_all(x, 1));
  ASSERT_TRUE(three.solve_all(x, 3));
  EXPECT_EQ(three.missing(), 0);
  for (int c = 0; c < one.num_combos(); ++c) expect_same(three.solution(c), one.solution(c));
  // more threads than subgames is one per subgame
  const Scenario e1 = load_shipped("e1_homogeneous.yaml");
  SubgameSet a(game_spec(e1)), b(game_spec(e1));
  ASSERT_TRUE(a.solve_all(initial_state(e1), 1));
  ASSERT_TRUE(b.solve_all(initial_state(e1), 64));
  for (int c = 0; c < a.num_combos(); ++c) expect_same(b.solution(c), a.solution(c));
}

TEST(SharedSolving, ASubgameNeitherSolvedNorReceivedFailsTheStep) {
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  AgentPlanner p(planning_problem(s));
  const EpisodeStepper ep(s);
  ASSERT_TRUE(p.prepare(ep.x(), ep.opinions()));
  SubgameSet& g = p.subgames();
  g.begin_step();
  for (int c = 0; c + 1 < g.num_combos(); ++c) g.solve(c, ep.x());
  EXPECT_EQ(g.missing(), 1);
  EXPECT_FALSE(g.all_ok());
  EXPECT_NE(g.failures().find("not solved this step"), std::string::npos) << g.failures();
  EXPECT_FALSE(p.finish(ep.x(), ep.opinions()));
  EXPECT_TRUE(p.control(0, Policy::L0).fallback);
}

}  // namespace
}  // namespace og
