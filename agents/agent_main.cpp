// og_agent: the GiNOD agent process for one vehicle.
//
//   og_agent --scenario deploy/scenarios/e1_homogeneous.yaml --vehicle 1
#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <spdlog/spdlog.h>

#include "agents/ginod_agent.hpp"
#include "dds/cli.hpp"
#include "util/cli_bounds.hpp"

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"opinion-game GiNOD agent"};
  std::string scenario_path, policy;
  int vehicle = 0;
  og::agent::AgentOptions opt;
  og::dds::DdsOptions dds;
  app.add_option("--scenario", scenario_path, "scenario YAML file (the world's)")
      ->required()
      ->check(og::cli::path());
  app.add_option("--vehicle", vehicle, "vehicle to drive, 1-based in scenario order")
      ->required()
      ->check(CLI::PositiveNumber);
  app.add_option("--policy", policy, "L0 or L1 (default: the scenario's)")
      ->check(CLI::IsMember({"L0", "L1"}));
  app.add_option("--agent-id", opt.agent_id, "name (default: car<K>-<host>-<pid>)")
      ->check(og::cli::identifier(og::kMaxIdChars));
  app.add_option("--opinion-timeout", opt.opinion_timeout_s,
                 "lockstep: seconds to wait for the other agents' opinions")
      ->check(CLI::PositiveNumber);
  app.add_option("--world-timeout", opt.world_timeout_s,
                 "seconds without a world before this agent stops")
      ->check(CLI::PositiveNumber);
  app.add_flag("--stay", opt.stay, "after an episode, wait for the world's next one");
  std::string shared = "on";
  app.add_option("--shared-solving", shared,
                 "on: take a share of every step's subgames and use the other GiNOD agents' "
                 "solutions (idl/README.md); off: solve every subgame here")
      ->check(CLI::IsMember({"on", "off"}));
  app.add_option("--share-wait-ms", opt.share_wait_ms,
                 "real time: milliseconds after a state to wait for the others' solutions "
                 "before solving the missing ones here (default: 40% of the state period)")
      ->check(CLI::Range(0.0, 10000.0));
  og::dds::add_dds_options(app, dds);
  CLI11_PARSE(app, argc, argv);

  og::Scenario s;
  try {
    s = og::load_scenario_file(scenario_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "og_agent: %s\n", e.what());
    return 2;
  }
  if (vehicle > s.num_vehicles()) {
    std::fprintf(stderr, "og_agent: --vehicle %d: scenario '%s' has %d vehicles\n", vehicle,
                 s.name.c_str(), s.num_vehicles());
    return 2;
  }
  opt.vehicle = vehicle - 1;
  opt.share_subgames = shared == "on";
  opt.policy = policy.empty() ? s.vehicles[opt.vehicle].policy : og::policy_from_string(policy);
  if (dds.identity.empty()) dds.identity = "car" + std::to_string(vehicle);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    og::dds::Participant p(dds, "og_agent_car" + std::to_string(vehicle));
    og::agent::GinodAgent a(s, opt, p);
    return a.run(g_stop);
  } catch (const std::exception& e) {
    spdlog::error("og_agent: {}", e.what());
    return 1;
  }
}
