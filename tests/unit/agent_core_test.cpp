// The GiNOD agent's protocol without a transport (episode/agent_core.hpp),
// on a fake clock: no DDS, no threads, no sleeping. The tests play the
// world's part themselves: they build its states, carry each agent's
// samples to the others with the endpoint keys a transport would give, and
// step the physics with the episode core (episode/stepper.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <utility>

#include "episode/agent_core.hpp"
#include "episode/stepper.hpp"
#include "sim/simulator.hpp"
#include "support.hpp"

namespace og {
namespace {

using test::load_shipped;

using ms = std::chrono::duration<double, std::milli>;

struct FakeClock {
  AgentClock::time_point t{std::chrono::hours(1)};
  AgentCore::Now source() {
    return [this] { return t; };
  }
  void advance(double millis) { t += std::chrono::duration_cast<AgentClock::duration>(ms(millis)); }
};

// Vehicle v's (0-based) participant as a transport would key it: the first
// 12 bytes name the participant, the last 4 an entity in it.
EndpointKey key(int v, int entity) {
  EndpointKey k{};
  k[0] = static_cast<std::uint8_t>(v + 1);
  k[15] = static_cast<std::uint8_t>(entity);
  return k;
}
constexpr int kAnnounceWriter = 1, kAnnounceInstance = 2, kOpinionWriter = 3, kSolutionWriter = 4;

constexpr unsigned long long kTestEpisode = 7;

// Car 2's own opinion z for step `step` of the test's episode.
OpinionMsg car2_opinion(long long step, std::vector<double> z, double lambda = 0.0) {
  OpinionMsg m;
  m.agent_id = "car2";
  m.vehicle = 2;
  m.episode = kTestEpisode;
  m.step = step;
  m.z = std::move(z);
  m.lambda = lambda;
  return m;
}

bool noted(const std::vector<AgentNote>& notes, const std::string& part) {
  for (const AgentNote& n : notes) {
    if (n.text.find(part) != std::string::npos) return true;
  }
  return false;
}

// A world without a transport, and one AgentCore per vehicle.
struct Lockstep {
  explicit Lockstep(const std::string& file, bool lockstep = true, int steps = 0)
      : s(with_steps(load_shipped(file), steps)), world(s), lockstep(lockstep) {
    world.reset();
    for (int v = 0; v < s.num_vehicles(); ++v) {
      AgentOptions o;
      o.vehicle = v;
      o.policy = s.vehicles[v].policy;
      o.agent_id = "car" + std::to_string(v + 1);
      agents.push_back(std::make_unique<AgentCore>(s, o, clock.source()));
    }
  }

  static Scenario with_steps(Scenario s, int steps) {
    if (steps > 0) s.steps = steps;
    return s;
  }

  StateMsg state(EpisodeStatus status = EpisodeStatus::Running) const {
    StateMsg m;
    m.world_id = "world-test";
    m.episode = kEpisode;
    m.step = world.step();
    m.dt = s.dt;
    m.scenario_digest = scenario_digest(s);
    m.x.assign(world.x().data(), world.x().data() + world.x().size());
    m.status = status;
    m.lockstep = lockstep;
    for (int v = 0; v < s.num_vehicles(); ++v) {
      SlotMsg sl;
      sl.agent_id = "car" + std::to_string(v + 1);
      sl.agent_participant = key(v, 0);
      sl.agent_present = present[v];
      sl.publishes_opinion = true;
      sl.solves_subgames = true;
      m.slots.push_back(sl);
    }
    return m;
  }

  // Every agent hears every announcement.
  void announce() {
    for (auto& a : agents) {
      for (int v = 0; v < s.num_vehicles(); ++v) {
        a->on_announcement("car" + std::to_string(v + 1), v, key(v, kAnnounceInstance),
                           key(v, kAnnounceWriter));
      }
    }
  }

  // What agent `from` sent, to every other agent (the transport's part).
  void deliver(int from, const AgentOutbox& out) {
    for (int v = 0; v < static_cast<int>(agents.size()); ++v) {
      if (v == from || !running[v]) continue;
      for (const SolutionMsg& m : out.solutions) {
        agents[v]->on_solution(m, from, key(from, kSolutionWriter));
      }
      for (const OpinionMsg& m : out.opinions) {
        agents[v]->on_opinion(m, from, key(from, kOpinionWriter));
      }
    }
  }

