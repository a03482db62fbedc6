// og_bridge's parts: the channels it serves (Bridge), and its two sources of
// frames: the world's DDS topics (run_live) and a recorded episode
// (run_replay). deploy/README.md ("Watching an episode") is the operator's
// view of it.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "dds/participant.hpp"
#include "record/record.hpp"
#include "scenario/scenario.hpp"
#include "world/bridge/foxglove.hpp"
#include "world/bridge/scene.hpp"

namespace og::bridge {

class Bridge {
 public:
  Bridge(const Scenario& s, const std::string& source);
  FoxgloveProtocol& protocol() { return proto_; }
  // Publishes a frame: /world_state and /episode always; /scene and the
  // opinions only when `new_step` (each step once).
  void publish(const Frame& f, bool new_step);
  bool anyone_subscribed() const;
  std::uint64_t frames() const { return frames_; }

 private:
  const Scenario& s_;
  FoxgloveProtocol proto_;
  std::uint32_t scene_, episode_, world_;
  std::vector<std::uint32_t> opinion_;
  std::uint64_t frames_ = 0;
};

struct LiveStats {
  std::uint64_t states = 0;    // world states taken
  std::uint64_t rejected = 0;  // samples dropped as malformed or foreign
};

// Reads og/state (and the vehicles' og/opinion and og/control) until stop;
// never writes to DDS. Returns the process exit status.
int run_live(Bridge& b, const Scenario& s, const dds::DdsOptions& opt,
             const std::atomic<bool>& stop, LiveStats& stats);

struct ReplayOptions {
  double rate = 1.0;  // simulated seconds per wall second
  bool loop = false;
  double wait_s = 0.0;  // 0: wait for a subscriber as long as it takes (until stop)
};

// Plays a record once a client has subscribed to any channel (again and
// again with loop). counters: the episode's totals (summary.json), said in
// every /episode message. Returns the process exit status.
int run_replay(Bridge& b, const Scenario& s, const EpisodeRecord& rec,
               const EpisodeCounters& counters, bool partial, const ReplayOptions& o,
               const std::atomic<bool>& stop);

// The one HTML page (world/bridge/view.html), built into the binary.
const std::string& view_html();

}  // namespace og::bridge
