// The world process: owns the scenario and the ground truth, waits for an
// agent for every vehicle, steps the joint vehicle physics at the scenario's
// dt, referees the controls and opinions it receives, and writes the episode
// record (the same files as og_sim).
#pragma once

#include <atomic>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dds/convert.hpp"
#include "dds/participant.hpp"
#include "planning/qmdp.hpp"
#include "record/record.hpp"

namespace og::world {

struct WorldOptions {
  bool lockstep = true;        // false: real time
  double time_scale = 1.0;     // real time: wall seconds per simulated second = 1 / time_scale
  double join_timeout_s = 60;  // wait this long for an agent for every vehicle
  double step_timeout_s = 10;  // lockstep: wait this long for a step's samples, then fall back
  std::string world_id;
};

struct Counters {
  int fallbacks = 0;        // controls the world substituted (safe control)
  int deadline_misses = 0;  // real time: a vehicle's control for the step was not there
  int rejected_samples = 0; // samples refused (bad value, unknown agent, wrong step, ...)
  int clamped_controls = 0; // controls outside the box by rounding (<= 1e-6), clamped and used
  int late_controls = 0;    // real time: controls that arrived after their step
};

class WorldNode {
 public:
  WorldNode(const Scenario& s, const WorldOptions& o, dds::Participant& p);
  // Runs one episode (a new episode id, the scenario's initial state), its
  // record in out_dir; returns the process exit status (0: completed). The
  // agents that joined stay registered for the next episode.
  int run(const std::atomic<bool>& stop, const std::string& out_dir);

  const Counters& counters() const { return counters_; }

 private:
  struct Agent {
    std::string id;
    int vehicle = 0;  // 0-based
    bool ginod = false;
    bool publishes_opinion = false;
    bool alive = true;  // false once its liveliness was lost
    dds::fdds::InstanceHandle_t handle;  // its announcement instance
    dds::fdds::InstanceHandle_t writer;  // its announcement writer (liveliness)
  };
  struct OwnOpinion {  // the last opinion a vehicle's own agent published
    Eigen::VectorXd z;
    double lambda = 0.0;
    int step = -1;
  };
  struct OpinionSample {
    Eigen::VectorXd z;
    double lambda = 0.0;
    double poi = 1.0;
    bool modelled = false;
  };

  void poll();
  // v: the vehicle whose partition the sample came from (0-based)
  void on_announcement(const og_msgs::AgentAnnouncement& a, int v,
                       const dds::fdds::SampleInfo& info);
  void on_agent_gone(int v, const dds::fdds::InstanceHandle_t& handle, bool by_writer);
  bool any_ginod_present() const;
  void on_control(const og_msgs::VehicleControl& c, int v);
  void on_opinion(const og_msgs::Opinion& o, int v);
  static int matched(const std::vector<std::unique_ptr<dds::Notifier>>& n);
  void reject(const std::string& why);

  bool all_joined() const;
  bool step_complete(int k) const;
  std::vector<int> missing_vehicles() const;
  void publish(og_msgs::EpisodeStatus status, const std::string& reason = "");
  const OpinionSample* opinion_for(int vehicle, int step) const;
  int finish(bool completed, const std::string& reason);
  void reset(const std::string& out_dir);
  // summary.json of the record so far (partial unless completed)
  EpisodeSummary write_summary(bool completed);

  Scenario s_;
  WorldOptions opt_;
  dds::Participant& p_;
  std::string digest_;
  QmdpPlanner safety_;  // for the documented safe control
  OptionLayout layout_;
  dds::Wakeup wake_;
  dds::WriterNotifier state_n_{wake_};
  dds::fdds::DataWriter* state_w_ = nullptr;
  // one reader per vehicle partition and topic: a sample's vehicle is known
  // from where it came, not from what it claims
  std::vector<std::unique_ptr<dds::Notifier>> announce_n_, control_n_, opinion_n_;
  std::vector<dds::fdds::DataReader*> announce_r_, control_r_, opinion_r_;

  unsigned long long episode_ = 0;
  std::string out_dir_;
  int step_ = 0;
  JointState x_;
  std::map<std::string, Agent> agents_;
  std::vector<std::vector<Agent>> pending_;  // per vehicle: claims waiting for it to be free
  bool joining_ = false;                     // waiting for the agents of an episode
  std::vector<std::pair<og_msgs::Opinion, int>> early_;  // opinions ahead of announcements
  std::vector<std::string> owner_;                    // agent id per vehicle ("" if none)
  std::vector<std::map<int, VehControl>> controls_;   // per vehicle: step -> control
  std::vector<std::map<int, double>> plan_ms_;        // per vehicle: step -> agent's compute time
  std::vector<double> step_wall_ms_, step_plan_ms_;   // per step: wall time, slowest agent
  std::vector<std::map<int, OpinionSample>> opinions_; // per vehicle: step -> opinion
  std::vector<OwnOpinion> own_;                       // per vehicle
  std::vector<Eigen::VectorXd> z_now_;                // per vehicle: z_k as recorded
  std::vector<double> lambda_now_;
  Counters counters_;
  EpisodeRecord record_;
  std::optional<TrajectoryWriter> writer_;
};

}  // namespace og::world
