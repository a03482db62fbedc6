#include "world/world_node.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <spdlog/spdlog.h>
#include <thread>
#include <utility>

#include "planning/agent_planner.hpp"
#include "sim/simulator.hpp"

namespace og::world {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

WorldNode::WorldNode(const Scenario& s, const WorldOptions& o, dds::Participant& p)
    : s_(s), opt_(o), p_(p), digest_(scenario_digest(s)), safety_(s),
      layout_(OptionLayout::from(s)) {
  const int n = s_.num_vehicles();
  owner_.assign(n, "");
  controls_.resize(n);
  plan_ms_.resize(n);
  own_.resize(n);
  pending_.resize(n);
  opinions_.resize(n);
  x_.resize(kNx * n);
  for (int i = 0; i < n; ++i) x_.segment<kNx>(kNx * i) = s_.vehicles[i].x0;
  if (opt_.world_id.empty()) opt_.world_id = dds::process_id("world");
  state_w_ = p_.make_writer(dds::TopicKind::State, dds::kWorldPartition, &state_n_);
  for (int v = 0; v < n; ++v) {
    const std::string part = dds::vehicle_partition(v + 1);
    announce_n_.push_back(std::make_unique<dds::Notifier>(wake_));
    control_n_.push_back(std::make_unique<dds::Notifier>(wake_));
    opinion_n_.push_back(std::make_unique<dds::Notifier>(wake_));
    announce_r_.push_back(p_.make_reader(dds::TopicKind::Announce, part, announce_n_.back().get()));
    control_r_.push_back(p_.make_reader(dds::TopicKind::Control, part, control_n_.back().get()));
    opinion_r_.push_back(p_.make_reader(dds::TopicKind::Opinion, part, opinion_n_.back().get()));
  }
}

void WorldNode::reject(const std::string& why) {
  ++counters_.rejected_samples;
  spdlog::warn("rejected: {}", why);
}

int WorldNode::matched(const std::vector<std::unique_ptr<dds::Notifier>>& n) {
  int sum = 0;
  for (const auto& x : n) sum += x->matched();
  return sum;
}

void WorldNode::poll() {
  // every vehicle's announcements first: a new agent is registered before
  // its first control or opinion is looked at
  for (int v = 0; v < s_.num_vehicles(); ++v) {
    std::vector<dds::fdds::SampleInfo> infos;
    std::vector<dds::fdds::InstanceHandle_t> gone;
    const auto anns = dds::take_all<og_msgs::AgentAnnouncement>(announce_r_[v], infos, gone);
    for (std::size_t i = 0; i < anns.size(); ++i) on_announcement(anns[i], v, infos[i]);
    for (const auto& h : gone) on_agent_gone(v, h, false);
    for (const auto& h : announce_n_[v]->take_lost()) on_agent_gone(v, h, true);
  }
  // opinions that came before their agent's announcement (while joining)
  for (auto& [o, v] : std::exchange(early_, {})) on_opinion(o, v);
  for (int v = 0; v < s_.num_vehicles(); ++v) {
    for (const auto& c : dds::take_all<og_msgs::VehicleControl>(control_r_[v])) on_control(c, v);
    for (const auto& o : dds::take_all<og_msgs::Opinion>(opinion_r_[v])) on_opinion(o, v);
  }
}

// An agent is gone when its announcement writer lost liveliness (by_writer)
// or its announcement instance lost its writers. Its vehicle is free: a
// waiting claim takes it over, else the vehicle gets the safe control until
// an agent joins.
void WorldNode::on_agent_gone(int v, const dds::fdds::InstanceHandle_t& handle, bool by_writer) {
  auto& pend = pending_[v];
  pend.erase(std::remove_if(pend.begin(), pend.end(),
                            [&](const Agent& a) {
                              return by_writer ? a.writer == handle : a.handle == handle;
                            }),
             pend.end());
  for (auto& [id, a] : agents_) {
    if (a.vehicle != v || !a.alive) continue;
    if (!(by_writer ? a.writer == handle : a.handle == handle)) continue;
    a.alive = false;
    if (owner_[v] != id) continue;
    owner_[v].clear();
    spdlog::warn("vehicle {}: agent '{}' is gone (liveliness lost) at step {}", v + 1, id, step_);
    if (!pend.empty()) {
      const Agent next = pend.front();
      pend.erase(pend.begin());
      agents_[next.id] = next;
      owner_[v] = next.id;
      spdlog::info("vehicle {}: agent '{}' joined at step {} (it was waiting for the vehicle)",
                   v + 1, next.id, step_);
    } else {
      spdlog::warn("vehicle {}: safe fallback control until an agent joins", v + 1);
    }
  }
}

bool WorldNode::any_ginod_present() const {
  for (const auto& [id, a] : agents_) {
    if (a.ginod && a.alive && owner_[a.vehicle] == id) return true;
  }
  return false;
}

void WorldNode::on_announcement(const og_msgs::AgentAnnouncement& a, int from,
                                const dds::fdds::SampleInfo& info) {
  const std::string id = dds::str(a.agent_id());
  const int n = s_.num_vehicles();
  if (a.idl_version() != og_msgs::CONTRACT_VERSION) {
    return reject("agent '" + id + "' speaks IDL version " + std::to_string(a.idl_version()) +
                  ", the world " + std::to_string(og_msgs::CONTRACT_VERSION));
  }
  if (a.vehicle() < 1 || static_cast<int>(a.vehicle()) > n) {
    return reject("agent '" + id + "' claims vehicle " + std::to_string(a.vehicle()) +
                  ", the scenario has vehicles 1.." + std::to_string(n));
  }
  if (dds::str(a.scenario_digest()) != digest_) {
    return reject("agent '" + id + "' runs scenario digest " + dds::str(a.scenario_digest()) +
                  ", the world's is " + digest_ + " (" + s_.name + "): not the same scenario");
  }
  const int v = static_cast<int>(a.vehicle()) - 1;
  if (v != from) {
    return reject("agent '" + id + "' claims vehicle " + std::to_string(v + 1) +
                  " from vehicle " + std::to_string(from + 1) + "'s partition");
  }
  Agent ag{id, v, a.kind() == og_msgs::AGENT_GINOD, a.publishes_opinion(), true,
           info.instance_handle, info.publication_handle};
  if (!owner_[v].empty() && owner_[v] != id) {
    // kept: if the current agent turns out to be gone, this one takes over
    if (std::none_of(pending_[v].begin(), pending_[v].end(),
                     [&](const Agent& p) { return p.id == id; })) {
      pending_[v].push_back(ag);
    }
    return reject("agent '" + id + "' claims vehicle " + std::to_string(v + 1) +
                  ", which agent '" + owner_[v] + "' already drives");
  }
  if (agents_.count(id) && agents_[id].vehicle != v) {
    return reject("agent '" + id + "' changed its vehicle; ignored");
  }
  if (!agents_.count(id) || !agents_[id].alive) {
    spdlog::info("vehicle {}: agent '{}' joined ({}, {}){}", v + 1, id, dds::to_string(a.kind()),
                 a.publishes_opinion() ? "publishes its opinion" : "opinion modelled by others",
                 step_ > 0 ? fmt::format(" at step {}", step_) : "");
  }
  agents_[id] = ag;
  owner_[v] = id;
}

void WorldNode::on_control(const og_msgs::VehicleControl& c, int from) {
  const std::string id = dds::str(c.agent_id());
  const auto it = agents_.find(id);
  if (it == agents_.end()) return reject("control from unknown agent id '" + id + "'");
  const Agent& ag = it->second;
  if (ag.vehicle != from) {
    return reject("control signed '" + id + "' (vehicle " + std::to_string(ag.vehicle + 1) +
                  ") arrived from vehicle " + std::to_string(from + 1) + "'s partition");
  }
  if (owner_[ag.vehicle] != id) {
    return reject("control from agent '" + id + "', which does not drive vehicle " +
                  std::to_string(ag.vehicle + 1) + " (any more)");
  }
  if (static_cast<int>(c.vehicle()) != ag.vehicle + 1) {
    return reject("agent '" + id + "' sent a control for vehicle " +
                  std::to_string(c.vehicle()) + " but drives vehicle " +
                  std::to_string(ag.vehicle + 1));
  }
  VehControl u(c.accel(), c.steer());
  if (!u.allFinite()) {
    return reject("control from agent '" + id + "' is not finite (a=" +
                  std::to_string(c.accel()) + ", delta=" + std::to_string(c.steer()) + ")");
  }
  // Outside the control box: by rounding (up to 1e-6) it is clamped and
  // counted; by more it is rejected, so the step keeps the agent's own
  // control or falls back, and a bad sample never drives a vehicle.
  const VehControl clipped = s_.vehicle.clip(u);
  if ((clipped - u).cwiseAbs().maxCoeff() > 1e-6) {
    return reject("control from agent '" + id + "' outside the control box (a=" +
                  std::to_string(u(0)) + " in [" + std::to_string(s_.vehicle.a_min) + ", " +
                  std::to_string(s_.vehicle.a_max) + "], delta=" + std::to_string(u(1)) +
                  " in [" + std::to_string(s_.vehicle.delta_min) + ", " +
                  std::to_string(s_.vehicle.delta_max) + "])");
  }
  if (c.episode_id() != episode_) {
    return reject("control from agent '" + id + "' for another episode (" +
                  std::to_string(c.episode_id()) + ")");
  }
  const int k = static_cast<int>(c.step());
  if (k < step_) {
    if (!opt_.lockstep) {
      ++counters_.late_controls;
      return;
    }
    return reject("control from agent '" + id + "' for step " + std::to_string(k) +
                  ", which already passed (now " + std::to_string(step_) + ")");
  }
  if (k > step_) {
    return reject("control from agent '" + id + "' for future step " + std::to_string(k));
  }
  if (clipped != u) ++counters_.clamped_controls;
  controls_[ag.vehicle][k] = clipped;
  plan_ms_[ag.vehicle][k] = std::isfinite(c.plan_ms()) ? c.plan_ms() : 0.0;
}

void WorldNode::on_opinion(const og_msgs::Opinion& o, int from) {
  const std::string id = dds::str(o.agent_id());
  const auto it = agents_.find(id);
  if (it == agents_.end() && joining_ && o.step() == 0) {
    early_.emplace_back(o, from);  // its announcement is on the way
    return;
  }
  if (it == agents_.end()) return reject("opinion from unknown agent id '" + id + "'");
  if (it->second.vehicle != from) {
    return reject("opinion signed '" + id + "' arrived from vehicle " + std::to_string(from + 1) +
                  "'s partition");
  }
  if (o.episode_id() != episode_) {
    return reject("opinion from agent '" + id + "' for another episode");
  }
  const int v = static_cast<int>(o.vehicle()) - 1;
  if (v < 0 || v >= s_.num_vehicles()) {
    return reject("opinion from agent '" + id + "' about unknown vehicle " +
                  std::to_string(o.vehicle()));
  }
  if (!o.modelled() && v != it->second.vehicle) {
    return reject("agent '" + id + "' published an own opinion for vehicle " +
                  std::to_string(v + 1) + " it does not drive");
  }
  const int m = layout_.num_options(v);
  if (static_cast<int>(o.z().size()) != m) {
    return reject("opinion from agent '" + id + "' has " + std::to_string(o.z().size()) +
                  " entries, vehicle " + std::to_string(v + 1) + " has " + std::to_string(m) +
                  " options");
  }
  OpinionSample smp;
  smp.z = Eigen::Map<const Eigen::VectorXd>(o.z().data(), m);
  smp.lambda = o.lambda();
  smp.poi = o.poi();
  smp.modelled = o.modelled();
  if (!smp.z.allFinite() || !std::isfinite(smp.lambda) || !std::isfinite(smp.poi)) {
    return reject("opinion from agent '" + id + "' holds a non-finite number");
  }
  if (!smp.modelled && static_cast<int>(o.step()) > own_[v].step) {
    own_[v] = OwnOpinion{smp.z, smp.lambda, static_cast<int>(o.step())};
  }
  auto& slot = opinions_[v];
  const auto have = slot.find(static_cast<int>(o.step()));
  // the vehicle's own agent wins over a model of it
  if (have != slot.end() && !have->second.modelled && smp.modelled) return;
  slot[static_cast<int>(o.step())] = smp;
}

bool WorldNode::all_joined() const {
  for (const auto& o : owner_) {
    if (o.empty()) return false;
  }
  return true;
}

std::vector<int> WorldNode::missing_vehicles() const {
  std::vector<int> v;
  for (int i = 0; i < static_cast<int>(owner_.size()); ++i) {
    if (owner_[i].empty()) v.push_back(i + 1);
  }
  return v;
}

// Lockstep: every vehicle's control for k and, for every vehicle with an
// opinion source, its opinion for k + 1.
// A vehicle without an agent (gone) is not waited for: it gets the safe
// control, and its opinion is what the GiNOD agents model of it.
bool WorldNode::step_complete(int k) const {
  const bool any_ginod = any_ginod_present();
  for (int v = 0; v < s_.num_vehicles(); ++v) {
    const bool present = !owner_[v].empty();
    if (present && !controls_[v].count(k)) return false;
    const bool own = present && agents_.at(owner_[v]).publishes_opinion;
    if ((own || any_ginod) && !opinions_[v].count(k + 1)) return false;
  }
  return true;
}

const WorldNode::OpinionSample* WorldNode::opinion_for(int vehicle, int step) const {
  const auto& slot = opinions_[vehicle];
  auto it = slot.find(step);
  if (it != slot.end()) return &it->second;
  if (opt_.lockstep || slot.empty()) return nullptr;
  // real time: the newest sample not newer than the step
  it = slot.upper_bound(step);
  if (it == slot.begin()) return nullptr;
  return &std::prev(it)->second;
}

void WorldNode::publish(og_msgs::EpisodeStatus status, const std::string& reason) {
  og_msgs::WorldState m;
  m.world_id(opt_.world_id);
  m.episode_id(episode_);
  m.step(static_cast<uint32_t>(step_));
  m.sim_time(step_ * s_.dt);
  m.dt(s_.dt);
  m.scenario_digest(digest_);
  dds::put_state(m, x_);
  m.slots().resize(s_.num_vehicles());
  for (int v = 0; v < s_.num_vehicles(); ++v) {
    og_msgs::VehicleSlot& sl = m.slots()[v];
    sl.agent_id(owner_[v]);
    sl.agent_present(!owner_[v].empty());
    sl.publishes_opinion(!owner_[v].empty() && agents_.at(owner_[v]).publishes_opinion);
    if (z_now_.size() == owner_.size() && z_now_[v].allFinite()) {
      sl.z(std::vector<double>(z_now_[v].data(), z_now_[v].data() + z_now_[v].size()));
      sl.lambda(lambda_now_[v]);
    }
    if (own_[v].step >= 0) {
      sl.own_z(std::vector<double>(own_[v].z.data(), own_[v].z.data() + own_[v].z.size()));
      sl.own_lambda(own_[v].lambda);
      sl.own_step(static_cast<uint32_t>(own_[v].step));
    }
  }
  m.status(status);
  m.status_reason(reason);
  m.lockstep(opt_.lockstep);
  m.idl_version(og_msgs::CONTRACT_VERSION);
  state_w_->write(&m);
}

void WorldNode::reset(const std::string& out_dir) {
  const int n = s_.num_vehicles();
  episode_ = dds::new_episode_id();
  out_dir_ = out_dir;
  step_ = 0;
  for (int i = 0; i < n; ++i) x_.segment<kNx>(kNx * i) = s_.vehicles[i].x0;
  for (auto& c : controls_) c.clear();
  for (auto& p : plan_ms_) p.clear();
  for (auto& o : opinions_) o.clear();
  for (auto& o : own_) o = OwnOpinion{};
  const Eigen::VectorXd z0 = initial_opinions(s_);
  z_now_.assign(n, Eigen::VectorXd());
  lambda_now_.assign(n, s_.ginod.lambda0);
  for (int v = 0; v < n; ++v) z_now_[v] = z0.segment(layout_.offset(v), layout_.num_options(v));
  step_wall_ms_.clear();
  step_plan_ms_.clear();
  counters_ = Counters{};
  record_ = EpisodeRecord{};
  writer_.reset();
}

int WorldNode::run(const std::atomic<bool>& stop, const std::string& out_dir) {
  reset(out_dir);
  const int n = s_.num_vehicles();
  spdlog::info("world '{}': scenario '{}' (digest {}), {} vehicles, {} steps of {} s, {} clock{}",
               opt_.world_id, s_.name, digest_, n, s_.steps, s_.dt,
               opt_.lockstep ? "lockstep" : "real-time",
               opt_.lockstep ? "" : fmt::format(" x{}", opt_.time_scale));
  spdlog::info("episode {}: waiting up to {} s for agents", episode_, opt_.join_timeout_s);
  publish(og_msgs::STATUS_WAITING);
  const auto join_deadline = Clock::now() + std::chrono::duration<double>(opt_.join_timeout_s);
  // joined, and every agent's endpoints matched ours, so that no state,
  // control or opinion of the first step is lost or late
  joining_ = true;
  const bool joined = wake_.wait_until(join_deadline, [&] {
    poll();
    if (stop) return true;
    if (!all_joined()) return false;
    // every agent that publishes opinions answered this episode's waiting
    // state (its initial opinion for step 0): it hears us, and we hear it
    int ginod = 0;
    for (int v = 0; v < n; ++v) {
      if (!agents_.at(owner_[v]).publishes_opinion) continue;
      ++ginod;
      if (!opinions_[v].count(0)) return false;
    }
    const int na = n;  // one agent per vehicle
    return matched(control_n_) >= na && state_n_.matched() >= na && matched(opinion_n_) >= ginod;
  });
  joining_ = false;
  early_.clear();
  if (stop) return finish(false, "stopped while waiting for agents");
  if (!joined) {
    std::string miss;
    for (int v : missing_vehicles()) miss += (miss.empty() ? "" : ", ") + std::to_string(v);
    spdlog::error("join timeout after {} s: no agent for vehicle(s) {}", opt_.join_timeout_s,
                  miss.empty() ? "(all joined, endpoints not matched)" : miss);
    publish(og_msgs::STATUS_ABORTED, "join timeout");
    return 3;
  }

  std::error_code ec;
  fs::create_directories(out_dir_, ec);
  if (ec) {
    spdlog::error("cannot create the record directory '{}': {}", out_dir_, ec.message());
    publish(og_msgs::STATUS_ABORTED, "cannot write the record");
    return 1;
  }
  writer_.emplace((fs::path(out_dir_) / "trajectory.csv").string(), s_);
  write_summary(false);  // a record exists, and says it is partial, from the start
  const double period = s_.dt / opt_.time_scale;
  auto tick = Clock::now();
  for (step_ = 0; step_ < s_.steps; ++step_) {
    if (stop) return finish(false, "stopped by signal");
    const int k = step_;
    const auto t0 = Clock::now();
    // z_k and lambda_k of every vehicle, as its agent (or a model of it) said
    for (int v = 0; k > 0 && v < n; ++v) {
      if (const OpinionSample* o = opinion_for(v, k)) {
        z_now_[v] = o->z;
        lambda_now_[v] = o->lambda;
      } else {
        z_now_[v].setConstant(std::nan(""));
        lambda_now_[v] = std::nan("");
      }
    }
    publish(og_msgs::STATUS_RUNNING);
    if (opt_.lockstep) {
      const auto deadline = t0 + std::chrono::duration<double>(opt_.step_timeout_s);
      wake_.wait_until(deadline, [&] {
        poll();
        return stop || step_complete(k);
      });
    } else {
      tick += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period));
      wake_.wait_until(tick, [&] {
        poll();
        return bool(stop);
      });
    }
    StepRecord row;
    row.step = k;
    row.t = k * s_.dt;
    JointControl u(kNu * n);
    double slowest = 0.0;
    for (int v = 0; v < n; ++v) {
      const VehState xv = x_.segment<kNx>(kNx * v);
      if (auto pm = plan_ms_[v].find(k); pm != plan_ms_[v].end()) {
        slowest = std::max(slowest, pm->second);
      }
      plan_ms_[v].erase(plan_ms_[v].begin(), plan_ms_[v].upper_bound(k));
      auto& slot = controls_[v];
      auto it = slot.find(k);
      // The step's control; in real time a control one step late is reused
      // once (a deadline miss); anything older, or an agent that is gone,
      // gets the documented safe control (a fallback).
      VehControl uv;
      const bool present = !owner_[v].empty();
      if (it != slot.end()) {
        uv = it->second;
      } else if (!opt_.lockstep && present && !slot.empty() && slot.rbegin()->first == k - 1) {
        ++counters_.deadline_misses;
        uv = slot.rbegin()->second;
        spdlog::warn("step {}: no control from vehicle {} in time: deadline miss, reusing step "
                     "{}'s", k, v + 1, k - 1);
      } else {
        if (!opt_.lockstep && present) ++counters_.deadline_misses;
        ++counters_.fallbacks;
        uv = safety_.safe_control(xv);
        spdlog::warn("step {}: no control from vehicle {}{}: safe fallback control", k, v + 1,
                     present ? "" : " (no agent)");
      }
      u.segment<kNu>(kNu * v) = uv;
      row.x.push_back(xv);
      row.u.push_back(uv);
      double poi = std::nan("");
      if (const OpinionSample* o = opinion_for(v, k + 1)) poi = o->poi;
      row.z.push_back(z_now_[v]);
      row.lambda.push_back(lambda_now_[v]);
      row.poi.push_back(poi);
      // keep only what later steps can still ask for
      slot.erase(slot.begin(), slot.lower_bound(k));
      opinions_[v].erase(opinions_[v].begin(), opinions_[v].lower_bound(k));
    }
    // the record's step time is the agents' planning compute (the slowest);
    // the wall time of a lockstep step adds the communication
    row.plan_ms = slowest;
    step_plan_ms_.push_back(slowest);
    step_wall_ms_.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    writer_->write(row);
    record_.steps.push_back(row);
    if (k % 10 == 9) write_summary(false);
    if (k % 10 == 0 || k + 1 == s_.steps) spdlog::info("{}", progress_line(s_, row));
    x_ = joint_step(s_.vehicle, x_, u, s_.dt);
  }
  return finish(true, "");
}

