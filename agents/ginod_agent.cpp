#include "agents/ginod_agent.hpp"

#include <algorithm>
#include <chrono>
#include <memory>
#include <spdlog/spdlog.h>

#include "dds/convert.hpp"
#include "dds/drain.hpp"
#include "dds/participant.hpp"
#include "episode/pending_states.hpp"

namespace og::agent {

struct GinodAgent::Dds {
  explicit Dds(dds::Participant& p) : p(p) {}
  // the readers go before the listeners they call
  ~Dds() { p.delete_entities(); }
  dds::Participant& p;
  dds::Wakeup wake;
  dds::Notifier state_n{wake}, announce_n{wake}, solution_n{wake};
  dds::fdds::DataWriter* announce_w = nullptr;
  dds::fdds::DataWriter* control_w = nullptr;
  dds::fdds::DataWriter* opinion_w = nullptr;
  dds::fdds::DataWriter* solution_w = nullptr;
  dds::fdds::DataReader* state_r = nullptr;
  // per vehicle partition: a sample's partition is its reader's, so a
  // sample read here came in that vehicle's partition (which DDS Security
  // confines to that vehicle's identity)
  std::vector<dds::fdds::DataReader*> opinion_r, announce_r, solution_r;
  // the opinions, taken as they arrive, the vehicle's agent's apart from
  // everybody else's (dds/drain.hpp)
  std::vector<std::unique_ptr<dds::Drain<og_msgs::Opinion>>> opinion_n;
  // states taken but not yet answered: the newest per world (at most 8
  // worlds, so made-up world ids cannot grow it; episode/pending_states.hpp)
  static std::string world_of(const og_msgs::WorldState& m) { return dds::str(m.world_id()); }
  PendingStates<og_msgs::WorldState, std::string (*)(const og_msgs::WorldState&)> pending{
      8, &world_of};
};

GinodAgent::GinodAgent(const Scenario& s, const AgentOptions& o, dds::Participant& p)
    : core_(s,
            [&] {
              AgentOptions named = o;
              if (named.agent_id.empty()) {
                named.agent_id = dds::process_id("car" + std::to_string(o.vehicle + 1));
              }
              return named;
            }()),
      dds_(std::make_unique<Dds>(p)) {
  const int n = s.num_vehicles();
  const bool sharing = core_.no_sharing().empty();
  // endpoints first, announcement last: when the world sees us, we can talk
  Dds& d = *dds_;
  const std::string mine = dds::vehicle_partition(o.vehicle + 1);
  d.p.size_for(n, core_.shared_subgames());
  d.state_r = d.p.make_reader(dds::TopicKind::State, dds::kWorldPartition, &d.state_n);
  for (int v = 0; v < n; ++v) {
    const std::string part = dds::vehicle_partition(v + 1);
    d.opinion_n.push_back(std::make_unique<dds::Drain<og_msgs::Opinion>>(
        d.wake, dds::kInboxCapacity, dds::kOthersWake));
    d.opinion_r.push_back(d.p.make_reader(dds::TopicKind::Opinion, part, d.opinion_n.back().get()));
    d.announce_r.push_back(d.p.make_reader(dds::TopicKind::Announce, part, &d.announce_n));
    if (sharing && v != o.vehicle) {
      d.solution_r.push_back(d.p.make_reader(dds::TopicKind::Solution, part, &d.solution_n));
    } else {
      d.solution_r.push_back(nullptr);
    }
  }
  d.control_w = d.p.make_writer(dds::TopicKind::Control, mine);
  d.opinion_w = d.p.make_writer(dds::TopicKind::Opinion, mine);
  if (sharing) d.solution_w = d.p.make_writer(dds::TopicKind::Solution, mine);
  d.announce_w = d.p.make_writer(dds::TopicKind::Announce, mine);
}

GinodAgent::~GinodAgent() = default;

void GinodAgent::announce() {
  const AgentOptions& o = core_.options();
  og_msgs::AgentAnnouncement a;
  a.agent_id(o.agent_id);
  a.vehicle(static_cast<uint32_t>(o.vehicle + 1));
  a.kind(og_msgs::AGENT_GINOD);
  a.policy(dds::to_msg(o.policy));
  a.scenario_digest(core_.digest());
  a.software_version("opinion-game 0.1");
  a.publishes_opinion(true);
  a.idl_version(og_msgs::CONTRACT_VERSION);
  a.solves_subgames(core_.no_sharing().empty());
  dds_->announce_w->write(&a);
}

void GinodAgent::poll_announcements() {
  Dds& d = *dds_;
  for (int v = 0; v < static_cast<int>(d.announce_r.size()); ++v) {
    std::vector<dds::fdds::SampleInfo> infos;
    std::vector<dds::fdds::InstanceHandle_t> gone;
    const auto anns = dds::take_all<og_msgs::AgentAnnouncement>(d.announce_r[v], infos, gone);
    for (std::size_t i = 0; i < anns.size(); ++i) {
      // its own fields (episode/messages.hpp), as the world checks them
      const AnnouncementMsg a = dds::from_msg(anns[i]);
      if (const std::string why = announcement_problem(a); !why.empty()) {
        core_.reject(AgentCore::Rejected::Announcement,
                     fmt::format("an announcement in vehicle {}'s partition: {}", v + 1, why));
        continue;
      }
      core_.on_announcement(a.agent_id, v, dds::key_of(infos[i].instance_handle),
                            dds::key_of(infos[i].publication_handle));
    }
    for (const auto& h : gone) core_.on_announcement_gone(dds::key_of(h));
  }
  for (const auto& e : d.announce_n.take_liveliness()) {
    core_.on_liveliness(dds::key_of(e.writer), e.alive);
  }
}

void GinodAgent::poll_opinions() {
  Dds& d = *dds_;
  for (int v = 0; v < static_cast<int>(d.opinion_n.size()); ++v) {
    for (const auto& m : d.opinion_n[v]->inbox().take()) {
      core_.on_opinion(dds::from_msg(m.sample), v, m.writer);
    }
  }
}

void GinodAgent::set_speakers(const og_msgs::WorldState& st) {
  Dds& d = *dds_;
  if (dds::str(st.world_id()) != core_.world_id()) return;
  for (int v = 0;
       v < static_cast<int>(d.opinion_n.size()) && v < static_cast<int>(st.slots().size()); ++v) {
    EndpointKey speaker{};
    const auto& prefix = st.slots()[v].agent_participant();
    std::copy(prefix.begin(), prefix.end(), speaker.begin());
    d.opinion_n[v]->inbox().set_speaker(speaker);
  }
}

void GinodAgent::poll_solutions() {
  Dds& d = *dds_;
  for (int v = 0; v < static_cast<int>(d.solution_r.size()); ++v) {
    if (!d.solution_r[v]) continue;
    std::vector<dds::fdds::SampleInfo> infos;
    const auto samples = dds::take_all<og_msgs::SubgameSolution>(d.solution_r[v], &infos);
    for (std::size_t i = 0; i < samples.size(); ++i) {
      if (samples[i].idl_version() != og_msgs::CONTRACT_VERSION) {
        core_.reject(AgentCore::Rejected::Solution,
                     fmt::format("a subgame solution of IDL version {} in vehicle {}'s partition",
                                 samples[i].idl_version(), v + 1));
        continue;
      }
      core_.on_solution(dds::from_msg(samples[i]), v, dds::key_of(infos[i].publication_handle));
    }
  }
}

void GinodAgent::flush() {
  Dds& d = *dds_;
  AgentOutbox out = core_.take_outbox();
  for (const SolutionMsg& m : out.solutions) {
    og_msgs::SubgameSolution msg = dds::to_msg(m);
    d.solution_w->write(&msg);
  }
  for (const OpinionMsg& m : out.opinions) {
    og_msgs::Opinion msg = dds::to_msg(m);
    d.opinion_w->write(&msg);
  }
  if (out.control) {
    og_msgs::VehicleControl msg = dds::to_msg(*out.control);
    d.control_w->write(&msg);
  }
  for (const AgentNote& n : out.notes) {
    switch (n.level) {
      case AgentNote::Level::Info: spdlog::info("{}", n.text); break;
      case AgentNote::Level::Warn: spdlog::warn("{}", n.text); break;
      case AgentNote::Level::Error: spdlog::error("{}", n.text); break;
    }
  }
}

bool GinodAgent::step(const std::atomic<bool>& stop) {
  Dds& d = *dds_;
  poll_announcements();
  core_.begin_step();
  flush();  // this agent's share of the subgames goes out at once
  d.wake.wait_until(core_.wake_by(), [&] {
    poll_announcements();
    poll_opinions();
    if (core_.wants_solutions()) poll_solutions();
    // a stop signal ends the wait (run() then exits without a control)
    return core_.step_ready() || bool(stop);
  });
  if (stop) return false;
  core_.finish_step();
  flush();
  return true;
}

int GinodAgent::run(const std::atomic<bool>& stop) {
  Dds& d = *dds_;
  const AgentOptions& o = core_.options();
  announce();
  spdlog::info("agent '{}' drives vehicle {} with {} (scenario '{}', digest {})", o.agent_id,
               o.vehicle + 1, to_string(o.policy), core_.scenario().name, core_.digest());
  auto gone_since = AgentClock::time_point::max();
  auto last_note = AgentClock::now();
  for (;;) {
    if (stop) {
      spdlog::info("stopped by signal");
      return 130;
    }
    bool fresh = false;
    og_msgs::WorldState st;
    d.wake.wait_until(AgentClock::now() + std::chrono::milliseconds(200), [&] {
      // every world's newest state is kept until answered: keeping only the
      // last sample of a take lost world-a's step when world-b's state came
      // in the same take
      for (auto& m : dds::take_all<og_msgs::WorldState>(d.state_r)) {
        d.pending.keep(std::move(m), core_.world_id());
      }
      fresh = d.pending.next(core_.world_id(), st);
      return fresh || bool(stop);
    });
    if (stop) continue;  // a signal wins over whatever state came with it (exit 130 above)
    // the world is gone: its state writer unmatched for world_timeout_s
    if (d.state_n.ever_matched() && d.state_n.matched() == 0) {
      if (gone_since == AgentClock::time_point::max()) gone_since = AgentClock::now();
      if (AgentClock::now() - gone_since > std::chrono::duration<double>(o.world_timeout_s)) {
        spdlog::error(
            "the world is gone (no state publisher for {} s): stopping, no more "
            "controls",
            o.world_timeout_s);
        return 3;
      }
    } else {
      gone_since = AgentClock::time_point::max();
    }
    if (!fresh) {
      if (AgentClock::now() - last_note > std::chrono::seconds(5)) {
        spdlog::info("waiting for the world (domain {})", d.p.raw()->get_domain_id());
        last_note = AgentClock::now();
      }
      continue;
    }
    const AgentCore::Verdict v = core_.on_state(dds::from_msg(st));
    set_speakers(st);
    flush();
    if (v.action == AgentCore::Action::Exit) return v.exit_code;
    if (v.action == AgentCore::Action::Plan && !step(stop)) continue;
  }
}

}  // namespace og::agent
