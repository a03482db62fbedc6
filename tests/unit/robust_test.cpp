// The robust model end to end (deploy/scenarios/*_robust.yaml): safe (no
// collision, no station entry, no road departure) and live (every car past
// the station) over 200 steps, from the published starts, from exactly
// neutral opinions and from random starts; and the steering does not chatter.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "sim/simulator.hpp"

namespace og {
namespace {

Scenario load(const std::string& file) {
  return load_scenario_file(std::string(OG_SOURCE_DIR) + "/deploy/scenarios/" + file);
}

std::string outcome(const EpisodeSummary& s) {
  std::string o = "booths";
  for (const VehicleOutcome& v : s.vehicles) o += " " + (v.booth ? std::to_string(*v.booth) : "-");
  o += ", min distance " + std::to_string(s.min_distance);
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
    const bool at_bounds = (a == p.delta_min && b == p.delta_max) ||
                           (a == p.delta_max && b == p.delta_min);
    flips += at_bounds;
  }
  return flips;
}

TEST(RobustE1, PublishedStartTakesBooths1And2SafelyAndLive) {
  const Scenario s = load("e1_homogeneous_robust.yaml");
  const EpisodeResult r = Simulator(s).run();
  expect_safe_and_live(r.summary, "E1 robust");
  EXPECT_EQ(r.summary.vehicles[0].booth, 1);
  EXPECT_EQ(r.summary.vehicles[1].booth, 2);
}

TEST(RobustE1, ExactlyNeutralOpinionsKeepEachCarOnItsSide) {
  Scenario s = load("e1_homogeneous_robust.yaml");
  for (VehicleSpec& v : s.vehicles) v.z0 = {0.0, 0.0};
  s.symmetry = SymmetryBreaking{1, 1e-6};
  const EpisodeResult r = Simulator(s).run();
  expect_safe_and_live(r.summary, "E1 robust, neutral");
  EXPECT_EQ(r.summary.vehicles[0].booth, 1);  // car 1 starts in the upper half
  EXPECT_EQ(r.summary.vehicles[1].booth, 2);
}

TEST(RobustE1, RandomStartsOnEitherSideAreSafeLiveAndUncrossed) {
  // car 1 anywhere in the upper half of the approach, car 2 in the lower,
  // both neutral: every start ends with each car through the booth on its
  // side, without a collision, a station entry or a road departure
  const Scenario base = load("e1_homogeneous_robust.yaml");
  std::mt19937_64 gen(20261215);
  std::uniform_real_distribution<double> x(0.0, 10.0), upper(4.0, 7.5), lower(-0.5, 3.0);
  for (int k = 0; k < 6; ++k) {
    Scenario s = base;
    s.vehicles[0].x0 = VehState(x(gen), upper(gen), 0.0, 3.0);
    s.vehicles[1].x0 = VehState(x(gen), lower(gen), 0.0, 3.0);
    for (VehicleSpec& v : s.vehicles) v.z0 = {0.0, 0.0};
    s.symmetry = SymmetryBreaking{static_cast<std::uint64_t>(k + 1), 1e-6};
    const EpisodeResult r = Simulator(s).run();
    const std::string what = "start " + std::to_string(k) + ": car 1 at (" +
                             std::to_string(s.vehicles[0].x0(PX)) + ", " +
                             std::to_string(s.vehicles[0].x0(PY)) + "), car 2 at (" +
                             std::to_string(s.vehicles[1].x0(PX)) + ", " +
                             std::to_string(s.vehicles[1].x0(PY)) + ")";
    expect_safe_and_live(r.summary, what);
    EXPECT_EQ(r.summary.vehicles[0].booth, 1) << what;
    EXPECT_EQ(r.summary.vehicles[1].booth, 2) << what;
  }
}

TEST(RobustE2, SteeringDoesNotChatterWhereThePaperModelDoes) {
  // the paper model's period-2 opinions drive the steering from bound to
  // bound; the robust model's integrated opinions do not
  Scenario paper = load("e2_heterogeneous.yaml");
  paper.steps = 200;
  const Scenario robust = load("e2_heterogeneous_robust.yaml");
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

}  // namespace
}  // namespace og
