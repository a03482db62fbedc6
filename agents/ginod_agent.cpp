#include "agents/ginod_agent.hpp"

#include <chrono>
#include <cmath>
#include <spdlog/spdlog.h>

namespace og::agent {

using Clock = std::chrono::steady_clock;

GinodAgent::GinodAgent(const Scenario& s, const AgentOptions& o, dds::Participant& p)
    : s_(s), opt_(o), p_(p), digest_(scenario_digest(s)), planner_(s),
      layout_(planner_.layout()) {
  const int n = s_.num_vehicles();
  publishes_.assign(n, -1);
  owner_.assign(n, "");
  received_.resize(n);
  if (opt_.agent_id.empty()) opt_.agent_id = dds::process_id("car" + std::to_string(o.vehicle + 1));
  // endpoints first, announcement last: when the world sees us, we can talk
  const std::string mine = dds::vehicle_partition(o.vehicle + 1);
  state_r_ = p_.make_reader(dds::TopicKind::State, dds::kWorldPartition, &state_n_);
  opinion_r_ = p_.make_reader(dds::TopicKind::Opinion, dds::kAnyVehiclePartition, &opinion_n_);
  announce_r_ =
      p_.make_reader(dds::TopicKind::Announce, dds::kAnyVehiclePartition, &announce_n_);
  control_w_ = p_.make_writer(dds::TopicKind::Control, mine);
  opinion_w_ = p_.make_writer(dds::TopicKind::Opinion, mine);
  announce_w_ = p_.make_writer(dds::TopicKind::Announce, mine);
}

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
  announce_w_->write(&a);
}

// Announcements only tell this agent who died (their liveliness): which
// agent drives which vehicle comes from the world's state, the authority.
void GinodAgent::poll_announcements() {
  std::vector<dds::fdds::SampleInfo> infos;
  std::vector<dds::fdds::InstanceHandle_t> gone;
  const auto anns = dds::take_all<og_msgs::AgentAnnouncement>(announce_r_, infos, gone);
  for (std::size_t i = 0; i < anns.size(); ++i) {
    const std::string id = dds::str(anns[i].agent_id());
    handles_[id] = {infos[i].instance_handle, infos[i].publication_handle};
    dead_.erase(id);
  }
  auto mark = [&](const dds::fdds::InstanceHandle_t& h, bool by_writer) {
    for (const auto& [id, hh] : handles_) {
      if ((by_writer ? hh.second : hh.first) == h && !dead_.count(id)) {
        dead_.insert(id);
        spdlog::warn("agent '{}' is gone: modelling its opinion", id);
      }
    }
  };
  for (const auto& h : gone) mark(h, false);
  for (const auto& h : announce_n_.take_lost()) mark(h, true);
  for (int j = 0; j < s_.num_vehicles(); ++j) {
    if (publishes_[j] == 1 && dead_.count(owner_[j])) publishes_[j] = 0;
  }
}

void GinodAgent::update_registry(const og_msgs::WorldState& st) {
  for (int j = 0; j < s_.num_vehicles() && j < static_cast<int>(st.slots().size()); ++j) {
    const og_msgs::VehicleSlot& sl = st.slots()[j];
    owner_[j] = dds::str(sl.agent_id());
    publishes_[j] = sl.agent_present() && sl.publishes_opinion() && !dead_.count(owner_[j]);
  }
}

void GinodAgent::poll_opinions() {
  for (const auto& m : dds::take_all<og_msgs::Opinion>(opinion_r_)) {
    const int v = static_cast<int>(m.vehicle()) - 1;
    if (m.modelled() || v < 0 || v >= s_.num_vehicles() || v == opt_.vehicle) continue;
    if (m.episode_id() != episode_) continue;
    if (!owner_[v].empty() && dds::str(m.agent_id()) != owner_[v]) continue;
    const int mv = layout_.num_options(v);
    if (static_cast<int>(m.z().size()) != mv) {
      spdlog::warn("ignoring opinion of vehicle {} with {} entries (expected {})", v + 1,
                   m.z().size(), mv);
      continue;
    }
    Received r{Eigen::Map<const Eigen::VectorXd>(m.z().data(), mv), m.lambda()};
    if (!r.z.allFinite() || !std::isfinite(r.lambda)) {
      spdlog::warn("ignoring non-finite opinion of vehicle {}", v + 1);
      continue;
    }
    received_[v][static_cast<int>(m.step())] = r;
  }
}

