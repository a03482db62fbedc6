// og_bridge: watch an episode live, or replay a record, in Foxglove (the
// Foxglove WebSocket protocol) or in the browser page it serves itself.
//
//   og_bridge --scenario deploy/scenarios/e1_homogeneous.yaml            (live, DDS domain 0)
//   og_bridge --scenario deploy/scenarios/e1_homogeneous.yaml --replay out/e1/trajectory.csv
//
// Then ws://localhost:8765 in Foxglove, or http://localhost:8765/ in a browser.
#include <CLI/CLI.hpp>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <spdlog/spdlog.h>
#include <thread>

#include "dds/cli.hpp"
#include "util/cli_bounds.hpp"
#include "world/bridge/bridge.hpp"
#include "world/bridge/ws_server.hpp"

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

namespace fs = std::filesystem;

// "ADDR:PORT" (or "[v6]:PORT"); false when it is not one
bool parse_listen(const std::string& s, std::string& addr, int& port) {
  const auto colon = s.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == s.size()) return false;
  addr = s.substr(0, colon);
  if (addr.size() > 2 && addr.front() == '[' && addr.back() == ']')
    addr = addr.substr(1, addr.size() - 2);
  const std::string p = s.substr(colon + 1);
  if (p.size() > 5 || p.find_first_not_of("0123456789") != std::string::npos) return false;
  port = std::stoi(p);
  return port <= 65535;
}

// The episode's counters from the summary.json beside a record, if there is
// one. Throws og::FileError when it holds more than og::kMaxSummaryBytes.
og::bridge::EpisodeCounters summary_counters(const fs::path& csv, bool& partial) {
  og::bridge::EpisodeCounters c;
  partial = false;
  const fs::path file = csv.parent_path() / "summary.json";
  std::error_code ec;
  if (!fs::exists(file, ec)) return c;
  const std::string text = og::read_file_bounded(file.string(), og::kMaxSummaryBytes, "summary");
  const auto j = nlohmann::json::parse(text, nullptr, false);
  if (!j.is_object()) return c;
  auto get = [&](const char* k, long long& out) {
    if (j.contains(k) && j[k].is_number()) out = j[k].get<long long>();
  };
  get("deadline_misses", c.deadline_misses);
  get("fallbacks", c.fallbacks);
  get("rejected_samples", c.rejected_samples);
  if (j.contains("partial") && j["partial"].is_boolean()) partial = j["partial"].get<bool>();
  return c;
}

