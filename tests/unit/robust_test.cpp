// The robust model end to end (deploy/scenarios/*_robust.yaml): safe (no
// collision, no station entry, no road departure) and live (every car past
// the station) over 200 steps, from the published starts, from exactly
// neutral opinions and from random starts; the steering does not chatter;
// three cars take three booths (ginod.value_bias_form best_rival); a car
// gives up a booth it can no longer reach (planner.reachable_only).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "episode/problem.hpp"
#include "opinion/ginod.hpp"
#include "planning/reachability.hpp"
#include "planning/safety_filter.hpp"
#include "sim/simulator.hpp"

#include "support.hpp"

namespace og {
namespace {

using test::load_shipped;

// text then a number, by appending: GCC 12 warns (-Wrestrict, a false
// positive) on "text" + std::to_string(x), i.e. const char* + std::string&&
template <class T>
std::string label(const char* text, T value) {
  std::string s(text);
  s += std::to_string(value);
  return s;
}

std::string outcome(const EpisodeSummary& s) {
  std::string o = "booths";
  for (const VehicleOutcome& v : s.vehicles)
    o += v.booth ? label(" ", *v.booth) : std::string(" -");
  o += label(", min distance ", s.min_distance);
  return o;
}

void expect_safe_and_live(const EpisodeSummary& s, const std::string& what) {
  EXPECT_FALSE(s.collision) << what << ": " << outcome(s);
  EXPECT_FALSE(s.obstacle_entered) << what << ": " << outcome(s);
  EXPECT_FALSE(s.road_departure) << what << ": " << outcome(s);
  EXPECT_TRUE(s.passed_all) << what << ": " << outcome(s);
}

// Steps at which a car's steering jumps from one bound of its box to the other.
int bang_bang_flips(const EpisodeRecord& r, int car, const VehicleParams& p) {
  int flips = 0;
  for (std::size_t k = 1; k < r.steps.size(); ++k) {
    const double a = r.steps[k - 1].u[car](STEER), b = r.steps[k].u[car](STEER);
    const bool at_bounds =
        (a == p.delta_min && b == p.delta_max) || (a == p.delta_max && b == p.delta_min);
    flips += at_bounds;
  }
  return flips;
}

TEST(RobustE1, PublishedStartTakesBooths1And2SafelyAndLive) {
  const Scenario s = load_shipped("e1_homogeneous_robust.yaml");
  const EpisodeResult r = Simulator(s).run();
  expect_safe_and_live(r.summary, "E1 robust");
  EXPECT_EQ(r.summary.vehicles[0].booth, 1);
  EXPECT_EQ(r.summary.vehicles[1].booth, 2);
}

TEST(RobustE1, ExactlyNeutralOpinionsKeepEachCarOnItsSide) {
  Scenario s = load_shipped("e1_homogeneous_robust.yaml");
  for (VehicleSpec& v : s.vehicles) v.z0 = {0.0, 0.0};
  s.symmetry = SymmetryBreaking{1, 1e-6};
  const EpisodeResult r = Simulator(s).run();
  expect_safe_and_live(r.summary, "E1 robust, neutral");
  EXPECT_EQ(r.summary.vehicles[0].booth, 1);  // car 1 starts in the upper half
  EXPECT_EQ(r.summary.vehicles[1].booth, 2);
}

// A random start: car 1 anywhere in the upper half of the approach (y in
// [3.6, 8]), car 2 anywhere in the lower half ([-1, 3.4]), x in [0, 15],
// speeds in [2, 4], at least 4 m apart (the safety filter's car distance).
void random_start(Scenario& s, std::mt19937_64& gen) {
  std::uniform_real_distribution<double> x(0.0, 15.0), upper(3.6, 8.0), lower(-1.0, 3.4),
      v(2.0, 4.0);
  do {
    s.vehicles[0].x0 = VehState(x(gen), upper(gen), 0.0, v(gen));
    s.vehicles[1].x0 = VehState(x(gen), lower(gen), 0.0, v(gen));
  } while (std::hypot(s.vehicles[0].x0(PX) - s.vehicles[1].x0(PX),
                      s.vehicles[0].x0(PY) - s.vehicles[1].x0(PY)) < 4.0);
}

std::string describe_start(const Scenario& s) {
  std::string d;
  for (std::size_t i = 0; i < s.vehicles.size(); ++i) {
    const VehState& x0 = s.vehicles[i].x0;
    d += label("car ", i + 1) + " at (" + std::to_string(x0(PX)) + ", " + std::to_string(x0(PY)) +
         ") phi " + std::to_string(x0(PHI)) + " v " + std::to_string(x0(V)) + ", z0 (";
    for (double z : s.vehicles[i].z0) d += std::to_string(z) + " ";
    d += "); ";
  }
  return d;
}

TEST(RobustE1, RandomStartsOnEitherSideAreSafeLiveAndUncrossed) {
  // both neutral: every start ends with each car through the booth on its
  // side, without a collision, a station entry or a road departure
  const Scenario base = load_shipped("e1_homogeneous_robust.yaml");
  std::mt19937_64 gen(20261215);
  for (int k = 0; k < 16; ++k) {
    Scenario s = base;
    random_start(s, gen);
    for (VehicleSpec& v : s.vehicles) v.z0 = {0.0, 0.0};
    s.symmetry = SymmetryBreaking{static_cast<std::uint64_t>(k + 1), 1e-6};
    const EpisodeResult r = Simulator(s).run();
    const std::string what = label("start ", k) + ": " + describe_start(s);
    expect_safe_and_live(r.summary, what);
    EXPECT_EQ(r.summary.vehicles[0].booth, 1) << what;
    EXPECT_EQ(r.summary.vehicles[1].booth, 2) << what;
  }
}

TEST(RobustE2, RandomStartsWithRandomWeightsAndOpinionsAreSafeAndLive) {
  // E2's robust file with each booth weight drawn from [30, 60] and formed
  // initial opinions drawn from [-2, 2] (often asking the cars to cross)
  const Scenario base = load_shipped("e2_heterogeneous_robust.yaml");
  std::mt19937_64 gen(20261216);
  std::uniform_real_distribution<double> weight(30.0, 60.0), opinion(-2.0, 2.0);
  for (int k = 0; k < 10; ++k) {
    Scenario s = base;
    random_start(s, gen);
    for (VehicleSpec& v : s.vehicles) {
      for (OptionSpec& o : v.options) o.weight = weight(gen);
      for (double& z : v.z0) z = opinion(gen);
    }
    const EpisodeResult r = Simulator(s).run();
    std::string what = label("start ", k) + ": " + describe_start(s) + "weights";
    for (const VehicleSpec& v : s.vehicles) {
      for (const OptionSpec& o : v.options) what += label(" ", o.weight);
    }
    expect_safe_and_live(r.summary, what);
  }
}

// Every car anywhere across the road (not on a side of its own), x in
// [0, 30], heading within +-0.1 rad, speed in [1.5, 4.5] m/s, L0 or L1,
// booth weights in [20, 70], and for each option a formed initial opinion in
// [-2, 2] or a neutral one; every two cars at least 4 m apart (the safety
// filter's car distance). Returns the draws, for the failure messages.
std::string random_anywhere(Scenario& s, std::mt19937_64& gen) {
  const Geometry& g = s.geometry;
  std::uniform_real_distribution<double> x(0.0, 30.0), y(g.road_y_min + 0.5, g.road_y_max - 0.5),
      phi(-0.1, 0.1), v(1.5, 4.5), weight(20.0, 70.0), opinion(-2.0, 2.0), coin(0.0, 1.0);
  auto too_close = [&] {
    for (std::size_t i = 0; i < s.vehicles.size(); ++i) {
      for (std::size_t j = i + 1; j < s.vehicles.size(); ++j) {
        const VehState &a = s.vehicles[i].x0, &b = s.vehicles[j].x0;
        if (std::hypot(a(PX) - b(PX), a(PY) - b(PY)) < 4.0) return true;
      }
    }
    return false;
  };
  do {
    for (VehicleSpec& c : s.vehicles) c.x0 = VehState(x(gen), y(gen), phi(gen), v(gen));
  } while (too_close());
  std::string what;
  for (VehicleSpec& c : s.vehicles) {
    c.policy = coin(gen) < 0.5 ? Policy::L0 : Policy::L1;
    for (OptionSpec& o : c.options) o.weight = weight(gen);
    for (double& z : c.z0) z = coin(gen) < 0.5 ? opinion(gen) : 0.0;
    what += std::string(" ") + (c.policy == Policy::L1 ? "L1" : "L0") + " weights";
    for (const OptionSpec& o : c.options) what += label(" ", o.weight);
  }
  return what;
}

// `count` of random_anywhere's starts on `file`, each safe and live.
void expect_random_anywhere_safe_and_live(const std::string& file, std::uint64_t seed, int count) {
  const Scenario base = load_shipped(file);
  std::mt19937_64 gen(seed);
  for (int k = 0; k < count; ++k) {
    Scenario s = base;
    const std::string what = label("start ", k) + ":" + random_anywhere(s, gen);
    s.symmetry = SymmetryBreaking{static_cast<std::uint64_t>(k + 1), 1e-6};
    const EpisodeResult r = Simulator(s).run();
    expect_safe_and_live(r.summary, what + "; " + describe_start(s));
  }
}

TEST(RobustE2, StartsAnywhereWithAnyHeadingSpeedPolicyAndPreferenceAreSafeAndLive) {
  // wider than the tests above: random_anywhere's starts
  expect_random_anywhere_safe_and_live("e2_heterogeneous_robust.yaml", 20261217, 10);
}

TEST(RobustThreeCars, StartsAnywhereWithAnyHeadingSpeedPolicyAndPreferenceAreSafeAndLive) {
  // three cars and three booths, random_anywhere's starts
  expect_random_anywhere_safe_and_live("three_cars_robust.yaml", 20261218, 4);
}

// The closest two cars are at the start.
double start_distance(const Scenario& s) {
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < s.vehicles.size(); ++i) {
    for (std::size_t j = i + 1; j < s.vehicles.size(); ++j) {
      const VehState &a = s.vehicles[i].x0, &b = s.vehicles[j].x0;
      d = std::min(d, std::hypot(a(PX) - b(PX), a(PY) - b(PY)));
    }
  }
  return d;
}

// How far the closest two cars at the start come closer while both brake
// as hard as their boxes allow: their closing speed along the line between
// them, squared, over twice the braking of both (a start cannot undo it).
double braking_approach(const Scenario& s) {
  double worst = 0.0, best_d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < s.vehicles.size(); ++i) {
    for (std::size_t j = i + 1; j < s.vehicles.size(); ++j) {
      const VehState &a = s.vehicles[i].x0, &b = s.vehicles[j].x0;
      const double dx = b(PX) - a(PX), dy = b(PY) - a(PY), d = std::hypot(dx, dy);
      if (d >= best_d) continue;
      best_d = d;
      const double rel = ((a(V) * std::cos(a(PHI)) - b(V) * std::cos(b(PHI))) * dx +
                          (a(V) * std::sin(a(PHI)) - b(V) * std::sin(b(PHI))) * dy) /
                         d;
      const double brake = -s.vehicles[i].dynamics.a_min - s.vehicles[j].dynamics.a_min;
      worst = rel > 0.0 ? rel * rel / (2.0 * brake) : 0.0;
    }
  }
  return worst;
}

