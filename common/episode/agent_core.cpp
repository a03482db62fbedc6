#include "episode/agent_core.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <fmt/format.h>
#include <utility>

#include "episode/problem.hpp"

namespace og {

namespace {

using Level = AgentNote::Level;

double ms_between(AgentClock::time_point a, AgentClock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

AgentClock::time_point after(AgentClock::time_point t, double ms) {
  return t + std::chrono::duration_cast<AgentClock::duration>(
                 std::chrono::duration<double, std::milli>(ms));
}

// The opinion of step k the world recorded (or the last one an agent
// published itself): what an agent joining a running episode resumes from.
std::optional<OpinionSample> sample_of(const std::vector<double>& z, double lambda) {
  if (z.empty()) return std::nullopt;
  return OpinionSample{
      Eigen::Map<const Eigen::VectorXd>(z.data(), static_cast<Eigen::Index>(z.size())), lambda,
      1.0};
}

}  // namespace

AgentCore::AgentCore(const Scenario& s, const AgentOptions& o, Now now)
    : s_(s), opt_(o), now_(std::move(now)), digest_(scenario_digest(s)),
      planner_(planning_problem(s)), layout_(option_layout(s)), book_(s, o.vehicle),
      announcers_(static_cast<std::size_t>(kAgentsPerVehicle * s.num_vehicles())) {
  const int n = s_.num_vehicles();
  source_.assign(n, OpinionSource::Unknown);
  owner_.assign(n, "");
  owner_participant_.assign(n, EndpointKey{});
  solves_.assign(n, false);
  if (const auto why = cannot_share(layout_, s_.solver)) no_sharing_ = *why;
  if (!opt_.share_subgames) no_sharing_ = "off (--shared-solving off)";
  // (with interaction groups there are no subgames of every car to share)
  if (!planner_.games().grouped()) early_.resize(layout_.num_combos());
}

void AgentCore::note(Level level, std::string text) {
  out_.notes.push_back(AgentNote{level, std::move(text)});
}

AgentOutbox AgentCore::take_outbox() {
  AgentOutbox o = std::move(out_);
  out_ = AgentOutbox{};
  return o;
}

// ---------------------------------------------------------------- the state

AgentCore::Verdict AgentCore::on_state(const StateMsg& st) {
  const auto now = now_();
  // its own fields (episode/messages.hpp), before its world id is looked at
  if (const std::string why = state_problem(st); !why.empty()) {
    reject(Rejected::State, "a world state: " + why);
    return {};
  }
  if (world_id_.empty()) {
    world_id_ = st.world_id;
    note(Level::Info, fmt::format("following world '{}'", world_id_));
  } else if (st.world_id != world_id_) {
    note(Level::Warn,
         fmt::format("ignoring a state from another world '{}' on this domain", st.world_id));
    return {};
  }
  if (st.scenario_digest != digest_) {
    note(Level::Error, fmt::format("the world runs scenario digest {}, this agent {}: not the "
                                   "same scenario file; stopping",
                                   st.scenario_digest, digest_));
    return {Action::Exit, 2};
  }
  switch (st.status) {
    case EpisodeStatus::Finished:
      if (st.episode == finished_) return {};
      note(Level::Info, fmt::format("episode {} finished: {} ({} samples ignored)", st.episode,
                                    st.status_reason, rejected_));
      note_sharing();
      if (!opt_.stay) return {Action::Exit, 0};
      finished_ = st.episode;
      return {};
    case EpisodeStatus::Aborted:
      if (episode_ == 0 && st.status_reason.rfind(kRivalReason, 0) == 0) {
        // two worlds on this domain, and ours left before any episode: follow the other
        note(Level::Warn, fmt::format("world '{}' left: {}; following the next world on this "
                                      "domain",
                                      world_id_, st.status_reason));
        world_id_.clear();
        return {};
      }
      note(Level::Error,
           fmt::format("episode {} aborted by the world: {}", st.episode, st.status_reason));
      return {Action::Exit, 4};
    case EpisodeStatus::Waiting: {
      // ready: the world starts an episode once every GiNOD agent has
      // answered its waiting state with its initial opinion (step 0). Every
      // waiting state (the world says it again each second) is answered, so
      // that an answer the world could not keep (heard before this agent's
      // announcement, under a flood) is made good by the next one.
      const unsigned long long keep = episode_;
      episode_ = st.episode;
      const OpinionState o0 = initial_opinion_state(s_);
      OpinionUpdate init;
      init.z_next = o0.z.segment(layout_.offset(opt_.vehicle), layout_.num_options(opt_.vehicle));
      init.lambda_next = o0.lambda(opt_.vehicle);
      init.poi = 1.0;
      publish_opinion(opt_.vehicle, 0, init, false);
      episode_ = keep;
      return {};
    }
    case EpisodeStatus::Running: break;
    case EpisodeStatus::Unknown: return {};
  }
  if (st.episode != episode_) {
    if (episode_ != 0) note(Level::Info, fmt::format("new episode {}", st.episode));
    episode_ = st.episode;
    last_step_ = -1;
    book_.clear();
    period_.restart();
  }
  const int k = static_cast<int>(st.step);
  if (k <= last_step_) return {};
  state_time_ = now;
  // the state period (real time): how long the share wait may be
  if (st.lockstep) {
    period_.restart();
  } else {
    period_.observe(k, std::chrono::duration<double, std::milli>(now.time_since_epoch()).count());
  }
  state_ = st;
  planning_step_ = k;
  update_registry(st);
  return {Action::Plan, 0};
}

// Which agent drives which vehicle comes from the world's state, the authority.
void AgentCore::update_registry(const StateMsg& st) {
  for (int j = 0; j < s_.num_vehicles() && j < static_cast<int>(st.slots.size()); ++j) {
    const SlotMsg& sl = st.slots[j];
    owner_[j] = sl.agent_id;
    owner_participant_[j] = EndpointKey{};
    std::copy_n(sl.agent_participant.begin(), 12, owner_participant_[j].begin());
    source_[j] = sl.agent_present && sl.publishes_opinion && !dead_.count(owner_[j])
                     ? OpinionSource::OwnAgent
                     : OpinionSource::Modelled;
    solves_[j] = sl.agent_present && sl.solves_subgames;
  }
}

// ------------------------------------------------------------ announcements

// Announcements tell this agent which participant speaks for an agent id
// (the Announcers book) and who died (their liveliness).
void AgentCore::on_announcement(const std::string& id, int v, const EndpointKey& instance,
                                const EndpointKey& writer) {
  if (v < 0 || v >= s_.num_vehicles()) return;
  if (const auto why = announcers_.announced(id, v, instance, writer)) {
    return reject(Rejected::Announcement, *why);
  }
  if (speaks_for(v, owner_participant_[v], v, writer)) {
    dead_.erase(id);
  } else if (!owner_[v].empty() && owner_[v] == id) {
    reject(Rejected::Announcement,
           fmt::format("agent id '{}' announced by a participant other than the one the "
                       "world registered for vehicle {}",
                       id, v + 1));
  }
}

void AgentCore::on_announcement_gone(const EndpointKey& instance) {
  mark_gone(announcers_.lost(instance, false));
}

void AgentCore::on_liveliness(const EndpointKey& writer, bool alive) {
  if (!alive) return mark_gone(announcers_.lost(writer, true));
  for (const auto& a : announcers_.regained(writer)) {
    if (dead_.erase(a.id) > 0) {
      note(Level::Info, fmt::format("agent '{}' is back: taking its opinions again", a.id));
    }
  }
}

// Announcers whose liveliness was lost: an owner the world registered is
// gone (its opinion is modelled from now on); anyone else using its id is not it.
void AgentCore::mark_gone(const std::vector<Announcers::Announcer>& lost) {
  for (const auto& a : lost) {
    const int v = a.vehicle;
    if (v < 0 || v >= s_.num_vehicles() || owner_[v] != a.id ||
        !speaks_for(v, owner_participant_[v], v, a.writer)) {
      continue;
    }
    set_dead(a.id);
  }
}

void AgentCore::set_dead(const std::string& id) {
  if (!dead_.insert(id).second) return;
  note(Level::Warn, fmt::format("agent '{}' is gone: modelling its opinion", id));
  for (int j = 0; j < s_.num_vehicles(); ++j) {
    if (source_[j] == OpinionSource::OwnAgent && owner_[j] == id) {
      source_[j] = OpinionSource::Modelled;
    }
  }
}

void AgentCore::reject(Rejected kind, const std::string& why) {
  ++rejected_;
  int left_out = 0;
  // one limit per kind: a flood of one kind does not hide another
  const bool log = log_limits_[static_cast<int>(kind)].allow(&left_out, now_());
  if (left_out > 0) {
    note(Level::Warn,
         fmt::format("{} more ignored samples in the last second, not logged", left_out));
  }
  if (log) note(Level::Warn, "ignored: " + why);
}

// ----------------------------------------------------------------- opinions

// Another vehicle's own opinion, from vehicle `from`'s partition, written by
// `writer`. Taken only from the participant the world registered for the
// vehicle's owner (the world's state names it).
void AgentCore::on_opinion(const OpinionMsg& m, int from, const EndpointKey& writer) {
  if (from < 0 || from >= s_.num_vehicles()) return;
  const int v = m.vehicle - 1;
  if (v == opt_.vehicle) return;  // this agent's own opinion
  if (m.modelled) return;         // this agent models the others itself
  if (m.episode != episode_) return;
  // only the steps this agent can still use: the one it plans and the next
  if (m.step < planning_step_ || m.step > planning_step_ + 1) return;
  if (v != from) {
    return reject(
        Rejected::Opinion,
        fmt::format("an opinion for vehicle {} in vehicle {}'s partition", v + 1, from + 1));
  }
  if (!speaks_for(v, owner_participant_[v], from, writer)) {
    return reject(Rejected::Opinion,
                  fmt::format("an opinion for vehicle {} not from its agent '{}' (from another "
                              "participant than the world registered, claiming '{}')",
                              v + 1, owner_[v], m.agent_id));
  }
  // its own fields (episode/messages.hpp), the world's check: one entry per
  // option, every number finite and within its bound. From the vehicle's own
  // agent, a failure is its opinion for the step missing now, not after a
  // timeout: the cost is its sender's, not this agent's.
  const int mv = layout_.num_options(v);
  if (const std::string why = opinion_problem(m, mv); !why.empty()) {
    book_.forfeit(v, static_cast<int>(m.step));
    ++counts_.invalid_opinions;
    return reject(Rejected::Opinion,
                  fmt::format("the opinion of vehicle {} for step {} from its agent '{}': {}; "
                              "counted as missing",
                              v + 1, m.step, owner_[v], why));
  }
  const Eigen::VectorXd z = Eigen::Map<const Eigen::VectorXd>(m.z.data(), mv);
  book_.receive(v, static_cast<int>(m.step), z, m.lambda);
}

void AgentCore::publish_opinion(int vehicle, int step, const OpinionUpdate& u, bool modelled) {
  OpinionMsg m;
  m.agent_id = opt_.agent_id;
  m.vehicle = vehicle + 1;
  m.episode = episode_;
  m.step = step;
  m.modelled = modelled;
  m.z.assign(u.z_next.data(), u.z_next.data() + u.z_next.size());
  m.lambda = u.lambda_next;
  m.poi = u.poi;
  out_.opinions.push_back(std::move(m));
}

// Lockstep: every vehicle whose own agent publishes has its opinion for k in.
bool AgentCore::opinions_in() const {
  for (int j = 0; j < s_.num_vehicles(); ++j) {
    if (j != opt_.vehicle && source_[j] == OpinionSource::OwnAgent &&
        !book_.settled(j, planning_step_)) {
      return false;
    }
  }
  return true;
}

// ---------------------------------------------------------- shared solving

// The vehicles whose agents take a share of this step's subgames (the
// world's state says; ascending): empty if this agent does not share.
std::vector<int> AgentCore::sharers() const {
  std::vector<int> out;
  if (!no_sharing_.empty()) return out;
  for (int v = 0; v < s_.num_vehicles(); ++v) {
    if (solves_[v]) out.push_back(v);
  }
  // alone, there is nothing to share
  if (out.size() == 1 && out[0] == opt_.vehicle) out.clear();
  return out;
}

void AgentCore::publish_solution(int c, int step) {
  SolutionMsg m = encode_solution(planner_.subgames().solution(c), layout_, c);
  m.agent_id = opt_.agent_id;
  m.vehicle = opt_.vehicle + 1;
  m.episode = episode_;
  m.step = step;
  m.scenario_digest = digest_;
  out_.solutions.push_back(std::move(m));
}

// A subgame solution from vehicle `from`'s partition: taken only from the
// participant the world registered for a vehicle whose agent shares, for
// this episode and scenario, for the step being planned (kept) or the next
// (kept for it), and only if it is a solution of this game.
void AgentCore::on_solution(const SolutionMsg& m, int from, const EndpointKey& writer) {
  if (!no_sharing_.empty()) return;
  if (m.episode != episode_ || m.step < planning_step_ || m.step > planning_step_ + 1) return;
  if (from < 0 || from >= s_.num_vehicles()) return;
  if (m.vehicle - 1 != from) {
    return reject(Rejected::Solution,
                  fmt::format("a subgame solution for vehicle {} in vehicle {}'s partition",
                              m.vehicle, from + 1));
  }
  if (const std::string why = solution_problem(m); !why.empty()) {
    return reject(Rejected::Solution,
                  fmt::format("a subgame solution in vehicle {}'s partition: {}", from + 1, why));
  }
  if (!speaks_for(from, owner_participant_[from], from, writer)) {
    return reject(Rejected::Solution,
                  fmt::format("a subgame solution in vehicle {}'s partition not from its agent "
                              "'{}' (from another participant than the world registered, "
                              "claiming '{}')",
                              from + 1, owner_[from], m.agent_id));
  }
  if (!solves_[from]) {
    return reject(
        Rejected::Solution,
        fmt::format("a subgame solution from vehicle {}'s agent, which takes no share", from + 1));
  }
  if (m.scenario_digest != digest_) {
    return reject(Rejected::Solution,
                  fmt::format("a subgame solution from vehicle {} for scenario digest {}", from + 1,
                              m.scenario_digest));
  }
  DecodedSolution d = decode_solution(m, layout_, s_.solver.horizon);
  if (!d.solution) {
    return reject(Rejected::Solution, fmt::format("from vehicle {}: {}", from + 1, d.refused));
  }
  if (m.step == planning_step_ + 1) {
    early_[m.subgame] = Early{m.step, std::move(*d.solution)};
    return;
  }
  SubgameSet& games = planner_.subgames();
  if (!open_ || games.has(m.subgame)) return;  // solved here already (or received twice)
  games.install(m.subgame, std::move(*d.solution));
  ++counts_.received;
}

// Whether every subgame of the step is in, or not to be waited for: its
// solver's agent is known to be gone.
bool AgentCore::solutions_in() const {
  const SubgameSet& games = planner_.games();
  for (int c = 0; c < games.num_combos(); ++c) {
    if (games.has(c)) continue;
    const int v = solver_of(c, share_);
    if (v >= 0 && !dead_.count(owner_[v])) return false;
  }
  return true;
}

void AgentCore::note_sharing() {
  const SubgameSet& games = planner_.games();
  if (games.grouped()) {
    note(Level::Info,
         fmt::format("shared solving: {}; solved {} group games in {} steps ({})", no_sharing_,
                     games.group_games_solved(), counts_.alone,
                     own_group_only() ? "the groups of my vehicle and of the vehicles I model"
                                      : "every group's"));
    return;
  }
  if (!no_sharing_.empty()) {
    note(Level::Info, fmt::format("shared solving: {}; solved all {} subgames {} times",
                                  no_sharing_, layout_.num_combos(), counts_.alone));
    return;
  }
  note(Level::Info,
       fmt::format("shared solving: solved {} subgames of my shares, received {}, "
                   "took over {}; {} steps solved alone",
                   counts_.solved, counts_.received, counts_.taken_over, counts_.alone));
}

// --------------------------------------------------------------------- step

void AgentCore::begin_step() {
  open_ = false;
  try {
    begin_step_unchecked();
  } catch (const std::exception& e) {
    open_ = false;
    note(Level::Error, fmt::format("step {}: {}", planning_step_, e.what()));
  }
}

void AgentCore::begin_step_unchecked() {
  const int n = s_.num_vehicles();
  const int k = planning_step_;
  const StateMsg& st = state_;
  if (const std::string why = state_scenario_problem(st, n); !why.empty()) {
    throw std::runtime_error(why);
  }
  x_ = Eigen::Map<const Eigen::VectorXd>(st.x.data(), kNx * n);
  continuing_ = k > 0 && last_step_ == k - 1;
  if (k == 0) {
    book_.start();
  } else if (!continuing_) {
    std::vector<std::optional<OpinionSample>> recorded(n);
    std::optional<OpinionSample> own;
    for (int j = 0; j < n && j < static_cast<int>(st.slots.size()); ++j) {
      const SlotMsg& sl = st.slots[j];
      recorded[j] = sample_of(sl.z, sl.attention);
      if (j == opt_.vehicle) own = sample_of(sl.own_z, sl.own_attention);
    }
    if (book_.resume(k, recorded, own)) {
      const SlotMsg& mine = st.slots[opt_.vehicle];
      note(Level::Info,
           fmt::format("joining at step {}: resuming from my last published "
                       "opinion (step {}): z = [{}], lambda = {:.3f}",
                       k, mine.own_step, fmt::join(mine.own_z, ", "), mine.own_attention));
    }
  }

  // The subgames: this agent's share first, published at once, then the
  // others' solutions (and in lockstep the others' opinions) are waited
  // for; what is still missing at the deadline is solved here.
  const auto t0 = now_();
  SubgameSet& games = planner_.subgames();
  games.begin_step();
  if (games.grouped()) {
    // interaction groups: the games of the groups that hold my vehicle or a
    // vehicle whose opinion I model (an L1 planner predicts the opinions of
    // its own group's cars only); under solver.warm_start every group's, so
    // that each game's warm start is the one og_sim has
    std::vector<bool> need(n, !own_group_only());
    need[opt_.vehicle] = true;
    for (int j = 0; j < n; ++j) need[j] = need[j] || source_[j] != OpinionSource::OwnAgent;
    games.set_needed(std::move(need));
  }
  share_ = sharers();
  for (int c = 0; c < static_cast<int>(early_.size()); ++c) {
    // solutions for this step that came while the last one was planned
    if (early_[c].step == k && !share_.empty()) {
      games.install(c, std::move(early_[c].solution));
      ++counts_.received;
    }
    early_[c].step = -1;
  }
  open_ = true;
  if (!share_.empty()) {
    for (const int c : share_of(opt_.vehicle, share_, games.num_combos())) {
      if (games.has(c)) continue;
      games.solve(c, x_);
      publish_solution(c, k);
      ++counts_.solved;
    }
  }
  const auto now = now_();
  compute_ms_ = ms_between(t0, now);
  wait_opinions_ = continuing_ && st.lockstep;
  if (!wait_opinions_ && share_.empty()) {
    solutions_by_ = deadline_ = now;  // nothing to wait for
    return;
  }
  // Solutions: whoever solves a subgame, its solution is the same, so
  // waiting for them is only worth less than solving them here.
  if (st.lockstep) {
    solutions_by_ = after(now, std::max<double>(compute_ms_, kMinShareWait.count()));
  } else {
    const double wait = opt_.share_wait_ms > 0.0    ? opt_.share_wait_ms
                        : period_.period_ms() > 0.0 ? 0.4 * period_.period_ms()
                                                    : 0.4 * 1000.0 * st.dt;
    solutions_by_ = std::max(after(state_time_, wait), after(now, 0.25 * compute_ms_));
  }
  if (share_.empty()) solutions_by_ = now;
  deadline_ = wait_opinions_ ? std::max(solutions_by_, after(now, 1000.0 * opt_.opinion_timeout_s))
                             : solutions_by_;
}

bool AgentCore::step_ready() const {
  if (!open_) return true;
  const auto now = now_();
  if (now >= deadline_) return true;
  const bool solutions = share_.empty() || solutions_in() || now >= solutions_by_;
  return solutions && (!wait_opinions_ || opinions_in());
}

void AgentCore::finish_step() {
  if (!open_) return;
  try {
    finish_step_unchecked();
  } catch (const std::exception& e) {
    note(Level::Error, fmt::format("step {}: {}", planning_step_, e.what()));
  }
  open_ = false;
}

void AgentCore::finish_step_unchecked() {
  const int n = s_.num_vehicles();
  const int k = planning_step_;
  if (wait_opinions_ && !opinions_in()) {
    note(Level::Warn, fmt::format("step {}: an opinion did not arrive in time; using my model", k));
  }
  if (continuing_) book_.advance(k, state_.lockstep);

  const auto t1 = now_();
  SubgameSet& games = planner_.subgames();
  int taken = 0;
  std::set<int> late;
  if (games.grouped()) games.solve_step(x_);  // every group game this agent needs
  for (int c = 0; !games.grouped() && c < games.num_combos(); ++c) {
    if (games.has(c)) continue;
    if (!share_.empty()) {
      ++taken;
      late.insert(solver_of(c, share_) + 1);
    }
    games.solve(c, x_);
  }
  if (share_.empty()) {
    ++counts_.alone;
  } else if (taken > 0) {
    counts_.taken_over += taken;
    int left_out = 0;
    if (takeover_log_.allow(&left_out, t1)) {
      note(Level::Warn, fmt::format("step {}: took over {} subgame(s) of vehicle(s) {}: not in "
                                    "time",
                                    k, taken, fmt::join(late, ", ")));
    }
  }
  planner_.finish(x_, book_.state());
  const PlanResult pr = planner_.control(opt_.vehicle, opt_.policy);
  if (pr.fallback)
    note(Level::Warn, fmt::format("step {}: safe fallback control: {}", k, pr.error));
  if (pr.solver_errors > 0) {
    note(Level::Warn, fmt::format("step {}: {} NLopt run(s) failed ({}); their best point still "
                                  "counted",
                                  k, pr.solver_errors, pr.solver_error));
  }
  for (int j = 0; j < n; ++j) {
    const OpinionUpdate u = planner_.opinion(j);
    book_.predicted(j, u);
    if (j == opt_.vehicle) {
      publish_opinion(j, k + 1, u, false);
    } else if (source_[j] == OpinionSource::Modelled) {
      publish_opinion(j, k + 1, u, true);  // nobody else speaks for this vehicle
    }
  }
  // the planning compute time: this agent's share, what it took over and its
  // own planning (not the waits)
  const auto t2 = now_();
  compute_ms_ += ms_between(t1, t2);
  ControlMsg c;
  c.agent_id = opt_.agent_id;
  c.vehicle = opt_.vehicle + 1;
  c.episode = episode_;
  c.step = k;
  c.accel = pr.u(ACC);
  c.steer = pr.u(STEER);
  c.plan_ms = compute_ms_;
  c.fallback = pr.fallback;
  c.safety_action = static_cast<int>(pr.safety);
  out_.control = c;
  last_step_ = k;
  if (k % 20 == 0) {
    const Eigen::VectorXd p = softmax(
        book_.state().z.segment(layout_.offset(opt_.vehicle), layout_.num_options(opt_.vehicle)));
    note(Level::Info,
         fmt::format("step {}: a={:.2f} delta={:.3f} P(booth 1)={:.2f} plan {:.1f} "
                     "ms ({:.1f} ms from the state to the control)",
                     k, pr.u(ACC), pr.u(STEER), p(0), compute_ms_, ms_between(state_time_, t2)));
  }
}

}  // namespace og