class WsOutlet : public og::bridge::Outlet {
 public:
  og::bridge::WsServer* ws = nullptr;
  bool send(og::bridge::ClientId c, std::shared_ptr<const std::string> p, bool binary) override {
    return ws && ws->send(c, std::move(p), binary);
  }
};
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"og_bridge: the episode in Foxglove (WebSocket protocol) and in a browser page"};
  std::string scenario_path, listen = "127.0.0.1:8765", replay;
  og::bridge::WsServerOptions ws;
  og::bridge::ReplayOptions ro;
  og::dds::DdsOptions dds;
  double stats_s = 10.0;
  app.add_option("--scenario", scenario_path, "the scenario YAML of the world (or of the record)")
      ->required()
      ->check(og::cli::path());
  app.add_option("--listen", listen,
                 "ADDR:PORT to serve WebSocket and HTTP on (default 127.0.0.1:8765, this host "
                 "only; 0.0.0.0:8765 exposes it)")
      ->check(og::cli::text(255));
  app.add_option("--max-clients", ws.max_clients, "at most this many WebSocket clients at once")
      ->check(CLI::Range(1, 64));
  app.add_option("--queue", ws.queue_messages,
                 "messages queued per client; past it the oldest is dropped (counted)")
      ->check(CLI::Range(1, 100000));
  app.add_option("--client-buffer", ws.max_buffered_bytes,
                 "bytes handed to a client's socket and not yet sent, at most (default 1 MiB); "
                 "also the socket's send buffer when given")
      ->check(CLI::Range(4096, 1 << 26));
  app.add_option("--replay", replay,
                 "serve this trajectory.csv (og_world's or og_sim's) instead "
                 "of the live episode")
      ->check(og::cli::path());
  app.add_option("--rate", ro.rate, "replay: simulated seconds per wall second (default 1)")
      ->check(CLI::Range(0.01, 1000.0));
  app.add_flag("--loop", ro.loop, "replay: start again at the end, until stopped");
  app.add_option("--wait", ro.wait_s,
                 "replay: give up (exit 3) when no client subscribed within this many seconds "
                 "(default: wait until stopped)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--stats", stats_s, "log the clients' counters every this many seconds (0: never)")
      ->check(CLI::NonNegativeNumber);
  og::dds::add_dds_options(app, dds);
  CLI11_PARSE(app, argc, argv);
  if (app.count("--client-buffer") > 0) {
    ws.socket_send_buffer = static_cast<int>(ws.max_buffered_bytes);
  }
  if (!parse_listen(listen, ws.address, ws.port)) {
    std::fprintf(stderr, "og_bridge: --listen '%s' is not ADDR:PORT\n", listen.c_str());
    return 2;
  }
  og::Scenario s;
  try {
    s = og::load_scenario_file(scenario_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "og_bridge: %s\n", e.what());
    return 2;
  }
  std::optional<og::EpisodeRecord> rec;
  og::bridge::EpisodeCounters counters;
  bool partial = false;
  if (!replay.empty()) {
    try {
      rec = og::read_trajectory(replay, s);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "og_bridge: --replay: %s\n", e.what());
      return 2;
    }
    if (rec->steps.empty()) {
      std::fprintf(stderr, "og_bridge: --replay: '%s' records no step\n", replay.c_str());
      return 2;
    }
    try {
      counters = summary_counters(replay, partial);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "og_bridge: --replay: %s\n", e.what());
      return 2;
    }
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGPIPE, SIG_IGN);

  og::bridge::Bridge bridge(s, rec ? "replay" : "live");
  og::bridge::FoxgloveProtocol& proto = bridge.protocol();
  WsOutlet outlet;
  proto.set_outlet(&outlet);
  og::bridge::WsHandlers h;
  h.on_open = [&](og::bridge::ClientId c, const std::string& remote) {
    spdlog::info("bridge: client {} connected from {}", c, remote);
    proto.on_open(c);
  };
  h.on_text = [&](og::bridge::ClientId c, const std::string& t) { proto.on_text(c, t); };
  h.on_binary = [&](og::bridge::ClientId c, std::size_t n) { proto.on_binary(c, n); };
  h.on_close = [&](og::bridge::ClientId c) {
    spdlog::info("bridge: client {} left", c);
    proto.on_close(c);
  };
  h.on_refused = [&](const std::string& remote) {
    spdlog::warn("bridge: refused a client from {}: {} clients already", remote, ws.max_clients);
  };
  h.on_http = [](const std::string& resource) {
    og::bridge::HttpReply r;
    const std::string path = resource.substr(0, resource.find('?'));
    if (path == "/" || path == "/index.html") {
      r.status = 200;
      r.content_type = "text/html; charset=utf-8";
      r.body = og::bridge::view_html();
    }
    return r;
  };
  std::unique_ptr<og::bridge::WsServer> server;
  try {
    server = std::make_unique<og::bridge::WsServer>(ws, h);
  } catch (const og::bridge::ListenError& e) {
    std::fprintf(stderr,
                 "og_bridge: %s (another og_bridge, or another program, on that port? "
                 "choose another with --listen)\n",
                 e.what());
    return 2;
  }
  outlet.ws = server.get();
  server->start();
  spdlog::info("bridge: serving ws://{}:{} (Foxglove) and http://{}:{}/ (browser view)", ws.address,
               server->port(), ws.address, server->port());

  // the clients' counters, now and then, on a thread of their own
  std::atomic<bool> done{false};
  auto log_stats = [&] {
    std::uint64_t queued = 0;
    const auto all = server->stats();
    for (const auto& c : all) queued += c.queued;
    spdlog::info("bridge: {} clients, {} frames, {} messages sent, {} queued, {} dropped",
                 all.size(), bridge.frames(), proto.counters().published, queued,
                 server->dropped_total());
  };
  std::thread stats([&] {
    auto next = std::chrono::steady_clock::now();
    while (!done && stats_s > 0) {
      next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::duration<double>(stats_s));
      while (!done && std::chrono::steady_clock::now() < next) {
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
      if (!done) log_stats();
    }
  });
  int rc = 0;
  try {
    if (rec) {
      rc = og::bridge::run_replay(bridge, s, *rec, counters, partial, ro, g_stop);
    } else {
      og::bridge::LiveStats ls;
      rc = og::bridge::run_live(bridge, s, dds, g_stop, ls);
      spdlog::info("bridge: {} world states taken, {} samples dropped", ls.states, ls.rejected);
    }
  } catch (const std::exception& e) {
    spdlog::error("og_bridge: {}", e.what());
    rc = 1;
  }
  done = true;
  stats.join();
  log_stats();
  proto.set_outlet(nullptr);
  server.reset();
  return rc;
}