  // The state of step k to every present agent, and their shares out.
  void begin() {
    const StateMsg st = state();
    for (int v = 0; v < s.num_vehicles(); ++v) {
      if (!running[v]) continue;
      ASSERT_EQ(agents[v]->on_state(st).action, AgentCore::Action::Plan) << "vehicle " << v + 1;
      agents[v]->begin_step();
      ASSERT_TRUE(agents[v]->step_open());
    }
    for (int v = 0; v < s.num_vehicles(); ++v) {
      if (running[v]) deliver(v, agents[v]->take_outbox());
    }
  }

  // Each present agent finishes (at the fake clock's time); their samples
  // go to the others and their controls and opinions to the world, which
  // steps. Vehicles without an agent get the safe control. The opinions of
  // vehicle `lost` (0-based) are lost on the way to the other agents.
  void finish(int lost = -1) {
    std::vector<VehicleInput> in(s.num_vehicles());
    for (int v = 0; v < s.num_vehicles(); ++v) {
      if (!running[v]) continue;
      agents[v]->finish_step();
      AgentOutbox out = agents[v]->take_outbox();
      last[v] = out;
      ASSERT_TRUE(out.control.has_value()) << "vehicle " << v + 1;
      in[v].u = VehControl(out.control->accel, out.control->steer);
      in[v].fallback = out.control->fallback;
      in[v].safety = out.control->safety_action;
      for (const OpinionMsg& m : out.opinions) {
        if (m.vehicle == v + 1 && !m.modelled) {
          in[v].next = OpinionSample{
              Eigen::Map<const Eigen::VectorXd>(m.z.data(), static_cast<Eigen::Index>(m.z.size())),
              m.lambda, m.poi};
        }
      }
      if (v == lost) out.opinions.clear();
      deliver(v, out);
    }
    world.advance(in, 0.0);
  }