// Runs each scenario on its own thread, two at a time (the test machine has
// two cores), and returns the results in order.
std::vector<EpisodeResult> run_all(const std::vector<Scenario>& scenarios) {
  std::vector<EpisodeResult> out(scenarios.size());
  for (std::size_t k = 0; k < scenarios.size(); k += 2) {
    std::vector<std::thread> t;
    for (std::size_t j = k; j < std::min(k + 2, scenarios.size()); ++j) {
      t.emplace_back([&, j] { out[j] = Simulator(scenarios[j]).run(); });
    }
    for (std::thread& th : t) th.join();
  }
  return out;
}

// Two cars side by side at x, gap apart across the road around y_mid, car 1
// above heading h1 down toward car 2, car 2 below heading h2 up toward car 1,
// neutral opinions: nobody is obliged to go first.
Scenario level_pair(const std::string& file, double x, double y_mid, double gap, double h1,
                    double h2, double v1, double v2) {
  Scenario s = load_shipped(file);
  s.vehicles[0].x0 = VehState(x, y_mid + gap / 2, -h1, v1);
  s.vehicles[1].x0 = VehState(x, y_mid - gap / 2, h2, v2);
  for (VehicleSpec& c : s.vehicles) std::fill(c.z0.begin(), c.z0.end(), 0.0);
  return s;
}

