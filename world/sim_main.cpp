// og_sim: run a scenario in one process (world and all agents, no DDS), or
// sweep it over symmetry-breaking seeds.
//
//   og_sim --scenario deploy/scenarios/e1_homogeneous.yaml --out out/e1
//   og_sim --scenario deploy/scenarios/e3_l1_vs_l0.yaml --seeds 20 --out out/e3
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <spdlog/spdlog.h>
#include <thread>

#include "sim/sweep.hpp"
#include "util/cli_bounds.hpp"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  CLI::App app{"opinion-game single-process simulator"};
  std::string scenario_path, out_dir = "out";
  int steps = -1, seeds = 0, jobs = 0, progress_every = 10, threads = 0;
  std::uint64_t seed_start = 1;
  std::optional<std::uint64_t> seed;
  std::optional<double> sigma;
  bool quiet = false, reference = false, neutral = false;
  app.add_option("--scenario", scenario_path, "scenario YAML file")->check(og::cli::path());
  app.add_flag("--scenario-reference", reference,
               "print every key of a scenario file with its default and bound, and exit");
  app.add_option("--out", out_dir,
                 "output directory (created if missing; may be a symbolic link to one)")
      ->check(og::cli::path());
  app.add_option("--steps", steps, "number of steps (default: the scenario's; 200 in a sweep)")
      ->check(CLI::PositiveNumber);
  app.add_option("--seed", seed, "symmetry-breaking seed (overrides the scenario)");
  app.add_option("--sigma", sigma, "symmetry-breaking size (overrides the scenario)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--seeds", seeds, "sweep: run this many seeds and write sweep.csv")
      ->check(CLI::PositiveNumber);
  app.add_option("--seed-start", seed_start, "sweep: first seed");
  app.add_option("--jobs", jobs, "sweep: parallel episodes (default: one per core)");
  app.add_option("--threads", threads,
                 "one episode: solve each step's subgames on N threads (default: one per core; "
                 "the result is the same bits for any N)")
      ->check(CLI::Range(0, 64));
  app.add_option("--progress-every", progress_every, "log progress every N steps")
      ->check(CLI::PositiveNumber);
  app.add_flag("--quiet", quiet, "no progress lines");
  app.add_flag("--neutral", neutral,
               "start every agent from exactly neutral opinions (z0 = 0), with seeded symmetry "
               "breaking of 1e-6 unless the scenario or --sigma sets one");
  CLI11_PARSE(app, argc, argv);
  if (reference) {
    std::cout << og::scenario_reference();
    return 0;
  }
  if (scenario_path.empty()) {
    std::fprintf(stderr, "og_sim: --scenario FILE is required (see --help)\n");
    return 2;
  }

  og::Scenario s;
  try {
    s = og::load_scenario_file(scenario_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "og_sim: %s\n", e.what());
    return 2;
  }
  if (neutral) {
    for (og::VehicleSpec& v : s.vehicles) v.z0.assign(v.z0.size(), 0.0);
    if (s.symmetry.sigma == 0.0) s.symmetry = og::SymmetryBreaking{1, 1e-6};
  }
  if (seed) s.symmetry.seed = *seed;
  if (sigma) s.symmetry.sigma = *sigma;
  try {
    // a record name in --out that is a symbolic link is refused now, before
    // the episode runs
    og::prepare_record_dir(out_dir);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "og_sim: --out '%s': %s\n", out_dir.c_str(), e.what());
    return 2;
  }

  try {
    if (seeds > 0) {
      if (s.symmetry.sigma == 0.0) {
        spdlog::warn("symmetry.sigma is 0: every seed runs the same episode");
      }
      const int n_steps = steps > 0 ? steps : 200;
      spdlog::info("sweep of '{}': seeds {}..{}, {} steps each", s.name, seed_start,
                   seed_start + seeds - 1, n_steps);
      const auto rows = og::run_sweep(s, seed_start, seeds, n_steps, jobs);
      const std::string csv = (fs::path(out_dir) / "sweep.csv").string();
      og::write_sweep_csv(csv, s, rows);
      std::cout << og::sweep_report(s, rows);
      spdlog::info("sweep table: {}", csv);
      return 0;
    }
    if (steps > 0) s.steps = steps;
    spdlog::info("scenario '{}': {} vehicles, {} steps of {} s, seed {} sigma {}", s.name,
                 s.num_vehicles(), s.steps, s.dt, s.symmetry.seed, s.symmetry.sigma);
    const fs::path dir(out_dir);
    og::TrajectoryWriter writer((dir / "trajectory.csv").string(), s);
    if (threads == 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    og::Simulator sim(s, threads);
    const og::EpisodeResult r = sim.run([&](const og::StepRecord& row) {
      writer.write(row);
      if (!quiet && (row.step % progress_every == 0 || row.step + 1 == s.steps)) {
        spdlog::info("{}", og::progress_line(s, row));
      }
    });
    og::write_summary_json((dir / "summary.json").string(), r.summary);
    std::string err;
    if (!og::plot_episode((dir / "episode.png").string(), s, r.record, &err)) {
      spdlog::warn("episode.png not drawn: {}", err);
    }
    for (std::size_t i = 0; i < r.summary.vehicles.size(); ++i) {
      const auto& v = r.summary.vehicles[i];
      spdlog::info(
          "car {}: booth {}, final x {:.1f}, opinion formed at step {}, safety filter "
          "changed {} steps",
          i + 1, v.booth ? std::to_string(*v.booth) : "none", v.final_state(0),
          v.opinion_formed_step ? std::to_string(*v.opinion_formed_step) : "never",
          v.filter_changes);
      if (!v.booth_reason.empty()) {
        spdlog::info("car {}: its opinion favoured booth {}: {}", i + 1, *v.opinion_booth,
                     v.booth_reason);
      }
    }
    spdlog::info(
        "min distance {:.2f} m, collision {}, road departure {}, station entered {}, "
        "fallbacks {}, step time median {:.2f} ms",
        r.summary.min_distance, r.summary.collision, r.summary.road_departure,
        r.summary.obstacle_entered, r.fallbacks, r.summary.step_ms_median);
    for (const std::string& why : r.fallback_reasons) spdlog::warn("fallback at {}", why);
    if (r.fallbacks > static_cast<int>(r.fallback_reasons.size())) {
      spdlog::warn("{} more fallbacks, not listed", r.fallbacks - r.fallback_reasons.size());
    }
    spdlog::info("record: {}/trajectory.csv, {}/summary.json, {}/episode.png", out_dir, out_dir,
                 out_dir);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "og_sim: %s\n", e.what());
    return 1;
  }
  return 0;
}
