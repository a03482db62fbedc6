#include "world/world_node.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <spdlog/spdlog.h>
#include <stdexcept>
#include <thread>
#include <utility>

#include "dds/convert.hpp"
#include "dds/drain.hpp"
#include "dds/participant.hpp"
#include "util/stats.hpp"
#include "util/text.hpp"

namespace og::world {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// The DDS side: one state writer, and per vehicle partition one reader of
// each topic, so that a sample's vehicle is known from where it came, not
// from what it claims.
struct WorldNode::Dds {
  explicit Dds(dds::Participant& p) : p(p) {}
  // the readers go before the listeners they call
  ~Dds() { p.delete_entities(); }
  dds::Participant& p;
  dds::Wakeup wake;
  dds::WriterNotifier state_n{wake};
  dds::fdds::DataWriter* state_w = nullptr;
  // og/state as the agents see it: another world on this domain shows here
  dds::Notifier world_n{wake};
  dds::fdds::DataReader* world_r = nullptr;
  std::vector<std::unique_ptr<dds::Notifier>> announce_n;
  // controls and opinions are taken as they arrive, the vehicle's agent's
  // apart from everybody else's (dds/drain.hpp)
  std::vector<std::unique_ptr<dds::Drain<og_msgs::VehicleControl>>> control_n;
  std::vector<std::unique_ptr<dds::Drain<og_msgs::Opinion>>> opinion_n;
  std::vector<dds::fdds::DataReader*> announce_r, control_r, opinion_r;

