// og_bench_state: what one planning step holds in memory for a scenario
// (AgentPlanner::state_bytes: the games' solutions and warm starts and every
// group's opinion and planning quantities), prepared at the scenario's start
// for every car. Prints "GROUPS BYTES". tests/bench/scaling.sh --traffic
// runs it for 4 to 32 cars.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "episode/problem.hpp"
#include "planning/agent_planner.hpp"
#include "scenario/scenario.hpp"

int main(int argc, char** argv) {
  CLI::App app{"bytes one planning step holds"};
  std::string file;
  app.add_option("--scenario", file, "scenario YAML file")->required();
  CLI11_PARSE(app, argc, argv);
  try {
    const og::Scenario s = og::load_scenario_file(file);
    og::AgentPlanner p(og::planning_problem(s));
    if (!p.prepare(og::initial_state(s), og::initial_opinion_state(s))) {
      std::fprintf(stderr, "og_bench_state: the step failed: %s\n", p.failures().c_str());
      return 1;
    }
    const std::size_t groups = p.games().grouped() ? p.games().groups().size() : 1;
    std::printf("%zu %zu\n", groups, p.state_bytes());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "og_bench_state: %s\n", e.what());
    return 2;
  }
  return 0;
}
