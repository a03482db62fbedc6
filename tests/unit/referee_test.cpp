// The world's referee without a transport: which samples it accepts, and
// what each step gets when something is missing.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "world/referee.hpp"

#include "support.hpp"

namespace og::world {
namespace {

using test::load_shipped;

// An endpoint `entity` of participant `participant` (a DDS GUID: the first
// 12 bytes the participant, the last 4 the entity).
EndpointKey key(std::uint8_t participant, std::uint8_t entity = 1) {
  EndpointKey k{};
  k.fill(participant);
  k[15] = entity;
  return k;
}

AnnouncementMsg announcement(const Scenario& s, const std::string& id, int vehicle) {
  AnnouncementMsg a;
  a.agent_id = id;
  a.vehicle = vehicle;
  a.kind = kAgentGinod;
  a.policy = kPolicyL0;
  a.publishes_opinion = true;
  a.scenario_digest = scenario_digest(s);
  a.idl_version = 1;
  return a;
}

ControlMsg control(const std::string& id, int vehicle, unsigned long long ep, int k, double a,
                   double d) {
  ControlMsg c;
  c.agent_id = id;
  c.vehicle = vehicle;
  c.episode = ep;
  c.step = k;
  c.accel = a;
  c.steer = d;
  return c;
}

OpinionMsg opinion(const std::string& id, int vehicle, unsigned long long ep, long long k,
                   std::vector<double> z, double lambda = 0.0) {
  OpinionMsg o;
  o.agent_id = id;
  o.vehicle = vehicle;
  o.episode = ep;
  o.step = k;
  o.z = std::move(z);
  o.lambda = lambda;
  return o;
}

TEST(Referee, AcceptsTheOwnersControlWithinItsOwnBox) {
  Scenario s = load_shipped("e1_homogeneous.yaml");
  s.vehicles[1].dynamics.delta_max = 0.05;  // car 2's box is narrower
  Referee r(s, true, 1);
  r.begin_episode(7);
  r.on_announcement(announcement(s, "a1", 1), 0, key(1), key(2));
  r.on_announcement(announcement(s, "a2", 2), 1, key(3), key(4));
  EXPECT_TRUE(r.all_joined());
  r.on_control(control("a1", 1, 7, 0, 0.5, 0.08), 0, key(2, 7));
  r.on_control(control("a2", 2, 7, 0, 0.5, 0.08), 1, key(4, 7));  // outside car 2's box
  EXPECT_EQ(r.counters().rejected_samples, 1);
  const VehicleInput in1 = r.input_for(0, 0);
  ASSERT_TRUE(in1.u.has_value());
  EXPECT_EQ(*in1.u, VehControl(0.5, 0.08));
  EXPECT_FALSE(r.input_for(1, 0).u.has_value());  // the step falls back for car 2
}

TEST(Referee, RecordsTheSafetyActionAndRefusesAnUnknownCode) {
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  Referee r(s, true, 1);
  r.begin_episode(7);
  r.on_announcement(announcement(s, "a1", 1), 0, key(1), key(2));
  r.on_announcement(announcement(s, "a2", 2), 1, key(3), key(4));
  ControlMsg bad = control("a1", 1, 7, 0, 0.5, 0.0);
  bad.safety_action = 77;  // no such code
  r.on_control(bad, 0, key(2, 7));
  EXPECT_EQ(r.counters().rejected_samples, 1);
  EXPECT_FALSE(r.input_for(0, 0).u.has_value());
  ControlMsg good = control("a1", 1, 7, 0, 0.5, 0.0);
  good.safety_action = 4;  // replaced by a control after which only braking is safe
  r.on_control(good, 0, key(2, 7));
  ControlMsg none = control("a2", 2, 7, 0, 0.5, 0.0);  // kSafetyNotReported
  r.on_control(none, 1, key(4, 7));
  EXPECT_EQ(r.counters().rejected_samples, 1);
  EXPECT_EQ(r.input_for(0, 0).safety, 4);
  EXPECT_EQ(r.input_for(1, 0).safety, -1);
}

TEST(Referee, RejectsWhatIsNotTheOwnersOrNotThisStep) {
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  Referee r(s, true, 1);
  r.begin_episode(7);
  r.on_announcement(announcement(s, "a1", 1), 0, key(1), key(2));
  r.on_control(control("nobody", 1, 7, 0, 0, 0), 0, key(9));  // unknown id
  r.on_control(control("a1", 1, 8, 0, 0, 0), 0, key(2, 7));   // another episode
  r.on_control(control("a1", 1, 7, 3, 0, 0), 0, key(2, 7));   // a future step
  r.on_control(control("a1", 1, 7, 0, std::nan(""), 0), 0, key(2, 7));
  r.on_control(control("a1", 1, 7, 0, 0, 0), 1, key(2, 7));  // from car 2's partition
  EXPECT_EQ(r.counters().rejected_samples, 5);
  // a second agent claiming a driven vehicle waits, and takes over once the
  // owner is gone
  r.on_announcement(announcement(s, "b1", 1), 0, key(5), key(6));
  EXPECT_EQ(r.slot(0).agent_id, "a1");
  r.on_agent_gone(0, key(2), true);
  EXPECT_EQ(r.slot(0).agent_id, "b1");
  // another scenario digest is refused
  AnnouncementMsg other = announcement(s, "c2", 2);
  other.scenario_digest = "0000000000000000";
  r.on_announcement(other, 1, key(7), key(8));
  EXPECT_FALSE(r.all_joined());
}

// An announcement whose own fields are not well formed (episode/messages.hpp
// announcement_problem) takes no vehicle, however free the vehicle is.
TEST(Referee, AnAnnouncementWithAnUnknownKindOrPolicyOrABadIdTakesNoVehicle) {
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  Referee r(s, true, 1);
  r.begin_episode(7);
  AnnouncementMsg a = announcement(s, "intruder", 2);
  a.kind = 99;
  a.policy = 77;
  r.on_announcement(a, 1, key(1), key(2));
  a = announcement(s, "intruder-policy", 2);
  a.policy = 77;
  r.on_announcement(a, 1, key(3), key(4));
  a = announcement(s, "", 2);
  r.on_announcement(a, 1, key(5), key(6));
  a = announcement(s, std::string(65, 'x'), 2);
  r.on_announcement(a, 1, key(7), key(8));
  a = announcement(s, "car2\nvehicle 1: agent 'x' joined", 2);
  r.on_announcement(a, 1, key(9), key(10));
  a = announcement(s, "intruder-version", 2);
  a.software_version = "v\x1b]0;owned\x07";
  r.on_announcement(a, 1, key(11), key(12));
  EXPECT_EQ(r.counters().rejected_samples, 6);
  EXPECT_EQ(r.slot(1).agent_id, "");
  EXPECT_EQ(r.missing_vehicles(), (std::vector<int>{1, 2}));
  // the same vehicle, well announced, is taken
  r.on_announcement(announcement(s, "car2", 2), 1, key(13), key(14));
  EXPECT_EQ(r.slot(1).agent_id, "car2");
}

// The state names the sharers of the subgames: GiNOD agents that announced
// so, while they drive; an external agent's claim to solve is ignored.
TEST(Referee, OnlyDrivingGinodAgentsShareTheSubgames) {
  const Scenario s = load_shipped("three_cars.yaml");
  Referee r(s, false, 1);
  r.begin_episode(7);
  AnnouncementMsg a1 = announcement(s, "a1", 1), a2 = announcement(s, "a2", 2),
                  a3 = announcement(s, "a3", 3);
  a1.solves_subgames = true;
  a2.solves_subgames = false;  // e.g. --shared-solving off
  a3.solves_subgames = true;
  a3.kind = kAgentExternal;  // an external agent
  a3.policy = kPolicyOther;
  a3.publishes_opinion = false;
  r.on_announcement(a1, 0, key(1), key(2));
  r.on_announcement(a2, 1, key(3), key(4));
  r.on_announcement(a3, 2, key(5), key(6));
  EXPECT_TRUE(r.slot(0).solves_subgames);
  EXPECT_FALSE(r.slot(1).solves_subgames);
  EXPECT_FALSE(r.slot(2).solves_subgames);
  r.on_agent_gone(0, key(2), true);
  EXPECT_FALSE(r.slot(0).solves_subgames);  // gone: no longer a sharer
}

TEST(Referee, StepCompleteNeedsEveryControlAndOpinion) {
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  Referee r(s, true, 1);
  r.begin_episode(7);
  r.on_announcement(announcement(s, "a1", 1), 0, key(1), key(2));
  r.on_announcement(announcement(s, "a2", 2), 1, key(3), key(4));
  EXPECT_FALSE(r.step_complete(0));
  r.on_control(control("a1", 1, 7, 0, 0, 0), 0, key(2, 7));
  r.on_control(control("a2", 2, 7, 0, 0, 0), 1, key(4, 7));
  EXPECT_FALSE(r.step_complete(0));  // the opinions for step 1 are missing
  for (int v = 1; v <= 2; ++v) {
    OpinionMsg o = opinion(v == 1 ? "a1" : "a2", v, 7, 1, {0.1, -0.1}, 0.2);
    o.poi = 1.5;
    r.on_opinion(o, v - 1, key(v == 1 ? 2 : 4, 8));
  }
  EXPECT_TRUE(r.step_complete(0));
  const VehicleInput in = r.input_for(1, 0);
  ASSERT_TRUE(in.next.has_value());
  EXPECT_EQ(in.next->poi, 1.5);
}

TEST(Referee, OpinionsOnlyForStepsKAndKPlusOneAndInRange) {
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  Referee r(s, true, 1);
  r.begin_episode(7);
  r.on_announcement(announcement(s, "a1", 1), 0, key(1), key(2));
  r.set_step(5);
  auto send = [&](long long step, double z, double lambda) {
    r.on_opinion(opinion("a1", 1, 7, step, {z, -z}, lambda), 0, key(2, 5));
  };
  send(2147483647, 0.1, 0.1);  // far future: never resumed from
  send(7, 0.1, 0.1);
  send(4, 0.1, 0.1);    // passed
  send(6, 1e300, 0.1);  // magnitudes no dynamics produce
  send(6, 0.1, 1e300);
  EXPECT_EQ(r.counters().rejected_samples, 5);
  EXPECT_EQ(r.counters().invalid_opinions, 2) << "the owner's, for a step it may still send";
  EXPECT_FALSE(r.slot(0).own.has_value());
  send(6, 0.3, 0.2);  // k + 1, but forfeited by the invalid ones: not taken
  send(5, 0.2, 0.2);  // k: accepted
  EXPECT_EQ(r.counters().rejected_samples, 5);
  ASSERT_TRUE(r.slot(0).own.has_value());
  EXPECT_EQ(r.slot(0).own_step, 5);
  EXPECT_EQ(r.slot(0).own->z(0), 0.2);
}

// An owner's invalid opinion (wrong size, NaN, Inf, out of range) is its
// vehicle's opinion missing for that step at once: the step does not wait
// for it, a later sample for the step is not taken, and the summary can
// name the sender. A valid one already in stays.
TEST(Referee, AnOwnersInvalidOpinionIsItsVehiclesOpinionMissingAtOnce) {
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<std::vector<double>> bad = {
      {0.1}, {std::nan(""), 0.0}, {inf, 0.0}, {1e308, 0.0}, {0.1, -0.1, 0.0}};
  for (const std::vector<double>& z : bad) {
    SCOPED_TRACE(testing::PrintToString(z));
    Referee r(s, true, 1);
    r.begin_episode(7);
    r.on_announcement(announcement(s, "a1", 1), 0, key(1), key(2));
    r.on_announcement(announcement(s, "a2", 2), 1, key(3), key(4));
    auto send = [&](int v, long long step, std::vector<double> zz) {
      r.on_opinion(opinion(v == 1 ? "a1" : "a2", v, 7, step, std::move(zz), 0.2), v - 1,
                   key(v == 1 ? 2 : 4, 8));
    };
    int publishers = 0;
    send(1, 0, {0.0, 0.0});
    EXPECT_FALSE(r.ready(publishers)) << "car 2's opinion for step 0 is waited for";
    send(2, 0, z);
    EXPECT_TRUE(r.ready(publishers)) << "car 2 forfeited step 0";
    r.on_control(control("a1", 1, 7, 0, 0, 0), 0, key(2, 7));
    r.on_control(control("a2", 2, 7, 0, 0, 0), 1, key(4, 7));
    send(1, 1, {0.1, -0.1});
    EXPECT_FALSE(r.step_complete(0));
    send(2, 1, z);
    EXPECT_TRUE(r.step_complete(0)) << "car 2's opinion for step 1 is not waited for";
    send(2, 1, {0.3, -0.3});  // too late: the step's opinion stays missing
    EXPECT_FALSE(r.input_for(1, 0).next.has_value());
    EXPECT_TRUE(r.input_for(0, 0).next.has_value());
    // a valid opinion first: an invalid one after it changes nothing
    send(1, 1, z);
    EXPECT_TRUE(r.input_for(0, 0).next.has_value());
    EXPECT_EQ(r.counters().invalid_opinions, 3);
    ASSERT_EQ(r.invalid_opinions().size(), 2u);
    EXPECT_EQ(r.invalid_opinions()[1].agent, "a2");
    EXPECT_EQ(r.invalid_opinions()[1].count, 2);
    EXPECT_EQ(r.invalid_opinions()[0].count, 1);
    // the same values signed by car 2's agent from another participant:
    // rejected, and nothing forfeited for car 2
    r.on_opinion(opinion("a2", 2, 7, 1, z), 1, key(9, 8));
    EXPECT_EQ(r.invalid_opinions()[1].count, 2);
    r.begin_episode(8);
    EXPECT_EQ(r.invalid_opinions()[1].count, 0) << "counted per episode";
  }
}

// Initial opinions heard before their announcement are kept for it; a flood
// under made-up ids from one participant keeps one of them, not all, and
// cannot push out the real agent's opinion in the same partition.
TEST(Referee, EarlyOpinionsAreKeptPerParticipantUnderAFlood) {
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  Referee r(s, true, 1);
  r.begin_episode(7);
  r.set_joining(true);
  auto initial = [&](const std::string& id, int vehicle, std::uint8_t participant) {
    r.on_opinion(opinion(id, vehicle, 7, 0, {0.0, 0.0}, 0.1), vehicle - 1, key(participant, 8));
  };
  for (int i = 0; i < 500; ++i) initial("made-up-" + std::to_string(i), 2, 9);
  initial("a2", 2, 4);  // car 2's agent, its announcement still on the way
  r.on_announcement(announcement(s, "a1", 1), 0, key(1), key(2));
  r.on_announcement(announcement(s, "a2", 2), 1, key(3), key(4));
  int publishers = 0;
  // all joined; what the world still waits for (its join timeout says so)
  EXPECT_FALSE(r.ready(publishers));
  EXPECT_TRUE(r.missing_vehicles().empty());
  EXPECT_EQ(r.missing_first_opinions(), std::vector<int>{1});
  initial("a1", 1, 2);
  EXPECT_TRUE(r.ready(publishers));
  EXPECT_EQ(publishers, 2);
  EXPECT_TRUE(r.missing_first_opinions().empty());
}

TEST(Referee, AFloodOfBadSamplesIsCountedButNotAllLogged) {
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  Referee r(s, true, 1);
  r.begin_episode(7);
  for (int i = 0; i < 1000; ++i) r.on_control(control("nobody", 1, 7, 0, 0, 0), 0, key(9));
  EXPECT_EQ(r.counters().rejected_samples, 1000);
  // within one second at most kRejectionLogsPerSecond lines
  EXPECT_GE(r.counters().rejection_logs_suppressed, 1000 - 2 * kRejectionLogsPerSecond);
  EXPECT_LT(r.counters().rejection_logs_suppressed, 1000);
}

TEST(Referee, IdentityIsTheAnnouncingParticipantNotThePayload) {
  // another process that copies the owner's agent_id (it is in every world
  // state) can neither drive the vehicle nor take its liveliness over
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  Referee r(s, true, 1);
  r.begin_episode(7);
  r.on_announcement(announcement(s, "a1", 1), 0, key(1), key(2));
  r.on_control(control("a1", 1, 7, 0, -2.0, 0.1), 0, key(66, 3));  // the hijacker
  EXPECT_EQ(r.counters().rejected_samples, 1);
  EXPECT_FALSE(r.input_for(0, 0).u.has_value());
  r.on_control(control("a1", 1, 7, 0, 0.5, 0.0), 0, key(2, 3));  // the owner's control writer
  ASSERT_TRUE(r.input_for(0, 0).u.has_value());
  EXPECT_EQ(*r.input_for(0, 0).u, VehControl(0.5, 0.0));
  // the kick: an announcement of the same id from another participant is
  // refused, and that participant's death does not unseat the owner
  r.on_announcement(announcement(s, "a1", 1), 0, key(1), key(66, 9));
  EXPECT_EQ(r.counters().rejected_samples, 2);
  r.on_agent_gone(0, key(66, 9), true);
  EXPECT_EQ(r.slot(0).agent_id, "a1");
  // a forged opinion for vehicle 1 is refused too
  r.on_opinion(opinion("a1", 1, 7, 1, {50.0, -50.0}), 0, key(66, 4));
  EXPECT_EQ(r.counters().rejected_samples, 3);
  // once the owner is gone, a restarted agent with the same id may announce
  r.on_agent_gone(0, key(2), true);
  r.on_announcement(announcement(s, "a1", 1), 0, key(5), key(6));
  EXPECT_EQ(r.slot(0).agent_id, "a1");
  r.on_control(control("a1", 1, 7, 0, 0.2, 0.0), 0, key(6, 3));
  EXPECT_EQ(*r.input_for(0, 0).u, VehControl(0.2, 0.0));
}

// A paused agent's liveliness returns: it drives its vehicle again if the
// vehicle is free, and waits behind the agent that took it over otherwise.
TEST(Referee, AnAgentWhoseLivelinessReturnsIsReadmittedOrQueued) {
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  Referee r(s, false, 1);
  r.begin_episode(7);
  r.on_announcement(announcement(s, "a1", 1), 0, key(1), key(2));
  r.on_announcement(announcement(s, "a2", 2), 1, key(3), key(4));
  r.on_agent_gone(1, key(4), true);  // a2 paused past its lease
  EXPECT_EQ(r.slot(1).agent_id, "");
  r.on_agent_back(1, key(9));  // somebody else's writer: nothing
  EXPECT_EQ(r.slot(1).agent_id, "");
  r.on_agent_back(1, key(4));
  EXPECT_EQ(r.slot(1).agent_id, "a2");
  r.on_control(control("a2", 2, 7, 0, 0.5, 0.0), 1, key(4, 7));
  EXPECT_TRUE(r.input_for(1, 0).u.has_value());

  // gone again, and a standby takes the vehicle: a2 waits behind it
  r.on_announcement(announcement(s, "b2", 2), 1, key(5), key(6));  // queued while a2 drives
  r.on_agent_gone(1, key(4), true);
  EXPECT_EQ(r.slot(1).agent_id, "b2");
  r.on_agent_back(1, key(4));
  EXPECT_EQ(r.slot(1).agent_id, "b2");
  r.on_agent_gone(1, key(6), true);  // b2 gone: a2, back and waiting, drives
  EXPECT_EQ(r.slot(1).agent_id, "a2");
}

}  // namespace
}  // namespace og::world
