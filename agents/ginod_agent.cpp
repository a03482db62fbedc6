#include "agents/ginod_agent.hpp"

#include <chrono>
#include <cmath>
#include <map>
#include <spdlog/spdlog.h>

#include "dds/convert.hpp"
#include "dds/participant.hpp"
#include "episode/problem.hpp"

namespace og::agent {

using Clock = std::chrono::steady_clock;

struct GinodAgent::Dds {
  explicit Dds(dds::Participant& p) : p(p) {}
  // the readers go before the listeners they call
  ~Dds() { p.delete_entities(); }
  dds::Participant& p;
  dds::Wakeup wake;
  dds::Notifier state_n{wake}, opinion_n{wake}, announce_n{wake};
  dds::fdds::DataWriter* announce_w = nullptr;
  dds::fdds::DataWriter* control_w = nullptr;
  dds::fdds::DataWriter* opinion_w = nullptr;
  dds::fdds::DataReader* state_r = nullptr;
  // per vehicle partition: a sample's partition is its reader's, so a
  // sample read here came in that vehicle's partition (which DDS Security
  // confines to that vehicle's identity)
  std::vector<dds::fdds::DataReader*> opinion_r, announce_r;
  og_msgs::WorldState state;  // the state being answered
};

GinodAgent::GinodAgent(const Scenario& s, const AgentOptions& o, dds::Participant& p)
    : s_(s), opt_(o), digest_(scenario_digest(s)), planner_(planning_problem(s)),
      layout_(option_layout(s)), book_(s, o.vehicle),
      announcers_(static_cast<std::size_t>(kAgentsPerVehicle * s.num_vehicles())),
      dds_(std::make_unique<Dds>(p)) {
  const int n = s_.num_vehicles();
  publishes_.assign(n, -1);
  owner_.assign(n, "");
  owner_participant_.assign(n, EndpointKey{});
  if (opt_.agent_id.empty()) opt_.agent_id = dds::process_id("car" + std::to_string(o.vehicle + 1));
  // endpoints first, announcement last: when the world sees us, we can talk
  Dds& d = *dds_;
  const std::string mine = dds::vehicle_partition(o.vehicle + 1);
  d.p.size_for(n);
  d.state_r = d.p.make_reader(dds::TopicKind::State, dds::kWorldPartition, &d.state_n);
  for (int v = 0; v < n; ++v) {
    const std::string part = dds::vehicle_partition(v + 1);
    d.opinion_r.push_back(d.p.make_reader(dds::TopicKind::Opinion, part, &d.opinion_n));
    d.announce_r.push_back(d.p.make_reader(dds::TopicKind::Announce, part, &d.announce_n));
  }
  d.control_w = d.p.make_writer(dds::TopicKind::Control, mine);
  d.opinion_w = d.p.make_writer(dds::TopicKind::Opinion, mine);
  d.announce_w = d.p.make_writer(dds::TopicKind::Announce, mine);
}

GinodAgent::~GinodAgent() = default;

void GinodAgent::announce() {
  og_msgs::AgentAnnouncement a;
  a.agent_id(opt_.agent_id);
  a.vehicle(static_cast<uint32_t>(opt_.vehicle + 1));
  a.kind(og_msgs::AGENT_GINOD);
  a.policy(dds::to_msg(opt_.policy));
  a.scenario_digest(digest_);
  a.software_version("opinion-game 0.1");
  a.publishes_opinion(true);
  a.idl_version(og_msgs::CONTRACT_VERSION);
  dds_->announce_w->write(&a);
}

// Announcements tell this agent which participant speaks for an agent id
// (the Announcers book) and who died (their liveliness); which agent drives
// which vehicle comes from the world's state, the authority.
void GinodAgent::poll_announcements() {
  Dds& d = *dds_;
  const int n = s_.num_vehicles();
  for (int v = 0; v < n; ++v) {
    std::vector<dds::fdds::SampleInfo> infos;
    std::vector<dds::fdds::InstanceHandle_t> gone;
    const auto anns = dds::take_all<og_msgs::AgentAnnouncement>(d.announce_r[v], infos, gone);
    for (std::size_t i = 0; i < anns.size(); ++i) {
      const std::string id = dds::str(anns[i].agent_id());
      const EndpointKey writer = dds::key_of(infos[i].publication_handle);
      if (const auto why =
              announcers_.announced(id, v, dds::key_of(infos[i].instance_handle), writer)) {
        reject(*why);
        continue;
      }
      if (speaks_for(v, owner_participant_[v], v, writer)) {
        dead_.erase(id);
      } else if (!owner_[v].empty() && owner_[v] == id) {
        reject(fmt::format("agent id '{}' announced by a participant other than the one the "
                           "world registered for vehicle {}", id, v + 1));
      }
    }
    for (const auto& h : gone) mark_gone(announcers_.lost(dds::key_of(h), false));
  }
  for (const auto& e : d.announce_n.take_liveliness()) {
    if (!e.alive) {
      mark_gone(announcers_.lost(dds::key_of(e.writer), true));
      continue;
    }
    for (const auto& a : announcers_.regained(dds::key_of(e.writer))) {
      if (dead_.erase(a.id) > 0) spdlog::info("agent '{}' is back: taking its opinions again", a.id);
    }
  }
  for (int j = 0; j < s_.num_vehicles(); ++j) {
    if (publishes_[j] == 1 && dead_.count(owner_[j])) publishes_[j] = 0;
  }
}

// Announcers whose liveliness was lost: an owner the world registered is
// gone (its opinion is modelled from now on); anyone else using its id is not it.
void GinodAgent::mark_gone(const std::vector<Announcers::Announcer>& lost) {
  for (const auto& a : lost) {
    const int v = a.vehicle;
    if (v < 0 || v >= s_.num_vehicles() || owner_[v] != a.id ||
        !speaks_for(v, owner_participant_[v], v, a.writer)) {
      continue;
    }
    if (dead_.insert(a.id).second) spdlog::warn("agent '{}' is gone: modelling its opinion", a.id);
  }
}

void GinodAgent::reject(const std::string& why) {
  ++rejected_;
  int left_out = 0;
  const bool log = log_limit_.allow(&left_out);
  if (left_out > 0) spdlog::warn("{} more ignored samples in the last second, not logged", left_out);
  if (log) spdlog::warn("ignored: {}", why);
}

void GinodAgent::update_registry() {
  const og_msgs::WorldState& st = dds_->state;
  for (int j = 0; j < s_.num_vehicles() && j < static_cast<int>(st.slots().size()); ++j) {
    const og_msgs::VehicleSlot& sl = st.slots()[j];
    owner_[j] = dds::str(sl.agent_id());
    owner_participant_[j] = EndpointKey{};
    std::copy_n(sl.agent_participant().begin(), sl.agent_participant().size(),
                owner_participant_[j].begin());
    publishes_[j] = sl.agent_present() && sl.publishes_opinion() && !dead_.count(owner_[j]);
  }
}

void GinodAgent::poll_opinions() {
  for (int v = 0; v < s_.num_vehicles(); ++v) {
    std::vector<dds::fdds::SampleInfo> infos;
    const auto samples = dds::take_all<og_msgs::Opinion>(dds_->opinion_r[v], &infos);
    for (std::size_t i = 0; i < samples.size(); ++i) {
      consider_opinion(dds::from_msg(samples[i]), v, dds::key_of(infos[i].publication_handle));
    }
  }
}

// Another vehicle's own opinion, from vehicle `from`'s partition, written by
// `writer`. Taken only from the participant the world registered for the
// vehicle's owner (the world's state names it).
void GinodAgent::consider_opinion(const OpinionMsg& m, int from, const EndpointKey& writer) {
  const int v = m.vehicle - 1;
  if (v == opt_.vehicle) return;  // this agent's own opinion
  if (m.modelled) return;          // this agent models the others itself
  if (m.episode != episode_) return;
  // only the steps this agent can still use: the one it plans and the next
  if (m.step < planning_step_ || m.step > planning_step_ + 1) return;
  if (v != from) {
    return reject(fmt::format("an opinion for vehicle {} in vehicle {}'s partition", v + 1,
                              from + 1));
  }
  if (!speaks_for(v, owner_participant_[v], from, writer)) {
    return reject(fmt::format("an opinion for vehicle {} not from its agent '{}' (from another "
                              "participant than the world registered, claiming '{}')",
                              v + 1, owner_[v], m.agent_id));
  }
  const int mv = layout_.num_options(v);
  if (static_cast<int>(m.z.size()) != mv) {
    return reject(fmt::format("an opinion of vehicle {} with {} entries (expected {})", v + 1,
                              m.z.size(), mv));
  }
  const Eigen::VectorXd z = Eigen::Map<const Eigen::VectorXd>(m.z.data(), mv);
  if (!z.allFinite() || !std::isfinite(m.lambda)) {
    return reject(fmt::format("a non-finite opinion of vehicle {}", v + 1));
  }
  if (z.cwiseAbs().maxCoeff() > kMaxOpinionMagnitude ||
      std::abs(m.lambda) > kMaxAttentionMagnitude) {
    return reject(fmt::format("an opinion of vehicle {} out of range", v + 1));
  }
  book_.receive(v, static_cast<int>(m.step), z, m.lambda);
}

void GinodAgent::publish_opinion(int vehicle, int step, const OpinionUpdate& u, bool modelled) {
  OpinionMsg m;
  m.agent_id = opt_.agent_id;
  m.vehicle = vehicle + 1;
  m.episode = episode_;
  m.step = step;
  m.modelled = modelled;
  m.z.assign(u.z_next.data(), u.z_next.data() + u.z_next.size());
  m.lambda = u.lambda_next;
  m.poi = u.poi;
  og_msgs::Opinion msg = dds::to_msg(m);
  dds_->opinion_w->write(&msg);
}

// The opinions of step k the world recorded (and for this agent's own
// vehicle the last opinion it published before, which the world serves in
// its transient-local state): what an agent joining a running episode
// resumes from, never the neutral opinion.
namespace {
std::optional<OpinionSample> sample_of(const std::vector<double>& z, double lambda) {
  if (z.empty()) return std::nullopt;
  return OpinionSample{Eigen::Map<const Eigen::VectorXd>(z.data(), static_cast<Eigen::Index>(z.size())),
                       lambda, 1.0};
}
}  // namespace

void GinodAgent::plan(int k) {
  Dds& d = *dds_;
  const og_msgs::WorldState& st = d.state;
  const int n = s_.num_vehicles();
  const JointState x = dds::get_state(st, n);
  const bool lockstep = st.lockstep();
  const bool continuing = k > 0 && last_step_ == k - 1;
  planning_step_ = k;
  update_registry();
  poll_announcements();
  if (k == 0) {
    book_.start();
  } else if (!continuing) {
    std::vector<std::optional<OpinionSample>> recorded(n);
    std::optional<OpinionSample> own;
    for (int j = 0; j < n && j < static_cast<int>(st.slots().size()); ++j) {
      const og_msgs::VehicleSlot& sl = st.slots()[j];
      recorded[j] = sample_of(sl.z(), sl.attention());
      if (j == opt_.vehicle) own = sample_of(sl.own_z(), sl.own_attention());
    }
    if (book_.resume(k, recorded, own)) {
      const std::vector<double>& src = st.slots()[opt_.vehicle].own_z();
      spdlog::info("joining at step {}: resuming from my last published opinion (step {}): "
                   "z = [{}], lambda = {:.3f}", k, st.slots()[opt_.vehicle].own_step(),
                   fmt::join(src.begin(), src.end(), ", "),
                   st.slots()[opt_.vehicle].own_attention());
    }
  } else {
    // z_k of the others: their own samples, else this agent's model of them
    if (lockstep) {
      const auto deadline = Clock::now() + std::chrono::duration<double>(opt_.opinion_timeout_s);
      const bool all = d.wake.wait_until(deadline, [&] {
        poll_announcements();
        poll_opinions();
        for (int j = 0; j < n; ++j) {
          if (j != opt_.vehicle && publishes_[j] == 1 && !book_.has(j, k)) return false;
        }
        return true;
      });
      if (!all) spdlog::warn("step {}: an opinion did not arrive in time; using my model", k);
    } else {
      poll_opinions();
    }
    book_.advance(k, lockstep);
  }

  const auto t0 = Clock::now();
  planner_.prepare(x, book_.state());
  const PlanResult pr = planner_.control(opt_.vehicle, opt_.policy);
  if (pr.fallback) spdlog::warn("step {}: safe fallback control: {}", k, pr.error);
  if (pr.solver_errors > 0) {
    spdlog::warn("step {}: {} NLopt run(s) failed ({}); their best point still counted", k,
                 pr.solver_errors, pr.solver_error);
  }
  for (int j = 0; j < n; ++j) {
    const OpinionUpdate u = planner_.opinion(j);
    book_.predicted(j, u);
    if (j == opt_.vehicle) {
      publish_opinion(j, k + 1, u, false);
    } else if (publishes_[j] == 0) {
      publish_opinion(j, k + 1, u, true);  // nobody else speaks for this vehicle
    }
  }
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  ControlMsg c;
  c.agent_id = opt_.agent_id;
  c.vehicle = opt_.vehicle + 1;
  c.episode = episode_;
  c.step = k;
  c.accel = pr.u(ACC);
  c.steer = pr.u(STEER);
  c.plan_ms = ms;
  c.fallback = pr.fallback;
  og_msgs::VehicleControl msg = dds::to_msg(c);
  d.control_w->write(&msg);
  last_step_ = k;
  if (k % 20 == 0) {
    const Eigen::VectorXd p = softmax(book_.state().z.segment(layout_.offset(opt_.vehicle),
                                                              layout_.num_options(opt_.vehicle)));
    spdlog::info("step {}: a={:.2f} delta={:.3f} P(booth 1)={:.2f} plan {:.1f} ms", k,
                 pr.u(ACC), pr.u(STEER), p(0), ms);
  }
}

int GinodAgent::run(const std::atomic<bool>& stop) {
  Dds& d = *dds_;
  announce();
  spdlog::info("agent '{}' drives vehicle {} with {} (scenario '{}', digest {})", opt_.agent_id,
               opt_.vehicle + 1, to_string(opt_.policy), s_.name, digest_);
  auto gone_since = Clock::time_point::max();
  auto last_note = Clock::now();
  for (;;) {
    if (stop) {
      spdlog::info("stopped by signal");
      return 130;
    }
    bool fresh = false;
    og_msgs::WorldState st;
    d.wake.wait_until(Clock::now() + std::chrono::milliseconds(200), [&] {
      for (auto& m : dds::take_all<og_msgs::WorldState>(d.state_r)) {
        st = m;
        fresh = true;
      }
      return fresh || bool(stop);
    });
    if (stop) continue;  // a signal wins over whatever state came with it (exit 130 above)
    // the world is gone: its state writer unmatched for world_timeout_s
    if (d.state_n.ever_matched() && d.state_n.matched() == 0) {
      if (gone_since == Clock::time_point::max()) gone_since = Clock::now();
      if (Clock::now() - gone_since > std::chrono::duration<double>(opt_.world_timeout_s)) {
        spdlog::error("the world is gone (no state publisher for {} s): stopping, no more "
                      "controls", opt_.world_timeout_s);
        return 3;
      }
    } else {
      gone_since = Clock::time_point::max();
    }
    if (!fresh) {
      if (Clock::now() - last_note > std::chrono::seconds(5)) {
        spdlog::info("waiting for the world (domain {})", d.p.raw()->get_domain_id());
        last_note = Clock::now();
      }
      continue;
    }
    if (world_id_.empty()) {
      world_id_ = dds::str(st.world_id());
      spdlog::info("following world '{}'", world_id_);
    } else if (dds::str(st.world_id()) != world_id_) {
      spdlog::warn("ignoring a state from another world '{}' on this domain",
                   dds::str(st.world_id()));
      continue;
    }
    if (dds::str(st.scenario_digest()) != digest_) {
      spdlog::error("the world runs scenario digest {}, this agent {}: not the same scenario "
                    "file; stopping", dds::str(st.scenario_digest()), digest_);
      return 2;
    }
    if (st.status() == og_msgs::STATUS_FINISHED) {
      if (st.episode_id() == finished_) continue;
      spdlog::info("episode {} finished: {} ({} samples ignored)", st.episode_id(),
                   dds::str(st.status_reason()), rejected_);
      if (!opt_.stay) return 0;
      finished_ = st.episode_id();
      continue;
    }
    if (st.status() == og_msgs::STATUS_ABORTED && episode_ == 0 &&
        dds::str(st.status_reason()).rfind(kRivalReason, 0) == 0) {
      // two worlds on this domain, and ours left before any episode: follow the other
      spdlog::warn("world '{}' left: {}; following the next world on this domain", world_id_,
                   dds::str(st.status_reason()));
      world_id_.clear();
      ready_episode_ = 0;
      continue;
    }
    if (st.status() == og_msgs::STATUS_ABORTED) {
      spdlog::error("episode {} aborted by the world: {}", st.episode_id(),
                    dds::str(st.status_reason()));
      return 4;
    }
    if (st.status() == og_msgs::STATUS_WAITING && st.episode_id() != ready_episode_) {
      // ready: the world starts an episode once every GiNOD agent has
      // answered its waiting state with its initial opinion (step 0)
      ready_episode_ = st.episode_id();
      const unsigned long long keep = episode_;
      episode_ = st.episode_id();
      OpinionUpdate init;
      const OpinionState o0 = initial_opinion_state(s_);
      init.z_next = o0.z.segment(layout_.offset(opt_.vehicle), layout_.num_options(opt_.vehicle));
      init.lambda_next = o0.lambda(opt_.vehicle);
      init.poi = 1.0;
      publish_opinion(opt_.vehicle, 0, init, false);
      episode_ = keep;
      continue;
    }
    if (st.status() != og_msgs::STATUS_RUNNING) continue;
    if (st.episode_id() != episode_) {
      if (episode_ != 0) spdlog::info("new episode {}", st.episode_id());
      episode_ = st.episode_id();
      last_step_ = -1;
      book_.clear();
    }
    const int k = static_cast<int>(st.step());
    if (k <= last_step_) continue;
    try {
      d.state = st;
      plan(k);
    } catch (const std::exception& e) {
      spdlog::error("step {}: {}", k, e.what());
    }
  }
}

}  // namespace og::agent
