// The protocol's samples as plain values (what idl/opinion_game.idl carries,
// minus the transport): the world's referee and the agents work on these,
// and common/dds/convert.hpp converts them from and to the DDS types. A new
// transport needs only a new conversion.
//
// Each sample type has one check of its own fields (messages.cpp), the
// *_problem functions below: "" when the sample is well formed, else the
// reason, naming the field and its value. Every receiver runs it before it
// looks at a sample (the world's referee, the agent core and its adaptor,
// og_bridge); what depends on the scenario or the episode (the vehicle's
// range, the control box, the step) each receiver checks after it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace og {

// The bounds of the IDL's strings and sequences. A longer string would be
// cut by the transport, so the programs refuse a longer one where they take
// it (a command line, util/cli_bounds.hpp) rather than send it cut.
inline constexpr std::size_t kMaxIdChars = 64;         // agent_id, world_id: string<64>
inline constexpr std::size_t kMaxDigestChars = 32;     // scenario_digest: string<32>
inline constexpr std::size_t kMaxVersionChars = 32;    // software_version: string<32>
inline constexpr std::size_t kMaxReasonChars = 128;    // status_reason: string<128>
inline constexpr std::size_t kMaxSlots = 64;           // WorldState.vehicles, .slots
inline constexpr std::size_t kMaxOpinionEntries = 16;  // z, own_z: sequence<double, 16>

// The IDL's enum values, as the plain samples carry them (the wire's value,
// so that an unknown one can be named when it is refused).
inline constexpr int kAgentGinod = 0;     // AGENT_GINOD
inline constexpr int kAgentExternal = 1;  // AGENT_EXTERNAL
inline constexpr int kPolicyL0 = 0;       // POLICY_L0
inline constexpr int kPolicyL1 = 1;       // POLICY_L1
inline constexpr int kPolicyOther = 2;    // POLICY_OTHER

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
  int vehicle = 0;               // 1-based, as on the wire
  long long kind = kAgentGinod;  // AgentKind as on the wire
  long long policy = kPolicyL0;  // PolicyKind as on the wire
  bool publishes_opinion = false;
  std::string scenario_digest;
  std::string software_version;
  unsigned idl_version = 0;
  bool solves_subgames = false;  // takes a share of the subgames (GiNOD agents only)
  bool ginod() const { return kind == kAgentGinod; }
};

// agent_id an identifier, kind and policy known values, scenario_digest and
// software_version within their bounds.
std::string announcement_problem(const AnnouncementMsg& a);

// The world's state of one step as an agent reads it (og/state): the ground
// truth x_k, the episode's status, and per vehicle who drives it and the
// opinion the world recorded for it.
enum class EpisodeStatus { Waiting, Running, Finished, Aborted, Unknown };

struct SlotMsg {
  std::string agent_id;  // the registered agent ("" while none)
  // the participant that announced agent_id, as the world's transport saw it
  // (the first 12 bytes, same_participant(); zeros while none)
  EndpointKey agent_participant{};
  bool agent_present = false;  // registered and alive
  bool publishes_opinion = false;
  bool solves_subgames = false;
  std::vector<double> z;  // z^i_k as recorded (empty if nobody spoke for the vehicle)
  double attention = 0.0;
  std::vector<double> own_z;  // the last opinion the vehicle's own agent published
  double own_attention = 0.0;
  long long own_step = 0;
};

struct StateMsg {
  std::string world_id;
  unsigned long long episode = 0;
  long long step = 0;  // k
  double dt = 0.0;
  std::string scenario_digest;
  std::vector<double> x;  // x_k: px, py, phi, v of every vehicle in scenario order
  std::vector<SlotMsg> slots;
  EpisodeStatus status = EpisodeStatus::Unknown;
  long long status_code = -1;  // EpisodeStatus as on the wire (-1: not from a wire)
  std::string status_reason;
  bool lockstep = true;
};

// world_id an identifier, a known status (not Unknown), scenario_digest and
// status_reason within their bounds, at most kMaxSlots vehicles and slots,
// each slot's agent_id empty or an identifier and its opinions within
// kMaxOpinionEntries.
std::string state_problem(const StateMsg& st);
// The state against a scenario of `vehicles` vehicles: one x_k (four
// numbers) per vehicle, every one finite. (A receiver that plans from the
// state or shows it runs this after state_problem.)
std::string state_scenario_problem(const StateMsg& st, int vehicles);

// VehicleControl.safety_action of an agent with no safety filter, or one
// that does not say (the record shows it as -1)
inline constexpr int kSafetyNotReported = 255;

struct ControlMsg {
  std::string agent_id;
  int vehicle = 0;  // 1-based
  unsigned long long episode = 0;
  long long step = 0;
  double accel = 0.0;
  double steer = 0.0;
  double plan_ms = 0.0;
  bool fallback = false;  // the agent's planner fell back to its safe control
  // what its safety filter did (planning/safety_filter.hpp SafetyAction), or
  // kSafetyNotReported
  int safety_action = kSafetyNotReported;
};

// agent_id an identifier, accel and steer finite, safety_action a known code.
// (The control box is the scenario's: the referee checks it.)
std::string control_problem(const ControlMsg& c);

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

// agent_id an identifier; z one entry per option of the vehicle (`options`,
// the scenario's), and z, the attention and the PoI finite and within
// kMaxOpinionMagnitude, kMaxAttentionMagnitude and kMaxPoiMagnitude.
std::string opinion_problem(const OpinionMsg& o, int options);

// A subgame's solution as one agent publishes it for the others (shared
// subgame solving, episode/shared_solving.hpp): the nominal plan, the value
// models and the costs of SubgameSolution, flattened (Eigen's column order).
// Bounded like the IDL's sequences: games of at most kMaxSharedPlayers
// players (joint state 4 n) and horizons of at most kMaxHorizon stages fit.
inline constexpr int kMaxSharedPlayers = 6;
inline constexpr int kMaxSolutionDoubles = 8192;  // xs, us, Z0, Z1
inline constexpr int kMaxSolutionZeta = 256;      // zeta0, zeta1
inline constexpr int kMaxSolutionError = 128;     // characters of `error`

struct SolutionMsg {
  std::string agent_id;
  int vehicle = 0;  // 1-based: the solver's vehicle
  unsigned long long episode = 0;
  long long step = 0;  // k: solved from x_k
  std::string scenario_digest;
  int subgame = 0;           // 0-based combination index (OptionLayout order)
  std::vector<int> options;  // that combination, l_i per vehicle, 1-based
  bool ok = false;
  std::string error;
  int iterations = 0;
  int horizon = 0;                   // K
  std::vector<double> xs;            // x_0 .. x_K, (K + 1) * 4 n
  std::vector<double> us;            // u_0 .. u_{K-1}, K * 2 n
  std::vector<double> cost;          // per player, n
  double social_cost = 0.0;          // their sum, as the solver formed it
  std::vector<double> Z0, Z1;        // per player a (4 n)^2 matrix, n * 16 n^2
  std::vector<double> zeta0, zeta1;  // per player a 4 n vector, 4 n^2
};

// agent_id an identifier, scenario_digest and error within their bounds.
// (Its sizes and numbers are the game's: decode_solution checks them,
// episode/shared_solving.hpp.)
std::string solution_problem(const SolutionMsg& m);

}  // namespace og