  template <class N>
  static int matched(const std::vector<std::unique_ptr<N>>& n) {
    int sum = 0;
    for (const auto& x : n) sum += x->matched();
    return sum;
  }
  long long pushed_out() const {
    long long sum = 0;
    for (const auto& x : control_n) sum += x->inbox().pushed_out();
    for (const auto& x : opinion_n) sum += x->inbox().pushed_out();
    return sum;
  }
};

WorldNode::WorldNode(const Scenario& s, const WorldOptions& o, dds::Participant& p)
    : s_(s), opt_(o), digest_(scenario_digest(s)), dds_(std::make_unique<Dds>(p)),
      referee_(s, o.lockstep, og_msgs::CONTRACT_VERSION), episode_(s) {
  const int n = s_.num_vehicles();
  if (opt_.world_id.empty()) opt_.world_id = dds::process_id("world");
  // what the state carries whole (a cut one would be another world's id)
  if (const std::string why = id_problem("world id", opt_.world_id, kMaxIdChars); !why.empty()) {
    throw std::invalid_argument(why);
  }
  Dds& d = *dds_;
  d.p.size_for(s_.num_vehicles());
  d.state_w = d.p.make_writer(dds::TopicKind::State, dds::kWorldPartition, &d.state_n);
  try {
    d.world_r = d.p.make_reader(dds::TopicKind::State, dds::kWorldPartition, &d.world_n);
  } catch (const dds::DdsError& e) {
    // DDS Security material made before worlds read og/state: no check for
    // a second world, which the permissions make unlikely anyway
    spdlog::warn(
        "{}: this world cannot see another world on its domain (remake the security "
        "material with deploy/security/make_security.sh)",
        e.what());
  }
  for (int v = 0; v < n; ++v) {
    const std::string part = dds::vehicle_partition(v + 1);
    d.announce_n.push_back(std::make_unique<dds::Notifier>(d.wake));
    d.control_n.push_back(std::make_unique<dds::Drain<og_msgs::VehicleControl>>(
        d.wake, dds::kInboxCapacity, dds::kOthersWake));
    d.opinion_n.push_back(std::make_unique<dds::Drain<og_msgs::Opinion>>(
        d.wake, dds::kInboxCapacity, dds::kOthersWake));
    d.announce_r.push_back(
        d.p.make_reader(dds::TopicKind::Announce, part, d.announce_n.back().get()));
    d.control_r.push_back(d.p.make_reader(dds::TopicKind::Control, part, d.control_n.back().get()));
    d.opinion_r.push_back(d.p.make_reader(dds::TopicKind::Opinion, part, d.opinion_n.back().get()));
  }
}

WorldNode::~WorldNode() = default;

void WorldNode::poll() {
  Dds& d = *dds_;
  // every vehicle's announcements first: a new agent is registered before
  // its first control or opinion is looked at
  for (int v = 0; v < s_.num_vehicles(); ++v) {
    std::vector<dds::fdds::SampleInfo> infos;
    std::vector<dds::fdds::InstanceHandle_t> gone;
    const auto anns = dds::take_all<og_msgs::AgentAnnouncement>(d.announce_r[v], infos, gone);
    for (std::size_t i = 0; i < anns.size(); ++i) {
      referee_.on_announcement(dds::from_msg(anns[i]), v, dds::key_of(infos[i].instance_handle),
                               dds::key_of(infos[i].publication_handle));
    }
    for (const auto& h : gone) referee_.on_agent_gone(v, dds::key_of(h), false);
    for (const auto& e : d.announce_n[v]->take_liveliness()) {
      if (e.alive) {
        referee_.on_agent_back(v, dds::key_of(e.writer));
      } else {
        referee_.on_agent_gone(v, dds::key_of(e.writer), true);
      }
    }
  }
  for (int v = 0; v < s_.num_vehicles(); ++v) {
    for (const auto& c : d.control_n[v]->inbox().take()) {
      referee_.on_control(dds::from_msg(c.sample), v, c.writer);
    }
    for (const auto& o : d.opinion_n[v]->inbox().take()) {
      referee_.on_opinion(dds::from_msg(o.sample), v, o.writer);
    }
    // who speaks for the vehicle from now on (its agent, or nobody yet)
    const EndpointKey speaker = referee_.slot(v).agent_writer;
    d.control_n[v]->inbox().set_speaker(speaker);
    d.opinion_n[v]->inbox().set_speaker(speaker);
  }
}

void WorldNode::publish(Status status, const std::string& reason) {
  static constexpr og_msgs::EpisodeStatus kStatus[] = {
      og_msgs::STATUS_WAITING, og_msgs::STATUS_RUNNING, og_msgs::STATUS_FINISHED,
      og_msgs::STATUS_ABORTED};
  og_msgs::WorldState m;
  m.world_id(opt_.world_id);
  m.episode_id(episode_id_);
  m.step(static_cast<uint32_t>(episode_.step()));
  m.sim_time(episode_.step() * s_.dt);
  m.dt(s_.dt);
  m.scenario_digest(digest_);
  dds::put_state(m, episode_.x());
  m.slots().resize(s_.num_vehicles());
  for (int v = 0; v < s_.num_vehicles(); ++v) {
    og_msgs::VehicleSlot& sl = m.slots()[v];
    const SlotView view = referee_.slot(v);
    sl.agent_id(view.agent_id);
    std::copy_n(view.agent_writer.begin(), sl.agent_participant().size(),
                sl.agent_participant().begin());
    sl.agent_present(!view.agent_id.empty());
    sl.publishes_opinion(view.publishes_opinion);
    sl.solves_subgames(view.solves_subgames);
    const Eigen::VectorXd z = episode_.z(v);
    if (z.allFinite()) {
      sl.z(std::vector<double>(z.data(), z.data() + z.size()));
      sl.attention(episode_.lambda(v));
    }
    if (view.own) {
      sl.own_z(std::vector<double>(view.own->z.data(), view.own->z.data() + view.own->z.size()));
      sl.own_attention(view.own->lambda);
      sl.own_step(static_cast<uint32_t>(view.own_step));
    }
  }
  m.status(kStatus[static_cast<int>(status)]);
  m.status_reason(printable(reason, kMaxReasonChars));  // what state_problem() accepts
  m.lockstep(opt_.lockstep);
  m.idl_version(og_msgs::CONTRACT_VERSION);
  dds_->state_w->write(&m);
}

void WorldNode::reset(const std::string& out_dir) {
  episode_id_ = dds::new_episode_id();
  out_dir_ = out_dir;
  referee_.begin_episode(episode_id_);
  episode_.reset();
  step_wall_ms_.clear();
  step_plan_ms_.clear();
  writer_.reset();
  pushed_out_at_reset_ = dds_->pushed_out();
}

int WorldNode::run(const std::atomic<bool>& stop, const std::string& out_dir) {
  reset(out_dir);
  Dds& d = *dds_;
  const int n = s_.num_vehicles();
  spdlog::info("world '{}': scenario '{}' (digest {}), {} vehicles, {} steps of {} s, {} clock{}",
               opt_.world_id, s_.name, digest_, n, s_.steps, s_.dt,
               opt_.lockstep ? "lockstep" : "real-time",
               opt_.lockstep ? "" : fmt::format(" x{}", opt_.time_scale));
  // the record's directory first: an unwritable --out, or a record name in
  // it that is a symbolic link, is said now, not after every agent has joined
  try {
    prepare_record_dir(out_dir_);
  } catch (const std::runtime_error& e) {
    spdlog::error("cannot write the record directory '{}': {}", out_dir_, e.what());
    publish(Status::Aborted, "cannot write the record");
    return 1;
  }
  spdlog::info("episode {}: waiting up to {} s for agents", episode_id_, opt_.join_timeout_s);
  publish(Status::Waiting);
  const auto join_deadline = Clock::now() + std::chrono::duration<double>(opt_.join_timeout_s);
  // joined, and every agent's endpoints matched ours, so that no state,
  // control or opinion of the first step is lost or late
  referee_.set_joining(true);
  std::string rival;
  auto last_waiting = Clock::now();
  const bool joined = d.wake.wait_until(join_deadline, [&] {
    poll();
    if (stop) return true;
    // said again every second while waiting: an agent that turned away from
    // another world on this domain finds this one without a new sample
    if (Clock::now() - last_waiting > std::chrono::seconds(1)) {
      publish(Status::Waiting);
      last_waiting = Clock::now();
    }
    if (!(rival = other_world(true)).empty()) return true;
    // every agent that publishes opinions answered this episode's waiting
    // state (its initial opinion for step 0): it hears us, and we hear it
    int ginod = 0;
    if (!referee_.ready(ginod)) return false;
    const int na = n;  // one agent per vehicle
    // our state is read by every agent and by our own world_r
    return Dds::matched(d.control_n) >= na && d.state_n.matched() >= na + (d.world_r ? 1 : 0) &&
           Dds::matched(d.opinion_n) >= ginod;
  });
  referee_.set_joining(false);
  if (!rival.empty()) {
    // two worlds on one domain: the agents would follow whichever they saw
    // first, and the other would wait for its join timeout
    spdlog::error(
        "another world, '{}', runs on DDS domain {}: this one ('{}') leaves it; run "
        "each world on its own domain (--domain)",
        rival, d.p.raw()->get_domain_id(), opt_.world_id);
    publish(Status::Aborted, std::string(kRivalReason) + ": " + rival);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    return 2;
  }
  if (stop) return finish(false, "stopped while waiting for agents");
  if (!joined) {
    auto list = [](const std::vector<int>& vs) {
      std::string l;
      for (int v : vs) l += (l.empty() ? "" : ", ") + std::to_string(v);
      return l;
    };
    const std::string miss = list(referee_.missing_vehicles());
    const std::string quiet = list(referee_.missing_first_opinions());
    if (!miss.empty()) {
      spdlog::error("join timeout after {} s: no agent for vehicle(s) {}", opt_.join_timeout_s,
                    miss);
    } else if (!quiet.empty()) {
      spdlog::error(
          "join timeout after {} s: all joined, but no opinion for step 0 from vehicle(s) {}",
          opt_.join_timeout_s, quiet);
    } else {
      spdlog::error("join timeout after {} s: all joined, endpoints not matched",
                    opt_.join_timeout_s);
    }
    publish(Status::Aborted, "join timeout");
    return 3;
  }

  writer_.emplace((fs::path(out_dir_) / "trajectory.csv").string(), s_);
  write_summary(false);  // a record exists, and says it is partial, from the start
  const double period = s_.dt / opt_.time_scale;
  auto tick = Clock::now();
  std::vector<VehicleInput> in(n);
  while (!episode_.done()) {
    if (stop) return finish(false, "stopped by signal");
    const int k = episode_.step();
    referee_.set_step(k);
    const auto t0 = Clock::now();
    publish(Status::Running);
    if (opt_.lockstep) {
      const auto deadline = t0 + std::chrono::duration<double>(opt_.step_timeout_s);
      d.wake.wait_until(deadline, [&] {
        poll();
        return stop || referee_.step_complete(k);
      });
    } else {
      tick += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period));
      d.wake.wait_until(tick, [&] {
        poll();
        return bool(stop);
      });
    }
    other_world(false);  // said once; the other world yields
    for (int v = 0; v < n; ++v) in[v] = referee_.input_for(v, k);
    // the record's step time is the agents' planning compute (the slowest);
    // the wall time of a lockstep step adds the communication
    const double slowest = referee_.slowest_plan_ms(k);
    referee_.end_step(k);
    const StepRecord& row = episode_.advance(in, slowest);
    step_plan_ms_.push_back(slowest);
    step_wall_ms_.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    // a record that cannot be written (disk full) ends the episode: what is
    // on disk stays valid, and the agents are told why
    try {
      writer_->write(row);
      if (k % 10 == 9) write_summary(false);
    } catch (const std::runtime_error& e) {
      spdlog::error("step {}: {}", k, e.what());
      return finish(false, std::string("cannot write the record: ") + e.what());
    }
    if (k % 10 == 0 || k + 1 == s_.steps) spdlog::info("{}", progress_line(s_, row));
  }
  return finish(true, "");
}

