#include "dds/convert.hpp"

#include <chrono>
#include <cmath>
#include <random>
#include <unistd.h>

#include "dds/participant.hpp"

namespace og::dds {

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

JointState get_state(const og_msgs::WorldState& m, int n) {
  if (static_cast<int>(m.vehicles().size()) != n) {
    throw DdsError("world state has " + std::to_string(m.vehicles().size()) +
                   " vehicles, the scenario " + std::to_string(n));
  }
  JointState x(kNx * n);
  for (int i = 0; i < n; ++i) {
    const og_msgs::VehicleState& v = m.vehicles()[i];
    x.segment<kNx>(kNx * i) << v.px(), v.py(), v.phi(), v.v();
  }
  if (!x.allFinite()) throw DdsError("world state holds a non-finite number");
  return x;
}

std::string process_id(const std::string& role) {
  char host[64] = {0};
  gethostname(host, sizeof host - 1);
  return role + "-" + host + "-" + std::to_string(getpid());
}

unsigned long long new_episode_id() {
  std::random_device rd;
  const auto t = static_cast<unsigned long long>(
      std::chrono::system_clock::now().time_since_epoch().count());
  unsigned long long id = (static_cast<unsigned long long>(rd()) << 32) ^ rd() ^ t ^
                          (static_cast<unsigned long long>(getpid()) << 16);
  return id == 0 ? 1 : id;
}

}  // namespace og::dds
