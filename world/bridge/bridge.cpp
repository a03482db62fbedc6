#include "world/bridge/bridge.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iterator>
#include <map>
#include <set>
#include <spdlog/spdlog.h>
#include <thread>

#include "dds/convert.hpp"
#include "episode/messages.hpp"
#include "util/text.hpp"

namespace og::bridge {

using Clock = std::chrono::steady_clock;

Bridge::Bridge(const Scenario& s, const std::string& source)
    : s_(s),
      proto_("og_bridge (" + source + ", scenario " + s.name + ")", dds::process_id("bridge")) {
  scene_ = proto_.add_channel("/scene", "foxglove.SceneUpdate", scene_schema());
  episode_ = proto_.add_channel("/episode", "og.Episode", episode_schema());
  world_ = proto_.add_channel("/world_state", "og.WorldState", world_state_schema());
  for (int i = 0; i < s.num_vehicles(); ++i) {
    opinion_.push_back(proto_.add_channel("/vehicles/" + std::to_string(i + 1) + "/opinion",
                                          "og.Opinion", opinion_schema()));
  }
}

bool Bridge::anyone_subscribed() const {
  const FoxgloveProtocol& p = proto_;
  if (p.subscribed(scene_) || p.subscribed(episode_) || p.subscribed(world_)) return true;
  for (auto c : opinion_) {
    if (p.subscribed(c)) return true;
  }
  return false;
}

void Bridge::publish(const Frame& f, bool new_step) {
  const std::uint64_t ts = time_ns(f.t);
  // a message is made only for a channel someone reads
  if (proto_.subscribed(world_)) proto_.publish(world_, ts, world_state_json(s_, f));
  if (proto_.subscribed(episode_)) proto_.publish(episode_, ts, episode_json(f));
  if (!new_step) return;
  ++frames_;
  // the opinions before the scene: a view that draws on each scene has
  // that step's opinions by then
  for (int i = 0; i < static_cast<int>(opinion_.size()); ++i) {
    if (!proto_.subscribed(opinion_[i])) continue;
    const std::string m = opinion_json(s_, f, i);
    if (!m.empty()) proto_.publish(opinion_[i], ts, m);
  }
  if (proto_.subscribed(scene_)) proto_.publish(scene_, ts, scene_json(s_, f));
}

// ---------------------------------------------------------------------------
// Live: the world's topics

namespace {

// What the bridge keeps of a vehicle between states.
struct VehicleSeen {
  std::map<long long, double> poi;  // step -> PoI of its own (or modelled) opinion, last 64
  long long last_control = -1;      // the newest step a control answered
  long long last_fallback = -1;     // the newest step counted as a fallback
};

}  // namespace

// og/state samples the bridge keeps per world: every step of a lockstep
// episode even while the bridge is descheduled for this many steps
constexpr int kStateDepth = 64;

int run_live(Bridge& b, const Scenario& s, const dds::DdsOptions& opt,
             const std::atomic<bool>& stop, LiveStats& stats) {
  const int n = s.num_vehicles();
  const std::string digest = scenario_digest(s);
  dds::Participant p(opt, "og_bridge");
  p.size_for(n);
  dds::Wakeup wake;
  dds::Notifier state_n(wake);
  std::vector<std::unique_ptr<dds::Notifier>> opinion_n, control_n;
  std::vector<dds::fdds::DataReader*> opinion_r, control_r;
  // readers only: the bridge is an observer like any external tool
  // every state, also one taken late: a deeper history than the topic's 1
  dds::fdds::DataReader* state_r =
      p.make_reader(dds::TopicKind::State, dds::kWorldPartition, &state_n, kStateDepth);
  for (int v = 0; v < n; ++v) {
    const std::string part = dds::vehicle_partition(v + 1);
    opinion_n.push_back(std::make_unique<dds::Notifier>(wake));
    control_n.push_back(std::make_unique<dds::Notifier>(wake));
    opinion_r.push_back(p.make_reader(dds::TopicKind::Opinion, part, opinion_n.back().get()));
    control_r.push_back(p.make_reader(dds::TopicKind::Control, part, control_n.back().get()));
  }
  spdlog::info("bridge: reading DDS domain {} for scenario '{}' (digest {}), {} vehicles",
               opt.domain, s.name, digest, n);

  std::vector<VehicleSeen> seen(n);
  unsigned long long episode = 0;
  long long last_step = -1;
  std::string last_status;
  EpisodeCounters counters;
  std::set<std::string> foreign;  // worlds of another scenario or contract (logged once)
  auto reject = [&](const std::string& why) {
    ++stats.rejected;
    ++counters.rejected_samples;
    // rate limit: the first few, then every 100th
    if (stats.rejected <= 5 || stats.rejected % 100 == 0) {
      spdlog::warn("bridge: dropped a sample ({}; {} so far)", why, stats.rejected);
    }
  };

  auto poll = [&] {
    for (int v = 0; v < n; ++v) {
      for (const auto& o : dds::take_all<og_msgs::Opinion>(opinion_r[v])) {
        if (o.idl_version() != og_msgs::CONTRACT_VERSION) {
          reject("opinion of another contract version");
          continue;
        }
        const OpinionMsg m = dds::from_msg(o);
        if (m.vehicle < 1 || m.vehicle > n) {
          reject("malformed opinion in vehicle " + std::to_string(v + 1) +
                 "'s partition: about vehicle " + std::to_string(m.vehicle));
          continue;
        }
        // its own fields (episode/messages.hpp), as the world checks them
        const int want = static_cast<int>(s.vehicles[m.vehicle - 1].options.size());
        if (const std::string why = opinion_problem(m, want); !why.empty()) {
          reject("malformed opinion in vehicle " + std::to_string(v + 1) + "'s partition: " + why);
          continue;
        }
        // an agent's own opinion, or one it models for a vehicle without one
        VehicleSeen& vs = seen[m.vehicle - 1];
        if (!m.modelled || !vs.poi.count(m.step)) vs.poi[m.step] = m.poi;
        while (vs.poi.size() > 64) vs.poi.erase(vs.poi.begin());
      }
      for (const auto& c : dds::take_all<og_msgs::VehicleControl>(control_r[v])) {
        const std::string why = c.idl_version() != og_msgs::CONTRACT_VERSION
                                    ? "another contract version"
                                : c.vehicle() != static_cast<std::uint32_t>(v + 1)
                                    ? "for vehicle " + std::to_string(c.vehicle())
                                    : control_problem(dds::from_msg(c));
        if (!why.empty()) {
          reject("malformed control in vehicle " + std::to_string(v + 1) + "'s partition: " + why);
          continue;
        }
        if (c.episode_id() != episode) continue;
        VehicleSeen& vs = seen[v];
        const long long k = c.step();
        vs.last_control = std::max(vs.last_control, k);
        if (c.fallback() && k > vs.last_fallback) {
          vs.last_fallback = k;
          ++counters.fallbacks;
        }
      }
    }
    for (const auto& m : dds::take_all<og_msgs::WorldState>(state_r)) {
      ++stats.states;
      const std::string wid = dds::str(m.world_id());
      if (m.idl_version() != og_msgs::CONTRACT_VERSION || dds::str(m.scenario_digest()) != digest) {
        // logged once per world (of the first few: made-up ids cannot grow the set)
        if (foreign.size() < 16 && foreign.insert(wid).second) {
          spdlog::warn(
              "bridge: world {} runs another scenario or contract (digest {}, "
              "version {}); its states are dropped",
              shown(wid), shown(dds::str(m.scenario_digest())), m.idl_version());
        }
        reject("state of another scenario or contract");
        continue;
      }
      Frame f;
      try {
        const StateMsg st = dds::from_msg(m);
        // its own fields (episode/messages.hpp), as the agents check them
        if (const std::string why = state_problem(st); !why.empty()) throw dds::DdsError(why);
        if (const std::string why = state_scenario_problem(st, n); !why.empty()) {
          throw dds::DdsError(why);
        }
        const Eigen::Map<const Eigen::VectorXd> x(st.x.data(), kNx * n);
        if (static_cast<int>(st.slots.size()) != n) throw dds::DdsError("slots");
        if (!std::isfinite(m.sim_time()) || m.sim_time() < 0) throw dds::DdsError("sim_time");
        for (int i = 0; i < n; ++i) {
          f.x.push_back(x.segment<kNx>(kNx * i));
          const SlotMsg& sl = st.slots[i];
          const auto& z = sl.z;
          Eigen::VectorXd zi;
          if (!z.empty()) {
            if (z.size() != s.vehicles[i].options.size()) throw dds::DdsError("opinion size");
            zi = Eigen::Map<const Eigen::VectorXd>(z.data(), static_cast<Eigen::Index>(z.size()));
            if (!zi.allFinite() || !std::isfinite(sl.attention)) throw dds::DdsError("opinion");
          }
          f.z.push_back(zi);
          f.attention.push_back(z.empty() ? std::nan("") : sl.attention);
          f.agent.push_back(sl.agent_id);
        }
      } catch (const dds::DdsError& e) {
        reject(std::string("malformed world state: ") + e.what());
        continue;
      }
      if (m.episode_id() != episode) {
        episode = m.episode_id();
        last_step = -1;
        counters = {};
        for (auto& vs : seen) vs.last_control = vs.last_fallback = -1;
        spdlog::info("bridge: episode {} of world '{}'", episode, wid);
      }
      const long long k = m.step();
      const bool running = m.status() != og_msgs::STATUS_WAITING;
      const bool new_step = running && k > last_step;
      // real time: a vehicle whose control for the step before had not come
      // when this state did (as the bridge sees it)
      if (new_step && !m.lockstep() && last_step >= 0) {
        for (auto& vs : seen) {
          if (vs.last_control < k - 1) ++counters.deadline_misses;
        }
      }
      f.source = "live";
      f.world_id = wid;
      f.episode_id = episode;
      f.status = dds::to_string(m.status());
      f.status_reason = dds::str(m.status_reason());
      f.step = static_cast<int>(k);
      f.t = m.sim_time();
      f.lockstep = m.lockstep();
      for (int i = 0; i < n; ++i) {
        const auto& poi = seen[i].poi;
        const auto it = poi.upper_bound(k);  // the newest at or before step k
        f.poi.push_back(it == poi.begin() ? std::nan("") : std::prev(it)->second);
      }
      f.counters = counters;
      b.publish(f, new_step);
      if (new_step) last_step = k;
      if (f.status != last_status) {
        spdlog::info("bridge: world '{}' {} at step {}{}", wid, f.status, k,
                     f.status_reason.empty() ? "" : " (" + f.status_reason + ")");
        last_status = f.status;
      }
    }
  };
  while (!stop) {
    wake.wait_until(Clock::now() + std::chrono::seconds(1), [&] {
      poll();
      return bool(stop);
    });
  }
  p.delete_entities();  // the readers go before their listeners
  return 0;
}

// ---------------------------------------------------------------------------
// Replay: a record

int run_replay(Bridge& b, const Scenario& s, const EpisodeRecord& rec,
               const EpisodeCounters& counters, bool partial, const ReplayOptions& o,
               const std::atomic<bool>& stop) {
  const int n = s.num_vehicles();
  const auto wait_until = Clock::now() + std::chrono::duration<double>(o.wait_s);
  spdlog::info("bridge: replay of {} steps at {}x{}: waiting for a client to subscribe",
               rec.steps.size(), o.rate, o.loop ? ", looping" : "");
  while (!stop && !b.anyone_subscribed()) {
    if (o.wait_s > 0 && Clock::now() > wait_until) {
      spdlog::error("bridge: no client subscribed within {} s", o.wait_s);
      return 3;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  // let a client that subscribes channel by channel finish doing so
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto period = std::chrono::duration<double>(s.dt / o.rate);
  for (unsigned long long round = 1; !stop; ++round) {
    spdlog::info("bridge: replay round {}", round);
    const auto t0 = Clock::now();
    Frame f;
    f.source = "replay";
    f.world_id = "replay";
    f.episode_id = round;
    f.counters = counters;
    f.lockstep = true;
    for (std::size_t k = 0; k < rec.steps.size() && !stop; ++k) {
      const StepRecord& r = rec.steps[k];
      f.status = "running";
      f.step = r.step;
      f.t = r.t;
      f.x = r.x;
      f.z = r.z;
      f.attention = r.lambda;
      f.poi = r.poi;
      f.agent.assign(n, "");
      b.publish(f, true);
      std::this_thread::sleep_until(t0 + static_cast<long>(k + 1) *
                                             std::chrono::duration_cast<Clock::duration>(period));
    }
    if (stop) break;
    f.status = partial ? "aborted" : "finished";
    f.status_reason = partial ? "the record is partial" : "episode complete";
    b.publish(f, false);
    if (!o.loop) break;
    std::this_thread::sleep_for(std::chrono::seconds(1));
  }
  // the last messages leave the queues
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  return 0;
}

}  // namespace og::bridge
