// The GiNOD agent process: drives one vehicle. Every step it takes the
// world's state x_k and the other agents' opinions z_k, solves the subgames
// (its share of them, with shared solving: the other GiNOD agents solve the
// rest and publish their solutions; what does not arrive in time it solves
// itself), plans with its L0- or L1-QMDP policy, steps its own GiNOD opinion
// and attention, and publishes its control for k and its opinion for k + 1.
// For vehicles whose agents publish no opinion (external agents) it models
// their opinion with the same dynamics and publishes that model too.
//
// All of that is the agent core's (episode/agent_core.hpp), which knows no
// transport; this class is its Fast DDS adaptor: it reads the samples, hands
// them to the core as plain values with the writers' keys, sleeps until the
// core's deadline or the next sample, and writes what the core hands back.
#pragma once

#include <atomic>
#include <memory>

#include "episode/agent_core.hpp"

namespace og::dds {
class Participant;
}
namespace og_msgs {
class WorldState;
}

namespace og::agent {

using og::AgentOptions;

class GinodAgent {
 public:
  GinodAgent(const Scenario& s, const AgentOptions& o, dds::Participant& p);
  ~GinodAgent();
  // Runs until the episode ends (0), the world is gone (3) or aborts (4), or
  // the scenario differs from the world's (2); 130 on a stop signal.
  int run(const std::atomic<bool>& stop);

 private:
  struct Dds;  // endpoints, listeners, the states not yet answered

  void announce();
  // Reads what the transport holds into the core.
  void poll_announcements();
  void poll_opinions();
  void poll_solutions();
  // Whose opinions arrive in each vehicle's partition as its agent's: the
  // participant the followed world's state names for it.
  void set_speakers(const og_msgs::WorldState& st);
  // Writes what the core handed back, and its log lines.
  void flush();
  // One step, from begin_step() to the control; false on a stop signal.
  bool step(const std::atomic<bool>& stop);

  AgentCore core_;
  std::unique_ptr<Dds> dds_;
};

}  // namespace og::agent
