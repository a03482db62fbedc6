// The episode core (episode/): the problem built from a scenario, the
// stepper that both og_sim and og_world drive, and the opinion book of a
// distributed agent.
#include <gtest/gtest.h>

#include "episode/announcers.hpp"
#include "episode/inbox.hpp"

#include <cmath>

#include "episode/opinion_book.hpp"
#include "episode/pending_states.hpp"
#include "episode/problem.hpp"
#include "episode/stepper.hpp"
#include "sim/simulator.hpp"
#include "util/period_estimate.hpp"

#include "support.hpp"
#include "support_record.hpp"

namespace og {
namespace {

using test::expect_identical;
using test::load_shipped;

std::vector<VehicleInput> zero_inputs(const EpisodeStepper& ep) {
  std::vector<VehicleInput> in(ep.scenario().num_vehicles());
  for (int v = 0; v < static_cast<int>(in.size()); ++v) {
    in[v].u = VehControl::Zero();
    in[v].next = OpinionSample{ep.z(v), ep.lambda(v), 1.0};
  }
  return in;
}

TEST(EpisodeStepper, StartsFromTheScenario) {
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  EpisodeStepper ep(s);
  EXPECT_EQ(ep.step(), 0);
  EXPECT_EQ(ep.x(), initial_state(s));
  EXPECT_EQ(ep.opinions().z, initial_opinions(s));
  EXPECT_EQ(ep.opinions().zbar, ep.opinions().z);
  EXPECT_EQ(ep.opinions().lambda, Eigen::VectorXd::Constant(2, s.ginod.lambda0));
  EXPECT_EQ(ep.record().final_state.size(), 2u);
  EXPECT_TRUE(ep.record().steps.empty());
}

TEST(EpisodeStepper, StepsThePhysicsAndRecordsStepK) {
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  EpisodeStepper ep(s);
  std::vector<VehicleInput> in = zero_inputs(ep);
  in[0].u = VehControl(0.5, 0.05);
  in[0].next = OpinionSample{Eigen::Vector2d(0.3, -0.3), 0.7, 2.5};
  const JointState x0 = ep.x();
  const Eigen::VectorXd z0 = ep.opinions().z;
  const StepRecord row = ep.advance(in, 4.0);
  EXPECT_EQ(row.step, 0);
  EXPECT_EQ(row.plan_ms, 4.0);
  EXPECT_EQ(row.x[0], VehState(x0.head<4>()));
  EXPECT_EQ(row.u[0], VehControl(0.5, 0.05));
  EXPECT_EQ(row.z[0], Eigen::VectorXd(z0.head(2)));  // z_k, not z_{k+1}
  EXPECT_EQ(row.poi[0], 2.5);                        // PoI_k comes with z_{k+1}
  // x_1 is the joint Euler step with each vehicle's own dynamics
  JointControl u(4);
  u << 0.5, 0.05, 0.0, 0.0;
  EXPECT_EQ(ep.x(), joint_step(s.dynamics(), x0, u, s.dt));
  EXPECT_EQ(ep.step(), 1);
  EXPECT_EQ(ep.z(0), Eigen::VectorXd(Eigen::Vector2d(0.3, -0.3)));
  EXPECT_EQ(ep.lambda(0), 0.7);
  EXPECT_EQ(ep.opinions().zbar, z0);
  EXPECT_EQ(ep.fallbacks(), 0);
  EXPECT_EQ(ep.record().final_state[0], VehState(ep.x().head<4>()));
}

TEST(EpisodeStepper, MissingOrNonFiniteControlsGetTheSafeControl) {
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  EpisodeStepper ep(s);
  std::vector<VehicleInput> in = zero_inputs(ep);
  in[0].u.reset();                          // nothing arrived
  in[1].u = VehControl(std::nan(""), 0.0);  // a NaN never drives a vehicle
  const VehControl safe0 = ep.safe_control(0), safe1 = ep.safe_control(1);
  EXPECT_EQ(safe0, safe_control(s.vehicles[0].dynamics, s.planner.fallback, ep.x(0), s.dt));
  const StepRecord row = ep.advance(in, 0.0);
  EXPECT_EQ(row.u[0], safe0);
  EXPECT_EQ(row.u[1], safe1);
  EXPECT_EQ(ep.fallbacks(), 2);
  // a planner's own fallback counts too
  in = zero_inputs(ep);
  in[1].fallback = true;
  ep.advance(in, 0.0);
  EXPECT_EQ(ep.fallbacks(), 3);
  EpisodeSummary sum = ep.summary(false);
  EXPECT_TRUE(sum.partial);
  ASSERT_FALSE(sum.extra_counters.empty());
  EXPECT_EQ(sum.extra_counters[0].first, "fallbacks");
  EXPECT_EQ(sum.extra_counters[0].second, 3);
}

TEST(EpisodeStepper, ControlsOutsideTheBoxAreClippedPerVehicle) {
  Scenario s = load_shipped("e1_homogeneous.yaml");
  s.vehicles[1].dynamics.delta_max = 0.05;  // a vehicle with a narrower box
  EpisodeStepper ep(s);
  std::vector<VehicleInput> in = zero_inputs(ep);
  in[0].u = VehControl(0.0, 0.08);
  in[1].u = VehControl(0.0, 0.08);
  const StepRecord row = ep.advance(in, 0.0);
  EXPECT_EQ(row.u[0](STEER), 0.08);
  EXPECT_EQ(row.u[1](STEER), 0.05);
}

TEST(EpisodeStepper, UnknownOpinionsAreRecordedAsNaN) {
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  EpisodeStepper ep(s);
  std::vector<VehicleInput> in = zero_inputs(ep);
  in[1].next.reset();
  const StepRecord row0 = ep.advance(in, 0.0);
  EXPECT_TRUE(std::isnan(row0.poi[1]));
  EXPECT_FALSE(ep.z(1).allFinite());
  EXPECT_TRUE(std::isnan(ep.lambda(1)));
  EXPECT_TRUE(ep.z(0).allFinite());
  const StepRecord row1 = ep.advance(zero_inputs(ep), 0.0);
  EXPECT_FALSE(row1.z[1].allFinite());
}

TEST(EpisodeStepper, RefusesAWrongInputCountAndStepsPastTheEnd) {
  Scenario s = load_shipped("e1_homogeneous.yaml");
  s.steps = 1;
  EpisodeStepper ep(s);
  EXPECT_THROW(ep.advance(std::vector<VehicleInput>(3), 0.0), std::invalid_argument);
  ep.advance(zero_inputs(ep), 0.0);
  EXPECT_TRUE(ep.done());
  EXPECT_THROW(ep.advance(zero_inputs(ep), 0.0), std::logic_error);
  ep.reset();
  EXPECT_EQ(ep.step(), 0);
  EXPECT_TRUE(ep.record().steps.empty());
}

TEST(EpisodeStepper, DrivenByTheAgentPlannerIsTheSimulator) {
  // og_sim is this loop; a distributed run feeds the same inputs over DDS
  Scenario s = load_shipped("e1_homogeneous.yaml");
  s.steps = 12;
  Simulator sim(s);
  const EpisodeResult r = sim.run();
  EpisodeStepper ep(s);
  AgentPlanner planner(planning_problem(s));
  while (!ep.done()) {
    planner.prepare(ep.x(), ep.opinions());
    std::vector<VehicleInput> in(2);
    for (int i = 0; i < 2; ++i) {
      const PlanResult p = planner.control(i, s.vehicles[i].policy);
      const OpinionUpdate u = planner.opinion(i);
      in[i] = VehicleInput{p.u, p.fallback, static_cast<int>(p.safety),
                           OpinionSample{u.z_next, u.lambda_next, u.poi}};
    }
    ep.advance(in, 0.0);
  }
  expect_identical(ep.record(), r.record);
}

TEST(Problem, EveryVehicleKeepsItsOwnDynamics) {
  Scenario s = load_shipped("e1_homogeneous.yaml");
  s.vehicles[1].dynamics.wheelbase = 6.0;
  s.vehicles[1].dynamics.a_max = 0.5;
  const GameSpec g = game_spec(s);
  ASSERT_EQ(g.settings.vehicles.size(), 2u);
  EXPECT_EQ(g.settings.vehicles[0].wheelbase, 3.0);
  EXPECT_EQ(g.settings.vehicles[1].wheelbase, 6.0);
  const QmdpSettings q = qmdp_settings(s);
  EXPECT_EQ(q.vehicles[1].a_max, 0.5);
  // the subgames plan within each player's own box
  SubgameSet games(g);
  ASSERT_TRUE(games.solve_all(initial_state(s)));
  for (int c = 0; c < games.num_combos(); ++c) {
    for (const JointControl& u : games.solution(c).us) EXPECT_LE(u(kNu + ACC), 0.5);
  }
}

TEST(Problem, StartSigmaMovesEachStartPositionBySeedAndLeavesTheOpinionsAlone) {
  Scenario s = load_shipped("e1_homogeneous.yaml");
  const JointState written = initial_state(s);
  for (int i = 0; i < s.num_vehicles(); ++i) {
    EXPECT_EQ(VehState(written.segment<kNx>(kNx * i)), s.vehicles[i].x0);  // 0: as written
  }
  const Eigen::VectorXd z_before = initial_opinions(s);
  s.symmetry.start_sigma = 0.3;
  const JointState a = initial_state(s);
  EXPECT_EQ(a, initial_state(s));  // the same seed, the same start
  EXPECT_EQ(initial_opinions(s), z_before);
  Scenario t = s;
  t.symmetry.seed += 1;
  const JointState b = initial_state(t);
  for (int i = 0; i < s.num_vehicles(); ++i) {
    const int o = kNx * i;
    EXPECT_NE(a(o + PX), b(o + PX)) << i;
    EXPECT_NE(a(o + PY), b(o + PY)) << i;
    // heading and speed as written, positions within a few sigma of them
    EXPECT_EQ(a(o + PHI), written(o + PHI));
    EXPECT_EQ(a(o + V), written(o + V));
    EXPECT_LT(std::abs(a(o + PX) - written(o + PX)), 5 * 0.3);
    EXPECT_LT(std::abs(a(o + PY) - written(o + PY)), 5 * 0.3);
    EXPECT_NE(a(o + PX), written(o + PX));
  }
  // the stepper, and so og_sim and og_world, start from it
  EXPECT_EQ(EpisodeStepper(s).x(), a);
}

TEST(Problem, StartSigmaDrawsOnlyLegalStarts) {
  // a sigma as large as the cars' spacing: many first draws put a car off the
  // road or two cars together; every start drawn keeps the rules
  Scenario s = load_shipped("e1_homogeneous.yaml");
  s.symmetry.start_sigma = 2.0;
  const Geometry& g = s.geometry;
  int moved = 0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    s.symmetry.seed = seed;
    const JointState x = initial_state(s);
    EXPECT_EQ(x, initial_state(s)) << seed;  // still one start per seed
    for (int i = 0; i < s.num_vehicles(); ++i) {
      const double py = x(kNx * i + PY);
      EXPECT_GE(py, g.road_y_min) << seed;
      EXPECT_LE(py, g.road_y_max) << seed;
      moved += x(kNx * i + PX) != s.vehicles[i].x0(PX);
    }
    EXPECT_GE(std::hypot(x(PX) - x(kNx + PX), x(PY) - x(kNx + PY)), s.collision_distance) << seed;
  }
  EXPECT_EQ(moved, 80);
  // no legal start within reach of the noise: an error that names the option
  s.vehicles[1].x0 = s.vehicles[0].x0;
  s.vehicles[1].x0(PX) += 1.0;  // written 1 m apart: that rule is not the sampler's to keep
  EXPECT_NO_THROW(initial_state(s));
  s.geometry.road_y_min = s.vehicles[0].x0(PY) - 1e-9;
  s.geometry.road_y_max = s.vehicles[0].x0(PY) + 1e-9;  // a road no wider than a hair
  try {
    initial_state(s);
    ADD_FAILURE() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("start_sigma"), std::string::npos) << e.what();
  }
}

