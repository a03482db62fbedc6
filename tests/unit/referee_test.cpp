// The world's referee without a transport: which samples it accepts, and
// what each step gets when something is missing.
#include <gtest/gtest.h>

#include "world/referee.hpp"

namespace og::world {
namespace {

Scenario load(const std::string& file) {
  return load_scenario_file(std::string(OG_SOURCE_DIR) + "/deploy/scenarios/" + file);
}

EndpointKey key(std::uint8_t b) {
  EndpointKey k{};
  k.fill(b);
  return k;
}

AnnouncementMsg announcement(const Scenario& s, const std::string& id, int vehicle) {
  return AnnouncementMsg{id, vehicle, true, true, scenario_digest(s), 1};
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

TEST(Referee, AcceptsTheOwnersControlWithinItsOwnBox) {
  Scenario s = load("e1_homogeneous.yaml");
  s.vehicles[1].dynamics.delta_max = 0.05;  // car 2's box is narrower
  Referee r(s, true, 1);
  r.begin_episode(7);
  r.on_announcement(announcement(s, "a1", 1), 0, key(1), key(2));
  r.on_announcement(announcement(s, "a2", 2), 1, key(3), key(4));
  EXPECT_TRUE(r.all_joined());
  r.on_control(control("a1", 1, 7, 0, 0.5, 0.08), 0);
  r.on_control(control("a2", 2, 7, 0, 0.5, 0.08), 1);  // outside car 2's box
  EXPECT_EQ(r.counters().rejected_samples, 1);
  const VehicleInput in1 = r.input_for(0, 0);
  ASSERT_TRUE(in1.u.has_value());
  EXPECT_EQ(*in1.u, VehControl(0.5, 0.08));
  EXPECT_FALSE(r.input_for(1, 0).u.has_value());  // the step falls back for car 2
}

TEST(Referee, RejectsWhatIsNotTheOwnersOrNotThisStep) {
  const Scenario s = load("e1_homogeneous.yaml");
  Referee r(s, true, 1);
  r.begin_episode(7);
  r.on_announcement(announcement(s, "a1", 1), 0, key(1), key(2));
  r.on_control(control("nobody", 1, 7, 0, 0, 0), 0);   // unknown id
  r.on_control(control("a1", 1, 8, 0, 0, 0), 0);       // another episode
  r.on_control(control("a1", 1, 7, 3, 0, 0), 0);       // a future step
  r.on_control(control("a1", 1, 7, 0, std::nan(""), 0), 0);
  r.on_control(control("a1", 1, 7, 0, 0, 0), 1);       // from car 2's partition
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

TEST(Referee, StepCompleteNeedsEveryControlAndOpinion) {
  const Scenario s = load("e1_homogeneous.yaml");
  Referee r(s, true, 1);
  r.begin_episode(7);
  r.on_announcement(announcement(s, "a1", 1), 0, key(1), key(2));
  r.on_announcement(announcement(s, "a2", 2), 1, key(3), key(4));
  EXPECT_FALSE(r.step_complete(0));
  r.on_control(control("a1", 1, 7, 0, 0, 0), 0);
  r.on_control(control("a2", 2, 7, 0, 0, 0), 1);
  EXPECT_FALSE(r.step_complete(0));  // the opinions for step 1 are missing
  for (int v = 1; v <= 2; ++v) {
    OpinionMsg o;
    o.agent_id = v == 1 ? "a1" : "a2";
    o.vehicle = v;
    o.episode = 7;
    o.step = 1;
    o.z = {0.1, -0.1};
    o.lambda = 0.2;
    o.poi = 1.5;
    r.on_opinion(o, v - 1);
  }
  EXPECT_TRUE(r.step_complete(0));
  const VehicleInput in = r.input_for(1, 0);
  ASSERT_TRUE(in.next.has_value());
  EXPECT_EQ(in.next->poi, 1.5);
}

}  // namespace
}  // namespace og::world
