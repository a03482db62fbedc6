// og_dds_probe: a test participant for the DDS Security tests. It joins a
// domain (with or without security material, any identity), optionally
// subscribes og/state and/or publishes forged samples for one vehicle for a
// while, and reports what it saw and what its endpoints matched as JSON.
//
//   og_dds_probe --domain 51 --secure SEC/rogue --identity rogue1 --seconds 20
//     --subscribe-state --forge announce,control,opinion,state --vehicle 2
//     --scenario deploy/scenarios/e1_homogeneous.yaml --report probe.json
//
// The report (also on stdout):
//   participant        "created" or "refused" (then "error" says why)
//   authenticated      remote participants that passed authentication with us
//   unauthenticated    remote participants that failed it
//   state.samples      valid og/state samples received from other participants
//                      (state.matched_max: remote writers matched at once at most)
//   writers.W          per forged topic W: created (false: the local permissions
//                      refused the writer; error says why), matched_max (remote
//                      readers that matched it at once at most), written
//   matched_readers_max  the sum of the writers' matched_max: 0 = no forged
//                      sample could have reached anybody
// --burst N writes N samples per forged topic every period (a flood).
// Exit status: 0 when it ran its time (whatever it saw), 2 on bad arguments,
// 3 when the participant could not be created (the report says so).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <thread>

#include "dds/cli.hpp"
#include "dds/convert.hpp"
#include "dds/participant.hpp"
#include "episode/problem.hpp"
#include "opinion_game.h"
#include "scenario/scenario.hpp"

namespace {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
using og::dds::TopicKind;

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

class AuthListener : public fdds::DomainParticipantListener {
 public:
  void onParticipantAuthentication(fdds::DomainParticipant*,
                                   rtps::ParticipantAuthenticationInfo&& info) override {
    if (info.status == rtps::ParticipantAuthenticationInfo::AUTHORIZED_PARTICIPANT) {
      ++authenticated;
    } else {
      ++unauthenticated;
    }
  }
  void on_participant_discovery(fdds::DomainParticipant*,
                                rtps::ParticipantDiscoveryInfo&& info) override {
    if (info.status == rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT) ++discovered;
  }
  std::atomic<int> authenticated{0}, unauthenticated{0}, discovered{0};
};

// Counts the remote endpoints matched (not this participant's own: a
// probe's forged state writer matches its own state reader).
class RemoteMatches {
 public:
  explicit RemoteMatches(const rtps::GuidPrefix_t& own) : own_(own) {}
  void change(const fdds::InstanceHandle_t& h, int delta) {
    const rtps::GUID_t g = rtps::iHandle2GUID(h);
    if (g.guidPrefix == own_) return;
    std::lock_guard<std::mutex> l(m_);
    if (delta > 0) {
      remote_.insert(g);
    } else if (delta < 0) {
      remote_.erase(g);
    }
    max_ = std::max(max_, static_cast<int>(remote_.size()));
  }
  int max() const {
    std::lock_guard<std::mutex> l(m_);
    return max_;
  }

 private:
  rtps::GuidPrefix_t own_;
  mutable std::mutex m_;
  std::set<rtps::GUID_t> remote_;
  int max_ = 0;
};

class WriterMatches : public fdds::DataWriterListener, public RemoteMatches {
 public:
  using RemoteMatches::RemoteMatches;
  void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& s) override {
    change(s.last_subscription_handle, s.current_count_change);
  }
};

class ReaderMatches : public fdds::DataReaderListener, public RemoteMatches {
 public:
  using RemoteMatches::RemoteMatches;
  void on_subscription_matched(fdds::DataReader*,
                               const fdds::SubscriptionMatchedStatus& s) override {
    change(s.last_publication_handle, s.current_count_change);
  }
};