// ------------------------------------------------------------ pending states

struct FakeState {
  std::string world;
  int step = 0;
};
std::string world_of(const FakeState& m) { return m.world; }
using Pending = PendingStates<FakeState, std::string (*)(const FakeState&)>;

TEST(PendingStates, TheFollowedWorldsStateIsNotLostToAnotherTakenWithIt) {
  Pending p(8, &world_of);
  FakeState out;
  EXPECT_FALSE(p.next("world-a", out));
  // one take: world-a's step 1, then world-b's state (the order that lost
  // world-a's step when only a take's last sample was answered)
  p.keep({"world-a", 1}, "world-a");
  p.keep({"world-b", 0}, "world-a");
  ASSERT_TRUE(p.next("world-a", out));
  EXPECT_EQ(out.world, "world-a");
  EXPECT_EQ(out.step, 1);
  ASSERT_TRUE(p.next("world-a", out));  // world-b's comes after it, to be ignored
  EXPECT_EQ(out.world, "world-b");
  EXPECT_FALSE(p.next("world-a", out));
  // following world-b, which leaves: world-a's state taken with it is still
  // there for the agent to follow next
  p.keep({"world-b", 0}, "world-b");
  p.keep({"world-a", 5}, "world-b");
  ASSERT_TRUE(p.next("world-b", out));
  EXPECT_EQ(out.world, "world-b");
  ASSERT_TRUE(p.next("", out));
  EXPECT_EQ(out.world, "world-a");
  EXPECT_EQ(out.step, 5);
}

