// Timing of the planning core on the shipped scenarios:
//   BM_SubgameSolve     one toll-station subgame, 36 iLQ iterations (target <= 1 ms)
//   BM_AgentStepL0      one agent's full step: 4 subgames + GiNOD + L0 (target <= 5 ms)
//   BM_PlannerL1        the L1 planner alone, subgames already solved (target <= 3 ms)
//   BM_AgentStepShared  one agent's step with shared solving: its share of the
//                       subgames solved, the others' decoded from the protocol's
//                       flat form and installed, its opinion step and QMDP
//                       (E1, three cars, four cars; target <= 3 ms for E1)
//   BM_ThreeCarStep     a whole three-car simulator step (every agent), on 1
//   BM_FourCarStep      and 2 threads (og_sim --threads), and four cars
#include <benchmark/benchmark.h>

#include "episode/problem.hpp"
#include "episode/shared_solving.hpp"
#include "planning/agent_planner.hpp"
#include "scenario/scenario.hpp"

namespace {

og::Scenario load(const char* name) {
  return og::load_scenario_file(std::string(OG_SOURCE_DIR) + "/deploy/scenarios/" + name);
}

// A state in the interesting part of the episode: lane costs active, close
// to the station, the cars 4 m apart laterally.
og::JointState mid_state(const og::Scenario& s) {
  og::JointState x = og::initial_state(s);
  for (int i = 0; i < s.num_vehicles(); ++i) x(og::kNx * i + og::PX) += 30.0;
  return x;
}

og::OpinionState opinions(const og::Scenario& s) {
  og::OpinionState o;
  o.z = og::initial_opinions(s);
  o.z = o.z.array() + 0.05 * Eigen::ArrayXd::LinSpaced(o.z.size(), -1.0, 1.0);
  o.zbar = o.z;
  o.lambda = Eigen::VectorXd::Constant(s.num_vehicles(), 1.0);
  return o;
}

void BM_SubgameSolve(benchmark::State& st) {
  const og::Scenario s = load("e1_homogeneous.yaml");
  og::SubgameSet games(og::game_spec(s));
  const og::JointState x = mid_state(s);
  for (auto _ : st) {
    games.solve_all(x);  // 4 subgames
    benchmark::DoNotOptimize(games.solution(0).social_cost);
  }
  st.SetItemsProcessed(st.iterations() * games.num_combos());
  // seconds per subgame (printed with an SI prefix: "1.1m" is 1.1 ms)
  st.counters["s_per_subgame"] =
      benchmark::Counter(games.num_combos(), benchmark::Counter::kIsIterationInvariantRate |
                                                 benchmark::Counter::kInvert);
}
BENCHMARK(BM_SubgameSolve)->Unit(benchmark::kMillisecond);

// One agent's full step (4 subgames, its opinion step, L0), for the paper's
// E1 (arg 0) and the robust E1 (arg 1: value bias, 10 opinion substeps, the
// safety filter, the commitment).
void BM_AgentStepL0(benchmark::State& st) {
  const og::Scenario s = load(st.range(0) ? "e1_homogeneous_robust.yaml" : "e1_homogeneous.yaml");
  og::AgentPlanner p(og::planning_problem(s));
  const og::JointState x = mid_state(s);
  const og::OpinionState o = opinions(s);
  for (auto _ : st) {
    p.prepare(x, o);
    benchmark::DoNotOptimize(p.control(0, og::Policy::L0).u);
    benchmark::DoNotOptimize(p.opinion(0).z_next);
  }
}
BENCHMARK(BM_AgentStepL0)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_PlannerL1(benchmark::State& st) {
  const og::Scenario s = load(st.range(0) ? "e3_l1_vs_l0_robust.yaml" : "e3_l1_vs_l0.yaml");
  og::AgentPlanner p(og::planning_problem(s));
  p.prepare(mid_state(s), opinions(s));
  for (auto _ : st) benchmark::DoNotOptimize(p.control(0, og::Policy::L1).u);
}
BENCHMARK(BM_PlannerL1)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_PlannerL0(benchmark::State& st) {
  const og::Scenario s = load("e1_homogeneous.yaml");
  og::AgentPlanner p(og::planning_problem(s));
  p.prepare(mid_state(s), opinions(s));
  for (auto _ : st) benchmark::DoNotOptimize(p.control(0, og::Policy::L0).u);
}
BENCHMARK(BM_PlannerL0)->Unit(benchmark::kMicrosecond);

const char* const kShared[] = {"e1_homogeneous.yaml", "three_cars.yaml", "four_cars.yaml"};

void BM_AgentStepShared(benchmark::State& st) {
  const og::Scenario s = load(kShared[st.range(0)]);
  const int n = s.num_vehicles();
  const og::OptionLayout layout = og::option_layout(s);
  const og::JointState x = mid_state(s);
  const og::OpinionState o = opinions(s);
  std::vector<int> sharers(n);
  for (int v = 0; v < n; ++v) sharers[v] = v;
  const std::vector<int> mine = og::share_of(0, sharers, layout.num_combos());
  // what the other agents publish for this state
  og::SubgameSet others(og::game_spec(s));
  others.solve_all(x);
  std::vector<og::SolutionMsg> received;
  for (int c = 0; c < layout.num_combos(); ++c) {
    if (og::solver_of(c, sharers) != 0)
      received.push_back(og::encode_solution(others.solution(c), layout, c));
  }
  og::AgentPlanner p(og::planning_problem(s));
  for (auto _ : st) {
    og::SubgameSet& g = p.subgames();
    g.begin_step();
    for (const int c : mine) g.solve(c, x);
    for (const og::SolutionMsg& m : received) {
      g.install(m.subgame, *og::decode_solution(m, layout, s.solver.horizon).solution);
    }
    p.finish(x, o);
    benchmark::DoNotOptimize(p.control(0, s.vehicles[0].policy).u);
    benchmark::DoNotOptimize(p.opinion(0).z_next);
  }
  st.counters["own_subgames"] = static_cast<double>(mine.size());
  st.counters["subgames"] = layout.num_combos();
}
BENCHMARK(BM_AgentStepShared)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);

void many_car_step(benchmark::State& st, const char* file) {
  const og::Scenario s = load(file);
  og::AgentPlanner p(og::planning_problem(s));
  p.set_threads(static_cast<int>(st.range(0)));
  const og::JointState x = mid_state(s);
  const og::OpinionState o = opinions(s);
  for (auto _ : st) {
    p.prepare(x, o);
    for (int i = 0; i < s.num_vehicles(); ++i) {
      benchmark::DoNotOptimize(p.control(i, s.vehicles[i].policy).u);
      benchmark::DoNotOptimize(p.opinion(i).z_next);
    }
  }
  st.counters["subgames"] = p.games().num_combos();
  st.counters["threads"] = static_cast<double>(st.range(0));
}
void BM_ThreeCarStep(benchmark::State& st) { many_car_step(st, "three_cars.yaml"); }
void BM_FourCarStep(benchmark::State& st) { many_car_step(st, "four_cars.yaml"); }
BENCHMARK(BM_ThreeCarStep)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FourCarStep)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
