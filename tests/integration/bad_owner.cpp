// og_bad_owner: a test agent that drives its vehicle as its legitimate owner
// (announced from its own participant, so every identity check passes) and
// publishes an invalid opinion of its own at every step: NaN, Inf, 1e308 and
// one entry too many, in turn. It holds its lane towards --booth-y with the
// external driver's feedback law and solves no subgame.
//
//   og_bad_owner --scenario FILE --vehicle 2 --booth-y 0 --domain N --report FILE.json
//
// It stops when the episode is finished or aborted, or after --timeout
// seconds, and reports how many invalid opinions it sent.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <vector>

#include "dds/convert.hpp"
#include "dds/participant.hpp"

namespace {
using Clock = std::chrono::steady_clock;

// The k-th invalid opinion of a vehicle of `options` options.
std::vector<double> invalid_z(int k, int options, double* lambda) {
  std::vector<double> z(options, 0.0);
  *lambda = 0.1;
  switch (k % 4) {
    case 0: z[0] = std::numeric_limits<double>::quiet_NaN(); break;
    case 1: *lambda = std::numeric_limits<double>::infinity(); break;
    case 2: z[0] = 1e308; break;
    default: z.push_back(0.0); break;
  }
  return z;
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"opinion-game test agent: a vehicle's owner that sends invalid opinions"};
  std::string scenario_path, report = "bad_owner.json";
  int vehicle = 2;
  double booth_y = 0.0, timeout_s = 300.0;
  og::dds::DdsOptions dds;
  app.add_option("--scenario", scenario_path)->required();
  app.add_option("--vehicle", vehicle)->check(CLI::Range(1, 32));
  app.add_option("--booth-y", booth_y);
  app.add_option("--report", report);
  app.add_option("--timeout", timeout_s)->check(CLI::Range(1.0, 3600.0));
  app.add_option("--domain", dds.domain);
  CLI11_PARSE(app, argc, argv);
  const og::Scenario s = og::load_scenario_file(scenario_path);
  if (vehicle > s.num_vehicles()) {
    std::fprintf(stderr, "og_bad_owner: the scenario has %d vehicles\n", s.num_vehicles());
    return 2;
  }
  const int options = static_cast<int>(s.vehicles[vehicle - 1].options.size());
  const og::VehicleParams& box = s.vehicles[vehicle - 1].dynamics;

  og::dds::Participant p(dds, "og_bad_owner");
  og::dds::Wakeup wake;
  og::dds::Notifier state_n(wake);
  auto* state_r = p.make_reader(og::dds::TopicKind::State, og::dds::kWorldPartition, &state_n);
  const std::string part = og::dds::vehicle_partition(vehicle);
  auto* ann_w = p.make_writer(og::dds::TopicKind::Announce, part);
  auto* ctrl_w = p.make_writer(og::dds::TopicKind::Control, part);
  auto* op_w = p.make_writer(og::dds::TopicKind::Opinion, part);
  const std::string id = "car" + std::to_string(vehicle) + "-bad-owner";

  og_msgs::AgentAnnouncement ann;
  ann.agent_id(id);
  ann.vehicle(static_cast<uint32_t>(vehicle));
  ann.kind(og_msgs::AGENT_EXTERNAL);
  ann.policy(og_msgs::POLICY_OTHER);
  ann.scenario_digest(og::scenario_digest(s));
  ann.software_version("bad_owner (tests)");
  ann.publishes_opinion(true);  // the others wait for its opinion
  ann.solves_subgames(false);
  ann.idl_version(og_msgs::CONTRACT_VERSION);
  ann_w->write(&ann);

  int sent = 0, last_answered = -2, rc = 3;
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
  auto opinion = [&](unsigned long long episode, uint32_t step) {
    double lambda = 0.0;
    og_msgs::Opinion o;
    o.agent_id(id);
    o.vehicle(static_cast<uint32_t>(vehicle));
    o.episode_id(episode);
    o.step(step);
    o.modelled(false);
    o.z(invalid_z(sent, options, &lambda));
    o.attention(lambda);
    o.poi(1.0);
    o.idl_version(og_msgs::CONTRACT_VERSION);
    if (op_w->write(&o)) ++sent;
  };
  while (Clock::now() < deadline && rc == 3) {
    std::vector<og_msgs::WorldState> states;
    wake.wait_until(deadline, [&] {
      states = og::dds::take_all<og_msgs::WorldState>(state_r);
      return !states.empty();
    });
    for (const auto& st : states) {
      if (st.status() == og_msgs::STATUS_FINISHED || st.status() == og_msgs::STATUS_ABORTED) {
        rc = st.status() == og_msgs::STATUS_FINISHED ? 0 : 4;
        break;
      }
      if (st.status() == og_msgs::STATUS_WAITING) {
        // the step-0 opinion every opinion publisher answers the waiting state with
        if (last_answered < -1) {
          opinion(st.episode_id(), 0);
          last_answered = -1;
        }
        continue;
      }
      const int k = static_cast<int>(st.step());
      if (st.status() != og_msgs::STATUS_RUNNING || k <= last_answered ||
          static_cast<int>(st.vehicles().size()) < vehicle) {
        continue;
      }
      const og_msgs::VehicleState& x = st.vehicles()[vehicle - 1];
      opinion(st.episode_id(), static_cast<uint32_t>(k + 1));
      og_msgs::VehicleControl c;
      c.agent_id(id);
      c.vehicle(static_cast<uint32_t>(vehicle));
      c.episode_id(st.episode_id());
      c.step(st.step());
      c.accel(std::clamp(0.5 * (3.0 - x.v()), box.a_min, box.a_max));
      c.steer(std::clamp(0.3 * (booth_y - x.py()) - 1.0 * x.phi(), box.delta_min, box.delta_max));
      c.safety_action(og::kSafetyNotReported);
      c.idl_version(og_msgs::CONTRACT_VERSION);
      ctrl_w->write(&c);
      last_answered = k;
    }
  }
  nlohmann::json j{{"invalid_opinions_sent", sent}, {"agent_id", id}, {"exit", rc}};
  std::ofstream(report) << j.dump(2) << '\n';
  std::printf("og_bad_owner: sent %d invalid opinions as '%s'\n", sent, id.c_str());
  return rc == 3 ? 1 : rc;
}