TEST(PendingStates, KeepsTheNewestPerWorldAndIsBoundedWithoutDroppingTheFollowed) {
  Pending p(3, &world_of);
  FakeState out;
  p.keep({"world-a", 1}, "world-a");
  p.keep({"world-a", 2}, "world-a");  // the newer replaces the older
  EXPECT_EQ(p.size(), 1u);
  for (int k = 0; k < 100; ++k) p.keep({"made-up-" + std::to_string(k), k}, "world-a");
  EXPECT_EQ(p.size(), 3u);  // bounded
  ASSERT_TRUE(p.next("world-a", out));
  EXPECT_EQ(out.world, "world-a");
  EXPECT_EQ(out.step, 2);
}

// ------------------------------------------------------------ opinion book

TEST(OpinionBook, StepKUsesPublishedOpinionsElseTheModel) {
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  OpinionBook book(s, 0);
  book.start();
  EXPECT_EQ(book.state().z, initial_opinions(s));
  // the model says agent 2 goes to (0.1, 0.2) and itself to (0.5, 0.6)
  OpinionUpdate mine{Eigen::Vector2d(0.5, 0.6), 0.4, 1.0};
  OpinionUpdate theirs{Eigen::Vector2d(0.1, 0.2), 0.3, 1.0};
  book.predicted(0, mine);
  book.predicted(1, theirs);
  const Eigen::VectorXd z0 = book.state().z;
  book.advance(1, true);  // agent 2 published nothing: the model
  EXPECT_EQ(book.state().z, (Eigen::VectorXd(4) << 0.5, 0.6, 0.1, 0.2).finished());
  EXPECT_EQ(book.state().zbar, z0);
  EXPECT_EQ(book.state().lambda, Eigen::Vector2d(0.4, 0.3));
  // agent 2 publishes for step 2: its own opinion wins over the model
  book.predicted(1, theirs);
  book.receive(1, 2, Eigen::Vector2d(-1.0, 1.0), 0.9);
  EXPECT_TRUE(book.has(1, 2));
  book.advance(2, true);
  EXPECT_EQ(book.state().z.tail<2>(), Eigen::Vector2d(-1.0, 1.0));
  EXPECT_EQ(book.state().lambda(1), 0.9);
  EXPECT_FALSE(book.has(1, 1));
}