std::string describe_level(const Scenario& s) { return s.name + " " + describe_start(s); }

TEST(RobustLevel, TwoCarsStoppedFaceToFaceDriveOffOneAfterTheOther) {
  // planner.safety_right_of_way: level at x = 10, 4.1 m apart, each headed
  // 0.15 rad toward the other at 3 m/s. No control keeps the filter's 4 m,
  // so without a right of way both are braked to a standstill 3.5 m apart,
  // and then every forward motion of either comes closer: both wait for
  // good. With it car 1 (level: the lower index) drives off, car 2 waits
  // and follows. (The shipped level_converging_robust.yaml is this start.)
  Scenario s = load_shipped("level_converging_robust.yaml");
  ASSERT_EQ(s.vehicles[0].x0, VehState(10.0, 5.55, -0.15, 3.0));
  ASSERT_EQ(s.vehicles[1].x0, VehState(10.0, 1.45, 0.15, 3.0));
  ASSERT_TRUE(s.planner.safety.right_of_way);  // the robust default
  const EpisodeResult on = Simulator(s).run();
  expect_safe_and_live(on.summary, "right of way on");
  ASSERT_TRUE(on.summary.vehicles[0].passed_step && on.summary.vehicles[1].passed_step);
  EXPECT_LT(*on.summary.vehicles[0].passed_step, *on.summary.vehicles[1].passed_step);
  EXPECT_GT(on.summary.filter_changes, 0);  // the record shows the filter at work
  s.planner.safety.right_of_way = false;
  const EpisodeResult off = Simulator(s).run();
  EXPECT_FALSE(off.summary.vehicles[0].passed);
  EXPECT_FALSE(off.summary.vehicles[1].passed);
}

TEST(RobustLevel, AGameInWhichBothWaitDoesNotHoldACarThatCanDriveOff) {
  // planner.safety_drive_off, from the level family below: at x = 30, 4.2 m
  // apart, both headed slightly toward the other. The games brake both cars
  // to a standstill 4 m apart and then plan a = 0 for both, step after step:
  // each one's moving first comes closer to the other, a Nash equilibrium in
  // which both wait (the filter passes standing still). Car 2, a little
  // ahead, has the right of way and may drive off; with drive_off it does.
  Scenario s = load_shipped("e1_homogeneous_robust.yaml");
  s.vehicles[0].x0 = VehState(30.0, 6.298, -0.0842, 2.1225);
  s.vehicles[1].x0 = VehState(30.0, 2.1407, 0.0784, 2.2238);
  for (VehicleSpec& c : s.vehicles) std::fill(c.z0.begin(), c.z0.end(), 0.0);
  ASSERT_TRUE(s.planner.safety.drive_off);  // the robust default
  const EpisodeResult on = Simulator(s).run();
  expect_safe_and_live(on.summary, "drive_off on");
  s.planner.safety.drive_off = false;
  const EpisodeResult off = Simulator(s).run();
  EXPECT_FALSE(off.summary.passed_all);
}

