// The GiNOD agent process: drives one vehicle. Every step it takes the
// world's state x_k and the other agents' opinions z_k, solves every subgame
// itself, plans with its L0- or L1-QMDP policy, steps its own GiNOD opinion
// and attention, and publishes its control for k and its opinion for k + 1.
// For vehicles whose agents publish no opinion (external agents) it models
// their opinion with the same dynamics and publishes that model too.
//
// The planning is the library's (planning/agent_planner.hpp), the opinion
// bookkeeping the OpinionBook's (episode/opinion_book.hpp); this class is
// their Fast DDS adaptor, whose DDS parts stay in ginod_agent.cpp.
#pragma once

#include <atomic>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "episode/announcers.hpp"
#include "episode/opinion_book.hpp"
#include "planning/agent_planner.hpp"
#include "util/log_limit.hpp"

namespace og::dds {
class Participant;
}

namespace og::agent {

struct AgentOptions {
  int vehicle = 0;  // 0-based
  Policy policy = Policy::L0;
  std::string agent_id;
  double opinion_timeout_s = 10.0;  // lockstep: wait this long for the others' opinions
  double world_timeout_s = 5.0;     // the world gone this long: exit
  bool stay = false;                // after an episode, wait for the world's next one
};

class GinodAgent {
 public:
  GinodAgent(const Scenario& s, const AgentOptions& o, dds::Participant& p);
  ~GinodAgent();
  // Runs until the episode ends (0), the world is gone (3) or aborts (4), or
  // the scenario differs from the world's (2).
  int run(const std::atomic<bool>& stop);

 private:
  struct Dds;  // endpoints, listeners, the last world state

  void announce();
  void poll_opinions();
  void consider_opinion(const OpinionMsg& m, int from, const EndpointKey& writer);
  void mark_gone(const std::vector<Announcers::Announcer>& lost);
  void reject(const std::string& why);
  void poll_announcements();
  void plan(int k);
  void update_registry();
  void publish_opinion(int vehicle, int step, const OpinionUpdate& u, bool modelled);

  Scenario s_;
  AgentOptions opt_;
  std::string digest_;
  AgentPlanner planner_;
  OptionLayout layout_;
  OpinionBook book_;
  Announcers announcers_;  // who announced which id (for liveliness)
  std::unique_ptr<Dds> dds_;

  std::string world_id_;  // the world this agent follows (the first it sees)
  unsigned long long episode_ = 0;
  unsigned long long finished_ = 0;       // last episode seen finished (with stay)
  unsigned long long ready_episode_ = 0;  // last waiting episode answered
  int last_step_ = -1;
  int planning_step_ = 0;  // the step being planned (opinions for it and the next are kept)
  std::vector<int> publishes_;  // per vehicle: 1 if its agent publishes its own opinion
  std::set<std::string> dead_;  // agents whose liveliness was lost
  // per vehicle: the participant the world registered for its owner
  std::vector<EndpointKey> owner_participant_;
  long long rejected_ = 0;         // samples ignored (logged at most 20 a second)
  LogLimit log_limit_;
  std::vector<std::string> owner_;
};

}  // namespace og::agent