TEST(OpinionBook, RealTimeTakesTheNewestSampleNotNewerThanK) {
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  OpinionBook book(s, 0);
  book.start();
  book.receive(1, 3, Eigen::Vector2d(0.7, -0.7), 0.2);
  book.receive(1, 6, Eigen::Vector2d(9.0, 9.0), 0.2);
  book.advance(5, true);  // lockstep: exact step only, so the model
  EXPECT_EQ(book.state().z.tail<2>(), initial_opinions(s).tail<2>());
  book.receive(1, 4, Eigen::Vector2d(0.7, -0.7), 0.2);
  book.advance(5, false);
  EXPECT_EQ(book.state().z.tail<2>(), Eigen::Vector2d(0.7, -0.7));
}

TEST(OpinionBook, ResumeTakesTheWorldsRecordAndMyOwnLastOpinion) {
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  OpinionBook book(s, 1);
  std::vector<std::optional<OpinionSample>> recorded(2);
  recorded[0] = OpinionSample{Eigen::Vector2d(2.0, -2.0), 1.5, 1.0};
  recorded[1] = OpinionSample{Eigen::Vector2d(0.0, 0.0), 0.0, 1.0};
  const std::optional<OpinionSample> own = OpinionSample{Eigen::Vector2d(-3.0, 3.0), 2.5, 1.0};
  EXPECT_TRUE(book.resume(40, recorded, own));
  EXPECT_EQ(book.state().z, (Eigen::VectorXd(4) << 2.0, -2.0, -3.0, 3.0).finished());
  EXPECT_EQ(book.state().zbar, book.state().z);
  EXPECT_EQ(book.state().lambda, Eigen::Vector2d(1.5, 2.5));
  // a non-finite record keeps what the book had
  recorded[0]->z(0) = std::nan("");
  EXPECT_FALSE(book.resume(41, recorded, std::nullopt));
  EXPECT_EQ(book.state().z(0), 2.0);
  EXPECT_EQ(book.state().z.tail<2>(), Eigen::Vector2d(0.0, 0.0));
}

}  // namespace
// The agents' book of announcers: bounded, an id is the owner's only from
// the participant the world registered, and a lost writer that returns is back.
TEST(Announcers, BoundedAndKnowsWhoComesBack) {
  auto key = [](std::uint8_t participant, std::uint8_t entity) {
    EndpointKey k{};
    k.fill(participant);
    k[15] = entity;
    return k;
  };
  Announcers book(2);
  EXPECT_FALSE(book.announced("a", 0, key(1, 1), key(1, 2)).has_value());
  EXPECT_FALSE(book.announced("a", 0, key(7, 1), key(7, 2)).has_value());  // a twin, kept apart
  EXPECT_TRUE(book.announced("c", 1, key(8, 1), key(8, 2)).has_value());   // full
  EXPECT_EQ(book.size(), 2u);
  // the world registered participant 1 for vehicle 0
  EXPECT_TRUE(speaks_for(0, key(1, 0), 0, key(1, 9)));
  EXPECT_FALSE(speaks_for(0, key(1, 0), 0, key(7, 9)));          // the twin
  EXPECT_FALSE(speaks_for(0, key(1, 0), 1, key(1, 9)));          // another partition
  EXPECT_FALSE(speaks_for(0, EndpointKey{}, 0, EndpointKey{}));  // nobody registered
  const auto lost = book.lost(key(7, 2), true);
  ASSERT_EQ(lost.size(), 1u);
  EXPECT_EQ(lost[0].writer, key(7, 2));
  EXPECT_EQ(book.size(), 1u);
  EXPECT_TRUE(book.regained(key(5, 2)).empty());
  ASSERT_EQ(book.regained(key(7, 2)).size(), 1u);
  EXPECT_EQ(book.size(), 2u);
}

