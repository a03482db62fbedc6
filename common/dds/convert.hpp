// Conversions between the IDL samples and the planning library's types.
#pragma once

#include <Eigen/Core>
#include <fastdds/rtps/common/InstanceHandle.h>
#include <string>

#include "episode/messages.hpp"
#include "model/joint.hpp"
#include "opinion_game.h"
#include "scenario/scenario.hpp"

namespace og::dds {

og_msgs::PolicyKind to_msg(Policy p);
const char* to_string(og_msgs::EpisodeStatus s);
const char* to_string(og_msgs::AgentKind k);

// x_k of every vehicle, in scenario order.
void put_state(og_msgs::WorldState& m, const JointState& x);

inline std::string str(const eprosima::fastrtps::fixed_string<64>& s) { return s.to_string(); }
inline std::string str(const eprosima::fastrtps::fixed_string<32>& s) { return s.to_string(); }
inline std::string str(const eprosima::fastrtps::fixed_string<128>& s) { return s.to_string(); }

// The transport's identity of an instance or writer, for the referee.
EndpointKey key_of(const eprosima::fastrtps::rtps::InstanceHandle_t& h);

// The samples as plain values (episode/messages.hpp) and back.
AnnouncementMsg from_msg(const og_msgs::AgentAnnouncement& a);
ControlMsg from_msg(const og_msgs::VehicleControl& c);
OpinionMsg from_msg(const og_msgs::Opinion& o);
StateMsg from_msg(const og_msgs::WorldState& w);
og_msgs::VehicleControl to_msg(const ControlMsg& c);
og_msgs::Opinion to_msg(const OpinionMsg& o);
SolutionMsg from_msg(const og_msgs::SubgameSolution& s);
og_msgs::SubgameSolution to_msg(const SolutionMsg& s);

// A short identifier for this process: "<role>-<host>-<pid>".
std::string process_id(const std::string& role);

// A fresh episode id: never 0, different for every world start.
unsigned long long new_episode_id();

}  // namespace og::dds
