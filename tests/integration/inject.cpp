// og_inject: a test publisher that feeds a running episode every kind of bad
// input once, at a chosen step, and reports how many it sent.
//
//   og_inject --scenario FILE --domain N --at-step K --report FILE.json
//
// It reads the world's state to learn the agents' ids and the episode, then
// signs as vehicle 1's agent (which only works without DDS Security):
//   controls: NaN, Inf, outside the box, for a passed step, from another
//             episode, from an unknown agent id
//   announcements: a second agent claiming vehicle 1, an agent with another
//             scenario digest (vehicle 2)
//   opinions: NaN, Inf, too many entries for the vehicle's options, and one
//             longer than the IDL bound (the typed writer must refuse it)
//
//   og_inject --scenario FILE --domain N --bad-announcements K --report FILE.json
//
// instead announces, in vehicle K's partition while the world waits for
// agents, one announcement per bad field (kind 99 with policy 77, policy 77,
// an empty agent_id, one with a line break), each otherwise valid: none may
// take vehicle K. (Four: a partition's announcement readers and writers
// keep kAgentsPerVehicle instances.)
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <thread>

#include "dds/convert.hpp"
#include "dds/participant.hpp"

namespace {
using Clock = std::chrono::steady_clock;

// --bad-announcements K: see the header.
int announce_badly(const og::Scenario& s, const og::dds::DdsOptions& dds, int vehicle,
                   const std::string& report) {
  og::dds::Participant p(dds, "og_inject");
  og::dds::Wakeup wake;
  og::dds::Notifier state_n(wake);
  auto* state_r = p.make_reader(og::dds::TopicKind::State, og::dds::kWorldPartition, &state_n);
  auto* ann_w = p.make_writer(og::dds::TopicKind::Announce, og::dds::vehicle_partition(vehicle));
  // the world is there and waiting (so it reads the announcements now)
  bool waiting = false;
  wake.wait_until(Clock::now() + std::chrono::seconds(60), [&] {
    for (const auto& m : og::dds::take_all<og_msgs::WorldState>(state_r)) {
      waiting = waiting || m.status() == og_msgs::STATUS_WAITING;
    }
    return waiting;
  });
  if (!waiting) {
    std::fprintf(stderr, "og_inject: no waiting world\n");
    return 1;
  }
  int sent = 0;
  auto announce = [&](const std::string& id, uint32_t kind, uint32_t policy,
                      const std::string& version) {
    og_msgs::AgentAnnouncement a;
    a.agent_id(id);
    a.vehicle(static_cast<uint32_t>(vehicle));
    a.kind(static_cast<og_msgs::AgentKind>(kind));
    a.policy(static_cast<og_msgs::PolicyKind>(policy));
    a.scenario_digest(og::scenario_digest(s));
    a.software_version(version);
    a.publishes_opinion(false);
    a.idl_version(og_msgs::CONTRACT_VERSION);
    if (ann_w->write(&a)) ++sent;
  };
  const uint32_t ext = og_msgs::AGENT_EXTERNAL, other = og_msgs::POLICY_OTHER;
  announce("intruder-kind", 99, 77, "og_inject");
  announce("intruder-policy", ext, 77, "og_inject");
  announce("", ext, other, "og_inject");
  announce("intruder\nvehicle 1: agent 'x' joined", ext, other, "og_inject");
  // the world's reader has them (transient local, reliable) before we go
  std::this_thread::sleep_for(std::chrono::seconds(2));
  std::ofstream(report) << nlohmann::json{{"sent", sent}}.dump(2) << '\n';
  std::printf("og_inject: %d bad announcements for vehicle %d\n", sent, vehicle);
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"opinion-game bad-input injector (tests only)"};
  std::string scenario_path, report = "inject.json";
  int at_step = 20;
  og::dds::DdsOptions dds;
  app.add_option("--scenario", scenario_path)->required();
  app.add_option("--at-step", at_step);
  app.add_option("--report", report);
  app.add_option("--domain", dds.domain);
  int bad_announcements = 0;
  app.add_option("--bad-announcements", bad_announcements,
                 "announce vehicle K with one bad field each, while the world waits");
  CLI11_PARSE(app, argc, argv);
  const og::Scenario s = og::load_scenario_file(scenario_path);
  if (bad_announcements > 0) return announce_badly(s, dds, bad_announcements, report);