  static constexpr unsigned long long kEpisode = kTestEpisode;
  Scenario s;
  EpisodeStepper world;
  bool lockstep;
  FakeClock clock;
  std::vector<std::unique_ptr<AgentCore>> agents;
  // per vehicle: registered in the world's state, and driven by the test
  std::vector<bool> present = std::vector<bool>(8, true);
  std::vector<bool> running = std::vector<bool>(8, true);
  std::vector<AgentOutbox> last = std::vector<AgentOutbox>(8);
};

TEST(AgentCore, SharingAgentsOnAFakeClockDriveAsOgSimDoes) {
  for (const char* file : {"e1_homogeneous.yaml", "three_cars.yaml"}) {
    SCOPED_TRACE(file);
    Lockstep w(file, true, /*steps=*/6);
    w.announce();
    for (int k = 0; k < w.s.steps; ++k) {
      w.begin();
      for (auto& a : w.agents) {
        // everything is in at once: nobody waits for a deadline
        EXPECT_TRUE(a->step_ready()) << "step " << k;
      }
      w.finish();
    }
    for (auto& a : w.agents) {
      EXPECT_EQ(a->counts().taken_over, 0);
      EXPECT_GT(a->counts().received, 0);
      EXPECT_EQ(a->rejected(), 0);
    }
    Scenario ref = load_shipped(file);
    ref.steps = w.s.steps;
    const EpisodeResult sim = Simulator(ref).run();
    const EpisodeRecord& got = w.world.record();
    ASSERT_EQ(got.steps.size(), sim.record.steps.size());
    for (std::size_t k = 0; k < got.steps.size(); ++k) {
      for (int v = 0; v < w.s.num_vehicles(); ++v) {
        EXPECT_LT((got.steps[k].x[v] - sim.record.steps[k].x[v]).cwiseAbs().maxCoeff(), 1e-9)
            << "step " << k << " vehicle " << v + 1;
        EXPECT_LT((got.steps[k].u[v] - sim.record.steps[k].u[v]).cwiseAbs().maxCoeff(), 1e-9)
            << "step " << k << " vehicle " << v + 1;
        EXPECT_LT((got.steps[k].z[v] - sim.record.steps[k].z[v]).cwiseAbs().maxCoeff(), 1e-9)
            << "step " << k << " vehicle " << v + 1;
      }
    }
  }
}

// E1's four subgames go to the two sharers alternately: car 1 solves 0 and
// 2, car 2 solves 1 and 3.
TEST(AgentCore, PublishesItsShareAtOnceAndTakesOverALateShareAtTheShareDeadline) {
  Lockstep w("e1_homogeneous.yaml");
  w.announce();
  AgentCore& a = *w.agents[0];
  ASSERT_EQ(a.on_state(w.state()).action, AgentCore::Action::Plan);
  a.begin_step();
  const AgentOutbox out = a.take_outbox();
  ASSERT_EQ(out.solutions.size(), 2u);
  EXPECT_EQ(out.solutions[0].subgame, 0);
  EXPECT_EQ(out.solutions[1].subgame, 2);
  EXPECT_FALSE(out.control.has_value());
  // lockstep: the fake clock says the own share took no time, so the
  // others' shares are waited for kMinShareWait
  const auto t0 = w.clock.t;
  EXPECT_EQ(a.wake_by(), t0 + kMinShareWait);
  EXPECT_FALSE(a.step_ready());
  w.clock.advance(kMinShareWait.count() - 1.0);
  EXPECT_FALSE(a.step_ready());
  w.clock.advance(1.0);
  EXPECT_TRUE(a.step_ready());
  a.finish_step();
  const AgentOutbox done = a.take_outbox();
  EXPECT_TRUE(done.control.has_value());
  EXPECT_EQ(a.counts().taken_over, 2);
  EXPECT_EQ(a.counts().received, 0);
  EXPECT_TRUE(noted(done.notes, "took over 2 subgame(s) of vehicle(s) 2"));
}

TEST(AgentCore, TheOthersShareEndsTheWaitBeforeTheDeadline) {
  Lockstep w("e1_homogeneous.yaml");
  w.announce();
  w.begin();  // both agents' shares are delivered to each other
  for (auto& a : w.agents) {
    EXPECT_TRUE(a->step_ready());
    EXPECT_EQ(a->counts().received, 2);
  }
  w.finish();
  for (auto& a : w.agents) EXPECT_EQ(a->counts().taken_over, 0);
}

// A real-time world: the share wait is 40% of the state period the agent
// measures from the states' arrival, counted from the state.
TEST(AgentCore, RealTimeWaitsFortyPercentOfTheMeasuredStatePeriod) {
  Lockstep w("e1_homogeneous.yaml", /*lockstep=*/false);
  w.running[1] = false;  // registered, but its agent sends nothing
  w.announce();
  AgentCore& a = *w.agents[0];
  for (int k = 0; k < 3; ++k) {
    const auto t_state = w.clock.t;
    ASSERT_EQ(a.on_state(w.state()).action, AgentCore::Action::Plan);
    a.begin_step();
    if (k == 0) {
      // no period measured yet: 40% of the scenario's dt
      EXPECT_EQ(a.wake_by(), t_state + std::chrono::duration_cast<AgentClock::duration>(
                                           ms(0.4 * 1000.0 * w.s.dt)));
    } else {
      EXPECT_EQ(a.wake_by(),
                t_state + std::chrono::duration_cast<AgentClock::duration>(ms(0.4 * 150.0)));
    }
    EXPECT_FALSE(a.step_ready());
    w.clock.t = a.wake_by();
    EXPECT_TRUE(a.step_ready());
    w.finish();
    w.clock.t = t_state + std::chrono::milliseconds(150);  // the world's period
  }
  // real time: no opinion wait, and car 2's share taken over every step
  EXPECT_EQ(a.counts().taken_over, 6);
}

TEST(AgentCore, DoesNotWaitForTheShareOrOpinionOfAnAgentWhoseLivelinessWasLost) {
  Lockstep w("e1_homogeneous.yaml");
  w.announce();
  w.begin();
  w.finish();  // step 0 with both
  AgentCore& a = *w.agents[0];
  EXPECT_EQ(a.source(1), OpinionSource::OwnAgent);
  a.on_liveliness(key(1, kAnnounceWriter), false);
  EXPECT_EQ(a.source(1), OpinionSource::Modelled);
  EXPECT_TRUE(noted(a.take_outbox().notes, "agent 'car2' is gone"));
  w.running[1] = false;  // car 2 sends nothing more
  ASSERT_EQ(a.on_state(w.state()).action, AgentCore::Action::Plan);
  a.begin_step();
  a.take_outbox();
  EXPECT_TRUE(a.step_ready());  // at once: neither its share nor its opinion is waited for
  a.finish_step();
  const AgentOutbox out = a.take_outbox();
  EXPECT_EQ(a.counts().taken_over, 2);
  bool modelled = false;
  for (const OpinionMsg& m : out.opinions) modelled = modelled || (m.vehicle == 2 && m.modelled);
  EXPECT_TRUE(modelled) << "car 1 publishes its model of car 2's opinion";
  // an announcement of car2 by another participant does not bring it back
  a.on_liveliness(key(5, kAnnounceWriter), true);
  EXPECT_EQ(a.source(1), OpinionSource::Modelled);
}

// An invalid opinion from a vehicle's own agent (its participant, its
// partition) is that vehicle's opinion missing for the step, at once: car 1
// does not wait the opinion timeout, plans exactly as it does when the
// opinion never comes, and takes no later sample for the step. The same
// values from another participant end nothing.
TEST(AgentCore, AnInvalidOpinionFromItsOwnerCountsAsMissingAtOnce) {
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<std::vector<double>> bad = {
      {std::nan(""), 0.0}, {inf, 0.0}, {1e308, 0.0}, {0.1}, {0.1, -0.1, 0.0}};
  // the reference: car 2's opinion for step 1 lost, car 1 waits it out
  Lockstep ref("e1_homogeneous.yaml");
  ref.announce();
  ref.begin();
  ref.finish(/*lost=*/1);
  AgentCore& r = *ref.agents[0];
  ASSERT_EQ(r.on_state(ref.state()).action, AgentCore::Action::Plan);
  r.begin_step();
  r.take_outbox();
  ref.clock.advance(1000.0 * r.options().opinion_timeout_s);
  ASSERT_TRUE(r.step_ready());
  r.finish_step();
  const AgentOutbox waited = r.take_outbox();
  ASSERT_TRUE(waited.control.has_value());

  for (const std::vector<double>& z : bad) {
    SCOPED_TRACE(testing::PrintToString(z));
    Lockstep w("e1_homogeneous.yaml");
    w.announce();
    w.begin();
    w.finish(/*lost=*/1);
    AgentCore& a = *w.agents[0];
    ASSERT_EQ(a.on_state(w.state()).action, AgentCore::Action::Plan);
    a.begin_step();
    a.take_outbox();
    w.clock.advance(kMinShareWait.count());  // the shares' wait is over
    EXPECT_FALSE(a.step_ready()) << "car 2's opinion for step 1 is waited for";
    OpinionMsg m = car2_opinion(1, z, 0.1);
    a.on_opinion(m, 1, key(4, kOpinionWriter));  // another participant
    EXPECT_FALSE(a.step_ready());
    EXPECT_EQ(a.counts().invalid_opinions, 0);
    a.on_opinion(m, 1, key(1, kOpinionWriter));  // car 2's own agent
    EXPECT_TRUE(a.step_ready()) << "at once, not at the opinion timeout";
    EXPECT_EQ(a.counts().invalid_opinions, 1);
    m.z = {0.4, -0.4};  // a valid one for the same step, too late
    a.on_opinion(m, 1, key(1, kOpinionWriter));
    EXPECT_FALSE(a.book().has(1, 1));
    a.finish_step();
    const AgentOutbox out = a.take_outbox();
    ASSERT_TRUE(out.control.has_value());
    EXPECT_FALSE(out.control->fallback);
    EXPECT_EQ(out.control->accel, waited.control->accel) << "as if the opinion never came";
    EXPECT_EQ(out.control->steer, waited.control->steer);
    EXPECT_EQ(a.book().state().z, r.book().state().z);
    EXPECT_TRUE(noted(out.notes, "counted as missing"));
    EXPECT_FALSE(noted(out.notes, "did not arrive in time"));
  }
}

TEST(AgentCore, LockstepWaitsForAnOpinionUpToTheOpinionTimeoutThenUsesItsModel) {
  Lockstep w("e1_homogeneous.yaml");
  w.announce();
  w.begin();
  w.finish(/*lost=*/1);  // car 2's opinion for step 1 never reaches car 1
  AgentCore& a = *w.agents[0];
  ASSERT_EQ(a.on_state(w.state()).action, AgentCore::Action::Plan);
  a.begin_step();
  a.take_outbox();
  const auto t0 = w.clock.t;
  EXPECT_EQ(a.wake_by(), t0 + std::chrono::seconds(10));
  w.clock.advance(9999.0);
  EXPECT_FALSE(a.step_ready()) << "car 2's opinion for step 1 is still waited for";
  // a forged opinion (not from car 2's participant) does not end the wait
  a.on_opinion(car2_opinion(1, {0.1, -0.1}), 1, key(4, kOpinionWriter));
  EXPECT_EQ(a.rejected(), 1);
  EXPECT_FALSE(a.step_ready());
  w.clock.advance(1.0);
  EXPECT_TRUE(a.step_ready());
  a.finish_step();
  const AgentOutbox out = a.take_outbox();
  EXPECT_TRUE(out.control.has_value());
  EXPECT_TRUE(noted(out.notes, "step 1: an opinion did not arrive in time; using my model"));
  EXPECT_EQ(a.counts().taken_over, 2);  // car 2 never began step 1 either
}

TEST(AgentCore, SolutionsForTheNextStepAreKeptAndUsedThen) {
  Lockstep w("e1_homogeneous.yaml");
  w.announce();
  w.begin();
  w.finish();
  // car 2 is a step ahead: its share for step 1 reaches car 1 before car
  // 1's state for step 1 (kept for step 1, not dropped)
  AgentCore& a = *w.agents[0];
  AgentCore& b = *w.agents[1];
  const StateMsg st = w.state();
  ASSERT_EQ(b.on_state(st).action, AgentCore::Action::Plan);
  b.begin_step();
  const long long before = a.counts().received;
  w.deliver(1, b.take_outbox());
  ASSERT_EQ(a.on_state(st).action, AgentCore::Action::Plan);
  a.begin_step();
  EXPECT_EQ(a.counts().received, before + 2);
  EXPECT_TRUE(a.step_ready());
}

TEST(AgentCore, RefusesSamplesThatDoNotSpeakForTheirVehicle) {
  Lockstep w("e1_homogeneous.yaml");
  w.announce();
  w.begin();
  AgentCore& a = *w.agents[0];
  // car 2's solution, in car 2's partition, but from a stranger's participant
  Lockstep other("e1_homogeneous.yaml");
  other.announce();
  ASSERT_EQ(other.agents[1]->on_state(other.state()).action, AgentCore::Action::Plan);
  other.agents[1]->begin_step();
  const AgentOutbox theirs = other.agents[1]->take_outbox();
  ASSERT_FALSE(theirs.solutions.empty());
  const long long received = a.counts().received;
  a.on_solution(theirs.solutions[0], 1, key(6, kSolutionWriter));
  EXPECT_EQ(a.rejected(), 1);
  // in another vehicle's partition
  a.on_solution(theirs.solutions[0], 0, key(0, kSolutionWriter));
  EXPECT_EQ(a.rejected(), 2);
  // for another scenario digest
  SolutionMsg digest = theirs.solutions[0];
  digest.scenario_digest = "0000";
  a.on_solution(digest, 1, key(1, kSolutionWriter));
  EXPECT_EQ(a.rejected(), 3);
  // an opinion of the wrong size
  const OpinionMsg wrong = car2_opinion(1, {0.1, 0.2, 0.3});
  a.on_opinion(wrong, 1, key(1, kOpinionWriter));
  EXPECT_EQ(a.rejected(), 4);
  // out of any partition the scenario has: ignored, not indexed
  a.on_opinion(wrong, 9, key(1, kOpinionWriter));
  a.on_solution(digest, -1, key(1, kSolutionWriter));
  EXPECT_EQ(a.counts().received, received);
  EXPECT_TRUE(noted(a.take_outbox().notes, "not from its agent 'car2'"));
}

TEST(AgentCore, AnswersAWaitingWorldWithItsInitialOpinionAndStopsOnAnotherScenario) {
  Lockstep w("e1_homogeneous.yaml");
  AgentCore& a = *w.agents[0];
  EXPECT_EQ(a.on_state(w.state(EpisodeStatus::Waiting)).action, AgentCore::Action::Ignore);
  const AgentOutbox out = a.take_outbox();
  ASSERT_EQ(out.opinions.size(), 1u);
  EXPECT_EQ(out.opinions[0].step, 0);
  EXPECT_EQ(out.opinions[0].vehicle, 1);
  EXPECT_EQ(out.opinions[0].episode, Lockstep::kEpisode);
  EXPECT_FALSE(out.opinions[0].modelled);
  // another world's state is ignored
  StateMsg other = w.state();
  other.world_id = "another";
  EXPECT_EQ(a.on_state(other).action, AgentCore::Action::Ignore);
  EXPECT_TRUE(noted(a.take_outbox().notes, "another world 'another'"));
  // another scenario: stop with 2
  StateMsg digest = w.state();
  digest.scenario_digest = "ffff";
  const AgentCore::Verdict v = a.on_state(digest);
  EXPECT_EQ(v.action, AgentCore::Action::Exit);
  EXPECT_EQ(v.exit_code, 2);
  // finished: 0 (without --stay); aborted: 4
  EXPECT_EQ(a.on_state(w.state(EpisodeStatus::Finished)).exit_code, 0);
  EXPECT_EQ(a.on_state(w.state(EpisodeStatus::Aborted)).exit_code, 4);
}

// A state whose own fields are not well formed (episode/messages.hpp
// state_problem) is refused before its world id is looked at: the agent
// follows no world by it, and a NaN PoI in another's opinion is refused as
// the world refuses it.
TEST(AgentCore, RefusesAStateOrOpinionWhoseFieldsAreNotWellFormed) {
  Lockstep w("e1_homogeneous.yaml");
  AgentCore& a = *w.agents[0];
  StateMsg st = w.state();
  st.world_id = std::string(65, 'w');
  EXPECT_EQ(a.on_state(st).action, AgentCore::Action::Ignore);
  st = w.state();
  st.status_reason = "done\nignored: everything";
  EXPECT_EQ(a.on_state(st).action, AgentCore::Action::Ignore);
  st = w.state();
  st.status = EpisodeStatus::Unknown;
  st.status_code = 42;
  EXPECT_EQ(a.on_state(st).action, AgentCore::Action::Ignore);
  EXPECT_EQ(a.rejected(), 3);
  EXPECT_EQ(a.world_id(), "");
  EXPECT_TRUE(noted(a.take_outbox().notes, "world_id has 65 characters, more than 64"));
  w.announce();
  w.begin();
  OpinionMsg o = car2_opinion(1, {0.1, -0.1});
  o.poi = std::nan("");
  a.on_opinion(o, 1, key(1, kOpinionWriter));
  EXPECT_EQ(a.rejected(), 4);
  EXPECT_TRUE(
      noted(a.take_outbox().notes,
            "the opinion of vehicle 2 for step 1 from its agent 'car2': poi is not finite"));
}

TEST(AgentCore, AStateOfTheWrongSizeClosesTheStepWithAnError) {
  Lockstep w("e1_homogeneous.yaml");
  AgentCore& a = *w.agents[0];
  StateMsg st = w.state();
  st.x.resize(4);
  ASSERT_EQ(a.on_state(st).action, AgentCore::Action::Plan);
  a.begin_step();
  EXPECT_FALSE(a.step_open());
  a.finish_step();
  const AgentOutbox out = a.take_outbox();
  EXPECT_FALSE(out.control.has_value());
  EXPECT_TRUE(noted(out.notes, "world state has 1 vehicles, the scenario 2"));
}

}  // namespace
}  // namespace og
