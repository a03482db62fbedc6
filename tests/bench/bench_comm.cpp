// og_bench_comm: what the DDS communication costs a lockstep step, in one run.
//
//   og_bench_comm [--scenario FILE] [--round-trips N] [--domain D] [--episodes N]
//
// (a) Raw round trip: a forked echo process and this one, each with its own
//     og::dds::Participant (the real processes' transport: loopback UDP),
//     bounce an og_msgs::WorldState with the scenario's
//     vehicles (2 in E1) over the og/state topic's reliable QoS, waiting the
//     way the world does (a reader listener waking a condition variable).
//     p50/p90/p99 over N round trips (default 5000) after a warm-up.
// (b) The distributed lockstep episode: og_world --clock lockstep and one
//     og_agent per vehicle, started from the build directory on domain D + 1,
//     run the scenario; the world's summary.json gives the per-step medians of
//     the wall time and of the communication overhead (wall time minus the
//     slowest agent's planning compute).
// Then it prints the overhead beside the raw round trip and their ratio. A
// lockstep step is one round trip on its critical path (state out, opinion and
// control back), plus the wake-ups and bookkeeping of both ends: the target is
// an overhead within 3x the raw round trip.
//
// Not a test: the figures depend on the machine. Bounded in time: every wait
// has a timeout, and every child process is stopped on the way out.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

#include "dds/convert.hpp"
#include "dds/participant.hpp"
#include "scenario/scenario.hpp"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using og::dds::TopicKind;

constexpr const char* kPing = "og_bench_ping";
constexpr const char* kPong = "og_bench_pong";

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

std::vector<pid_t> g_children;

bool alive(pid_t pid) { return waitpid(pid, nullptr, WNOHANG) == 0; }