TEST(RobustLevel, LevelConvergingStartsAreSafeAndLive) {
  // the family nobody must go first in: two cars level at x = 10 or 30,
  // 4.1-5.5 m apart across the road, each headed 0-0.15 rad toward the
  // other, 2-4 m/s, neutral opinions, on E1's and E2's robust files; a
  // third of the draws exact mirror images (equal headings and speeds)
  std::mt19937_64 gen(20261221);
  std::uniform_real_distribution<double> gap(4.1, 5.5), mid(2.7, 4.3), h(0.0, 0.15), v(2.0, 4.0),
      coin(0.0, 1.0);
  std::vector<Scenario> starts;
  for (int k = 0; k < 40; ++k) {
    const std::string file = k % 2 ? "e2_heterogeneous_robust.yaml" : "e1_homogeneous_robust.yaml";
    const double x = coin(gen) < 0.5 ? 10.0 : 30.0;
    const double g = gap(gen), m = mid(gen), h1 = h(gen), v1 = v(gen);
    const bool mirror = coin(gen) < 1.0 / 3.0;
    const double h2 = mirror ? h1 : h(gen), v2 = mirror ? v1 : v(gen);
    starts.push_back(level_pair(file, x, m, g, h1, h2, v1, v2));
  }
  const std::vector<EpisodeResult> r = run_all(starts);
  for (std::size_t k = 0; k < starts.size(); ++k) {
    expect_safe_and_live(r[k].summary,
                         "start " + std::to_string(k) + ": " + describe_level(starts[k]));
  }
}

// Three cars level at x, one per lane of three_cars_robust (10.5, 5.25, 0),
// the outer two headed toward the middle one.
Scenario level_three(double x, double h_top, double h_bottom, double v) {
  Scenario s = load_shipped("three_cars_robust.yaml");
  s.vehicles[0].x0 = VehState(x, 10.5, -h_top, v);
  s.vehicles[1].x0 = VehState(x, 5.25, 0.0, v);
  s.vehicles[2].x0 = VehState(x, 0.0, h_bottom, v);
  for (VehicleSpec& c : s.vehicles) std::fill(c.z0.begin(), c.z0.end(), 0.0);
  return s;
}

TEST(RobustThreeCars, ThreeCarsLevelAreSafeAndLive) {
  // one per lane at x = 10, the outer two converging on the middle one:
  // before the right of way all three stopped at x = 12.6 for good
  std::vector<Scenario> starts{level_three(10.0, 0.15, 0.15, 3.0),
                               level_three(10.0, 0.1, 0.05, 2.5),
                               level_three(10.0, 0.0, 0.12, 3.5)};
  const std::vector<EpisodeResult> r = run_all(starts);
  for (std::size_t k = 0; k < starts.size(); ++k) {
    expect_safe_and_live(r[k].summary,
                         "start " + std::to_string(k) + ": " + describe_start(starts[k]));
  }
}

TEST(RobustThreeCars, StartsCloserThanTheFilterDistanceMoveApartAndGetThrough) {
  // random_anywhere's starts, but with two cars 2.5-4 m apart (legal: the
  // collision distance is 2.5 m, the filter keeps 4 m) and half of them
  // level (every car at the same x): safe, live, and the closest approach
  // is the start's, give or take what braking from the start's speeds
  // takes and the right of way's slack
  const Scenario base = load_shipped("three_cars_robust.yaml");
  std::mt19937_64 gen(20261222);
  std::uniform_real_distribution<double> close(2.5, 4.0), dir(-3.14159, 3.14159), coin(0.0, 1.0);
  std::vector<Scenario> starts;
  std::vector<std::string> what;
  while (starts.size() < 4) {
    Scenario s = base;
    const std::string w = random_anywhere(s, gen);
    // move car 2 to 2.5-4 m from car 1, in a random direction, and level
    // every car on half the draws
    const double d = close(gen), a = dir(gen);
    VehState& c1 = s.vehicles[0].x0;
    VehState& c2 = s.vehicles[1].x0;
    c2(PX) = c1(PX) + d * std::cos(a);
    c2(PY) = c1(PY) + d * std::sin(a);
    if (coin(gen) < 0.5) {
      for (VehicleSpec& c : s.vehicles) c.x0(PX) = c1(PX);
      if (std::abs(c2(PY) - c1(PY)) < 2.5) continue;
    }
    const Geometry& g = s.geometry;
    bool legal = true;
    for (const VehicleSpec& c : s.vehicles) {
      legal = legal && c.x0(PY) > g.road_y_min + 0.5 && c.x0(PY) < g.road_y_max - 0.5 &&
              c.x0(PX) >= 0.0;
    }
    const double d0 = start_distance(s);
    if (!legal || d0 < 2.5 || d0 >= 4.0) continue;
    s.symmetry = SymmetryBreaking{starts.size() + 1, 1e-6};
    what.push_back(w);
    starts.push_back(s);
  }
  const std::vector<EpisodeResult> r = run_all(starts);
  for (std::size_t k = 0; k < starts.size(); ++k) {
    const std::string w =
        "start " + std::to_string(k) + ":" + what[k] + "; " + describe_start(starts[k]);
    expect_safe_and_live(r[k].summary, w);
    EXPECT_GE(r[k].summary.min_distance, start_distance(starts[k]) -
                                             starts[k].planner.safety.way_slack -
                                             braking_approach(starts[k]) - 0.1)
        << w;
  }
}

