#include "dds/convert.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <unistd.h>

#include "dds/participant.hpp"

namespace og::dds {

// The plain samples carry the IDL's enum values as numbers (episode/messages.hpp).
static_assert(og_msgs::AGENT_GINOD == kAgentGinod && og_msgs::AGENT_EXTERNAL == kAgentExternal);
static_assert(og_msgs::POLICY_L0 == kPolicyL0 && og_msgs::POLICY_L1 == kPolicyL1 &&
              og_msgs::POLICY_OTHER == kPolicyOther);
static_assert(og_msgs::STATUS_WAITING == 0 && og_msgs::STATUS_ABORTED == 3);

og_msgs::PolicyKind to_msg(Policy p) {
  return p == Policy::L1 ? og_msgs::POLICY_L1 : og_msgs::POLICY_L0;
}

const char* to_string(og_msgs::EpisodeStatus s) {
  switch (s) {
    case og_msgs::STATUS_WAITING: return "waiting";
    case og_msgs::STATUS_RUNNING: return "running";
    case og_msgs::STATUS_FINISHED: return "finished";
    case og_msgs::STATUS_ABORTED: return "aborted";
  }
  return "unknown";
}

const char* to_string(og_msgs::AgentKind k) {
  return k == og_msgs::AGENT_GINOD ? "ginod" : "external";
}

void put_state(og_msgs::WorldState& m, const JointState& x) {
  const int n = static_cast<int>(x.size()) / kNx;
  m.vehicles().resize(n);
  for (int i = 0; i < n; ++i) {
    og_msgs::VehicleState& v = m.vehicles()[i];
    v.px(x(kNx * i + PX));
    v.py(x(kNx * i + PY));
    v.phi(x(kNx * i + PHI));
    v.v(x(kNx * i + V));
  }
}

EndpointKey key_of(const eprosima::fastrtps::rtps::InstanceHandle_t& h) {
  EndpointKey k{};
  for (std::size_t i = 0; i < k.size(); ++i) k[i] = h.value[static_cast<unsigned>(i)];
  return k;
}

AnnouncementMsg from_msg(const og_msgs::AgentAnnouncement& a) {
  AnnouncementMsg m;
  m.agent_id = str(a.agent_id());
  m.vehicle = static_cast<int>(std::min<uint32_t>(a.vehicle(), 1u << 30));
  // the wire's values, whatever they are: announcement_problem() names an unknown one
  m.kind = static_cast<long long>(static_cast<std::uint32_t>(a.kind()));
  m.policy = static_cast<long long>(static_cast<std::uint32_t>(a.policy()));
  m.publishes_opinion = a.publishes_opinion();
  m.scenario_digest = str(a.scenario_digest());
  m.software_version = str(a.software_version());
  m.idl_version = a.idl_version();
  m.solves_subgames = a.solves_subgames();
  return m;
}

ControlMsg from_msg(const og_msgs::VehicleControl& c) {
  ControlMsg m;
  m.agent_id = str(c.agent_id());
  m.vehicle = static_cast<int>(std::min<uint32_t>(c.vehicle(), 1u << 30));
  m.episode = c.episode_id();
  m.step = c.step();
  m.accel = c.accel();
  m.steer = c.steer();
  m.plan_ms = c.plan_ms();
  m.fallback = c.fallback();
  m.safety_action = c.safety_action();
  return m;
}

OpinionMsg from_msg(const og_msgs::Opinion& o) {
  OpinionMsg m;
  m.agent_id = str(o.agent_id());
  m.vehicle = static_cast<int>(std::min<uint32_t>(o.vehicle(), 1u << 30));
  m.episode = o.episode_id();
  m.step = o.step();
  m.modelled = o.modelled();
  m.z = o.z();
  m.lambda = o.attention();
  m.poi = o.poi();
  return m;
}

StateMsg from_msg(const og_msgs::WorldState& w) {
  StateMsg m;
  m.world_id = str(w.world_id());
  m.episode = w.episode_id();
  m.step = w.step();
  m.dt = w.dt();
  m.scenario_digest = str(w.scenario_digest());
  m.x.reserve(kNx * w.vehicles().size());
  for (const og_msgs::VehicleState& v : w.vehicles()) {
    m.x.insert(m.x.end(), {v.px(), v.py(), v.phi(), v.v()});
  }
  m.slots.reserve(w.slots().size());
  for (const og_msgs::VehicleSlot& sl : w.slots()) {
    SlotMsg o;
    o.agent_id = str(sl.agent_id());
    std::copy_n(sl.agent_participant().begin(), sl.agent_participant().size(),
                o.agent_participant.begin());
    o.agent_present = sl.agent_present();
    o.publishes_opinion = sl.publishes_opinion();
    o.solves_subgames = sl.solves_subgames();
    o.z = sl.z();
    o.attention = sl.attention();
    o.own_z = sl.own_z();
    o.own_attention = sl.own_attention();
    o.own_step = sl.own_step();
    m.slots.push_back(std::move(o));
  }
  switch (w.status()) {
    case og_msgs::STATUS_WAITING: m.status = EpisodeStatus::Waiting; break;
    case og_msgs::STATUS_RUNNING: m.status = EpisodeStatus::Running; break;
    case og_msgs::STATUS_FINISHED: m.status = EpisodeStatus::Finished; break;
    case og_msgs::STATUS_ABORTED: m.status = EpisodeStatus::Aborted; break;
    default: m.status = EpisodeStatus::Unknown; break;
  }
  m.status_code = static_cast<long long>(static_cast<std::uint32_t>(w.status()));
  m.status_reason = str(w.status_reason());
  m.lockstep = w.lockstep();
  return m;
}

og_msgs::VehicleControl to_msg(const ControlMsg& c) {
  og_msgs::VehicleControl m;
  m.agent_id(c.agent_id);
  m.vehicle(static_cast<uint32_t>(c.vehicle));
  m.episode_id(c.episode);
  m.step(static_cast<uint32_t>(c.step));
  m.accel(c.accel);
  m.steer(c.steer);
  m.plan_ms(c.plan_ms);
  m.fallback(c.fallback);
  m.safety_action(static_cast<uint8_t>(c.safety_action));
  m.idl_version(og_msgs::CONTRACT_VERSION);
  return m;
}

og_msgs::Opinion to_msg(const OpinionMsg& o) {
  og_msgs::Opinion m;
  m.agent_id(o.agent_id);
  m.vehicle(static_cast<uint32_t>(o.vehicle));
  m.episode_id(o.episode);
  m.step(static_cast<uint32_t>(o.step));
  m.modelled(o.modelled);
  m.z(o.z);
  m.attention(o.lambda);
  m.poi(o.poi);
  m.idl_version(og_msgs::CONTRACT_VERSION);
  return m;
}

SolutionMsg from_msg(const og_msgs::SubgameSolution& s) {
  SolutionMsg m;
  m.agent_id = str(s.agent_id());
  m.vehicle = static_cast<int>(std::min<uint32_t>(s.vehicle(), 1u << 30));
  m.episode = s.episode_id();
  m.step = s.step();
  m.scenario_digest = str(s.scenario_digest());
  m.subgame = static_cast<int>(std::min<uint32_t>(s.subgame(), 1u << 30));
  m.options.assign(s.options().begin(), s.options().end());
  m.ok = s.ok();
  m.error = s.error().to_string();
  m.iterations = static_cast<int>(std::min<uint32_t>(s.iterations(), 1u << 30));
  m.horizon = static_cast<int>(std::min<uint32_t>(s.horizon(), 1u << 30));
  m.xs = s.xs();
  m.us = s.us();
  m.cost = s.cost();
  m.social_cost = s.social_cost();
  m.Z0 = s.z0();
  m.Z1 = s.z1();
  m.zeta0 = s.zeta0();
  m.zeta1 = s.zeta1();
  return m;
}

og_msgs::SubgameSolution to_msg(const SolutionMsg& s) {
  og_msgs::SubgameSolution m;
  m.agent_id(s.agent_id);
  m.vehicle(static_cast<uint32_t>(s.vehicle));
  m.episode_id(s.episode);
  m.step(static_cast<uint32_t>(s.step));
  m.scenario_digest(s.scenario_digest);
  m.subgame(static_cast<uint32_t>(s.subgame));
  m.options().assign(s.options.begin(), s.options.end());
  m.ok(s.ok);
  m.error(s.error);
  m.iterations(static_cast<uint32_t>(s.iterations));
  m.horizon(static_cast<uint32_t>(s.horizon));
  m.xs(s.xs);
  m.us(s.us);
  m.cost(s.cost);
  m.social_cost(s.social_cost);
  m.z0(s.Z0);
  m.z1(s.Z1);
  m.zeta0(s.zeta0);
  m.zeta1(s.zeta1);
  m.idl_version(og_msgs::CONTRACT_VERSION);
  return m;
}

std::string process_id(const std::string& role) {
  char host[256] = {0};
  gethostname(host, sizeof host - 1);
  const std::string pid = std::to_string(getpid());
  // an id the IDL's string<64> holds whole: the host name is cut to fit
  const std::size_t room = kMaxIdChars - std::min(kMaxIdChars, role.size() + pid.size() + 2);
  return role + "-" + std::string(host).substr(0, room) + "-" + pid;
}

unsigned long long new_episode_id() {
  std::random_device rd;
  const auto t =
      static_cast<unsigned long long>(std::chrono::system_clock::now().time_since_epoch().count());
  unsigned long long id = (static_cast<unsigned long long>(rd()) << 32) ^ rd() ^ t ^
                          (static_cast<unsigned long long>(getpid()) << 16);
  return id == 0 ? 1 : id;
}

}  // namespace og::dds
