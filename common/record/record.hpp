// The episode record: what happened at every step, the summary derived from
// it, and the files a run leaves behind (trajectory.csv, summary.json,
// episode.png). The simulator and the world process share this code.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "model/vehicle.hpp"
#include "scenario/scenario.hpp"
#include "util/files.hpp"

namespace og {

// One row of trajectory.csv: the state at step k, the controls applied at k,
// and every agent's opinion z_k, attention lambda_k and PoI_k.
struct StepRecord {
  int step = 0;
  double t = 0.0;
  std::vector<VehState> x;         // per vehicle
  std::vector<VehControl> u;       // per vehicle, applied at this step
  std::vector<Eigen::VectorXd> z;  // per agent, M_i entries
  std::vector<double> lambda;      // per agent
  std::vector<double> poi;         // per agent
  // per vehicle: what its safety filter did with the planned control
  // (SafetyAction of planning/safety_filter.hpp); -1: no filter, not
  // reported, or the world's safe control. Empty: -1 for every vehicle.
  std::vector<int> safety;
  double plan_ms = 0.0;  // planning compute time of this step (all agents)
};

struct EpisodeRecord {
  std::vector<StepRecord> steps;
  std::vector<VehState> final_state;  // x after the last step
  bool partial = false;               // the episode did not run to its end
};

struct VehicleOutcome {
  std::optional<int> booth;  // 1-based booth lane while crossing the station's x range
  VehState final_state = VehState::Zero();
  Policy policy = Policy::L0;
  bool passed = false;             // final px > geometry.pass_x
  std::optional<int> passed_step;  // first state index k (t = k dt) with px > geometry.pass_x
  bool entered_obstacle = false;   // deeper than geometry.obstacle_tolerance into a circle
  double max_penetration = 0.0;    // m, deepest point inside any circle (0: never inside)
  bool left_road = false;          // outside [road_y_min, road_y_max] at some step
  std::optional<int> opinion_formed_step;  // first step with max softmax(z) > threshold
  // steps at which the safety filter replaced the planned control, by
  // SafetyAction (index 0, kept, counts the steps it let the plan pass)
  std::vector<int> safety_actions;
  int filter_changes = 0;  // the steps it replaced the plan (actions 1 and up)
  // the booth (1-based) of the car's largest opinion entry at the first
  // step it was at the station (px >= station_x_min); none: it never got
  // there, or its opinion is unknown
  std::optional<int> opinion_booth;
  // where booth and opinion_booth differ: why (empty where they agree)
  std::string booth_reason;
  // the world process: own opinions of this car's agent that failed the
  // value checks (each counted as the car's opinion missing for its step),
  // and that agent's id ("" when none)
  int invalid_opinions = 0;
  std::string invalid_opinion_agent;
};

// min_distance of an episode with fewer than two cars (no pair to measure):
// a large finite number, so summary.json stays plain JSON (no Infinity).
inline constexpr double kNoPairDistance = 1.0e9;

struct EpisodeSummary {
  std::string scenario;
  int steps = 0;  // number of recorded steps (== scenario steps unless partial)
  double dt = 0.0;
  std::vector<VehicleOutcome> vehicles;
  double min_distance = 0.0;    // kNoPairDistance with fewer than two cars
  bool collision = false;       // min_distance < scenario.collision_distance
  bool road_departure = false;  // any vehicle left the road
  bool obstacle_entered = false;
  bool passed_all = false;
  double step_ms_median = 0.0, step_ms_p99 = 0.0, step_ms_max = 0.0;
  // (agent, step) pairs whose price of indecision was held at ginod.poi_cap
  int poi_capped = 0;
  int filter_changes = 0;  // car-steps whose planned control the safety filter replaced
  bool partial = false;
  std::string abort_reason;  // why the episode stopped early ("" when it did not)
  // Further counters (e.g. from the world process), written as top-level
  // numeric fields of summary.json; names must not clash with the fixed keys.
  std::vector<std::pair<std::string, double>> extra_counters;
};

// Checks run over every recorded step plus final_state (when present); the
// booth is the majority lane over the samples with px in [station_x_min,
// station_x_max]; step_ms_p99 is the nearest-rank percentile. Throws
// std::invalid_argument when the record's sizes do not match the scenario.
EpisodeSummary summarize(const Scenario& s, const EpisodeRecord& r);

// The names a run writes in its record folder (--out): trajectory.csv,
// summary.json, episode.png, sweep.csv, the temporary files beside them and
// the world's write check.
std::vector<std::string> record_file_names();

// Before a run: creates the record folder `dir` (which may itself be a
// symbolic link to a folder), checks that a file can be created in it, and
// refuses a record name in it that is a symbolic link. Throws
// std::runtime_error naming the path.
void prepare_record_dir(const std::string& dir);

// Streams trajectory.csv a row at a time, each row written through to the
// file, so a run that is killed leaves every finished step on disk. The file
// is a new one (util/files.hpp NewFile: a symbolic link of that name is
// refused, an earlier file of that name replaced, never written into).
class TrajectoryWriter {
 public:
  TrajectoryWriter(const std::string& path, const Scenario& s);  // writes the header
  // Throws std::invalid_argument when the row does not match the scenario
  // (vehicle count, opinion sizes), std::runtime_error when the write fails
  // (the disk is full, say: the message says why). A failed write leaves the
  // file as it was after its last whole row, and every later write throws.
  void write(const StepRecord& row);
  const std::string& path() const { return path_; }
  int rows() const { return rows_; }  // whole rows on disk

