#include "world/referee.hpp"

#include "util/text.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <spdlog/spdlog.h>
#include <utility>

namespace og::world {

Referee::Referee(const Scenario& s, bool lockstep, unsigned contract_version)
    : s_(s), lockstep_(lockstep), contract_version_(contract_version), digest_(scenario_digest(s)),
      layout_(option_layout(s)) {
  const int n = s_.num_vehicles();
  owner_.assign(n, "");
  controls_.resize(n);
  plan_ms_.resize(n);
  own_.resize(n);
  pending_.resize(n);
  opinions_.resize(n);
  forfeited_.resize(n);
  invalid_.resize(n);
}

void Referee::begin_episode(unsigned long long episode) {
  episode_ = episode;
  step_ = 0;
  for (auto& c : controls_) c.clear();
  for (auto& p : plan_ms_) p.clear();
  for (auto& o : opinions_) o.clear();
  for (auto& f : forfeited_) f.clear();
  for (auto& b : invalid_) b = InvalidOpinions{};
  for (auto& o : own_) o = OwnOpinion{};
  counters_ = Counters{};
}

void Referee::set_joining(bool joining) {
  joining_ = joining;
  if (!joining) early_.clear();
}

void Referee::reject(const std::string& why) {
  ++counters_.rejected_samples;
  // rate-limited: a flood of bad samples must not flood the log (it sits
  // beside the record)
  int left_out = 0;
  const bool log = log_limit_.allow(&left_out);
  if (left_out > 0) {
    spdlog::warn("{} more rejected samples in the last second were counted, not logged", left_out);
  }
  if (log) {
    spdlog::warn("rejected: {}", why);
  } else {
    ++counters_.rejection_logs_suppressed;
  }
}

void Referee::on_agent_gone(int v, const EndpointKey& key, bool by_writer) {
  auto& pend = pending_[v];
  pend.erase(std::remove_if(
                 pend.begin(), pend.end(),
                 [&](const Agent& a) { return by_writer ? a.writer == key : a.instance == key; }),
             pend.end());
  for (auto& [id, a] : agents_) {
    if (a.vehicle != v || !a.alive) continue;
    if (!(by_writer ? a.writer == key : a.instance == key)) continue;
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

bool Referee::queue(int v, const Agent& a) {
  auto& pend = pending_[v];
  if (pend.size() >= static_cast<std::size_t>(kAgentsPerVehicle) ||
      std::any_of(pend.begin(), pend.end(), [&](const Agent& p) { return p.id == a.id; })) {
    return false;
  }
  pend.push_back(a);
  return true;
}

void Referee::on_agent_back(int v, const EndpointKey& writer) {
  for (auto& [id, a] : agents_) {
    if (a.vehicle != v || a.alive || a.writer != writer) continue;
    a.alive = true;
    if (owner_[v].empty()) {
      owner_[v] = id;
      spdlog::info("vehicle {}: agent '{}' joined at step {} (its liveliness returned)", v + 1, id,
                   step_);
    } else if (owner_[v] != id && queue(v, a)) {
      spdlog::info(
          "vehicle {}: agent '{}' is back (liveliness returned); agent '{}' drives now, "
          "so it waits for the vehicle",
          v + 1, id, owner_[v]);
    }
  }
}

bool Referee::any_ginod_present() const {
  for (const auto& [id, a] : agents_) {
    if (a.ginod && a.alive && owner_[a.vehicle] == id) return true;
  }
  return false;
}

void Referee::on_announcement(const AnnouncementMsg& a, int from, const EndpointKey& instance,
                              const EndpointKey& writer) {
  const std::string& id = a.agent_id;
  const int n = s_.num_vehicles();
  if (a.idl_version != contract_version_) {
    return reject("agent " + shown(id) + " speaks IDL version " + std::to_string(a.idl_version) +
                  ", the world " + std::to_string(contract_version_));
  }
  // its own fields (episode/messages.hpp), before anything of it is used
  if (const std::string why = announcement_problem(a); !why.empty()) {
    return reject("announcement " + shown(id) + " in vehicle " + std::to_string(from + 1) +
                  "'s partition: " + why);
  }
  if (a.vehicle < 1 || a.vehicle > n) {
    return reject("agent '" + id + "' claims vehicle " + std::to_string(a.vehicle) +
                  ", the scenario has vehicles 1.." + std::to_string(n));
  }
  if (a.scenario_digest != digest_) {
    return reject("agent '" + id + "' runs scenario digest " + a.scenario_digest +
                  ", the world's is " + digest_ + " (" + s_.name + "): not the same scenario");
  }
  const int v = a.vehicle - 1;
  if (v != from) {
    return reject("agent '" + id + "' claims vehicle " + std::to_string(v + 1) + " from vehicle " +
                  std::to_string(from + 1) + "'s partition");
  }
  // only a GiNOD agent solves subgames for the others
  Agent ag{id,   v,        a.ginod(), a.publishes_opinion, a.ginod() && a.solves_subgames,
           true, instance, writer};
  if (const auto it = agents_.find(id);
      it != agents_.end() && it->second.alive && !same_participant(it->second.writer, writer)) {
    // the id is taken by a live participant: a second one claiming it is
    // refused (it cannot take the liveliness of the first over)
    return reject("agent id '" + id +
                  "' announced by a second participant while its first is "
                  "alive; the first keeps it");
  }
  if (!owner_[v].empty() && owner_[v] != id) {
    // kept: if the current agent turns out to be gone, this one takes over
    queue(v, ag);
    return reject("agent '" + id + "' claims vehicle " + std::to_string(v + 1) + ", which agent '" +
                  owner_[v] + "' already drives");
  }
  if (agents_.count(id) && agents_[id].vehicle != v) {
    return reject("agent '" + id + "' changed its vehicle; ignored");
  }
  if (!agents_.count(id) || !agents_[id].alive) {
    spdlog::info("vehicle {}: agent '{}' joined ({}, {}){}", v + 1, id,
                 a.ginod() ? "ginod" : "external",
                 a.publishes_opinion ? "publishes its opinion" : "opinion modelled by others",
                 step_ > 0 ? fmt::format(" at step {}", step_) : "");
  }
  agents_[id] = ag;
  owner_[v] = id;
  // opinions that came before this announcement (while joining)
  for (const Early& e : std::exchange(early_, {})) on_opinion(e.msg, e.from, e.writer);
}

void Referee::on_control(const ControlMsg& c, int from, const EndpointKey& writer) {
  const std::string& id = c.agent_id;
  const auto it = agents_.find(id);
  if (it == agents_.end()) return reject("control from unknown agent id " + shown(id));
  const Agent& ag = it->second;
  if (!same_participant(writer, ag.writer)) {
    return reject("control signed '" + id + "' from a participant that did not announce it");
  }
  if (ag.vehicle != from) {
    return reject("control signed '" + id + "' (vehicle " + std::to_string(ag.vehicle + 1) +
                  ") arrived from vehicle " + std::to_string(from + 1) + "'s partition");
  }
  if (owner_[ag.vehicle] != id) {
    return reject("control from agent '" + id + "', which does not drive vehicle " +
                  std::to_string(ag.vehicle + 1) + " (any more)");
  }
  if (c.vehicle != ag.vehicle + 1) {
    return reject("agent '" + id + "' sent a control for vehicle " + std::to_string(c.vehicle) +
                  " but drives vehicle " + std::to_string(ag.vehicle + 1));
  }
  // its own fields (episode/messages.hpp: finite, a known safety_action)
  if (const std::string why = control_problem(c); !why.empty()) {
    return reject("control from agent '" + id + "': " + why);
  }
  const VehControl u(c.accel, c.steer);
  // Outside the control box: by rounding (up to 1e-6) it is clamped and
  // counted; by more it is rejected, so the step keeps the agent's own
  // control or falls back, and a bad sample never drives a vehicle.
  const VehicleParams& box = s_.vehicles[ag.vehicle].dynamics;
  const VehControl clipped = box.clip(u);
  if ((clipped - u).cwiseAbs().maxCoeff() > 1e-6) {
    return reject("control from agent '" + id + "' outside the control box (a=" +
                  std::to_string(u(0)) + " in [" + std::to_string(box.a_min) + ", " +
                  std::to_string(box.a_max) + "], delta=" + std::to_string(u(1)) + " in [" +
                  std::to_string(box.delta_min) + ", " + std::to_string(box.delta_max) + "])");
  }
  if (c.episode != episode_) {
    return reject("control from agent '" + id + "' for another episode (" +
                  std::to_string(c.episode) + ")");
  }
  if (c.step < step_) {
    if (!lockstep_) {
      ++counters_.late_controls;
      return;
    }
    return reject("control from agent '" + id + "' for step " + std::to_string(c.step) +
                  ", which already passed (now " + std::to_string(step_) + ")");
  }
  if (c.step > step_) {
    return reject("control from agent '" + id + "' for future step " + std::to_string(c.step));
  }
  const int k = static_cast<int>(c.step);
  if (clipped != u) ++counters_.clamped_controls;
  controls_[ag.vehicle][k] =
      Control{clipped, c.fallback, c.safety_action == kSafetyNotReported ? -1 : c.safety_action};
  plan_ms_[ag.vehicle][k] = std::isfinite(c.plan_ms) ? c.plan_ms : 0.0;
}

void Referee::on_opinion(const OpinionMsg& o, int from, const EndpointKey& writer) {
  const std::string& id = o.agent_id;
  const auto it = agents_.find(id);
  if (it == agents_.end() && joining_ && o.step == 0) {
    // its announcement is on the way: kept, the newest per participant, and at
    // most kAgentsPerVehicle participants per partition, so that a flood of
    // made-up ids from one participant cannot push out another's opinion
    int in_partition = 0;
    for (Early& e : early_) {
      if (e.from != from) continue;
      if (same_participant(e.writer, writer)) {
        e.msg = o;
        return;
      }
      ++in_partition;
    }
    if (in_partition < kAgentsPerVehicle) early_.push_back(Early{o, from, writer});
    return;
  }
  if (it == agents_.end()) return reject("opinion from unknown agent id " + shown(id));
  if (!same_participant(writer, it->second.writer)) {
    return reject("opinion signed '" + id + "' from a participant that did not announce it");
  }
  if (it->second.vehicle != from) {
    return reject("opinion signed '" + id + "' arrived from vehicle " + std::to_string(from + 1) +
                  "'s partition");
  }
  if (o.episode != episode_) return reject("opinion from agent '" + id + "' for another episode");
  const int v = o.vehicle - 1;
  if (v < 0 || v >= s_.num_vehicles()) {
    return reject("opinion from agent '" + id + "' about unknown vehicle " +
                  std::to_string(o.vehicle));
  }
  if (!o.modelled && v != it->second.vehicle) {
    return reject("agent '" + id + "' published an own opinion for vehicle " +
                  std::to_string(v + 1) + " it does not drive");
  }
  // its own fields (episode/messages.hpp: one entry per option, every
  // number finite and within its bound; the agents check the same)
  const int m = layout_.num_options(v);
  if (const std::string why = opinion_problem(o, m); !why.empty()) {
    // From the vehicle's owner, for a step the protocol can still ask for:
    // the vehicle's opinion for that step is missing, at once (the step is
    // not held up waiting for it), and the offence counted against the agent.
    if (!o.modelled && o.step >= step_ && o.step <= step_ + 1) {
      const int step = static_cast<int>(o.step);
      const auto have = opinions_[v].find(step);
      // the first own sample of a step decides: a valid one already in stays
      if (have == opinions_[v].end() || have->second.modelled) forfeited_[v].insert(step);
      InvalidOpinions& bad = invalid_[v];
      if (bad.agent != id) bad = InvalidOpinions{id, 0};
      ++bad.count;
      ++counters_.invalid_opinions;
    }
    return reject("opinion from agent '" + id + "' about vehicle " + std::to_string(v + 1) + ": " +
                  why + (o.modelled ? "" : "; its opinion counts as missing for the step"));
  }
  StoredOpinion smp;
  smp.sample.z = Eigen::Map<const Eigen::VectorXd>(o.z.data(), m);
  smp.sample.lambda = o.lambda;
  smp.sample.poi = o.poi;
  smp.modelled = o.modelled;
  // only the steps the protocol can ask for: k and k + 1
  if (o.step < step_) {
    if (!lockstep_) return;  // real time: late, and of no use any more
    return reject("opinion from agent '" + id + "' for step " + std::to_string(o.step) +
                  ", which already passed (now " + std::to_string(step_) + ")");
  }
  if (o.step > step_ + 1) {
    return reject("opinion from agent '" + id + "' for future step " + std::to_string(o.step) +
                  " (now " + std::to_string(step_) + ")");
  }
  const int step = static_cast<int>(o.step);
  // the owner forfeited this step with an invalid sample: it stays missing
  // (whatever it sends for the step later), as it does for every agent
  if (!smp.modelled && forfeited_[v].count(step)) return;
  if (!smp.modelled && step > own_[v].step) own_[v] = OwnOpinion{smp.sample, step};
  auto& slot = opinions_[v];
  const auto have = slot.find(step);
  // the vehicle's own agent wins over a model of it
  if (have != slot.end() && !have->second.modelled && smp.modelled) return;
  slot[step] = smp;
}

bool Referee::all_joined() const {
  return std::none_of(owner_.begin(), owner_.end(), [](const std::string& o) { return o.empty(); });
}

std::vector<int> Referee::missing_vehicles() const {
  std::vector<int> v;
  for (int i = 0; i < static_cast<int>(owner_.size()); ++i) {
    if (owner_[i].empty()) v.push_back(i + 1);
  }
  return v;
}

std::vector<int> Referee::missing_first_opinions() const {
  std::vector<int> v;
  for (int i = 0; i < s_.num_vehicles(); ++i) {
    if (owner_[i].empty() || !agents_.at(owner_[i]).publishes_opinion) continue;
    if (!opinions_[i].count(0)) v.push_back(i + 1);
  }
  return v;
}

bool Referee::ready(int& opinion_publishers) const {
  opinion_publishers = 0;
  for (int v = 0; v < s_.num_vehicles(); ++v) {
    if (owner_[v].empty()) return false;
    if (!agents_.at(owner_[v]).publishes_opinion) continue;
    ++opinion_publishers;
    if (!opinions_[v].count(0) && !forfeited_[v].count(0)) return false;
  }
  return true;
}

// A vehicle without an agent (gone) is not waited for: it gets the safe
// control, and its opinion is what the GiNOD agents model of it.
bool Referee::step_complete(int k) const {
  const bool any_ginod = any_ginod_present();
  for (int v = 0; v < s_.num_vehicles(); ++v) {
    const bool present = !owner_[v].empty();
    if (present && !controls_[v].count(k)) return false;
    const bool own = present && agents_.at(owner_[v]).publishes_opinion;
    if ((own || any_ginod) && !opinions_[v].count(k + 1) && !forfeited_[v].count(k + 1)) {
      return false;
    }
  }
  return true;
}

const Referee::StoredOpinion* Referee::opinion_for(int vehicle, int step) const {
  const auto& slot = opinions_[vehicle];
  auto it = slot.find(step);
  if (it != slot.end()) return &it->second;
  if (lockstep_ || slot.empty()) return nullptr;
  // real time: the newest sample not newer than the step
  it = slot.upper_bound(step);
  if (it == slot.begin()) return nullptr;
  return &std::prev(it)->second;
}

VehicleInput Referee::input_for(int v, int k) {
  VehicleInput in;
  const auto& slot = controls_[v];
  const auto it = slot.find(k);
  const bool present = !owner_[v].empty();
  // The step's control; in real time a control one step late is reused once
  // (a deadline miss); anything older, or an agent that is gone, gets the
  // documented safe control (a fallback, applied by the episode core).
  if (it != slot.end()) {
    in.u = it->second.u;
    in.fallback = it->second.fallback;
    in.safety = it->second.safety;
  } else if (!lockstep_ && present && !slot.empty() && slot.rbegin()->first == k - 1) {
    ++counters_.deadline_misses;
    in.u = slot.rbegin()->second.u;
    spdlog::warn("step {}: no control from vehicle {} in time: deadline miss, reusing step {}'s", k,
                 v + 1, k - 1);
  } else {
    if (!lockstep_ && present) ++counters_.deadline_misses;
    spdlog::warn("step {}: no control from vehicle {}{}: safe fallback control", k, v + 1,
                 present ? "" : " (no agent)");
  }
  if (const StoredOpinion* o = opinion_for(v, k + 1)) in.next = o->sample;
  return in;
}

double Referee::slowest_plan_ms(int k) const {
  double slowest = 0.0;
  for (const auto& p : plan_ms_) {
    if (const auto it = p.find(k); it != p.end()) slowest = std::max(slowest, it->second);
  }
  return slowest;
}

void Referee::end_step(int k) {
  for (int v = 0; v < s_.num_vehicles(); ++v) {
    plan_ms_[v].erase(plan_ms_[v].begin(), plan_ms_[v].upper_bound(k));
    // keep only what later steps can still ask for
    controls_[v].erase(controls_[v].begin(), controls_[v].lower_bound(k));
    opinions_[v].erase(opinions_[v].begin(), opinions_[v].lower_bound(k));
    forfeited_[v].erase(forfeited_[v].begin(), forfeited_[v].lower_bound(k));
  }
}

SlotView Referee::slot(int v) const {
  SlotView sv;
  sv.agent_id = owner_[v];
  if (!owner_[v].empty()) sv.agent_writer = agents_.at(owner_[v]).writer;
  sv.publishes_opinion = !owner_[v].empty() && agents_.at(owner_[v]).publishes_opinion;
  sv.solves_subgames = !owner_[v].empty() && agents_.at(owner_[v]).solves_subgames;
  if (own_[v].step >= 0) {
    sv.own = own_[v].sample;
    sv.own_step = own_[v].step;
  }
  return sv;
}

}  // namespace og::world
