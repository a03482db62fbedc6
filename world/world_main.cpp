// og_world: the world process. Waits for an agent for every vehicle, steps
// the physics, records the episode.
//
//   og_world --scenario deploy/scenarios/e1_homogeneous.yaml --out out/e1 --clock lockstep
#include <CLI/CLI.hpp>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <spdlog/spdlog.h>

#include "dds/cli.hpp"
#include "util/cli_bounds.hpp"
#include "util/files.hpp"
#include "world/world_node.hpp"

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"opinion-game world process"};
  std::string scenario_path, clock = "lockstep";
  og::world::WorldOptions opt;
  og::dds::DdsOptions dds;
  bool print_vehicles = false;
  app.add_option("--scenario", scenario_path, "scenario YAML file")
      ->required()
      ->check(og::cli::path());
  std::string out_dir = "out";
  int episodes = 1;
  double duration_s = 0.0;
  app.add_option("--out", out_dir,
                 "output directory for the episode record (may be a symbolic link to one)")
      ->check(og::cli::path());
  app.add_option("--episodes", episodes,
                 "episodes to run back to back (records in OUT/episode-NNNN when > 1)")
      ->check(CLI::PositiveNumber);
  app.add_option("--duration", duration_s,
                 "run episodes back to back for this many wall seconds (records as above)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--clock", clock, "lockstep (deterministic) or realtime")
      ->check(CLI::IsMember({"lockstep", "realtime"}));
  app.add_option("--time-scale", opt.time_scale, "real time: simulated seconds per wall second")
      ->check(CLI::PositiveNumber);
  app.add_option("--join-timeout", opt.join_timeout_s, "seconds to wait for the agents")
      ->check(CLI::PositiveNumber);
  app.add_option("--step-timeout", opt.step_timeout_s,
                 "lockstep: seconds to wait for a step's samples before falling back")
      ->check(CLI::PositiveNumber);
  app.add_option("--world-id", opt.world_id, "name of this world (default: world-<host>-<pid>)")
      ->check(og::cli::identifier(og::kMaxIdChars));
  app.add_flag("--print-vehicles", print_vehicles,
               "print one line per vehicle (index, name, policy) and exit");
  og::dds::add_dds_options(app, dds);
  CLI11_PARSE(app, argc, argv);
  opt.lockstep = clock == "lockstep";
  if (dds.identity.empty()) dds.identity = "world";

  og::Scenario s;
  try {
    s = og::load_scenario_file(scenario_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "og_world: %s\n", e.what());
    return 2;
  }
  if (print_vehicles) {
    for (int i = 0; i < s.num_vehicles(); ++i) {
      std::cout << i + 1 << ' ' << s.vehicles[i].name << ' ' << og::to_string(s.vehicles[i].policy)
                << '\n';
    }
    return 0;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  int rc = 1;
  try {
    og::dds::Participant p(dds, "og_world");
    og::world::WorldNode w(s, opt, p);
    const bool many = episodes > 1 || duration_s > 0.0;
    const auto t0 = std::chrono::steady_clock::now();
    auto elapsed = [&] {
      return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    };
    for (int e = 1;; ++e) {
      char name[32];
      std::snprintf(name, sizeof name, "episode-%04d", e);
      // an episode's folder is made here: never a link planted in --out
      if (many) og::refuse_symlink(out_dir + "/" + name);
      rc = w.run(g_stop, many ? out_dir + "/" + name : out_dir);
      if (rc != 0 || g_stop) break;
      if (duration_s > 0.0 ? elapsed() >= duration_s : e >= episodes) break;
    }
  } catch (const std::exception& e) {
    spdlog::error("og_world: {}", e.what());
    return 1;
  }
  return rc;
}