void GinodAgent::publish_opinion(int vehicle, int step, const OpinionUpdate& u, bool modelled) {
  og_msgs::Opinion m;
  m.agent_id(opt_.agent_id);
  m.vehicle(static_cast<uint32_t>(vehicle + 1));
  m.episode_id(episode_);
  m.step(static_cast<uint32_t>(step));
  m.modelled(modelled);
  m.z(std::vector<double>(u.z_next.data(), u.z_next.data() + u.z_next.size()));
  m.lambda(u.lambda_next);
  m.poi(u.poi);
  m.idl_version(og_msgs::CONTRACT_VERSION);
  opinion_w_->write(&m);
}

// Joining a running episode (a restart, or a missed step): the opinions of
// step k as the world recorded them, and for this agent's own vehicle the
// last opinion and attention it published before (served by the world's
// transient-local state), never the neutral opinion.
void GinodAgent::resume(int k, const og_msgs::WorldState& st) {
  const int n = s_.num_vehicles();
  Eigen::VectorXd z = o_.z.size() ? o_.z : initial_opinions(s_);
  Eigen::VectorXd lambda =
      o_.lambda.size() ? o_.lambda : Eigen::VectorXd::Constant(n, s_.ginod.lambda0);
  for (int j = 0; j < n && j < static_cast<int>(st.slots().size()); ++j) {
    const og_msgs::VehicleSlot& sl = st.slots()[j];
    const int mj = layout_.num_options(j), oj = layout_.offset(j);
    const bool own = j == opt_.vehicle && static_cast<int>(sl.own_z().size()) == mj;
    const std::vector<double>& src = own ? sl.own_z() : sl.z();
    if (static_cast<int>(src.size()) != mj) continue;
    const Eigen::VectorXd zj = Eigen::Map<const Eigen::VectorXd>(src.data(), mj);
    const double lj = own ? sl.own_lambda() : sl.lambda();
    if (!zj.allFinite() || !std::isfinite(lj)) continue;
    z.segment(oj, mj) = zj;
    lambda(j) = lj;
    if (own) {
      spdlog::info("joining at step {}: resuming from my last published opinion (step {}): "
                   "z = [{}], lambda = {:.3f}", k, sl.own_step(),
                   fmt::join(src.begin(), src.end(), ", "), lj);
    }
  }
  o_.z = z;
  o_.zbar = z;
  o_.lambda = lambda;
}