// Another world's state on this domain: while waiting (`waiting`), returns
// its id when this world is the one to leave: the other runs an episode
// already, or both wait and the other's id is the smaller (a tie both sides
// break the same way). Otherwise logs it once and returns "".
std::string WorldNode::other_world(bool waiting) {
  if (!dds_->world_r) return "";
  for (const auto& m : dds::take_all<og_msgs::WorldState>(dds_->world_r)) {
    // a state whose own fields are not well formed is no world's
    if (!state_problem(dds::from_msg(m)).empty()) continue;
    std::string id = dds::str(m.world_id());  // not const: returned by move
    if (id == opt_.world_id) continue;
    if (m.status() == og_msgs::STATUS_ABORTED) continue;  // one that left
    if (waiting && (m.status() != og_msgs::STATUS_WAITING || id < opt_.world_id)) return id;
    if (rivals_.insert(id).second) {
      spdlog::warn("another world, '{}', appeared on this domain; it will leave it", id);
    }
  }
  return "";
}

EpisodeSummary WorldNode::write_summary(bool completed, const std::string& abort_reason) {
  EpisodeSummary sum = episode_.summary(completed);
  sum.abort_reason = abort_reason;
  const Counters& c = referee_.counters();
  sum.extra_counters.emplace_back("deadline_misses", c.deadline_misses);
  sum.extra_counters.emplace_back("rejected_samples", c.rejected_samples);
  sum.extra_counters.emplace_back("clamped_controls", c.clamped_controls);
  sum.extra_counters.emplace_back("late_controls", c.late_controls);
  sum.extra_counters.emplace_back("rejection_logs_suppressed", c.rejection_logs_suppressed);
  sum.extra_counters.emplace_back("invalid_opinions", c.invalid_opinions);
  for (std::size_t i = 0; i < sum.vehicles.size(); ++i) {
    const InvalidOpinions& bad = referee_.invalid_opinions()[i];
    sum.vehicles[i].invalid_opinions = bad.count;
    sum.vehicles[i].invalid_opinion_agent = bad.agent;
  }
  // samples of other participants than a vehicle's agent that a flood
  // pushed out before the world looked (never refereed)
  sum.extra_counters.emplace_back("pushed_out_samples", dds_->pushed_out() - pushed_out_at_reset_);
  if (opt_.lockstep && !step_wall_ms_.empty()) {
    // per-step communication overhead: wall time minus the slowest agent's compute
    std::vector<double> over(step_wall_ms_.size());
    for (std::size_t i = 0; i < over.size(); ++i) over[i] = step_wall_ms_[i] - step_plan_ms_[i];
    sum.extra_counters.emplace_back("step_wall_ms_median", median(step_wall_ms_));
    sum.extra_counters.emplace_back("step_overhead_ms_median", median(over));
  }
  // atomic (temporary file + rename): a reader never sees half a summary
  write_summary_json((fs::path(out_dir_) / "summary.json").string(), sum);
  summary_step_ = sum.steps;
  return sum;
}