double lowest_speed(const EpisodeRecord& r) {
  double v = std::numeric_limits<double>::infinity();
  for (const StepRecord& k : r.steps) {
    for (const VehState& x : k.x) v = std::min(v, x(V));
  }
  for (const VehState& x : r.final_state) v = std::min(v, x(V));
  return v;
}

// One car of a two-option random start: where it starts, how it plans,
// its booth weights and initial opinions.
void set_car(VehicleSpec& c, const VehState& x0, Policy policy, double w1, double w2,
             std::vector<double> z0) {
  c.x0 = x0;
  c.policy = policy;
  c.options[0].weight = w1;
  c.options[1].weight = w2;
  c.z0 = std::move(z0);
}

TEST(RobustE2, ACarBrakingAtAStandstillDoesNotReverse) {
  // vehicle.no_reverse: car 1 starts almost at rest (0.25 m/s) with car 2
  // closing from behind at 6 m/s in the lane above. Car 1's planner brakes;
  // on the authors' Euler step that sets it rolling backwards toward car 2
  // (at up to 3.5 m/s before the safety filter ranked the station first,
  // and both cars then ended stopped). With no_reverse the car stops, lets
  // car 2 by and drives on.
  Scenario s = load_shipped("e2_heterogeneous_robust.yaml");
  set_car(s.vehicles[0], VehState(22.947, 5.308, 0.0, 0.247), Policy::L1, 47.8, 50.3, {0.0, 0.0});
  set_car(s.vehicles[1], VehState(4.361, 7.457, 0.0, 5.988), Policy::L0, 63.4, 40.1,
          {-1.353, 0.944});
  ASSERT_TRUE(s.vehicles[0].dynamics.no_reverse);  // the robust default
  const EpisodeResult on = Simulator(s).run();
  EXPECT_GE(lowest_speed(on.record), 0.0);
  expect_safe_and_live(on.summary, "no_reverse on");
  for (VehicleSpec& c : s.vehicles) c.dynamics.no_reverse = false;
  // (and without the right of way: with it car 1, ahead, has the way, lets
  // car 2 do the braking and never brakes at a standstill in this start)
  s.planner.safety.right_of_way = false;
  s.planner.safety.drive_off = false;
  const EpisodeResult off = Simulator(s).run();
  EXPECT_LT(lowest_speed(off.record), -1.0);
}

TEST(RobustE2, ASlowCarThatTurnedSteeplyTowardTheEdgeStillGetsThrough) {
  // planner.safety_turn_room, from one of 30 random slow starts: both cars
  // start at 0.1-0.6 m/s and head for booth 2. Car 1 comes down across the
  // road behind car 2 at up to 0.49 rad, slows, and within 5 s at its speed
  // never sees that straightening out takes another 2 m sideways. Checking
  // the horizon's states only, it stops at the lower edge pointing 0.37 rad
  // off the road, for good; keeping the room to turn back, it gets through.
  Scenario s = load_shipped("e2_heterogeneous_robust.yaml");
  set_car(s.vehicles[0], VehState(8.997, 4.966, 0.088, 0.612), Policy::L1, 26.3, 68.6,
          {1.246, 0.0});
  set_car(s.vehicles[1], VehState(15.749, 2.724, -0.056, 0.122), Policy::L0, 28.6, 59.6,
          {1.224, -1.97});
  ASSERT_TRUE(s.planner.safety.turn_room);  // the robust default
  const EpisodeResult on = Simulator(s).run();
  expect_safe_and_live(on.summary, "safety_turn_room on");
  s.planner.safety.turn_room = false;
  const EpisodeResult off = Simulator(s).run();
  EXPECT_FALSE(off.summary.passed_all);
  EXPECT_FALSE(off.summary.vehicles[0].passed);
}

TEST(RobustE2, ACarThatComesDownIntoItsLaneLateStillGetsThrough) {
  // planner.safety_lane_backup, from one of 40 random starts (x up to 40,
  // heading up to 0.3 rad, 0-6 m/s): car 2 crosses up to booth 1 at 5.6 m/s, overshoots toward the
  // upper edge and comes down into the lane only at the first circle. Its
  // backup, turning back to heading 0, would leave it 0.25 m below the lane,
  // into the next circle, so the filter brakes it to a standstill in the
  // station, and car 1 stops behind it. Changing to the lane as a backup,
  // both get through.
  Scenario s = load_shipped("e2_heterogeneous_robust.yaml");
  set_car(s.vehicles[0], VehState(3.033, 6.97, -0.195, 1.707), Policy::L1, 30.5, 29.2,
          {0.0, -1.582});
  set_car(s.vehicles[1], VehState(8.879, 0.831, 0.192, 5.642), Policy::L1, 56.5, 26.0, {0.0, 0.0});
  ASSERT_TRUE(s.planner.safety.lane_backup);  // the robust default
  const EpisodeResult on = Simulator(s).run();
  expect_safe_and_live(on.summary, "safety_lane_backup on");
  s.planner.safety.lane_backup = false;
  // (and without the right of way, which in this start lets car 2, ahead,
  // drive on where the filter of the model without it held it)
  s.planner.safety.right_of_way = false;
  s.planner.safety.drive_off = false;
  const EpisodeResult off = Simulator(s).run();
  EXPECT_FALSE(off.summary.vehicles[1].passed);
  EXPECT_FALSE(off.summary.vehicles[0].passed);
}

