// The world's referee, without any transport: who drives which vehicle,
// which controls and opinions are accepted for which step, and what each
// step gets when something is missing. The DDS adaptor (world_node.cpp)
// feeds it plain samples (episode/messages.hpp) with the endpoint keys the
// transport saw; the episode core (episode/stepper.hpp) plays what it hands out.
#pragma once

#include <chrono>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "episode/messages.hpp"
#include "episode/stepper.hpp"
#include "util/log_limit.hpp"

namespace og::world {

struct Counters {
  int deadline_misses = 0;   // real time: a vehicle's control for the step was not there
  int rejected_samples = 0;  // samples refused (bad value, unknown agent, wrong step, ...)
  int clamped_controls = 0;  // controls outside the box by rounding (<= 1e-6), clamped and used
  int late_controls = 0;     // real time: controls that arrived after their step
  int rejection_logs_suppressed = 0;  // rejections counted but not logged (rate limit)
  // a vehicle's owner's own opinions that failed the value checks (size,
  // finite, range): each makes the vehicle's opinion for its step missing
  int invalid_opinions = 0;
};

// The invalid own opinions of one vehicle, and the agent that sent them (the
// last one, if its owner changed).
struct InvalidOpinions {
  std::string agent;
  int count = 0;
};

// At most this many rejected samples are logged per second; the rest are
// counted, and the number left out is logged once the second is over.
inline constexpr int kRejectionLogsPerSecond = LogLimit::kDefaultPerSecond;

// What the world tells the agents of one vehicle.
struct SlotView {
  std::string agent_id;        // "" while none
  EndpointKey agent_writer{};  // its announcement's writer (zeros while none)
  bool publishes_opinion = false;
  bool solves_subgames = false;      // its agent takes a share of the subgames
  std::optional<OpinionSample> own;  // the last opinion its own agent published
  int own_step = -1;
};

class Referee {
 public:
  // contract_version: the IDL major version every sample must carry.
  Referee(const Scenario& s, bool lockstep, unsigned contract_version);

  // A new episode: every sample of the last one is void; the agents stay.
  void begin_episode(unsigned long long episode);
  void set_step(int k) { step_ = k; }
  // While joining, opinions may come before their agent's announcement.
  void set_joining(bool joining);

  // from: the vehicle (0-based) whose partition the sample came from;
  // instance, writer: the transport's keys of its instance and writer.
  void on_announcement(const AnnouncementMsg& a, int from, const EndpointKey& instance,
                       const EndpointKey& writer);
  // An agent is gone: its writer lost liveliness (by_writer) or its
  // announcement instance lost its writers.
  void on_agent_gone(int v, const EndpointKey& key, bool by_writer);
  // A writer's liveliness (re)gained: an agent of vehicle v declared gone
  // with that announcement writer (a paused process that resumed) is
  // re-admitted if its vehicle is free, else queued behind its driver.
  void on_agent_back(int v, const EndpointKey& writer);
  // writer: the transport's key of the sample's writer. A vehicle's control
  // and opinion count only from the participant that announced its owner
  // (identity from the writer, not from the agent_id in the payload).
  void on_control(const ControlMsg& c, int from, const EndpointKey& writer);
  void on_opinion(const OpinionMsg& o, int from, const EndpointKey& writer);

  bool all_joined() const;
  std::vector<int> missing_vehicles() const;  // 1-based
  // Vehicles (1-based) whose agent publishes opinions but whose opinion for
  // step 0 has not come: what ready() still waits for once all joined.
  std::vector<int> missing_first_opinions() const;
  // Every vehicle with an agent answered the waiting state with its opinion
  // for step 0; returns how many agents publish opinions.
  bool ready(int& opinion_publishers) const;
  // Lockstep: every vehicle's control for k and, for every vehicle with an
  // opinion source, its opinion for k + 1.
  bool step_complete(int k) const;

  // What step k plays for vehicle v (counts and logs deadline misses).
  VehicleInput input_for(int v, int k);
  // The slowest agent's planning time of step k (0 if none said).
  double slowest_plan_ms(int k) const;
  // Drops what later steps can no longer ask for.
  void end_step(int k);

  SlotView slot(int v) const;
  const Counters& counters() const { return counters_; }
  // per vehicle (0-based): the invalid own opinions its owner sent this episode
  const std::vector<InvalidOpinions>& invalid_opinions() const { return invalid_; }

 private:
  struct Agent {
    std::string id;
    int vehicle = 0;  // 0-based
    bool ginod = false;
    bool publishes_opinion = false;
    bool solves_subgames = false;  // a GiNOD agent that takes a share of the subgames
    bool alive = true;             // false once its liveliness was lost
    EndpointKey instance{};        // its announcement instance
    EndpointKey writer{};          // its announcement writer (liveliness)
  };
  struct StoredOpinion {
    OpinionSample sample;
    bool modelled = false;
  };
  struct Control {
    VehControl u;
    bool fallback = false;
    int safety = -1;  // SafetyAction, -1 not reported
  };

  void reject(const std::string& why);
  bool any_ginod_present() const;
  const StoredOpinion* opinion_for(int vehicle, int step) const;

  Scenario s_;
  bool lockstep_;
  unsigned contract_version_;
  std::string digest_;
  OptionLayout layout_;
  unsigned long long episode_ = 0;
  int step_ = 0;
  bool joining_ = false;
  std::map<std::string, Agent> agents_;
  // Puts an agent in the line for vehicle v unless it is there already or
  // the line is full (kAgentsPerVehicle); returns whether it was added.
  bool queue(int v, const Agent& a);
  std::vector<std::vector<Agent>> pending_;  // per vehicle: claims waiting for it to be free
  struct Early {                             // an opinion ahead of its announcement
    OpinionMsg msg;
    int from = 0;
    EndpointKey writer{};
  };
  std::vector<Early> early_;
  std::vector<std::string> owner_;                      // agent id per vehicle ("" if none)
  std::vector<std::map<int, Control>> controls_;        // per vehicle: step -> control
  std::vector<std::map<int, double>> plan_ms_;          // per vehicle: step -> agent's compute time
  std::vector<std::map<int, StoredOpinion>> opinions_;  // per vehicle: step -> opinion
  // per vehicle: the steps whose own opinion its owner forfeited with an
  // invalid sample (not waited for, and not taken later)
  std::vector<std::set<int>> forfeited_;
  std::vector<InvalidOpinions> invalid_;
  struct OwnOpinion {  // the last opinion a vehicle's own agent published
    OpinionSample sample;
    int step = -1;
  };
  std::vector<OwnOpinion> own_;
  Counters counters_;
  LogLimit log_limit_{kRejectionLogsPerSecond};
};

}  // namespace og::world