// Waits up to `timeout_s` for a child; its exit status, or -1 if it still runs.
int wait_child(pid_t pid, double timeout_s) {
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    int st = 0;
    const pid_t r = waitpid(pid, &st, WNOHANG);
    if (r == pid) {
      std::erase(g_children, pid);
      return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    }
    if (r < 0) {
      std::erase(g_children, pid);
      return -2;
    }
    if (Clock::now() >= deadline) return -1;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

// SIGTERM, a moment to leave, then SIGKILL: every child this program started.
void stop_children() {
  for (pid_t p : std::vector<pid_t>(g_children)) {
    if (alive(p)) kill(p, SIGTERM);
  }
  for (pid_t p : std::vector<pid_t>(g_children)) {
    if (wait_child(p, 3.0) == -1) {
      kill(p, SIGKILL);
      wait_child(p, 2.0);
    }
  }
  g_children.clear();
}

struct Stats {
  double p50 = 0, p90 = 0, p99 = 0, min = 0, max = 0, mean = 0;
};

Stats stats(std::vector<double> v) {
  Stats s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  auto q = [&](double p) { return v[std::min(v.size() - 1, static_cast<size_t>(p * v.size()))]; };
  s.p50 = q(0.5);
  s.p90 = q(0.9);
  s.p99 = q(0.99);
  s.min = v.front();
  s.max = v.back();
  for (double x : v) s.mean += x;
  s.mean /= static_cast<double>(v.size());
  return s;
}

og_msgs::WorldState state_sample(const og::Scenario& s) {
  og::JointState x(og::kNx * s.num_vehicles());
  for (int i = 0; i < s.num_vehicles(); ++i) x.segment<og::kNx>(og::kNx * i) = s.vehicles[i].x0;
  og_msgs::WorldState m;
  m.world_id(og::dds::process_id("world"));
  m.episode_id(og::dds::new_episode_id());
  m.step(0);
  m.sim_time(0.0);
  m.dt(s.dt);
  m.scenario_digest(og::scenario_digest(s));
  og::dds::put_state(m, x);
  m.status(og_msgs::STATUS_RUNNING);
  m.status_reason("");
  m.lockstep(true);
  m.idl_version(og_msgs::CONTRACT_VERSION);
  return m;
}

// The echo process: every ping back as a pong, until a FINISHED ping, the
// parent's death or `life_s`.
[[noreturn]] void echo_main(int domain, double life_s) {
  prctl(PR_SET_PDEATHSIG, SIGKILL);
  int rc = 0;
  try {
    og::dds::DdsOptions opt;
    opt.domain = domain;
    og::dds::Participant p(opt, "og_bench_echo");
    og::dds::Wakeup wake;
    og::dds::Notifier rn(wake);
    og::dds::WriterNotifier wn(wake);
    auto* r = p.make_reader(TopicKind::State, kPing, &rn);
    auto* w = p.make_writer(TopicKind::State, kPong, &wn);
    const auto end = Clock::now() + std::chrono::duration<double>(life_s);
    bool done = false;
    while (!done && !g_stop && Clock::now() < end) {
      std::vector<og_msgs::WorldState> got;
      wake.wait_until(Clock::now() + std::chrono::milliseconds(200), [&] {
        got = og::dds::take_all<og_msgs::WorldState>(r);
        return !got.empty() || g_stop;
      });
      for (auto& m : got) {
        if (m.status() == og_msgs::STATUS_FINISHED) {
          done = true;
          break;
        }
        w->write(&m);
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "og_bench_comm echo: %s\n", e.what());
    rc = 1;
  }
  std::fflush(nullptr);
  _exit(rc);
}

struct RawResult {
  bool ok = false;
  Stats us;
  size_t bytes = 0;
  int samples = 0, lost = 0;
};

RawResult raw_round_trip(const og::Scenario& s, int domain, int round_trips, int warmup) {
  RawResult res;
  std::fflush(nullptr);
  const double life_s = 60.0 + 0.05 * (round_trips + warmup);  // far beyond what it needs
  const pid_t child = fork();
  if (child < 0) {
    std::perror("fork");
    return res;
  }
  if (child == 0) echo_main(domain, life_s);
  g_children.push_back(child);

  std::vector<double> rtt;
  {
    og::dds::DdsOptions opt;
    opt.domain = domain;
    og::dds::Participant p(opt, "og_bench_ping");
    og::dds::Wakeup wake;
    og::dds::Notifier rn(wake);
    og::dds::WriterNotifier wn(wake);
    auto* r = p.make_reader(TopicKind::State, kPong, &rn);
    auto* w = p.make_writer(TopicKind::State, kPing, &wn);
    const bool matched = wake.wait_until(Clock::now() + std::chrono::seconds(20), [&] {
      return g_stop || !alive(child) || (wn.matched() >= 1 && rn.matched() >= 1);
    });
    if (!matched || g_stop || !alive(child)) {
      std::fprintf(stderr, "og_bench_comm: the echo process did not match within 20 s\n");
      return res;
    }
    og_msgs::WorldState m = state_sample(s);
    res.bytes = og_msgs::WorldState::getCdrSerializedSize(m) + 4;  // + encapsulation header
    rtt.reserve(round_trips);
    const auto end = Clock::now() + std::chrono::duration<double>(life_s - 10.0);
    for (int i = 0; i < warmup + round_trips && !g_stop && Clock::now() < end; ++i) {
      m.step(static_cast<uint32_t>(i + 1));
      m.sim_time((i + 1) * s.dt);
      bool back = false;
      const auto t0 = Clock::now();
      w->write(&m);
      wake.wait_until(t0 + std::chrono::seconds(2), [&] {
        for (const auto& x : og::dds::take_all<og_msgs::WorldState>(r)) {
          back = back || x.step() == m.step();
        }
        return back || g_stop;
      });
      const auto t1 = Clock::now();
      if (!back) {
        ++res.lost;
        if (res.lost > std::max(10, (warmup + round_trips) / 20)) {
          std::fprintf(stderr, "og_bench_comm: too many round trips timed out (%d)\n", res.lost);
          break;
        }
        continue;
      }
      if (i >= warmup) rtt.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    }
    m.status(og_msgs::STATUS_FINISHED);
    w->write(&m);
    // let the reliable writer deliver the goodbye before the participant goes
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (wait_child(child, 5.0) == -1) {
    kill(child, SIGKILL);
    wait_child(child, 2.0);
  }
  res.samples = static_cast<int>(rtt.size());
  res.us = stats(rtt);
  res.ok = !g_stop && res.samples >= std::min(round_trips, 2000);
  return res;
}

// fork/exec with stdout and stderr into `log`; the argv is built before the
// fork, the child calls only async-signal-safe functions.
pid_t spawn(const std::vector<std::string>& args, const std::string& log) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    std::perror(log.c_str());
    return -1;
  }
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    dup2(fd, 1);
    dup2(fd, 2);
    execv(argv[0], argv.data());
    _exit(127);
  }
  close(fd);
  if (pid < 0) {
    std::perror("fork");
    return -1;
  }
  g_children.push_back(pid);
  return pid;
}