TEST(RobustE2, ACarAtTheRoadEdgeAngledOutGetsBackOntoTheRoad) {
  // planner.safety_road_recovery: car 1 starts 0.3 m inside the lower edge,
  // headed 0.15 rad out of the road at 0.5 m/s, car 2 behind it. Full lock
  // bends no tighter than 30 m, so any forward motion first takes car 1
  // (1 - cos 0.15) 30 m = 0.34 m further down, past the edge: no control
  // keeps the road, the filter brakes car 1 where it is for good, and car 2
  // waits behind it. With the recovery it takes the quickest way back, no
  // deeper than that needs, and both get through.
  Scenario s = load_shipped("e2_heterogeneous_robust.yaml");
  s.vehicles[0].x0 = VehState(10.0, -1.2, -0.15, 0.5);
  s.vehicles[1].x0 = VehState(3.0, 0.5, 0.0, 3.0);
  for (VehicleSpec& c : s.vehicles) std::fill(c.z0.begin(), c.z0.end(), 0.0);
  ASSERT_TRUE(s.planner.safety.road_recovery);  // the robust default
  const EpisodeResult on = Simulator(s).run();
  EXPECT_TRUE(on.summary.passed_all) << outcome(on.summary);
  EXPECT_FALSE(on.summary.collision);
  EXPECT_FALSE(on.summary.obstacle_entered);
  double lowest = s.vehicles[0].x0(PY);
  for (const StepRecord& k : on.record.steps) lowest = std::min(lowest, k.x[0](PY));
  const double unavoidable = -1.2 + s.vehicles[0].dynamics.turn_back_offset(-0.15);
  EXPECT_GE(lowest, unavoidable - 0.05);  // no deeper than the way back needs
  EXPECT_GT(on.summary.vehicles[0].safety_actions[static_cast<int>(SafetyAction::Recover)], 0);
  s.planner.safety.road_recovery = false;
  const EpisodeResult off = Simulator(s).run();
  EXPECT_FALSE(off.summary.vehicles[0].passed);
}

TEST(RobustE2, SteeringDoesNotChatterWhereThePaperModelDoes) {
  // the paper model's period-2 opinions drive the steering from bound to
  // bound; the robust model's integrated opinions do not
  Scenario paper = load_shipped("e2_heterogeneous.yaml");
  paper.steps = 200;
  const Scenario robust = load_shipped("e2_heterogeneous_robust.yaml");
  const EpisodeResult rp = Simulator(paper).run();
  const EpisodeResult rr = Simulator(robust).run();
  int paper_flips = 0, robust_flips = 0;
  for (int car = 0; car < 2; ++car) {
    paper_flips += bang_bang_flips(rp.record, car, paper.vehicles[car].dynamics);
    robust_flips += bang_bang_flips(rr.record, car, robust.vehicles[car].dynamics);
  }
  EXPECT_GT(paper_flips, 10);
  EXPECT_LE(robust_flips, paper_flips / 4);
  expect_safe_and_live(rr.summary, "E2 robust");
}

// The value bias of agent 0 in a {3, 2} game whose value depends only on
// agent 0's own option.
Eigen::VectorXd bias_of_three(ValueBiasForm form, const Eigen::Vector3d& own) {
  const OptionLayout lay({3, 2});
  Eigen::VectorXd v(lay.num_combos());
  for (int c = 0; c < lay.num_combos(); ++c) v(c) = own(lay.combo(c)[0]);
  GinodConfig cfg;
  cfg.value_bias_form = form;
  return Ginod(lay, cfg, 0.2).value_bias(0, v, Eigen::VectorXd::Zero(lay.total()));
}

TEST(RobustOpinions, BestRivalBiasSeparatesTheTwoCheapestOfThreeOptions) {
  // booth 1 far worse, booths 2 and 3 close (three_cars_robust: car 3 near
  // y = 1.5): the standardised bias gives 2 and 3 almost the same push, the
  // best-rival bias pushes 3 (the cheapest) up and both others down
  const Eigen::Vector3d own(150.0, 2.0, 0.0);
  const Eigen::VectorXd st = bias_of_three(ValueBiasForm::Standardised, own);
  const Eigen::VectorXd br = bias_of_three(ValueBiasForm::BestRival, own);
  EXPECT_LT(std::abs(st(2) - st(1)), 0.05);
  EXPECT_GT(br(2), 0.99);
  EXPECT_LT(br(1), -0.99);
  EXPECT_LT(br(0), -0.99);
  // equal values: no bias (Corollary 1 holds)
  EXPECT_EQ(bias_of_three(ValueBiasForm::BestRival, Eigen::Vector3d::Constant(5.0)),
            Eigen::VectorXd(Eigen::VectorXd::Zero(3)));
}