// A flood from another participant in a vehicle's partition pushes out only
// its own kind of samples, never the speaker's, and wakes the planning
// thread at most once per others_wake; what is kept comes out in arrival order.
TEST(Inbox, AFloodOfOthersNeitherPushesOutTheSpeakerNorWakesAtEverySample) {
  using Clock = Inbox<int>::Clock;
  auto who = [](std::uint8_t participant, std::uint8_t entity) {
    EndpointKey k{};
    k.fill(participant);
    k[15] = entity;
    return k;
  };
  Inbox<int> in(4, std::chrono::milliseconds(10));
  const Clock::time_point t0 = Clock::now();
  // no speaker yet: every sample is another's, the first wakes
  EXPECT_TRUE(in.put(1, who(7, 1), t0));
  EXPECT_FALSE(in.put(2, who(7, 1), t0 + std::chrono::milliseconds(1)));
  in.set_speaker(who(3, 9));  // the participant counts, not the entity
  EXPECT_TRUE(in.put(100, who(3, 2), t0 + std::chrono::milliseconds(2)));
  int woke = 0;
  for (int i = 0; i < 1000; ++i) {  // 1000 in 10 ms
    woke += in.put(1000 + i, who(7, 1), t0 + std::chrono::microseconds(2000 + 10 * i)) ? 1 : 0;
  }
  EXPECT_LE(woke, 1);
  EXPECT_TRUE(in.put(101, who(3, 2), t0 + std::chrono::milliseconds(13)));
  EXPECT_TRUE(in.put(5000, who(7, 1), t0 + std::chrono::milliseconds(25)));
  const auto items = in.take();
  // the speaker's two, and the newest four of the others
  ASSERT_EQ(items.size(), 6u);
  std::vector<int> got;
  for (const auto& it : items) got.push_back(it.sample);
  EXPECT_EQ(got, (std::vector<int>{100, 1997, 1998, 1999, 101, 5000}));
  EXPECT_EQ(items[0].writer, who(3, 2));
  EXPECT_EQ(in.pushed_out(), 1002 + 1 - 4);
  EXPECT_TRUE(in.take().empty());
  // nobody speaks any more: the former speaker is another too
  in.set_speaker(EndpointKey{});
  for (int i = 0; i < 6; ++i) in.put(200 + i, who(3, 2), t0 + std::chrono::milliseconds(40));
  EXPECT_EQ(in.take().size(), 4u);
}

