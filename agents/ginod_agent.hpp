// The GiNOD agent process: drives one vehicle. Every step it takes the
// world's state x_k and the other agents' opinions z_k, solves every subgame
// itself, plans with its L0- or L1-QMDP policy, steps its own GiNOD opinion
// and attention, and publishes its control for k and its opinion for k + 1.
// For vehicles whose agents publish no opinion (external agents) it models
// their opinion with the same dynamics and publishes that model too.
#pragma once

#include <atomic>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "dds/convert.hpp"
#include "dds/participant.hpp"
#include "planning/agent_planner.hpp"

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
  // Runs until the episode ends (0), the world is gone (3) or aborts (4), or
  // the scenario differs from the world's (2).
  int run(const std::atomic<bool>& stop);

 private:
  struct Received {
    Eigen::VectorXd z;
    double lambda = 0.0;
  };

  void announce();
  void poll_opinions();
  void poll_announcements();
  void plan(int k, const og_msgs::WorldState& st);
  void resume(int k, const og_msgs::WorldState& st);
  void update_registry(const og_msgs::WorldState& st);
  void publish_opinion(int vehicle, int step, const OpinionUpdate& u, bool modelled);

  Scenario s_;
  AgentOptions opt_;
  dds::Participant& p_;
  std::string digest_;
  AgentPlanner planner_;
  const OptionLayout& layout_;
  dds::Wakeup wake_;
  dds::Notifier state_n_{wake_}, opinion_n_{wake_}, announce_n_{wake_};
  dds::fdds::DataWriter* announce_w_ = nullptr;
  dds::fdds::DataWriter* control_w_ = nullptr;
  dds::fdds::DataWriter* opinion_w_ = nullptr;
  dds::fdds::DataReader* state_r_ = nullptr;
  dds::fdds::DataReader* opinion_r_ = nullptr;
  dds::fdds::DataReader* announce_r_ = nullptr;

  std::string world_id_;  // the world this agent follows (the first it sees)
  unsigned long long episode_ = 0;
  unsigned long long finished_ = 0;  // last episode seen finished (with stay)
  unsigned long long ready_episode_ = 0;  // last waiting episode answered
  int last_step_ = -1;
  std::vector<int> publishes_;  // per vehicle: 1 if its agent publishes its own opinion
  // per agent id: its announcement instance and writer
  std::map<std::string, std::pair<dds::fdds::InstanceHandle_t, dds::fdds::InstanceHandle_t>>
      handles_;
  std::set<std::string> dead_;  // agents whose liveliness was lost
  std::vector<std::string> owner_;
  std::vector<std::map<int, Received>> received_;  // per vehicle: step -> own opinion sample
  OpinionState o_;                  // z_k, z_{k-1}, lambda_k of every agent
  Eigen::VectorXd z_pred_, lambda_pred_;  // this agent's model of step k + 1 for every agent
};

}  // namespace og::agent
