// The world process: owns the scenario and the ground truth, waits for an
// agent for every vehicle, steps the joint vehicle physics at the scenario's
// dt, referees the controls and opinions it receives, and writes the episode
// record (the same files as og_sim). The stepping is the episode core's
// (episode/stepper.hpp), the refereeing the Referee's (referee.hpp); this
// class is their Fast DDS adaptor, whose DDS parts stay in world_node.cpp.
#pragma once

#include <atomic>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "episode/stepper.hpp"
#include "record/record.hpp"
#include "world/referee.hpp"

namespace og::dds {
class Participant;
}

namespace og::world {

struct WorldOptions {
  bool lockstep = true;        // false: real time
  double time_scale = 1.0;     // real time: wall seconds per simulated second = 1 / time_scale
  double join_timeout_s = 60;  // wait this long for an agent for every vehicle
  double step_timeout_s = 10;  // lockstep: wait this long for a step's samples, then fall back
  std::string world_id;
};

class WorldNode {
 public:
  WorldNode(const Scenario& s, const WorldOptions& o, dds::Participant& p);
  ~WorldNode();
  // Runs one episode (a new episode id, the scenario's initial state), its
  // record in out_dir; returns the process exit status (0: completed). The
  // agents that joined stay registered for the next episode.
  int run(const std::atomic<bool>& stop, const std::string& out_dir);

  const Counters& counters() const { return referee_.counters(); }

 private:
  struct Dds;  // the participant's endpoints and listeners

  void poll();
  enum class Status { Waiting, Running, Finished, Aborted };
  void publish(Status status, const std::string& reason = "");
  int finish(bool completed, const std::string& reason);
  void reset(const std::string& out_dir);
  std::string other_world(bool waiting);
  std::set<std::string> rivals_;  // other worlds seen on this domain (logged once)
  // summary.json of the record so far (partial unless completed; with the
  // reason when aborted). Throws std::runtime_error when it cannot be written.
  EpisodeSummary write_summary(bool completed, const std::string& abort_reason = "");
  int summary_step_ = -1;  // the recorded steps the summary.json on disk describes

  Scenario s_;
  WorldOptions opt_;
  std::string digest_;
  std::unique_ptr<Dds> dds_;
  Referee referee_;
  EpisodeStepper episode_;

  unsigned long long episode_id_ = 0;
  std::string out_dir_;
  std::vector<double> step_wall_ms_, step_plan_ms_;  // per step: wall time, slowest agent
  long long pushed_out_at_reset_ = 0;                // samples a flood pushed out before
  std::optional<TrajectoryWriter> writer_;
};

}  // namespace og::world
