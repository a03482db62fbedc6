// episode/messages.hpp: each sample type's check of its own fields accepts
// a well-formed sample, and refuses each enum and string field past its
// bound, naming the field and the value.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "episode/messages.hpp"

namespace og {
namespace {

using ::testing::HasSubstr;

const std::string k64(64, 'a'), k65(65, 'a');

AnnouncementMsg good_announcement() {
  AnnouncementMsg a;
  a.agent_id = "car1-host-4711";
  a.vehicle = 1;
  a.kind = kAgentGinod;
  a.policy = kPolicyL1;
  a.publishes_opinion = true;
  a.scenario_digest = "0123456789abcdef";
  a.software_version = "opinion-game 0.1";
  a.idl_version = 4;
  return a;
}

TEST(AnnouncementProblem, AcceptsEveryKnownKindAndPolicyAndTheBounds) {
  EXPECT_EQ(announcement_problem(good_announcement()), "");
  for (long long kind : {kAgentGinod, kAgentExternal}) {
    for (long long policy : {kPolicyL0, kPolicyL1, kPolicyOther}) {
      AnnouncementMsg a = good_announcement();
      a.kind = kind;
      a.policy = policy;
      EXPECT_EQ(announcement_problem(a), "") << kind << " " << policy;
    }
  }
  AnnouncementMsg a = good_announcement();
  a.agent_id = k64;
  a.scenario_digest = std::string(32, 'f');
  a.software_version = std::string(32, 'v');
  EXPECT_EQ(announcement_problem(a), "");
  a.software_version = "";
  EXPECT_EQ(announcement_problem(a), "");
}

TEST(AnnouncementProblem, NamesAnUnknownKindOrPolicy) {
  AnnouncementMsg a = good_announcement();
  a.kind = 99;
  a.policy = 77;
  EXPECT_THAT(announcement_problem(a), HasSubstr("kind 99 is not a known AgentKind"));
  a.kind = 2;
  EXPECT_THAT(announcement_problem(a), HasSubstr("kind 2 is not"));
  a.kind = kAgentExternal;
  EXPECT_THAT(announcement_problem(a), HasSubstr("policy 77 is not a known PolicyKind"));
  a.policy = 3;
  EXPECT_THAT(announcement_problem(a), HasSubstr("policy 3 is not"));
  a.policy = -1;
  EXPECT_THAT(announcement_problem(a), HasSubstr("policy -1 is not"));
}

TEST(AnnouncementProblem, NamesEachStringPastItsBound) {
  AnnouncementMsg a = good_announcement();
  a.agent_id = k65;
  EXPECT_THAT(announcement_problem(a), HasSubstr("agent_id has 65 characters, more than 64"));
  a.agent_id = "";
  EXPECT_THAT(announcement_problem(a), HasSubstr("agent_id is empty"));
  a.agent_id = "car1\r\nvehicle 2: agent 'x' joined";
  EXPECT_THAT(announcement_problem(a), HasSubstr("agent_id 'car1\\x0d\\x0avehicle"));
  a = good_announcement();
  a.scenario_digest = std::string(33, 'f');
  EXPECT_THAT(announcement_problem(a), HasSubstr("scenario_digest has 33 characters"));
  a.scenario_digest = "";
  EXPECT_THAT(announcement_problem(a), HasSubstr("scenario_digest is empty"));
  a = good_announcement();
  a.software_version = std::string(33, 'v');
  EXPECT_THAT(announcement_problem(a), HasSubstr("software_version has 33 characters"));
  a.software_version = "v1\x1b[31m";
  EXPECT_THAT(announcement_problem(a), HasSubstr("software_version"));
}

StateMsg good_state(int vehicles) {
  StateMsg st;
  st.world_id = "world-host-1";
  st.episode = 7;
  st.scenario_digest = "0123456789abcdef";
  st.x.assign(4 * vehicles, 0.0);
  st.slots.resize(vehicles);
  st.slots[0].agent_id = "car1";
  st.slots[0].z = {0.1, -0.1};
  st.status = EpisodeStatus::Running;
  st.status_code = 1;
  return st;
}

TEST(StateProblem, AcceptsAWellFormedStateAndTheBounds) {
  EXPECT_EQ(state_problem(good_state(2)), "");
  StateMsg st = good_state(static_cast<int>(kMaxSlots));
  st.world_id = k64;
  st.status_reason = std::string(128, 'r');
  st.slots[1].agent_id = k64;
  st.slots[1].z.assign(kMaxOpinionEntries, 0.0);
  st.slots[1].own_z.assign(kMaxOpinionEntries, 0.0);
  EXPECT_EQ(state_problem(st), "");
}

TEST(StateProblem, NamesEachFieldPastItsBound) {
  StateMsg st = good_state(2);
  st.world_id = k65;
  EXPECT_THAT(state_problem(st), HasSubstr("world_id has 65 characters, more than 64"));
  st.world_id = "";
  EXPECT_THAT(state_problem(st), HasSubstr("world_id is empty"));
  st = good_state(2);
  st.status = EpisodeStatus::Unknown;
  st.status_code = 9;
  EXPECT_THAT(state_problem(st), HasSubstr("status 9 is not a known EpisodeStatus"));
  st = good_state(2);
  st.status_reason = std::string(129, 'r');
  EXPECT_THAT(state_problem(st), HasSubstr("status_reason has 129 characters"));
  st.status_reason = "aborted\nrejected: everything";
  EXPECT_THAT(state_problem(st), HasSubstr("status_reason"));
  st = good_state(2);
  st.scenario_digest = std::string(33, 'd');
  EXPECT_THAT(state_problem(st), HasSubstr("scenario_digest has 33 characters"));
  st = good_state(2);
  st.slots[1].agent_id = "car 2";
  EXPECT_THAT(state_problem(st), HasSubstr("slots[1].agent_id 'car 2'"));
  st = good_state(2);
  st.slots[0].own_z.assign(kMaxOpinionEntries + 1, 0.0);
  EXPECT_THAT(state_problem(st), HasSubstr("slots[0].z or own_z has more than 16"));
  st = good_state(static_cast<int>(kMaxSlots) + 1);
  EXPECT_THAT(state_problem(st), HasSubstr("at most 64 vehicles"));
  st = good_state(2);
  st.x.resize(7);
  EXPECT_THAT(state_problem(st), HasSubstr("7 state numbers"));
}

ControlMsg good_control() {
  ControlMsg c;
  c.agent_id = "car1";
  c.vehicle = 1;
  c.accel = 0.5;
  c.steer = -0.05;
  return c;
}

TEST(StateScenarioProblem, NamesAWrongVehicleCountOrANonFiniteNumber) {
  StateMsg st = good_state(2);
  EXPECT_EQ(state_scenario_problem(st, 2), "");
  EXPECT_EQ(state_scenario_problem(st, 3), "world state has 2 vehicles, the scenario 3");
  st.x[6] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(state_scenario_problem(st, 2), "world state holds a non-finite number");
  st.x[6] = std::nan("");
  EXPECT_EQ(state_scenario_problem(st, 2), "world state holds a non-finite number");
}

TEST(ControlProblem, AcceptsEveryKnownSafetyAction) {
  ControlMsg c = good_control();
  EXPECT_EQ(control_problem(c), "");
  for (int a = 0; a <= 6; ++a) {
    c.safety_action = a;
    EXPECT_EQ(control_problem(c), "") << a;
  }
  c.safety_action = kSafetyNotReported;
  EXPECT_EQ(control_problem(c), "");
}

TEST(ControlProblem, NamesEachBadField) {
  ControlMsg c = good_control();
  c.safety_action = 7;
  EXPECT_THAT(control_problem(c), HasSubstr("safety_action 7 is not a known code (0-6, or 255"));
  c.safety_action = 254;
  EXPECT_THAT(control_problem(c), HasSubstr("safety_action 254"));
  c = good_control();
  c.accel = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(control_problem(c), HasSubstr("accel is not finite (nan)"));
  c = good_control();
  c.steer = -std::numeric_limits<double>::infinity();
  EXPECT_THAT(control_problem(c), HasSubstr("steer is not finite (-inf)"));
  c = good_control();
  c.agent_id = k65;
  EXPECT_THAT(control_problem(c), HasSubstr("agent_id has 65 characters"));
}

OpinionMsg good_opinion() {
  OpinionMsg o;
  o.agent_id = "car2";
  o.vehicle = 2;
  o.z = {0.3, -0.3};
  o.lambda = 1.0;
  o.poi = 1.0;
  return o;
}

TEST(OpinionProblem, AcceptsTheBoundsThemselves) {
  EXPECT_EQ(opinion_problem(good_opinion(), 2), "");
  OpinionMsg o = good_opinion();
  o.z = {kMaxOpinionMagnitude, -kMaxOpinionMagnitude};
  o.lambda = -kMaxAttentionMagnitude;
  o.poi = kMaxPoiMagnitude;
  EXPECT_EQ(opinion_problem(o, 2), "");
}

TEST(OpinionProblem, NamesEachBadNumberAndTheSize) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  OpinionMsg o = good_opinion();
  EXPECT_THAT(opinion_problem(o, 3), HasSubstr("z has 2 entries, the vehicle has 3 options"));
  o.z = {0.0, nan};
  EXPECT_THAT(opinion_problem(o, 2), HasSubstr("z[1] is not finite (nan)"));
  o.z = {std::nextafter(kMaxOpinionMagnitude, 2e3), 0.0};
  EXPECT_THAT(opinion_problem(o, 2),
              HasSubstr("z[0] = 1000.0000000000001 is out of range (|z[0]| <= 1000)"));
  o = good_opinion();
  o.lambda = std::numeric_limits<double>::infinity();
  EXPECT_THAT(opinion_problem(o, 2), HasSubstr("attention is not finite (inf)"));
  o.lambda = -1001;
  EXPECT_THAT(opinion_problem(o, 2), HasSubstr("attention = -1001 is out of range"));
  o = good_opinion();
  o.poi = nan;
  EXPECT_THAT(opinion_problem(o, 2), HasSubstr("poi is not finite"));
  o.poi = 1.5e6;
  EXPECT_THAT(opinion_problem(o, 2), HasSubstr("poi = 1500000 is out of range"));
  o = good_opinion();
  o.agent_id = "";
  EXPECT_THAT(opinion_problem(o, 2), HasSubstr("agent_id is empty"));
}

TEST(SolutionProblem, NamesEachStringPastItsBound) {
  SolutionMsg m;
  m.agent_id = "car1";
  m.scenario_digest = "0123456789abcdef";
  m.error = std::string(128, 'e');
  EXPECT_EQ(solution_problem(m), "");
  m.error = std::string(129, 'e');
  EXPECT_THAT(solution_problem(m), HasSubstr("error has 129 characters, more than 128"));
  m.error = "line 1\nline 2";
  EXPECT_THAT(solution_problem(m), HasSubstr("error 'line 1\\x0aline 2' holds a control"));
  m.error = "";
  m.scenario_digest = std::string(33, 'd');
  EXPECT_THAT(solution_problem(m), HasSubstr("scenario_digest has 33"));
  m.scenario_digest = "d";
  m.agent_id = k65;
  EXPECT_THAT(solution_problem(m), HasSubstr("agent_id has 65"));
}

}  // namespace
}  // namespace og