void GinodAgent::plan(int k, const og_msgs::WorldState& st) {
  const int n = s_.num_vehicles();
  const JointState x = dds::get_state(st, n);
  const bool lockstep = st.lockstep();
  const bool continuing = k > 0 && last_step_ == k - 1;
  update_registry(st);
  poll_announcements();
  if (k == 0) {
    o_.z = initial_opinions(s_);
    o_.zbar = o_.z;
    o_.lambda = Eigen::VectorXd::Constant(n, s_.ginod.lambda0);
  } else if (!continuing) {
    resume(k, st);
  } else {
    // z_k of the others: their own samples, else this agent's model of them
    if (lockstep) {
      const auto deadline = Clock::now() + std::chrono::duration<double>(opt_.opinion_timeout_s);
      const bool all = wake_.wait_until(deadline, [&] {
        poll_announcements();
        poll_opinions();
        for (int j = 0; j < n; ++j) {
          if (j != opt_.vehicle && publishes_[j] == 1 && !received_[j].count(k)) return false;
        }
        return true;
      });
      if (!all) spdlog::warn("step {}: an opinion did not arrive in time; using my model", k);
    } else {
      poll_opinions();
    }
    Eigen::VectorXd z = z_pred_, lambda = lambda_pred_;
    for (int j = 0; j < n; ++j) {
      if (j == opt_.vehicle || received_[j].empty()) continue;
      auto it = received_[j].find(k);
      if (it == received_[j].end()) {
        if (lockstep) continue;
        it = received_[j].upper_bound(k);  // real time: newest not newer than k
        if (it == received_[j].begin()) continue;
        --it;
      }
      z.segment(layout_.offset(j), layout_.num_options(j)) = it->second.z;
      lambda(j) = it->second.lambda;
    }
    o_.zbar = o_.z;
    o_.z = z;
    o_.lambda = lambda;
  }
  for (auto& r : received_) r.erase(r.begin(), r.lower_bound(k));
  z_pred_ = o_.z;
  lambda_pred_ = o_.lambda;

  const auto t0 = Clock::now();
  planner_.prepare(x, o_);
  const PlanResult pr = planner_.control(opt_.vehicle, opt_.policy);
  if (pr.fallback) spdlog::warn("step {}: safe fallback control: {}", k, pr.error);
  for (int j = 0; j < n; ++j) {
    const OpinionUpdate u = planner_.opinion(j);
    z_pred_.segment(layout_.offset(j), layout_.num_options(j)) = u.z_next;
    lambda_pred_(j) = u.lambda_next;
    if (j == opt_.vehicle) {
      publish_opinion(j, k + 1, u, false);
    } else if (publishes_[j] == 0) {
      publish_opinion(j, k + 1, u, true);  // nobody else speaks for this vehicle
    }
  }
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  og_msgs::VehicleControl c;
  c.agent_id(opt_.agent_id);
  c.vehicle(static_cast<uint32_t>(opt_.vehicle + 1));
  c.episode_id(episode_);
  c.step(static_cast<uint32_t>(k));
  c.accel(pr.u(ACC));
  c.steer(pr.u(STEER));
  c.plan_ms(ms);
  c.fallback(pr.fallback);
  c.idl_version(og_msgs::CONTRACT_VERSION);
  control_w_->write(&c);
  last_step_ = k;
  if (k % 20 == 0) {
    const Eigen::VectorXd p = softmax(o_.z.segment(layout_.offset(opt_.vehicle),
                                                   layout_.num_options(opt_.vehicle)));
    spdlog::info("step {}: a={:.2f} delta={:.3f} P(booth 1)={:.2f} plan {:.1f} ms", k,
                 pr.u(ACC), pr.u(STEER), p(0), ms);
  }
}

int GinodAgent::run(const std::atomic<bool>& stop) {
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
    wake_.wait_until(Clock::now() + std::chrono::milliseconds(200), [&] {
      for (auto& m : dds::take_all<og_msgs::WorldState>(state_r_)) {
        st = m;
        fresh = true;
      }
      return fresh || bool(stop);
    });
    // the world is gone: its state writer unmatched for world_timeout_s
    if (state_n_.ever_matched() && state_n_.matched() == 0) {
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
        spdlog::info("waiting for the world (domain {})", p_.raw()->get_domain_id());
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
      spdlog::info("episode {} finished: {}", st.episode_id(), dds::str(st.status_reason()));
      if (!opt_.stay) return 0;
      finished_ = st.episode_id();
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
      const Eigen::VectorXd z0 = initial_opinions(s_);
      init.z_next = z0.segment(layout_.offset(opt_.vehicle), layout_.num_options(opt_.vehicle));
      init.lambda_next = s_.ginod.lambda0;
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
      z_pred_.resize(0);
      for (auto& r : received_) r.clear();
    }
    const int k = static_cast<int>(st.step());
    if (k <= last_step_) continue;
    try {
      plan(k, st);
    } catch (const std::exception& e) {
      spdlog::error("step {}: {}", k, e.what());
    }
  }
}

}  // namespace og::agent