EpisodeSummary WorldNode::write_summary(bool completed) {
  const int n = s_.num_vehicles();
  record_.final_state.clear();
  for (int i = 0; i < n; ++i) record_.final_state.push_back(x_.segment<kNx>(kNx * i));
  record_.partial = !completed;
  EpisodeSummary sum = summarize(s_, record_);
  sum.extra_counters = {{"fallbacks", counters_.fallbacks},
                        {"deadline_misses", counters_.deadline_misses},
                        {"rejected_samples", counters_.rejected_samples},
                        {"clamped_controls", counters_.clamped_controls},
                        {"late_controls", counters_.late_controls}};
  if (opt_.lockstep && !step_wall_ms_.empty()) {
    // per-step communication overhead: wall time minus the slowest agent's compute
    std::vector<double> over(step_wall_ms_.size()), wall = step_wall_ms_;
    for (std::size_t i = 0; i < over.size(); ++i) over[i] = step_wall_ms_[i] - step_plan_ms_[i];
    auto median = [](std::vector<double> v) {
      std::sort(v.begin(), v.end());
      return v[v.size() / 2];
    };
    sum.extra_counters.emplace_back("step_wall_ms_median", median(wall));
    sum.extra_counters.emplace_back("step_overhead_ms_median", median(over));
  }
  // atomic (temporary file + rename): a reader never sees half a summary
  write_summary_json((fs::path(out_dir_) / "summary.json").string(), sum);
  return sum;
}