 private:
  void fail(const std::string& what);
  std::string path_;
  NewFile out_;
  std::uintmax_t good_bytes_ = 0;  // the file's size after its last whole row
  int rows_ = 0;
  bool failed_ = false;
  int vehicles_;
  std::vector<int> options_;
};

std::vector<std::string> trajectory_columns(const Scenario& s);

// Reads back a trajectory.csv that TrajectoryWriter wrote for scenario s (by
// og_world or og_sim): one StepRecord per row, every number as written
// (full precision). Reads at most kMaxSteps rows, and refuses before reading
// a file larger than max_trajectory_bytes(s). Throws std::runtime_error
// naming the file (and the line) when it cannot be opened, is too large, its
// header is not s's columns, or a row has a cell that is not a number or the
// wrong count.
EpisodeRecord read_trajectory(const std::string& path, const Scenario& s);

// The largest trajectory.csv read_trajectory reads for scenario s: its header
// and kMaxSteps rows of kMaxTrajectoryCellBytes a cell (the writer's cells
// take at most 24: "-1.2345678901234567e-308").
inline constexpr std::size_t kMaxTrajectoryCellBytes = 32;
std::uintmax_t max_trajectory_bytes(const Scenario& s);

// The largest summary.json a reader of one takes (og_bridge --replay): 1 MiB,
// about twenty times that of an episode of 64 cars (some 45 KB; 16 cars' is 11 KB,
// E1's is 1.7 KB).
inline constexpr std::uintmax_t kMaxSummaryBytes = std::uintmax_t{1} << 20;

// summary.json, written to a temporary file and renamed into place
// (util/files.hpp write_file_replacing). Throws std::runtime_error when it
// cannot be written or its name is a symbolic link, std::invalid_argument
// when an extra counter's name clashes with a fixed key.
void write_summary_json(const std::string& path, const EpisodeSummary& sum);

// episode.png: road, booths and obstacles with the trajectories and vehicle
// snapshots, and the opinions, their softmax, attention and PoI over time.
// Drawn in a new private folder beside png_path and renamed into place.
// Returns false when gnuplot is missing or fails, or png_path is a symbolic
// link, with the reason in *error (or on stderr when error is null). Never
// throws.
bool plot_episode(const std::string& png_path, const Scenario& s, const EpisodeRecord& r,
                  std::string* error = nullptr);

// The colours of episode.png ("#rrggbb"), which the bridge's views share:
// car i's (0-based) and booth b's (0-based, booth b + 1).
const char* car_colour(int i);
const char* booth_colour(int b);

// Whether the gnuplot executable plot_episode uses (OG_GNUPLOT) can be found.
bool gnuplot_available();

// A one-line progress report of a step, for the logs.
std::string progress_line(const Scenario& s, const StepRecord& r);

}  // namespace og