struct EpisodeResult {
  bool ok = false;
  double wall_ms = 0, overhead_ms = 0, plan_ms = 0;
  int steps = 0, fallbacks = 0, rejected = 0;
  bool collision = false;
};

double num(const nlohmann::json& j, const char* key) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : std::nan("");
}

std::vector<EpisodeResult> lockstep_episodes(const og::Scenario& s, const std::string& scenario,
                                             const std::string& bin, int domain, int episodes,
                                             double timeout_s, const std::string& out) {
  std::vector<EpisodeResult> res;
  const std::string world = bin + "/world/og_world", agent = bin + "/agents/og_agent";
  for (const auto& b : {world, agent}) {
    if (access(b.c_str(), X_OK) != 0) {
      std::fprintf(stderr, "og_bench_comm: %s not found: build og_world og_agent first\n",
                   b.c_str());
      return res;
    }
  }
  fs::create_directories(out + "/logs");
  const std::string d = std::to_string(domain);
  const pid_t w =
      spawn({world, "--scenario", scenario, "--out", out + "/record", "--clock", "lockstep",
             "--domain", d, "--episodes", std::to_string(episodes), "--join-timeout", "30"},
            out + "/logs/world.log");
  if (w < 0) return res;
  std::vector<pid_t> agents;
  for (int v = 1; v <= s.num_vehicles(); ++v) {
    std::vector<std::string> a = {
        agent, "--scenario", scenario, "--vehicle", std::to_string(v), "--domain", d};
    if (episodes > 1) a.push_back("--stay");
    const pid_t p = spawn(a, out + "/logs/car" + std::to_string(v) + ".log");
    if (p < 0) return res;
    agents.push_back(p);
  }
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
  int rc = -1;
  while (!g_stop && Clock::now() < deadline && (rc = wait_child(w, 0.1)) == -1) {
  }
  if (rc == -1) {
    std::fprintf(stderr, "og_bench_comm: %s; stopping the episode\n",
                 g_stop ? "interrupted" : "the world did not finish in time");
    stop_children();
    return res;
  }
  if (rc != 0) {
    std::fprintf(stderr, "og_bench_comm: og_world exited with status %d; see %s/logs/\n", rc,
                 out.c_str());
  }
  // without --stay the agents leave when the episode is over; with it, stop them
  for (pid_t p : agents) {
    if (episodes > 1 && alive(p)) kill(p, SIGTERM);
    if (wait_child(p, 8.0) == -1) {
      kill(p, SIGKILL);
      wait_child(p, 2.0);
    }
  }
  if (rc != 0) return res;
  for (int e = 1; e <= episodes; ++e) {
    char name[32];
    std::snprintf(name, sizeof name, "/episode-%04d", e);
    const std::string path = out + "/record" + (episodes > 1 ? name : "") + "/summary.json";
    std::ifstream in(path);
    EpisodeResult r;
    try {
      const nlohmann::json j = nlohmann::json::parse(in);
      r.wall_ms = num(j, "step_wall_ms_median");
      r.overhead_ms = num(j, "step_overhead_ms_median");
      if (j.contains("step_time_ms")) r.plan_ms = num(j["step_time_ms"], "median");
      r.steps = static_cast<int>(num(j, "steps"));
      r.fallbacks = static_cast<int>(num(j, "fallbacks"));
      r.rejected = static_cast<int>(num(j, "rejected_samples"));
      r.collision = j.value("collision", false);
      r.ok = !j.value("partial", true) && std::isfinite(r.overhead_ms);
    } catch (const std::exception& ex) {
      std::fprintf(stderr, "og_bench_comm: %s: %s\n", path.c_str(), ex.what());
    }
    res.push_back(r);
  }
  return res;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"opinion-game communication benchmark: raw DDS round trip vs lockstep overhead"};
  std::string scenario = std::string(OG_SOURCE_DIR) + "/deploy/scenarios/e1_homogeneous.yaml";
  std::string bin = OG_BINARY_DIR, out;
  int round_trips = 5000, warmup = 500, domain = 80, episodes = 1;
  double timeout_s = 180;
  bool keep = false, raw_only = false;
  app.add_option("--scenario", scenario, "scenario YAML file (default E1)")
      ->check(CLI::ExistingFile);
  app.add_option("--round-trips", round_trips, "raw round trips measured (after the warm-up)")
      ->check(CLI::Range(2000, 10000000));
  app.add_option("--warmup", warmup, "raw round trips not measured, first")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--domain", domain,
                 "DDS domain of the raw round trip; the episode runs on domain + 1")
      ->check(CLI::Range(0, 231));
  app.add_option("--episodes", episodes, "lockstep episodes (each one's medians are printed)")
      ->check(CLI::Range(1, 100));
  app.add_option("--timeout", timeout_s, "seconds the lockstep episodes may take in all")
      ->check(CLI::PositiveNumber);
  app.add_option("--bin", bin, "build directory with world/og_world and agents/og_agent");
  app.add_option("--out", out,
                 "where the episode's record and logs go (default: a temporary "
                 "directory, removed unless something failed)");
  app.add_flag("--keep", keep, "keep the episode's record and logs");
  app.add_flag("--raw-only", raw_only, "only the raw round trip");
  CLI11_PARSE(app, argc, argv);

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  og::Scenario s;
  try {
    s = og::load_scenario_file(scenario);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "og_bench_comm: %s\n", e.what());
    return 2;
  }
  const bool temp_out = out.empty();
  if (temp_out) {
    std::string tmpl = (fs::temp_directory_path() / "og-bench-comm.XXXXXX").string();
    if (!mkdtemp(tmpl.data())) {
      std::perror("mkdtemp");
      return 1;
    }
    out = tmpl;
  }

  std::printf(
      "og_bench_comm: scenario '%s' (%d vehicles), Fast DDS, loopback UDP, "
      "2 processes\n",
      s.name.c_str(), s.num_vehicles());
  std::printf(
      "(a) raw round trip: %d + %d warm-up, og_msgs::WorldState, og/state QoS "
      "(reliable, keep-last 1, transient-local), domain %d ...\n",
      round_trips, warmup, domain);
  std::fflush(stdout);
  const RawResult raw = raw_round_trip(s, domain, round_trips, warmup);
  stop_children();
  if (!raw.ok) {
    std::fprintf(stderr, "og_bench_comm: the raw round trip failed (%d samples, %d timed out)\n",
                 raw.samples, raw.lost);
    return 1;
  }
  std::printf("    sample %zu bytes serialized, %d round trips, %d timed out\n", raw.bytes,
              raw.samples, raw.lost);
  std::printf("    round trip us: p50 %.1f  p90 %.1f  p99 %.1f  min %.1f  mean %.1f  max %.1f\n",
              raw.us.p50, raw.us.p90, raw.us.p99, raw.us.min, raw.us.mean, raw.us.max);
  std::printf("    one way (p50 / 2): %.1f us\n", raw.us.p50 / 2);
  if (raw_only) return 0;

  std::printf(
      "(b) distributed lockstep: og_world + %d og_agent, %d episode(s), domain %d, "
      "records in %s ...\n",
      s.num_vehicles(), episodes, domain + 1, out.c_str());
  std::fflush(stdout);
  const std::vector<EpisodeResult> eps =
      lockstep_episodes(s, scenario, bin, domain + 1, episodes, timeout_s, out);
  stop_children();
  bool ok = !eps.empty() && !g_stop;
  std::vector<double> overheads;
  for (std::size_t i = 0; i < eps.size(); ++i) {
    const EpisodeResult& e = eps[i];
    ok = ok && e.ok;
    if (!e.ok) {
      std::printf("    episode %zu: no complete summary\n", i + 1);
      continue;
    }
    overheads.push_back(e.overhead_ms);
    std::printf(
        "    episode %zu: %d steps, step wall median %.3f ms, slowest agent's planning "
        "median %.3f ms, overhead median %.3f ms (fallbacks %d, rejected %d, "
        "collision %s)\n",
        i + 1, e.steps, e.wall_ms, e.plan_ms, e.overhead_ms, e.fallbacks, e.rejected,
        e.collision ? "yes" : "no");
  }
  if (!ok) {
    std::fprintf(stderr, "og_bench_comm: the lockstep episode failed; logs kept in %s/logs/\n",
                 out.c_str());
    return 1;
  }
  const double over_us = stats(overheads).p50 * 1000.0;
  const double ratio = over_us / raw.us.p50;
  std::printf(
      "result: lockstep overhead per step %.1f us  vs  raw round trip p50 %.1f us "
      "(p90 %.1f us): ratio %.2f (target <= 3): %s\n",
      over_us, raw.us.p50, raw.us.p90, ratio, ratio <= 3.0 ? "met" : "NOT met");
  if (temp_out && !keep) {
    std::error_code ec;
    fs::remove_all(out, ec);
  } else {
    std::printf("records and logs kept in %s\n", out.c_str());
  }
  return 0;
}
