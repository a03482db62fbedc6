// The single-process receding-horizon simulator (model.md section 7): E1 is
// deterministic and reproduces the published outcome, opinions feel only the
// damping while every subgame is the same game (Corollary 1), the seeded
// symmetry breaking is deterministic, and three cars run end to end.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "planning/agent_planner.hpp"
#include "scenario/scenario.hpp"
#include "sim/simulator.hpp"
#include "sim/sweep.hpp"
#include "util/rng.hpp"

#include "support.hpp"
#include "support_record.hpp"

namespace og {
namespace {

using test::expect_identical;
using test::load_shipped;

void expect_finite(const EpisodeResult& r, int cars, int steps) {
  ASSERT_EQ(static_cast<int>(r.record.steps.size()), steps);
  for (const StepRecord& row : r.record.steps) {
    ASSERT_EQ(static_cast<int>(row.x.size()), cars);
    ASSERT_EQ(static_cast<int>(row.u.size()), cars);
    ASSERT_EQ(static_cast<int>(row.z.size()), cars);
    ASSERT_EQ(static_cast<int>(row.lambda.size()), cars);
    ASSERT_EQ(static_cast<int>(row.poi.size()), cars);
    for (int i = 0; i < cars; ++i) {
      EXPECT_TRUE(row.x[i].allFinite()) << "step " << row.step;
      EXPECT_TRUE(row.u[i].allFinite()) << "step " << row.step;
      EXPECT_TRUE(row.z[i].allFinite()) << "step " << row.step;
      EXPECT_TRUE(std::isfinite(row.lambda[i])) << "step " << row.step;
      EXPECT_TRUE(std::isfinite(row.poi[i])) << "step " << row.step;
    }
  }
  ASSERT_EQ(static_cast<int>(r.record.final_state.size()), cars);
  for (const VehState& x : r.record.final_state) EXPECT_TRUE(x.allFinite());
  EXPECT_FALSE(r.record.partial);
  EXPECT_FALSE(r.summary.partial);
  EXPECT_EQ(r.summary.steps, steps);
  ASSERT_EQ(static_cast<int>(r.summary.vehicles.size()), cars);
  EXPECT_TRUE(std::isfinite(r.summary.min_distance));
}

// One E1 episode shared by the tests below (about a second each).
const EpisodeResult& e1_run() {
  static const EpisodeResult r = Simulator(load_shipped("e1_homogeneous.yaml")).run();
  return r;
}

TEST(SimulatorE1, DeterministicBitForBit) {
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  Simulator sim(s);
  int rows = 0;
  const EpisodeResult again = sim.run([&](const StepRecord& r) {
    EXPECT_EQ(r.step, rows);
    ++rows;
  });
  EXPECT_EQ(rows, s.steps);
  expect_identical(e1_run().record, again.record);
  // a second run of the same simulator object starts from scratch too
  const EpisodeResult third = sim.run();
  expect_identical(again.record, third.record);
}

TEST(SimulatorE1, ReproducesThePublishedOutcome) {
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  const EpisodeResult& r = e1_run();
  expect_finite(r, 2, s.steps);
  const EpisodeSummary& sum = r.summary;
  ASSERT_TRUE(sum.vehicles[0].booth.has_value());
  ASSERT_TRUE(sum.vehicles[1].booth.has_value());
  EXPECT_EQ(*sum.vehicles[0].booth, 1) << "car 1 takes booth 1 (upper)";
  EXPECT_EQ(*sum.vehicles[1].booth, 2) << "car 2 takes booth 2 (lower)";
  ASSERT_TRUE(sum.vehicles[0].opinion_formed_step.has_value());
  ASSERT_TRUE(sum.vehicles[1].opinion_formed_step.has_value());
  EXPECT_LT(*sum.vehicles[1].opinion_formed_step, *sum.vehicles[0].opinion_formed_step)
      << "car 2 decides before car 1";
  EXPECT_FALSE(sum.collision) << "min distance " << sum.min_distance;
  EXPECT_GE(sum.min_distance, s.collision_distance);
  EXPECT_FALSE(sum.road_departure);
  EXPECT_FALSE(sum.vehicles[0].left_road);
  EXPECT_FALSE(sum.vehicles[1].left_road);
  // the formed opinions point at the booths taken
  const StepRecord& last = r.record.steps.back();
  EXPECT_GT(softmax(last.z[0])(0), s.ginod.formed_threshold);  // car 1: option 1 = booth 1
  EXPECT_GT(softmax(last.z[1])(1), s.ginod.formed_threshold);  // car 2: option 2 = booth 2
}

TEST(SimulatorE1, OnlyDampingWhileTheLaneCostsAreOutOfReach) {
  // While no car can reach px_lb within the horizon every subgame is the same
  // game (Corollary 1): PoI = 1, the attention stays 0 and the opinions decay
  // by exactly the damping, z_{k+1} = (1 - dt d) z_k.
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  const EpisodeResult& r = e1_run();
  // generous: from 3 m/s with a_max = 1 over the 3 s horizon a rollout covers < 13.5 m
  const double reach = 16.0;
  int checked = 0;
  for (std::size_t k = 0; k + 1 < r.record.steps.size(); ++k) {
    const StepRecord& row = r.record.steps[k];
    bool far = true;
    for (const VehState& x : row.x) far = far && x(PX) + reach < s.costs.px_lb;
    if (!far) break;
    ++checked;
    const StepRecord& next = r.record.steps[k + 1];
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(row.poi[i], 1.0, 1e-12) << "step " << k;
      EXPECT_EQ(row.lambda[i], 0.0) << "step " << k;
      const Eigen::VectorXd want = row.z[i] * (1.0 - s.dt * s.ginod.damping);
      EXPECT_LT((next.z[i] - want).cwiseAbs().maxCoeff(), 1e-15) << "step " << k;
    }
  }
  EXPECT_GE(checked, 5);
  // and later the opinions do move beyond the damping (attention rises)
  double max_lambda = 0.0;
  for (const StepRecord& row : r.record.steps) max_lambda = std::max(max_lambda, row.lambda[0]);
  EXPECT_GT(max_lambda, 0.1);
}

TEST(InitialOpinions, TheSeedDrawsTheSamePerturbationAndSigmaZeroNone) {
  Scenario s = load_shipped("e3_l1_vs_l0.yaml");
  const Eigen::VectorXd z0 = (Eigen::VectorXd(4) << s.vehicles[0].z0[0], s.vehicles[0].z0[1],
                              s.vehicles[1].z0[0], s.vehicles[1].z0[1])
                                 .finished();
  s.symmetry.sigma = 1e-6;
  s.symmetry.seed = 7;
  const Eigen::VectorXd a = initial_opinions(s), b = initial_opinions(s);
  EXPECT_TRUE(a == b) << "same seed, same opinions";
  EXPECT_FALSE(a == z0);
  EXPECT_LT((a - z0).cwiseAbs().maxCoeff(), 1e-5);  // 10 sigma
  // z0 + sigma n, n drawn from PortableNormal(seed) in agent then option order
  PortableNormal n(7);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(a(k), z0(k) + 1e-6 * n());
  s.symmetry.seed = 8;
  const Eigen::VectorXd c = initial_opinions(s);
  EXPECT_FALSE(c == a) << "different seed, different opinions";
  for (int k = 0; k < 4; ++k) EXPECT_NE(c(k), a(k));
  s.symmetry.sigma = 0.0;
  EXPECT_TRUE(initial_opinions(s) == z0) << "sigma 0: exactly z0";
  // E1 ships without perturbation
  const Scenario e1 = load_shipped("e1_homogeneous.yaml");
  const Eigen::VectorXd ze = initial_opinions(e1);
  EXPECT_EQ(ze(0), 0.01);
  EXPECT_EQ(ze(1), -0.01);
  EXPECT_EQ(ze(2), -0.01);
  EXPECT_EQ(ze(3), 0.01);
}

TEST(Sweep, AFailingEpisodeIsReportedNotFatal) {
  // an exception in a worker thread would end the process; the sweep
  // rethrows it in the caller, naming the seed
  Scenario s = load_shipped("e1_homogeneous.yaml");
  s.vehicles[1].options.clear();  // not a game: building its subgames throws
  s.vehicles[1].z0.clear();
  try {
    run_sweep(s, 5, 2, 3, 2);
    FAIL() << "the sweep did not report the failure";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("sweep: seed "), std::string::npos) << e.what();
  }
}

