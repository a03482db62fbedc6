// What the bridge publishes, as JSON: a frame of the episode (from a world
// state over DDS, or from a row of a record) turned into the messages of its
// channels, and the JSON schemas it advertises for them. No transport here.
//
//   /scene                 foxglove.SceneUpdate: road edges, station circles,
//                          booth lanes, each car as a box at its pose in the
//                          colour of its most likely booth, with a label
//   /vehicles/<N>/opinion  og.Opinion: z, softmax p, attention, PoI, formed
//   /episode               og.Episode: status, step, time, counters
//   /world_state           og.WorldState: the frame's states and opinions
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "model/vehicle.hpp"
#include "scenario/scenario.hpp"

namespace og::bridge {

// Episode counters: the world's (replay, from summary.json) or what the
// bridge saw (live; see deploy/README.md "Watching an episode").
struct EpisodeCounters {
  long long deadline_misses = 0;
  long long fallbacks = 0;
  long long rejected_samples = 0;
};

struct Frame {
  std::string source;  // "live" or "replay"
  std::string world_id;
  unsigned long long episode_id = 0;
  std::string status;  // WAITING, RUNNING, FINISHED, ABORTED
  std::string status_reason;
  int step = 0;
  double t = 0.0;
  bool lockstep = true;
  std::vector<VehState> x;         // per vehicle
  std::vector<Eigen::VectorXd> z;  // per vehicle; empty: unknown
  std::vector<double> attention;   // per vehicle; NaN: unknown
  std::vector<double> poi;         // per vehicle; NaN: unknown
  std::vector<std::string> agent;  // per vehicle: its agent ("" none or unknown)
  EpisodeCounters counters;
};

// Nanoseconds of episode time t (>= 0).
std::uint64_t time_ns(double t);

std::string scene_json(const Scenario& s, const Frame& f);
// vehicle 0-based; "" when its opinion is unknown in this frame
std::string opinion_json(const Scenario& s, const Frame& f, int vehicle);
std::string episode_json(const Frame& f);
std::string world_state_json(const Scenario& s, const Frame& f);

// The JSON schemas (as JSON text) advertised with the channels.
std::string scene_schema();
std::string opinion_schema();
std::string episode_schema();
std::string world_state_schema();

// Where the scene's road is drawn along x: from before the first car's start
// to past the station.
struct RoadExtent {
  double x_min, x_max;
};
RoadExtent road_extent(const Scenario& s);

}  // namespace og::bridge
