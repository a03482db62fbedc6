// The checks of the samples' own fields (episode/messages.hpp): one per
// sample type, used by every receiver.
#include "episode/messages.hpp"

#include <charconv>
#include <cmath>
#include <utility>

#include "planning/safety_filter.hpp"
#include "util/text.hpp"

namespace og {
namespace {

// "" when the first problem of `checks` is none; else that problem.
template <class... S>
std::string first(S&&... checks) {
  std::string out;
  ((out.empty() ? (void)(out = std::forward<S>(checks)) : (void)0), ...);
  return out;
}

// The shortest text that reads back as v (so a value just past a bound
// does not show as the bound).
std::string number(double v) {
  char buf[40];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// A number that must be finite and at most `bound` in magnitude.
std::string magnitude_problem(const std::string& field, double v, double bound) {
  if (!std::isfinite(v)) return field + " is not finite (" + number(v) + ")";
  if (std::abs(v) > bound) {
    return field + " = " + number(v) + " is out of range (|" + field + "| <= " + number(bound) +
           ")";
  }
  return "";
}

}  // namespace

std::string announcement_problem(const AnnouncementMsg& a) {
  if (auto why = id_problem("agent_id", a.agent_id, kMaxIdChars); !why.empty()) return why;
  if (a.kind != kAgentGinod && a.kind != kAgentExternal) {
    return "kind " + std::to_string(a.kind) +
           " is not a known AgentKind (0 AGENT_GINOD, 1 AGENT_EXTERNAL)";
  }
  if (a.policy != kPolicyL0 && a.policy != kPolicyL1 && a.policy != kPolicyOther) {
    return "policy " + std::to_string(a.policy) +
           " is not a known PolicyKind (0 POLICY_L0, 1 POLICY_L1, 2 POLICY_OTHER)";
  }
  return first(id_problem("scenario_digest", a.scenario_digest, kMaxDigestChars),
               text_problem("software_version", a.software_version, kMaxVersionChars));
}

std::string state_problem(const StateMsg& st) {
  if (auto why = id_problem("world_id", st.world_id, kMaxIdChars); !why.empty()) return why;
  if (st.status == EpisodeStatus::Unknown) {
    return "status " + (st.status_code >= 0 ? std::to_string(st.status_code) : "?") +
           " is not a known EpisodeStatus (0 WAITING, 1 RUNNING, 2 FINISHED, 3 ABORTED)";
  }
  if (auto why = first(id_problem("scenario_digest", st.scenario_digest, kMaxDigestChars),
                       text_problem("status_reason", st.status_reason, kMaxReasonChars));
      !why.empty()) {
    return why;
  }
  // (how many vehicles the scenario has, each receiver checks)
  if (st.x.size() % 4 != 0 || st.x.size() / 4 > kMaxSlots || st.slots.size() > kMaxSlots) {
    return "vehicles and slots: " + std::to_string(st.x.size()) + " state numbers and " +
           std::to_string(st.slots.size()) + " slots (4 numbers a vehicle, at most " +
           std::to_string(kMaxSlots) + " vehicles)";
  }
  for (std::size_t i = 0; i < st.slots.size(); ++i) {
    const SlotMsg& sl = st.slots[i];
    const std::string slot = "slots[" + std::to_string(i) + "].";
    if (!sl.agent_id.empty()) {
      if (auto why = id_problem(slot + "agent_id", sl.agent_id, kMaxIdChars); !why.empty()) {
        return why;
      }
    }
    if (sl.z.size() > kMaxOpinionEntries || sl.own_z.size() > kMaxOpinionEntries) {
      return slot + "z or own_z has more than " + std::to_string(kMaxOpinionEntries) + " entries";
    }
  }
  return "";
}

std::string control_problem(const ControlMsg& c) {
  if (auto why = id_problem("agent_id", c.agent_id, kMaxIdChars); !why.empty()) return why;
  if (!std::isfinite(c.accel)) return "accel is not finite (" + number(c.accel) + ")";
  if (!std::isfinite(c.steer)) return "steer is not finite (" + number(c.steer) + ")";
  if (c.safety_action != kSafetyNotReported &&
      (c.safety_action < 0 || c.safety_action >= kSafetyActions)) {
    return "safety_action " + std::to_string(c.safety_action) + " is not a known code (0-" +
           std::to_string(kSafetyActions - 1) + ", or " + std::to_string(kSafetyNotReported) +
           " for none)";
  }
  return "";
}

std::string opinion_problem(const OpinionMsg& o, int options) {
  if (auto why = id_problem("agent_id", o.agent_id, kMaxIdChars); !why.empty()) return why;
  if (static_cast<int>(o.z.size()) != options) {
    return "z has " + std::to_string(o.z.size()) + " entries, the vehicle has " +
           std::to_string(options) + " options";
  }
  for (std::size_t j = 0; j < o.z.size(); ++j) {
    if (auto why = magnitude_problem("z[" + std::to_string(j) + "]", o.z[j], kMaxOpinionMagnitude);
        !why.empty()) {
      return why;
    }
  }
  return first(magnitude_problem("attention", o.lambda, kMaxAttentionMagnitude),
               magnitude_problem("poi", o.poi, kMaxPoiMagnitude));
}

std::string state_scenario_problem(const StateMsg& st, int vehicles) {
  if (st.x.size() != 4 * static_cast<std::size_t>(vehicles)) {
    return "world state has " + std::to_string(st.x.size() / 4) + " vehicles, the scenario " +
           std::to_string(vehicles);
  }
  for (const double v : st.x) {
    if (!std::isfinite(v)) return "world state holds a non-finite number";
  }
  return "";
}

std::string solution_problem(const SolutionMsg& m) {
  return first(id_problem("agent_id", m.agent_id, kMaxIdChars),
               id_problem("scenario_digest", m.scenario_digest, kMaxDigestChars),
               text_problem("error", m.error, static_cast<std::size_t>(kMaxSolutionError)));
}

}  // namespace og