TEST(Summary, CountsThePricesOfIndecisionHeldAtTheCap) {
  Scenario s = load_shipped("e1_homogeneous.yaml");
  s.steps = 40;
  s.ginod.poi_cap = 1.2;  // low enough that the cap holds PoI at some steps
  Simulator sim(s);
  const EpisodeResult r = sim.run();
  int at_cap = 0;
  for (const StepRecord& row : r.record.steps) {
    for (double p : row.poi) at_cap += p >= s.ginod.poi_cap;
  }
  EXPECT_GT(at_cap, 0);
  EXPECT_EQ(r.summary.poi_capped, at_cap);
}

TEST(PortableNormal, IsStandardNormalAndRepeatsPerSeed) {
  PortableNormal a(123), b(123), c(124);
  double sum = 0.0, sq = 0.0;
  bool differs = false;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    const double x = a();
    EXPECT_EQ(x, b());
    differs = differs || x != c();
    sum += x;
    sq += x * x;
  }
  EXPECT_TRUE(differs);
  const double mean = sum / n, var = sq / n - mean * mean;
  EXPECT_NEAR(mean, 0.0, 5.0 / std::sqrt(n));
  EXPECT_NEAR(var, 1.0, 0.05);
}

TEST(SimulatorThreeCars, AnEpisodeRunsToTheEndFiniteWithThreeOptionOpinions) {
  const Scenario s = load_shipped("three_cars.yaml");
  ASSERT_EQ(s.num_vehicles(), 3);
  const EpisodeResult r = Simulator(s).run();
  expect_finite(r, 3, s.steps);
  for (const StepRecord& row : r.record.steps) {
    for (int i = 0; i < 3; ++i) EXPECT_EQ(row.z[i].size(), 3);
  }
}

}  // namespace
}  // namespace og
