// The GiNOD agent process: drives one vehicle. Every step it takes the
// world's state x_k and the other agents' opinions z_k, solves the subgames
// (its share of them, with shared solving: the other GiNOD agents solve the
// rest and publish their solutions; what does not arrive in time it solves
// itself), plans with its L0- or L1-QMDP policy, steps its own GiNOD opinion
// and attention, and publishes its control for k and its opinion for k + 1.
// For vehicles whose agents publish no opinion (external agents) it models
// their opinion with the same dynamics and publishes that model too.
//
// The planning is the library's (planning/agent_planner.hpp), the opinion
// bookkeeping the OpinionBook's (episode/opinion_book.hpp); this class is
// their Fast DDS adaptor, whose DDS parts stay in ginod_agent.cpp.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "episode/announcers.hpp"
#include "episode/opinion_book.hpp"
#include "episode/shared_solving.hpp"
#include "planning/agent_planner.hpp"
#include "util/log_limit.hpp"
#include "util/period_estimate.hpp"

namespace og::dds {
class Participant;
}

namespace og::agent {

using Clock = std::chrono::steady_clock;

struct AgentOptions {
  int vehicle = 0;  // 0-based
  Policy policy = Policy::L0;
  std::string agent_id;
  double opinion_timeout_s = 10.0;  // lockstep: wait this long for the others' opinions
  double world_timeout_s = 5.0;     // the world gone this long: exit
  bool stay = false;                // after an episode, wait for the world's next one
  // Shared subgame solving (episode/shared_solving.hpp): take a share of
  // every step's subgames, publish their solutions and use the others'.
  bool share_subgames = true;
  // Real time: how long after a state this agent waits for the others'
  // solutions before it solves the missing ones itself; 0: 40% of the
  // measured state period (and never less than 1.25 times its own share).
  double share_wait_ms = 0.0;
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
  enum class Rejected { Announcement, Opinion, Solution };
  void reject(Rejected kind, const std::string& why);
  void poll_announcements();
  void plan(int k);
  void update_registry();
  void publish_opinion(int vehicle, int step, const OpinionUpdate& u, bool modelled);
  // With interaction groups: solve only the groups this agent needs (not
  // with --shared-solving off, nor for an L1 planner, nor with warm starts:
  // a group's game that this agent left out last step would start cold
  // where og_sim's starts warm)
  bool own_group_only() const {
    return opt_.share_subgames && opt_.policy == Policy::L0 && !s_.solver.warm_start;
  }
  // shared solving
  std::vector<int> sharers() const;
  void publish_solution(int c, int step);
  void poll_solutions();
  void consider_solution(const SolutionMsg& m, int from, const EndpointKey& writer);
  bool solutions_in(const std::vector<int>& sharers) const;
  void log_sharing() const;

  Scenario s_;
  AgentOptions opt_;
  std::string digest_;
  AgentPlanner planner_;
  OptionLayout layout_;
  OpinionBook book_;
  Announcers announcers_;  // who announced which id (for liveliness)
  std::unique_ptr<Dds> dds_;
  const std::atomic<bool>* stop_ = nullptr;  // run()'s stop flag

  std::string world_id_;  // the world this agent follows (the first it sees)
  unsigned long long episode_ = 0;
  unsigned long long finished_ = 0;       // last episode seen finished (with stay)
  int last_step_ = -1;
  int planning_step_ = 0;  // the step being planned (opinions for it and the next are kept)
  std::vector<int> publishes_;  // per vehicle: 1 if its agent publishes its own opinion
  std::set<std::string> dead_;  // agents whose liveliness was lost
  // per vehicle: the participant the world registered for its owner
  std::vector<EndpointKey> owner_participant_;
  long long rejected_ = 0;         // samples ignored (logged at most 20 a second)
  std::array<LogLimit, 3> log_limits_;  // per Rejected kind
  LogLimit takeover_log_;
  std::vector<std::string> owner_;
  // shared solving: whether this game can be shared (why not, if not), the
  // solutions that came for the next step, the time of the state being
  // answered, the measured state period, and what was solved where
  std::string no_sharing_;
  std::vector<int> solves_;  // per vehicle: its agent takes a share (the world's state)
  struct Early {
    long long step = -1;  // the step it is for (-1: none)
    SubgameSolution solution;
  };
  std::vector<Early> early_;  // per subgame
  Clock::time_point state_time_{};
  PeriodEstimate period_;  // the world's state period (real time)
  struct SharingCounts {
    long long solved = 0, received = 0, taken_over = 0, alone = 0;
  } counts_;
};

}  // namespace og::agent