int WorldNode::finish(bool completed, const std::string& reason) {
  const int n = s_.num_vehicles();
  publish(completed ? og_msgs::STATUS_FINISHED : og_msgs::STATUS_ABORTED,
          completed ? "episode complete" : reason);
  if (writer_) {
    const EpisodeSummary sum = write_summary(completed);
    const fs::path dir(out_dir_);
    std::string err;
    if (!plot_episode((dir / "episode.png").string(), s_, record_, &err)) {
      spdlog::warn("episode.png not drawn: {}", err);
    }
    for (int i = 0; i < n; ++i) {
      const auto& v = sum.vehicles[i];
      spdlog::info("car {}: booth {}, final x {:.1f}", i + 1,
                   v.booth ? std::to_string(*v.booth) : "none", v.final_state(0));
    }
    spdlog::info("min distance {:.2f} m, collision {}, fallbacks {}, deadline misses {}, "
                 "rejected samples {}",
                 sum.min_distance, sum.collision, counters_.fallbacks, counters_.deadline_misses,
                 counters_.rejected_samples);
    spdlog::info("record: {}, {}, {}", (dir / "trajectory.csv").string(),
                 (dir / "summary.json").string(), (dir / "episode.png").string());
  }
  // give the agents a moment to read the final state before we leave
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  if (!completed) spdlog::error("episode aborted: {}", reason);
  return completed ? 0 : 4;
}

}  // namespace og::world