int WorldNode::finish(bool completed, const std::string& reason) {
  const int n = s_.num_vehicles();
  publish(completed ? Status::Finished : Status::Aborted, completed ? "episode complete" : reason);
  if (writer_) {
    EpisodeSummary sum;
    try {
      sum = write_summary(completed, completed ? "" : reason);
    } catch (const std::runtime_error& e) {
      // the summary.json on disk is the last one written: valid, and partial
      spdlog::error(
          "summary.json not updated ({}); the one on disk describes {} steps and says "
          "partial",
          e.what(), summary_step_);
      sum = episode_.summary(completed);
    }
    const fs::path dir(out_dir_);
    std::string err;
    if (!plot_episode((dir / "episode.png").string(), s_, episode_.record(), &err)) {
      spdlog::warn("episode.png not drawn: {}", err);
    }
    for (int i = 0; i < n; ++i) {
      const auto& v = sum.vehicles[i];
      spdlog::info("car {}: booth {}, final x {:.1f}, safety filter changed {} steps", i + 1,
                   v.booth ? std::to_string(*v.booth) : "none", v.final_state(0), v.filter_changes);
      if (!v.booth_reason.empty()) {
        spdlog::info("car {}: its opinion favoured booth {}: {}", i + 1, *v.opinion_booth,
                     v.booth_reason);
      }
    }
    const Counters& c = referee_.counters();
    spdlog::info(
        "min distance {:.2f} m, collision {}, fallbacks {}, deadline misses {}, "
        "rejected samples {}",
        sum.min_distance, sum.collision, episode_.fallbacks(), c.deadline_misses,
        c.rejected_samples);
    for (int i = 0; i < n; ++i) {
      const InvalidOpinions& bad = referee_.invalid_opinions()[i];
      if (bad.count > 0) {
        spdlog::warn("car {}: its agent '{}' sent {} invalid opinion(s), each counted as missing",
                     i + 1, bad.agent, bad.count);
      }
    }
    spdlog::info("record: {}, {}, {}", (dir / "trajectory.csv").string(),
                 (dir / "summary.json").string(), (dir / "episode.png").string());
  }
  // give the agents a moment to read the final state before we leave
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  if (!completed) spdlog::error("episode aborted: {}", reason);
  return completed ? 0 : 4;
}

}  // namespace og::world