TEST(RobustOpinions, BestRivalBiasEqualsTheStandardisedOneForTwoOptions) {
  const OptionLayout lay({2, 2});
  std::mt19937_64 gen(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  GinodConfig st, br;
  br.value_bias_form = ValueBiasForm::BestRival;
  for (int k = 0; k < 20; ++k) {
    Eigen::VectorXd v(4), z(4);
    for (int c = 0; c < 4; ++c) v(c) = 100.0 * u(gen);
    for (int c = 0; c < 4; ++c) z(c) = u(gen);
    const Eigen::VectorXd a = Ginod(lay, st, 0.2).value_bias(0, v, z);
    const Eigen::VectorXd b = Ginod(lay, br, 0.2).value_bias(0, v, z);
    EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(RobustOpinions, BestRivalBiasDerivativesMatchFiniteDifferences) {
  const OptionLayout lay({3, 3});
  std::mt19937_64 gen(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  GinodConfig cfg;
  cfg.value_bias_form = ValueBiasForm::BestRival;
  cfg.std_epsilon = 0.5;  // a smooth bias, so the difference quotient is accurate
  const Ginod g(lay, cfg, 0.2);
  Eigen::VectorXd v(9), z(6);
  for (int c = 0; c < 9; ++c) v(c) = 3.0 * u(gen);
  for (int c = 0; c < 6; ++c) z(c) = u(gen);
  Eigen::MatrixXd dv(9, 2);
  for (int c = 0; c < 9; ++c) dv.row(c) << u(gen), u(gen);
  std::vector<Eigen::VectorXd> db;
  g.value_bias(1, v, z, &dv, &db);
  const double h = 1e-6;
  for (int k = 0; k < 2; ++k) {
    const Eigen::VectorXd vp = v + h * dv.col(k), vm = v - h * dv.col(k);
    const Eigen::VectorXd fd = (g.value_bias(1, vp, z) - g.value_bias(1, vm, z)) / (2 * h);
    EXPECT_LT((db[k] - fd).cwiseAbs().maxCoeff(), 1e-6) << k;
  }
}

TEST(RobustThreeCars, EachCarTakesItsOwnBoothSafelyAndLive) {
  // with the standardised bias car 3 stays undecided between booths 2 and 3,
  // drifts up into booth 2's lane and takes it; car 2 is pushed to booth 1
  // and car 1 follows car 3 through booth 2 (booths 2, 1, 2)
  const Scenario s = load_shipped("three_cars_robust.yaml");
  ASSERT_EQ(s.ginod.value_bias_form, ValueBiasForm::BestRival);
  ASSERT_EQ(s.steps, 200);
  const EpisodeResult r = Simulator(s).run();
  expect_safe_and_live(r.summary, "three cars robust");
  for (int i = 0; i < 3; ++i) EXPECT_EQ(r.summary.vehicles[i].booth, i + 1) << outcome(r.summary);
}

TEST(RobustThreeCars, ExactlyNeutralOpinionsStillGiveEachCarItsOwnBooth) {
  Scenario s = load_shipped("three_cars_robust.yaml");
  for (VehicleSpec& v : s.vehicles) v.z0 = {0.0, 0.0, 0.0};
  s.symmetry = SymmetryBreaking{1, 1e-6};
  const EpisodeResult r = Simulator(s).run();
  expect_safe_and_live(r.summary, "three cars robust, neutral");
  for (int i = 0; i < 3; ++i) EXPECT_EQ(r.summary.vehicles[i].booth, i + 1) << outcome(r.summary);
}

// ------------------------------------------------------------ reachability

// The last x (on a 0.25 m grid) from which a car at y0, heading along the
// road, can still reach the lane at lane_y past E1's station.
double last_reachable_x(double y0, double lane_y, double margin) {
  const Scenario s = load_shipped("e1_homogeneous_robust.yaml");
  const std::vector<Circle> circles = s.geometry.all_circles();
  double last = -1.0;
  for (double x = 0.0; x < 60.0; x += 0.25) {
    if (lane_reachable(s.vehicle, VehState(x, y0, 0.0, 3.0), lane_y, circles, s.planner.reach,
                       margin, s.dt)) {
      last = x;
    }
  }
  return last;
}

TEST(RobustReach, AnUpperLaneCarCannotReachTheLowerBoothLateInTheApproach) {
  // the first circle begins at x = 46.5; full lock bends the path no tighter
  // than L / tan(0.1) = 30 m, so the 7 m lane change takes about 28 m
  const double down = last_reachable_x(7.0, 0.0, 0.0);
  EXPECT_GT(down, 46.5 - 30.0);
  EXPECT_LT(down, 46.5 - 15.0);
  // its own lane stays open all the way through the station
  EXPECT_GE(last_reachable_x(7.0, 7.0, 0.0), 59.0);
  // the margin moves the station that much toward the car
  EXPECT_NEAR(last_reachable_x(7.0, 0.0, 6.0), down - 6.0, 0.25);
  // from the station's centre line both lanes close at the same point
  EXPECT_NEAR(last_reachable_x(3.5, 7.0, 0.0), last_reachable_x(3.5, 0.0, 0.0), 0.25);
  EXPECT_LT(last_reachable_x(3.5, 0.0, 0.0), 46.5);
}

TEST(RobustReach, ACarKeepsTheBoothsItCanReachAndAllWhenItCanReachNone) {
  const Scenario s = load_shipped("e1_homogeneous_robust.yaml");
  const PlanningProblem p = planning_problem(s);
  const OptionLayout lay = option_layout(s);
  JointState x(2 * kNx);
  x << 30.0, 7.0, 0.0, 3.0,  // car 1 in the upper lane, 16.5 m before the station
      45.0, 3.5, 0.0, 3.0;   // car 2 on the centre line, 1.5 m before it
  const OptionMask m = reachable_options(lay, x, p.qmdp.option_lanes, p.qmdp.vehicles,
                                         p.qmdp.circles, s.planner.reach, s.dt);
  ASSERT_EQ(m.size(), 4);
  EXPECT_TRUE(m(0));          // car 1, booth 1 (its lane)
  EXPECT_FALSE(m(1));         // car 1, booth 2
  EXPECT_TRUE(m(2) && m(3));  // car 2 reaches neither: the check says nothing
  // a booth reachable only without the margin still counts when it is the
  // car's only one: car 1 at y = 5, between the two limits for booth 1
  const double open = last_reachable_x(5.0, 7.0, 0.0);
  x.segment<kNx>(0) = VehState(open - 2.0, 5.0, 0.0, 3.0);
  ASSERT_FALSE(lane_reachable(s.vehicle, x.segment<kNx>(0), 7.0, p.qmdp.circles, s.planner.reach,
                              s.planner.reach.margin, s.dt));
  const OptionMask m2 = reachable_options(lay, x, p.qmdp.option_lanes, p.qmdp.vehicles,
                                          p.qmdp.circles, s.planner.reach, s.dt);
  EXPECT_TRUE(m2(0));
  EXPECT_FALSE(m2(1));
}

TEST(RobustReach, TheMixtureAndTheNominalSubgameSkipUnreachableBooths) {
  const Scenario s = load_shipped("e1_homogeneous_robust.yaml");
  const PlanningProblem p = planning_problem(s);
  const OptionLayout lay = option_layout(s);
  const QmdpPlanner q(p.qmdp, lay);
  OptionMask m = OptionMask::Constant(4, true);
  m(1) = false;  // car 1 cannot reach booth 2
  Eigen::VectorXd z(4);
  z << -0.3, 0.8, 0.2, -0.1;  // car 1 leans to booth 2, car 2 to booth 1
  EXPECT_EQ(q.nominal_combo(0, z), lay.combo_index({1, 0}));
  EXPECT_EQ(q.nominal_combo(0, z, m), lay.combo_index({0, 0}));
  CombinationProbabilities probs(lay);
  probs.evaluate(z, false);
  Eigen::VectorXd P = probs.p();
  Eigen::MatrixXd G = probs.gradient();
  q.restrict_mixture(m, P, &G);
  EXPECT_NEAR(P.sum(), 1.0, 1e-15);
  for (int c = 0; c < lay.num_combos(); ++c) {
    if (lay.combo(c)[0] == 1) EXPECT_EQ(P(c), 0.0) << c;
    else EXPECT_GT(P(c), 0.0) << c;
  }
  // the restricted weights' gradient against central differences in z
  const double h = 1e-6;
  for (int k = 0; k < 4; ++k) {
    Eigen::VectorXd zp = z, zm = z;
    zp(k) += h;
    zm(k) -= h;
    probs.evaluate(zp, false);
    Eigen::VectorXd Pp = probs.p();
    probs.evaluate(zm, false);
    Eigen::VectorXd Pm = probs.p();
    q.restrict_mixture(m, Pp, nullptr);
    q.restrict_mixture(m, Pm, nullptr);
    EXPECT_LT(((Pp - Pm) / (2 * h) - G.row(k).transpose()).cwiseAbs().maxCoeff(), 1e-8) << k;
  }
  // a mask that allows everything leaves the mixture alone
  probs.evaluate(z, false);
  Eigen::VectorXd P0 = probs.p();
  q.restrict_mixture(OptionMask::Constant(4, true), P0, nullptr);
  EXPECT_EQ(P0, probs.p());
}

TEST(RobustReach, ASymmetricContestIsLiveOnlyWithReachability) {
  // both cars prefer booth 2 from either lane (weights 30, 50), level, 6.5 m
  // apart across the road: both pick booth 2 at the same step; without the
  // check the upper car holds to it until it has to stop in front of the
  // circles (11 of 12 seeds stall), with it the car turns to booth 1
  Scenario base = load_shipped("contested_robust.yaml");
  base.vehicles[0].x0 = VehState(0.0, 6.75, 0.0, 3.0);
  base.vehicles[1].x0 = VehState(0.0, 0.25, 0.0, 3.0);
  for (VehicleSpec& v : base.vehicles) {
    v.options[0].weight = 30.0;
    v.options[1].weight = 50.0;
    v.policy = Policy::L0;
  }
  ASSERT_TRUE(base.planner.reach.enabled);
  int stalled_without = 0;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    Scenario s = base;
    s.symmetry.seed = seed;
    const EpisodeResult with = Simulator(s).run();
    expect_safe_and_live(with.summary, label("seed ", seed));
    EXPECT_EQ(with.summary.vehicles[0].booth, 1) << outcome(with.summary);
    EXPECT_EQ(with.summary.vehicles[1].booth, 2) << outcome(with.summary);
    s.planner.reach.enabled = false;
    stalled_without += !Simulator(s).run().summary.passed_all;
  }
  EXPECT_GE(stalled_without, 2);
}

}  // namespace
}  // namespace og