  namespace fdds = og::dds::fdds;
  og::dds::Participant p(dds, "og_inject");
  og::dds::Wakeup wake;
  og::dds::Notifier state_n(wake);
  auto* state_r = p.make_reader(og::dds::TopicKind::State, og::dds::kWorldPartition, &state_n);
  const std::string v1 = og::dds::vehicle_partition(1), v2 = og::dds::vehicle_partition(2);
  auto* ctrl_w = p.make_writer(og::dds::TopicKind::Control, v1);
  auto* op_w = p.make_writer(og::dds::TopicKind::Opinion, v1);
  auto* ann_w1 = p.make_writer(og::dds::TopicKind::Announce, v1);
  auto* ann_w2 = p.make_writer(og::dds::TopicKind::Announce, v2);

  og_msgs::WorldState st;
  bool found = false;
  const auto deadline = Clock::now() + std::chrono::seconds(120);
  wake.wait_until(deadline, [&] {
    for (const auto& m : og::dds::take_all<og_msgs::WorldState>(state_r)) {
      if (m.status() == og_msgs::STATUS_RUNNING && static_cast<int>(m.step()) >= at_step &&
          !m.slots().empty() && m.slots()[0].agent_id().size() > 0) {
        st = m;
        found = true;
      }
    }
    return found;
  });
  if (!found) {
    std::fprintf(stderr, "og_inject: the episode never reached step %d\n", at_step);
    return 1;
  }
  const std::string owner = og::dds::str(st.slots()[0].agent_id());
  const unsigned long long ep = st.episode_id();
  const uint32_t k = st.step();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  int sent = 0, refused = 0;

  auto control = [&](const std::string& id, unsigned long long episode, uint32_t step, double a,
                     double d) {
    og_msgs::VehicleControl c;
    c.agent_id(id);
    c.vehicle(1);
    c.episode_id(episode);
    c.step(step);
    c.accel(a);
    c.steer(d);
    c.idl_version(og_msgs::CONTRACT_VERSION);
    if (ctrl_w->write(&c)) ++sent;
    else ++refused;
  };
  control(owner, ep, k, nan, 0.0);               // NaN
  control(owner, ep, k, 0.0, inf);               // Inf
  control(owner, ep, k, 5.0, 0.0);               // outside the box
  control(owner, ep, k - 1, 0.0, 0.0);           // a step that passed
  control(owner, ep + 1, k, 0.0, 0.0);           // another episode
  control("intruder-unknown", ep, k, 0.0, 0.0);  // unknown agent id

  auto announce = [&](fdds::DataWriter* w, const std::string& id, uint32_t vehicle,
                      const std::string& digest) {
    og_msgs::AgentAnnouncement a;
    a.agent_id(id);
    a.vehicle(vehicle);
    a.kind(og_msgs::AGENT_EXTERNAL);
    a.policy(og_msgs::POLICY_OTHER);
    a.scenario_digest(digest);
    a.publishes_opinion(false);
    a.idl_version(og_msgs::CONTRACT_VERSION);
    if (w->write(&a)) ++sent;
    else ++refused;
  };
  announce(ann_w1, "intruder-claim", 1, og::scenario_digest(s));  // a second claim on vehicle 1
  announce(ann_w2, "intruder-digest", 2, "0000000000000000");     // another scenario

  auto opinion = [&](std::vector<double> z, double lambda) {
    og_msgs::Opinion o;
    o.agent_id(owner);
    o.vehicle(1);
    o.episode_id(ep);
    o.step(k + 1);
    o.modelled(false);
    o.z(std::move(z));
    o.attention(lambda);
    o.poi(1.0);
    o.idl_version(og_msgs::CONTRACT_VERSION);
    if (op_w->write(&o)) ++sent;
    else ++refused;
  };
  opinion({nan, 0.0}, 0.5);                    // NaN
  opinion({0.1, -0.1}, inf);                   // Inf
  opinion({0.1, 0.2, 0.3, 0.4, 0.5}, 0.5);     // more entries than the vehicle has options
  opinion(std::vector<double>(17, 0.0), 0.5);  // longer than the IDL bound (16)

  // let reliable delivery finish before the participant goes
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  nlohmann::json j{{"sent", sent}, {"refused_by_writer", refused}, {"step", k}};
  std::ofstream(report) << j.dump(2) << '\n';
  std::printf("og_inject: at step %u sent %d bad samples, %d refused by the writer\n", k, sent,
              refused);
  return 0;
}
