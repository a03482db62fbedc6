// The protocol's samples as plain values (what idl/opinion_game.idl carries,
// minus the transport): the world's referee and the agents work on these,
// and common/dds/convert.hpp converts them from and to the DDS types. A new
// transport needs only a new conversion.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace og {

// An opaque, transport-given identity of an endpoint or instance (for DDS the
// 16 bytes of an instance or publication handle): who sent a sample, as the
// transport saw it, not as the sample claims.
using EndpointKey = std::array<std::uint8_t, 16>;

// Whether two endpoints belong to the same participant (process): for DDS
// the first 12 bytes of a handle are the participant's GUID prefix, the last
// 4 the entity within it.
inline bool same_participant(const EndpointKey& a, const EndpointKey& b) {
  for (int i = 0; i < 12; ++i) {
    if (a[i] != b[i]) return false;
  }
  return true;
}

// The status_reason of a world that leaves a domain on which another world
// runs (before any episode): its agents follow the other world.
inline constexpr const char* kRivalReason = "another world runs on this domain";

// The agents one vehicle may have at once: its driver, one waiting to take
// over, one restarting, one spare. What the world keeps per vehicle (waiting
// agents, opinions before their announcements) and the DDS readers' instance
// limits (common/dds/participant.hpp) are sized by it.
inline constexpr int kAgentsPerVehicle = 4;

struct AnnouncementMsg {
  std::string agent_id;
  int vehicle = 0;  // 1-based, as on the wire
  bool ginod = false;
  bool publishes_opinion = false;
  std::string scenario_digest;
  unsigned idl_version = 0;
};

struct ControlMsg {
  std::string agent_id;
  int vehicle = 0;  // 1-based
  unsigned long long episode = 0;
  long long step = 0;
  double accel = 0.0;
  double steer = 0.0;
  double plan_ms = 0.0;
  bool fallback = false;  // the agent's planner fell back to its safe control
};

// Magnitudes far beyond any the opinion dynamics produce (|z| stays below
// about 20, |lambda| below about 100): a sample past them is refused, so it
// reaches neither a planner nor the record.
inline constexpr double kMaxOpinionMagnitude = 1e3;
inline constexpr double kMaxAttentionMagnitude = 1e3;
inline constexpr double kMaxPoiMagnitude = 1e6;

struct OpinionMsg {
  std::string agent_id;
  int vehicle = 0;  // 1-based: whose opinion
  unsigned long long episode = 0;
  long long step = 0;
  bool modelled = false;  // computed by agent_id for another vehicle
  std::vector<double> z;
  double lambda = 0.0;
  double poi = 1.0;
};

}  // namespace og