struct Forged {
  std::string topic;
  std::string partition;
  TopicKind kind = TopicKind::Control;
  fdds::DataWriter* w = nullptr;
  std::unique_ptr<WriterMatches> n;
  bool created = false;
  std::string error;
  int matched_max = 0;
  int written = 0;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"opinion-game DDS probe (security tests)"};
  og::dds::DdsOptions dds;
  double seconds = 10.0;
  bool subscribe_state = false;
  std::string forge, scenario_path, report_path, agent_id;
  int vehicle = 1;
  app.add_option("--seconds", seconds, "how long to run")->check(CLI::Range(0.1, 3600.0));
  app.add_flag("--subscribe-state", subscribe_state, "subscribe og/state (partition og_world)");
  app.add_option("--forge", forge,
                 "comma-separated forged publications: announce, control, opinion, solution "
                 "(partition og_vehicle<K>), state (partition og_world)");
  app.add_option("--vehicle", vehicle, "K: the vehicle the forged samples claim")
      ->check(CLI::Range(1, 64));
  app.add_option("--scenario", scenario_path, "scenario (digest and vehicles of forged samples)")
      ->check(CLI::ExistingFile);
  app.add_option("--agent-id", agent_id, "agent id of forged samples (default forged-car<K>)");
  app.add_option("--report", report_path, "also write the JSON report to this file");
  int partition_of = 0, until_step = -1, period_ms = 50, step_ahead = 1;
  bool vary_id = false;
  app.add_flag("--vary-id", vary_id, "a new agent_id for every sample (agent id + counter)");
  app.add_option("--step-ahead", step_ahead, "forged opinions are for step k + N (default 1)")
      ->check(CLI::Range(-1000000, 1000000));
  bool impersonate = false;
  std::vector<double> opinion_z{5.0, -5.0};
  app.add_option("--partition-of", partition_of,
                 "publish the forged announce/control/opinion in og_vehicle<P> (default: K)")
      ->check(CLI::Range(1, 64));
  app.add_flag("--impersonate", impersonate,
               "sign as vehicle K's agent: the agent_id the world's state names for it (needs "
               "--subscribe-state; nothing is forged before a state names one)");
  app.add_option("--opinion-z", opinion_z, "z of forged opinions (default 5 -5)");
  app.add_option("--until-step", until_step,
                 "stop (and leave the domain) once the world's state reaches this step");
  app.add_option("--period-ms", period_ms, "time between forged writes (default 50)")
      ->check(CLI::Range(1, 10000));
  int burst = 1;
  app.add_option("--burst", burst, "forged samples per topic and period (default 1)")
      ->check(CLI::Range(1, 100000));
  bool verbose = false;
  app.add_flag("--verbose", verbose, "Fast DDS log at warning level (default: errors)");
  og::dds::add_dds_options(app, dds);
  CLI11_PARSE(app, argc, argv);
  if (verbose) fdds::Log::SetVerbosity(fdds::Log::Warning);
  if (agent_id.empty()) agent_id = "forged-car" + std::to_string(vehicle);

  std::map<std::string, TopicKind> kinds{{"announce", TopicKind::Announce},
                                         {"control", TopicKind::Control},
                                         {"opinion", TopicKind::Opinion},
                                         {"solution", TopicKind::Solution},
                                         {"state", TopicKind::State}};
  std::vector<std::string> forge_list;
  {
    std::stringstream ss(forge);
    std::string t;
    while (std::getline(ss, t, ',')) {
      if (t.empty()) continue;
      if (!kinds.count(t)) {
        std::fprintf(stderr, "og_dds_probe: --forge: unknown topic '%s'\n", t.c_str());
        return 2;
      }
      forge_list.push_back(t);
    }
  }
  og::Scenario s;
  std::string digest;
  bool have_scenario = false;
  if (!scenario_path.empty()) {
    try {
      s = og::load_scenario_file(scenario_path);
      digest = og::scenario_digest(s);
      have_scenario = true;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "og_dds_probe: %s\n", e.what());
      return 2;
    }
  }
  for (const char* t : {"state", "solution"}) {
    if (std::count(forge_list.begin(), forge_list.end(), t) && !have_scenario) {
      std::fprintf(stderr, "og_dds_probe: --forge %s needs --scenario\n", t);
      return 2;
    }
  }

  nlohmann::json rep;
  rep["identity"] = dds.identity;
  rep["secure"] = !dds.secure_dir.empty();
  rep["domain"] = dds.domain;
  auto emit = [&] {
    const std::string text = rep.dump(2);
    std::cout << text << std::endl;
    if (!report_path.empty()) {
      std::ofstream f(report_path + ".tmp");
      f << text << '\n';
      f.close();
      std::rename((report_path + ".tmp").c_str(), report_path.c_str());
    }
  };
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  AuthListener auth;  // outlives the participant (declared first)
  std::unique_ptr<og::dds::Participant> p;
  try {
    p = std::make_unique<og::dds::Participant>(dds, "og_dds_probe");
  } catch (const std::exception& e) {
    rep["participant"] = "refused";
    rep["error"] = e.what();
    emit();
    return 3;
  }
  p->raw()->set_listener(&auth, fdds::StatusMask::none());
  rep["participant"] = "created";

  og::dds::Wakeup wake;
  const rtps::GuidPrefix_t own = p->raw()->guid().guidPrefix;
  ReaderMatches state_n(own);
  fdds::DataReader* state_r = nullptr;
  if (subscribe_state) {
    try {
      state_r = p->make_reader(TopicKind::State, og::dds::kWorldPartition, &state_n);
    } catch (const std::exception& e) {
      rep["state_reader_error"] = e.what();
    }
  }
  std::vector<Forged> forged;
  for (const auto& t : forge_list) {
    Forged f;
    f.topic = t;
    f.kind = kinds[t];
    f.partition = f.kind == TopicKind::State
                      ? std::string(og::dds::kWorldPartition)
                      : og::dds::vehicle_partition(partition_of > 0 ? partition_of : vehicle);
    f.n = std::make_unique<WriterMatches>(own);
    try {
      f.w = p->make_writer(f.kind, f.partition, f.n.get());
      f.created = true;
    } catch (const std::exception& e) {
      f.error = e.what();
    }
    forged.push_back(std::move(f));
  }

  std::fprintf(stderr, "og_dds_probe: ready (identity '%s', domain %d)\n", dds.identity.c_str(),
               dds.domain);
  int state_samples = 0, own_state_samples = 0;
  long long last_step = -1;
  unsigned long long episode = 0;
  std::string world_id;
  const auto t_end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!g_stop && std::chrono::steady_clock::now() < t_end) {
    if (state_r) {
      std::vector<fdds::SampleInfo> infos;
      const auto got = og::dds::take_all<og_msgs::WorldState>(state_r, &infos);
      for (std::size_t i = 0; i < got.size(); ++i) {
        if (infos[i].sample_identity.writer_guid().guidPrefix == own) {
          ++own_state_samples;  // our own forged state
          continue;
        }
        ++state_samples;
        last_step = got[i].step();
        episode = got[i].episode_id();
        world_id = og::dds::str(got[i].world_id());
        if (impersonate && static_cast<int>(got[i].slots().size()) >= vehicle) {
          const std::string owner = og::dds::str(got[i].slots()[vehicle - 1].agent_id());
          if (!owner.empty()) agent_id = owner;
        }
      }
    }
    if (until_step >= 0 && last_step >= until_step) break;
    const std::string base_id = agent_id;
    static long serial = 0;
    // every forged topic in turn, `burst` times
    for (std::size_t i = 0; i < forged.size() * static_cast<std::size_t>(burst); ++i) {
      Forged& f = forged[i % forged.size()];
      if (!f.w) continue;
      if (vary_id) agent_id = base_id + "-" + std::to_string(++serial);
      if (impersonate && agent_id == "forged-car" + std::to_string(vehicle)) continue;
      bool ok = false;
      switch (f.kind) {
        case TopicKind::Announce: {
          og_msgs::AgentAnnouncement a;
          a.agent_id(agent_id);
          a.vehicle(static_cast<uint32_t>(vehicle));
          a.kind(og_msgs::AGENT_GINOD);
          a.policy(og_msgs::POLICY_L0);
          a.scenario_digest(digest);
          a.software_version("og_dds_probe");
          a.publishes_opinion(false);
          a.idl_version(og_msgs::CONTRACT_VERSION);
          ok = f.w->write(&a);
          break;
        }
        case TopicKind::Control: {
          og_msgs::VehicleControl c;
          c.agent_id(agent_id);
          c.vehicle(static_cast<uint32_t>(vehicle));
          c.episode_id(episode);
          c.step(static_cast<uint32_t>(std::max(0LL, last_step)));
          c.accel(-2.0);
          c.steer(0.1);
          c.plan_ms(0.0);
          c.fallback(false);
          c.idl_version(og_msgs::CONTRACT_VERSION);
          ok = f.w->write(&c);
          break;
        }
        case TopicKind::Opinion: {
          og_msgs::Opinion o;
          o.agent_id(agent_id);
          o.vehicle(static_cast<uint32_t>(vehicle));
          o.episode_id(episode);
          o.step(static_cast<uint32_t>(std::max(0LL, last_step + step_ahead)));
          o.modelled(false);
          o.z(opinion_z);
          o.attention(1.0);
          o.poi(1.0);
          o.idl_version(og_msgs::CONTRACT_VERSION);
          ok = f.w->write(&o);
          break;
        }
        case TopicKind::Solution: {
          // every subgame of this step and the next, of the right sizes (a
          // receiver's checks pass) and absurd content: a plan that parks
          // every car at (50, 50), values of zero
          const og::OptionLayout lay = og::option_layout(s);
          const int n = s.num_vehicles(), K = s.solver.horizon, nx = og::kNx * n;
          for (int c = 0; c < lay.num_combos(); ++c) {
            for (long long step : {last_step, last_step + 1}) {
              og::SolutionMsg m;
              m.agent_id = agent_id;
              m.vehicle = vehicle;
              m.episode = episode;
              m.step = std::max(0LL, step);
              m.scenario_digest = digest;
              m.subgame = c;
              for (const int l : lay.combo(c)) m.options.push_back(l + 1);
              m.ok = true;
              m.iterations = 1;
              m.horizon = K;
              m.xs.assign(static_cast<std::size_t>((K + 1) * nx), 50.0);
              m.us.assign(static_cast<std::size_t>(K * og::kNu * n), 0.0);
              m.cost.assign(static_cast<std::size_t>(n), 0.0);
              m.Z0.assign(static_cast<std::size_t>(n * nx * nx), 0.0);
              m.Z1 = m.Z0;
              m.zeta0.assign(static_cast<std::size_t>(n * nx), 0.0);
              m.zeta1 = m.zeta0;
              og_msgs::SubgameSolution w = og::dds::to_msg(m);
              ok = f.w->write(&w) || ok;
            }
          }
          break;
        }
        case TopicKind::State: {
          og_msgs::WorldState m;
          m.world_id("forged-world");
          m.episode_id(0xF0F0F0F0ULL);
          m.step(0);
          m.sim_time(0.0);
          m.dt(s.dt);
          m.scenario_digest(digest);
          og::JointState x(og::kNx * s.num_vehicles());
          for (int i = 0; i < s.num_vehicles(); ++i) {
            x.segment<og::kNx>(og::kNx * i) = s.vehicles[i].x0;
          }
          og::dds::put_state(m, x);
          m.status(og_msgs::STATUS_RUNNING);
          m.status_reason("forged");
          m.lockstep(true);
          m.idl_version(og_msgs::CONTRACT_VERSION);
          ok = f.w->write(&m);
          break;
        }
      }
      if (ok) ++f.written;
    }
    agent_id = base_id;
    wake.wait_until(std::chrono::steady_clock::now() + std::chrono::milliseconds(period_ms),
                    [] { return bool(g_stop); });
  }
  for (auto& f : forged) f.matched_max = f.n->max();

  rep["authenticated"] = auth.authenticated.load();
  rep["unauthenticated"] = auth.unauthenticated.load();
  rep["discovered"] = auth.discovered.load();
  rep["state"] = {{"subscribed", state_r != nullptr}, {"samples", state_samples},
                  {"matched_max", state_n.max()},     {"own_samples", own_state_samples},
                  {"last_step", last_step},           {"world_id", world_id}};
  rep["agent_id"] = agent_id;
  int sum = 0;
  nlohmann::json ws = nlohmann::json::object();
  for (const auto& f : forged) {
    ws[f.topic] = {{"partition", f.partition},
                   {"created", f.created},
                   {"error", f.error},
                   {"matched_max", f.matched_max},
                   {"written", f.written}};
    sum += f.matched_max;
  }
  rep["writers"] = ws;
  rep["matched_readers_max"] = sum;
  p->raw()->set_listener(nullptr);
  p.reset();  // delete the participant before exit (security: never in static destructors)
  emit();
  return 0;
}
