// The seed sweep: one scenario over many symmetry-breaking seeds
// (model.md section 9.3), each episode run to `steps` steps, in parallel.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sim/simulator.hpp"

namespace og {

struct SweepRow {
  std::uint64_t seed = 0;
  EpisodeSummary summary;
  int fallbacks = 0;
};

// Runs seeds first .. first + count - 1 on `jobs` threads (0: one per core).
std::vector<SweepRow> run_sweep(const Scenario& s, std::uint64_t first, int count, int steps,
                                int jobs = 0);

// sweep.csv: seed, booth_1..booth_N (empty if never crossed), min_distance,
// collision, obstacle_entered, road_departure, passed_all, formed_1..formed_N,
// passed_1..passed_N (the step each car got past pass_x, empty if never),
// fallbacks, filter_changes (car-steps the safety filter replaced the plan).
// Written atomically (util/files.hpp write_file_replacing: a symbolic link
// of either name is refused).
void write_sweep_csv(const std::string& path, const Scenario& s, const std::vector<SweepRow>& rows);

// A printed table and the outcome counts (how often each booth assignment,
// collision, station entry, stall occurred).
std::string sweep_report(const Scenario& s, const std::vector<SweepRow>& rows);

}  // namespace og