TEST(PeriodEstimate, APausedAgentDoesNotTakeThePauseForThePeriod) {
  // states every 100 ms; the agent is stopped for 3 s and reads the next
  // queued state then; afterwards it is slow and sees every second state
  PeriodEstimate p;
  double t = 0.0;
  long long k = 0;
  for (; k < 10; ++k, t += 100.0) p.observe(k, t);
  EXPECT_NEAR(p.period_ms(), 100.0, 1e-9);
  p.observe(k, t + 3000.0);  // the queued state, read after the pause
  EXPECT_LE(p.period_ms(), PeriodEstimate::kMaxRise * 100.0);
  EXPECT_LT(p.period_ms(), 130.0);  // a plain running mean gives 680
  t += 3000.0;
  // skipping states: two steps per 200 ms is still 100 ms per step
  for (int i = 0; i < 20; ++i) {
    k += 2;
    t += 200.0;
    p.observe(k, t);
  }
  EXPECT_NEAR(p.period_ms(), 100.0, 1.0);
  // a world that really slows to 400 ms per step is followed
  for (int i = 0; i < 30; ++i) p.observe(++k, t += 400.0);
  EXPECT_NEAR(p.period_ms(), 400.0, 5.0);
  // older and repeated steps are ignored; a new episode starts again
  const double before = p.period_ms();
  p.observe(k - 5, t + 10.0);
  p.observe(k, t + 10.0);
  EXPECT_EQ(p.period_ms(), before);
  p.restart();
  p.observe(0, t + 50000.0);
  EXPECT_EQ(p.period_ms(), before);
}

}  // namespace og
