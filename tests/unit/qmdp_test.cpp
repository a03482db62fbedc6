// The opinion-weighted QMDP planners (model.md section 6): the L0 and L1
// objectives' gradients against finite differences, the L0 solve against a
// brute-force grid, the L1 opinion prediction against finite differences and
// against the agents' own GiNOD step / Lemma 3's closed form, the safe
// fallback and the nominal subgame.
#include "planning/qmdp.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "episode/problem.hpp"
#include "planning/agent_planner.hpp"
#include "scenario/scenario.hpp"

#include "support.hpp"

namespace og {
namespace {

using test::load_shipped;

using Eigen::MatrixXd;
using Eigen::VectorXd;

VectorXd vec(std::initializer_list<double> v) {
  VectorXd out(static_cast<int>(v.size()));
  int i = 0;
  for (double d : v) out(i++) = d;
  return out;
}

// An AgentPlanner prepared at (x, z, zbar, lambda) and the PlanningInput it
// builds, rebuilt here from the public pieces.
struct Prepared {
  Scenario s;
  AgentPlanner planner;
  CombinationProbabilities pz, pzbar;
  PlanningInput in;
  bool ok = false;
  Prepared(const Scenario& sc, const JointState& x, const VectorXd& z, const VectorXd& zbar,
           const VectorXd& lambda)
      : s(sc), planner(planning_problem(sc)), pz(planner.layout()), pzbar(planner.layout()) {
    OpinionState o{z, zbar, lambda};
    ok = planner.prepare(x, o);
    pz.evaluate(z, false);
    pzbar.evaluate(zbar, true);
    // (the scenarios here have no interaction groups: one group of every car)
    const AgentPlanner::Group* g = planner.group_of(0);
    in.games = g ? &g->games : nullptr;
    in.x = x;
    in.z = z;
    in.zbar = zbar;
    in.lambda = lambda;
    in.probs_z = &pz;
    in.probs_zbar = &pzbar;
  }
  const QmdpPlanner& q() const { return planner.qmdp(); }
};

struct Opinions {
  VectorXd z, zbar, lambda;
};

// Small non-uniform opinions, the nominal opinion a little behind them.
Opinions small_opinions() {
  return {vec({0.02, -0.01, -0.015, 0.03}), vec({0.015, -0.005, -0.01, 0.02}), vec({1.5, 2.0})};
}

// Nearly uniform opinions (differences of 1e-4): the raw-Hessian forms (paper,
// Lemma 3) are saturated by the small opinions above, not by these.
Opinions near_uniform_opinions() {
  const double d = 1e-4;
  return {vec({0.01 + d, 0.01 - 0.5 * d, 0.01 - 0.8 * d, 0.01 + 1.5 * d}),
          vec({0.01 + 0.5 * d, 0.01 - 0.25 * d, 0.01 - 0.3 * d, 0.01 + 0.7 * d}), vec({1.5, 2.0})};
}

std::unique_ptr<Prepared> prepare(const Scenario& s, const JointState& x,
                                  const Opinions& o = small_opinions()) {
  auto p = std::make_unique<Prepared>(s, x, o.z, o.zbar, o.lambda);
  EXPECT_TRUE(p->ok) << p->planner.failures();
  return p;
}

JointState past_px_lb() {
  JointState x(8);
  x << 31.0, 4.6, 0.04, 3.1, 35.0, 2.4, -0.03, 2.9;
  return x;
}

// E1 and E1 with value_half toggled, at the initial state and past px_lb.
std::vector<std::unique_ptr<Prepared>> e1_cases() {
  std::vector<std::unique_ptr<Prepared>> out;
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  Scenario t = s;
  t.options.value_half = !t.options.value_half;
  for (const Scenario* sc : std::vector<const Scenario*>{&s, &t}) {
    out.push_back(prepare(*sc, initial_state(*sc)));
    out.push_back(prepare(*sc, past_px_lb()));
  }
  return out;
}

std::string label(const Prepared& p, int ego) {
  return p.s.name + " value_half=" + std::to_string(p.s.options.value_half) +
         " px=" + std::to_string(p.in.x(0)) + " ego=" + std::to_string(ego);
}

// ------------------------------------------------------------------ L0

TEST(L0Objective, GradientMatchesFiniteDifferences) {
  for (const auto& p : e1_cases()) {
    for (int ego = 0; ego < 2; ++ego) {
      for (const VehControl& u : {VehControl(0.0, 0.0), VehControl(0.7, -0.08),
                                  VehControl(-1.6, 0.05), VehControl(0.2, 0.099)}) {
        VehControl g;
        const double J = p->q().l0_objective(ego, p->in, u, &g);
        EXPECT_DOUBLE_EQ(J, p->q().l0_objective(ego, p->in, u, nullptr));
        // h = 1e-4: the objective is a difference of large quadratic terms, so
        // roundoff (~1e-16 |terms| / h) dominates a smaller step
        const double h = 1e-4;
        for (int c = 0; c < 2; ++c) {
          VehControl up = u, um = u;
          up(c) += h;
          um(c) -= h;
          const double fd = (p->q().l0_objective(ego, p->in, up, nullptr) -
                             p->q().l0_objective(ego, p->in, um, nullptr)) /
                            (2 * h);
          EXPECT_NEAR(g(c), fd, 1e-6 * (1.0 + std::abs(fd)) + 1e-10 * std::abs(J))
              << label(*p, ego) << " component " << c;
        }
      }
    }
  }
}

TEST(L0Objective, IsTheOpinionWeightedQuadraticValue) {
  // eq. 13 evaluated directly from the subgame solutions
  for (const auto& p : e1_cases()) {
    const Scenario& s = p->s;
    const double q = s.options.value_half ? 0.5 : 1.0;
    const int L = s.ginod.lookahead;
    for (int ego = 0; ego < 2; ++ego) {
      const VehControl u(0.3, -0.04);
      const SubgameSolution& gn = p->in.games->solution(p->q().nominal_combo(ego, p->in.z));
      const VehControl du = u - VehControl(gn.us[0].segment<2>(2 * ego));
      double J = s.planner.w_a * du(0) * du(0) + s.planner.w_delta * du(1) * du(1);
      for (int c = 0; c < p->in.games->num_combos(); ++c) {
        const SubgameSolution& g = p->in.games->solution(c);
        JointControl uj = g.us[0];
        uj.segment<2>(2 * ego) = u;
        const VectorXd e = joint_step(s.dynamics(), p->in.x, uj, s.dt) - g.xs[L];
        J += p->pz.p()(c) * (q * e.dot(g.Z0[ego] * e) + g.zeta0[ego].dot(e));
      }
      EXPECT_NEAR(p->q().l0_objective(ego, p->in, u, nullptr), J, 1e-9 * (1.0 + std::abs(J)))
          << label(*p, ego);
    }
  }
}

TEST(PlanL0, NoWorseThanABruteForceGrid) {
  for (const auto& p : e1_cases()) {
    for (int ego = 0; ego < 2; ++ego) {
      const VehicleParams& v = p->s.vehicles[ego].dynamics;
      double grid_min = std::numeric_limits<double>::infinity();
      const int n = 201;
      for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) {
          const VehControl u(v.a_min + (v.a_max - v.a_min) * i / (n - 1),
                             v.delta_min + (v.delta_max - v.delta_min) * j / (n - 1));
          grid_min = std::min(grid_min, p->q().l0_objective(ego, p->in, u, nullptr));
        }
      }
      const PlanResult r = p->q().plan_l0(ego, p->in);
      EXPECT_FALSE(r.fallback) << r.error;
      EXPECT_GE(r.u(0), v.a_min);
      EXPECT_LE(r.u(0), v.a_max);
      EXPECT_GE(r.u(1), v.delta_min);
      EXPECT_LE(r.u(1), v.delta_max);
      EXPECT_NEAR(r.objective, p->q().l0_objective(ego, p->in, r.u, nullptr),
                  1e-12 * (1.0 + std::abs(r.objective)));
      EXPECT_LE(r.objective, grid_min + 1e-9 * (1.0 + std::abs(grid_min))) << label(*p, ego);
      EXPECT_GT(r.evaluations, 0);
      // plan() gives the same control, and so does the AgentPlanner
      const PlanResult viaplan = p->q().plan(ego, Policy::L0, p->in);
      EXPECT_FALSE(viaplan.fallback);
      EXPECT_EQ(viaplan.u, r.u);
      EXPECT_EQ(p->planner.control(ego, Policy::L0).u, r.u);
    }
  }
}

// ------------------------------------------------------------------ L1

struct L1Variant {
  L1OpinionStep step;
  GinodForm form;
  std::string name;
  bool robust = false;  // the value bias and the opinion substeps on
};

std::vector<L1Variant> l1_variants() {
  return {{L1OpinionStep::Ginod, GinodForm::Operational, "ginod/operational"},
          {L1OpinionStep::Ginod, GinodForm::Paper, "ginod/paper"},
          {L1OpinionStep::Lemma3, GinodForm::Operational, "lemma3/operational"},
          {L1OpinionStep::Lemma3, GinodForm::Paper, "lemma3/paper"},
          {L1OpinionStep::Ginod, GinodForm::Operational, "ginod/operational robust", true},
          {L1OpinionStep::Ginod, GinodForm::Paper, "ginod/paper robust", true}};
}

Scenario e3_variant(const L1Variant& v) {
  Scenario s = load_shipped("e3_l1_vs_l0.yaml");
  EXPECT_EQ(s.vehicles[0].policy, Policy::L1);
  s.options.l1_opinion_step = v.step;
  s.ginod.form = v.form;
  if (v.robust) {
    s.ginod.value_bias = 1.0;
    s.ginod.substeps = 10;
  }
  return s;
}

JointState e3_past_px_lb() {
  JointState x(8);
  x << 26.0, 4.8, 0.03, 3.0, 30.0, 2.3, -0.02, 3.1;
  return x;
}

TEST(L1Objective, GradientMatchesFiniteDifferences) {
  for (const L1Variant& v : l1_variants()) {
    const Scenario s = e3_variant(v);
    for (const JointState& x : {initial_state(s), e3_past_px_lb()}) {
      for (const Opinions& o : {small_opinions(), near_uniform_opinions()}) {
        const auto p = prepare(s, x, o);
        // all booths reachable, and car 2's booth 1 closed (planner.reachable_only)
        OptionMask closed = OptionMask::Constant(4, true);
        closed(2) = false;
        for (const OptionMask& mask : {OptionMask(), closed}) {
          p->in.reachable = mask;
          for (const Eigen::Vector4d& u :
               {Eigen::Vector4d(0.0, 0.0, 0.0, 0.0), Eigen::Vector4d(0.6, -0.07, -1.2, 0.04),
                Eigen::Vector4d(-1.8, 0.09, 0.9, -0.095)}) {
            Eigen::Vector4d g;
            const double J = p->q().l1_objective(0, p->in, u, &g);
            EXPECT_DOUBLE_EQ(J, p->q().l1_objective(0, p->in, u, nullptr));
            const double h = 1e-4;
            for (int c = 0; c < 4; ++c) {
              Eigen::Vector4d up = u, um = u;
              up(c) += h;
              um(c) -= h;
              const double fd = (p->q().l1_objective(0, p->in, up, nullptr) -
                                 p->q().l1_objective(0, p->in, um, nullptr)) /
                                (2 * h);
              EXPECT_NEAR(g(c), fd, 1e-6 * (1.0 + std::abs(fd)) + 1e-10 * std::abs(J))
                  << v.name << " px=" << x(0) << " z=" << o.z.transpose() << " component " << c
                  << " mask " << mask.size();
            }
          }
        }
      }
    }
  }
}

TEST(PlanL1, NoWorseThanItsStartingPoints) {
  for (const L1Variant& v : l1_variants()) {
    const Scenario s = e3_variant(v);
    const auto p = prepare(s, e3_past_px_lb());
    const PlanResult r = p->q().plan_l1(0, p->in);
    ASSERT_FALSE(r.fallback) << r.error;
    EXPECT_TRUE(std::isfinite(r.objective));
    const SubgameSolution& gn = p->in.games->solution(p->q().nominal_combo(0, p->in.z));
    Eigen::Vector4d nominal;
    nominal << gn.us[0].segment<2>(0), gn.us[1].segment<2>(0);
    const PlanResult l0 = p->q().plan_l0(0, p->in);
    Eigen::Vector4d from_l0;
    from_l0 << l0.u, l0.u;
    for (const Eigen::Vector4d& u0 : {nominal, from_l0, Eigen::Vector4d(0, 0, 0, 0)}) {
      EXPECT_LE(r.objective, p->q().l1_objective(0, p->in, u0, nullptr) + 1e-12) << v.name;
    }
    const PlanResult viaplan = p->q().plan(0, Policy::L1, p->in);
    EXPECT_FALSE(viaplan.fallback);
    EXPECT_EQ(viaplan.u, r.u);
  }
}

TEST(PredictOpinions, JacobianMatchesFiniteDifferences) {
  for (const L1Variant& v : l1_variants()) {
    const Scenario s = e3_variant(v);
    double largest = 0.0;  // the test must see a nonzero Jacobian for every variant
    for (const JointState& x : {initial_state(s), e3_past_px_lb()}) {
      for (const Opinions& o : {small_opinions(), near_uniform_opinions()}) {
        const auto p = prepare(s, x, o);
        for (int ego = 0; ego < 2; ++ego) {
          JointState x1 = joint_step(s.dynamics(), x, VectorXd::Zero(4), s.dt);
          x1(kNx * ego + PHI) += 0.02;
          MatrixXd J;
          const VectorXd z1 = p->q().predict_opinions(ego, p->in, x1, &J);
          EXPECT_EQ(z1, p->q().predict_opinions(ego, p->in, x1, nullptr));
          ASSERT_EQ(J.rows(), 4);
          ASSERT_EQ(J.cols(), 4);
          largest = std::max(largest, J.cwiseAbs().maxCoeff());
          const double h = 1e-6;
          for (int k = 0; k < kNx; ++k) {
            JointState xp = x1, xm = x1;
            xp(kNx * ego + k) += h;
            xm(kNx * ego + k) -= h;
            const VectorXd fd = (p->q().predict_opinions(ego, p->in, xp, nullptr) -
                                 p->q().predict_opinions(ego, p->in, xm, nullptr)) /
                                (2 * h);
            EXPECT_LT((J.col(k) - fd).cwiseAbs().maxCoeff(),
                      1e-6 * (1.0 + fd.cwiseAbs().maxCoeff()))
                << v.name << " px=" << x(0) << " z=" << o.z.transpose() << " ego=" << ego
                << " state entry " << k;
          }
        }
      }
    }
    EXPECT_GT(largest, 1e-4) << v.name;
  }
}

TEST(PredictOpinions, GinodStepEqualsTheAgentsOwnOpinionStep) {
  // at x1 = x the prediction is exactly the step every agent takes
  for (GinodForm form : {GinodForm::Operational, GinodForm::Paper}) {
    Scenario s = e3_variant({L1OpinionStep::Ginod, form, ""});
    for (const Opinions& o : {small_opinions(), near_uniform_opinions()}) {
      const auto p = prepare(s, e3_past_px_lb(), o);
      for (int ego = 0; ego < 2; ++ego) {
        const VectorXd z1 = p->q().predict_opinions(ego, p->in, p->in.x, nullptr);
        for (int j = 0; j < 2; ++j) {
          const OpinionUpdate u = p->planner.opinion(j);
          EXPECT_LT((z1.segment(2 * j, 2) - u.z_next).cwiseAbs().maxCoeff(), 1e-12)
              << "ego " << ego << " agent " << j;
          EXPECT_GT((u.z_next - o.z.segment(2 * j, 2)).cwiseAbs().maxCoeff(), 1e-6);
        }
      }
    }
  }
}

TEST(PredictOpinions, Lemma3StepIsTheCentredGammaClosedForm) {
  // departure 6: z1 = z + dt (-d z + lambda tanh(M z + b)),
  // M = (Gamma - mean(Gamma)) kron [[1,-1],[-1,1]], Gamma of Lemma 3 at (zbar, x1)
  const Scenario s = e3_variant({L1OpinionStep::Lemma3, GinodForm::Operational, ""});
  const auto p = prepare(s, e3_past_px_lb(), near_uniform_opinions());
  JointState x1 = p->in.x;
  x1(0) += 0.6;
  x1(1) -= 0.1;
  const MatrixXd V = subgame_values(*p->in.games, x1, s.ginod.lookahead, s.options.value_half);
  const Eigen::Vector4d v1 = V.row(0).transpose(), v2 = V.row(1).transpose();
  const Eigen::Matrix2d G = lemma3_gamma(v1, v2, p->in.zbar.head<2>(), p->in.zbar.tail<2>());
  const double mean = G.mean();
  MatrixXd M(4, 4);
  for (int a = 0; a < 2; ++a) {
    for (int b = 0; b < 2; ++b) {
      const double g = G(a, b) - mean;
      M.block<2, 2>(2 * a, 2 * b) << g, -g, -g, g;
    }
  }
  const VectorXd th = ((M * p->in.z).array() + s.ginod.bias).tanh();
  EXPECT_LT(th.cwiseAbs().minCoeff(), 0.99);  // not saturated: the test sees M z
  const VectorXd z1 = p->q().predict_opinions(0, p->in, x1, nullptr);
  for (int j = 0; j < 2; ++j) {
    const VectorXd zj = p->in.z.segment(2 * j, 2);
    const VectorXd want =
        zj + s.dt * (-s.ginod.damping * zj + p->in.lambda(j) * th.segment(2 * j, 2));
    EXPECT_LT((z1.segment(2 * j, 2) - want).cwiseAbs().maxCoeff(), 1e-12) << "agent " << j;
  }
}

// ------------------------------------------------------- fallback and nominal

TEST(Plan, NonFiniteInputFallsBackToTheSafeControl) {
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  const auto p = prepare(s, initial_state(s));
  for (Policy pol : {Policy::L0, Policy::L1}) {
    // NaN in the opponent's state: the ego's own state still drives the safe control
    PlanningInput in = p->in;
    in.x(kNx * 1 + PY) = std::nan("");
    const PlanResult r = p->q().plan(0, pol, in);
    EXPECT_TRUE(r.fallback);
    EXPECT_FALSE(r.error.empty());
    EXPECT_TRUE(r.u.allFinite());
    EXPECT_EQ(r.u, p->q().safe_control(0, in.x.segment<4>(0)));
    // NaN in the ego's own state
    in = p->in;
    in.x(PHI) = std::nan("");
    const PlanResult r2 = p->q().plan(0, pol, in);
    EXPECT_TRUE(r2.fallback);
    EXPECT_TRUE(r2.u.allFinite());
    EXPECT_EQ(r2.u, p->q().safe_control(0, VehState::Zero()));
    // NaN opinion, NaN attention, no subgames
    in = p->in;
    in.z(1) = std::nan("");
    EXPECT_TRUE(p->q().plan(1, pol, in).fallback);
    EXPECT_EQ(p->q().plan(1, pol, in).u, p->q().safe_control(1, in.x.segment<4>(4)));
    in = p->in;
    in.lambda(0) = std::numeric_limits<double>::infinity();
    EXPECT_TRUE(p->q().plan(1, pol, in).fallback);
    in = p->in;
    in.games = nullptr;
    const PlanResult r3 = p->q().plan(0, pol, in);
    EXPECT_TRUE(r3.fallback);
    EXPECT_TRUE(r3.u.allFinite());
  }
  // an AgentPlanner that could not prepare hands out the safe control
  AgentPlanner ap(planning_problem(s));
  JointState bad = initial_state(s);
  bad(0) = std::nan("");
  OpinionState o{p->in.z, p->in.zbar, p->in.lambda};
  EXPECT_FALSE(ap.prepare(bad, o));
  const PlanResult r = ap.control(1, Policy::L0);
  EXPECT_TRUE(r.fallback);
  EXPECT_TRUE(r.u.allFinite());
  // ... and holds the opinions
  const OpinionUpdate u = ap.opinion(0);
  EXPECT_EQ(u.z_next, p->in.z.head<2>());
  EXPECT_EQ(u.lambda_next, p->in.lambda(0));
}

TEST(Plan, AFailedNloptRunIsReportedNotSwallowed) {
  // an inverted control box makes every NLopt run throw (invalid bounds):
  // the planner says so and falls back, instead of a silent generic failure
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  const auto p = prepare(s, initial_state(s));
  QmdpSettings bad = qmdp_settings(s);
  std::swap(bad.vehicles[0].a_min, bad.vehicles[0].a_max);
  const QmdpPlanner q(bad, option_layout(s));
  const PlanResult r = q.plan_l0(0, p->in);
  EXPECT_EQ(r.solver_errors, 6);  // one per start
  EXPECT_FALSE(r.solver_error.empty());
  EXPECT_TRUE(r.fallback);
  EXPECT_NE(r.error.find("NLopt"), std::string::npos) << r.error;
  // a sound problem has none
  EXPECT_EQ(p->q().plan_l0(0, p->in).solver_errors, 0);
}

TEST(Plan, SafeControlBrakesWithoutReversingAndSteersBack) {
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  const QmdpPlanner q(qmdp_settings(s), option_layout(s));
  // brake at fallback_accel, steer -gain * heading
  VehControl u = q.safe_control(0, VehState(0, 0, 0.1, 3.0));
  EXPECT_DOUBLE_EQ(u(ACC), s.planner.fallback.accel);
  EXPECT_DOUBLE_EQ(u(STEER), -s.planner.fallback.heading_gain * 0.1);
  // large heading: the steering saturates at the box
  u = q.safe_control(0, VehState(0, 0, -1.0, 3.0));
  EXPECT_DOUBLE_EQ(u(STEER), s.vehicle.delta_max);
  // the planner's safe control is the model's (one definition)
  EXPECT_EQ(
      u, safe_control(s.vehicles[0].dynamics, s.planner.fallback, VehState(0, 0, -1.0, 3.0), s.dt));
  // slow car: never below standstill within one step
  for (double v : {0.0, 0.05, 0.1, 0.19}) {
    const VehState x(0, 0, 0, v);
    const VehState n = vehicle_step(s.vehicle, x, q.safe_control(0, x), s.dt);
    EXPECT_GE(n(V), -1e-15) << "v=" << v;
    EXPECT_LE(n(V), v);
  }
}

TEST(NominalCombo, IsTheArgmaxWithPlayerTwosIndicesSwappedOnlyWhenAsked) {
  Scenario s = load_shipped("e1_homogeneous.yaml");
  ASSERT_TRUE(s.options.swap_nominal_index);
  const QmdpPlanner swapped(qmdp_settings(s), option_layout(s));
  s.options.swap_nominal_index = false;
  const QmdpPlanner plain(qmdp_settings(s), option_layout(s));
  // most likely options: car 1 -> 0, car 2 -> 1; combination index = 2 l1 + l2
  const VectorXd z = vec({0.3, -0.1, -0.2, 0.5});
  EXPECT_EQ(plain.nominal_combo(0, z), 1);
  EXPECT_EQ(plain.nominal_combo(1, z), 1);
  EXPECT_EQ(swapped.nominal_combo(0, z), 1);
  EXPECT_EQ(swapped.nominal_combo(1, z), 2);  // (l2, l1) = (1, 0)
  // equal most likely options: the swap changes nothing
  const VectorXd same = vec({0.3, -0.1, 0.2, -0.5});
  EXPECT_EQ(swapped.nominal_combo(1, same), 0);
  EXPECT_EQ(plain.nominal_combo(1, same), 0);
  // ties go to the lowest index
  const VectorXd tie = vec({0.1, 0.1, -0.3, -0.3});
  EXPECT_EQ(plain.nominal_combo(0, tie), 0);
  EXPECT_EQ(swapped.nominal_combo(1, tie), 0);
  const VectorXd other = vec({-0.2, 0.4, 0.0, 0.0});
  EXPECT_EQ(plain.nominal_combo(0, other), 2);
  EXPECT_EQ(swapped.nominal_combo(1, other), 1);
  // three players: everyone's argmax; the swap is refused, never silently dropped
  Scenario t = load_shipped("three_cars.yaml");
  const QmdpPlanner three(qmdp_settings(t), option_layout(t));
  VectorXd z3(9);
  z3 << 0.0, 0.3, 0.1, 0.5, 0.0, 0.0, -1.0, -1.0, 0.2;  // options (1, 0, 2)
  for (int ego = 0; ego < 3; ++ego) EXPECT_EQ(three.nominal_combo(ego, z3), 9 * 1 + 3 * 0 + 2);
  t.options.swap_nominal_index = true;
  EXPECT_THROW(QmdpPlanner(qmdp_settings(t), option_layout(t)), std::invalid_argument);
  t.options.swap_nominal_index = false;
  t.options.l1_opinion_step = L1OpinionStep::Lemma3;
  EXPECT_THROW(QmdpPlanner(qmdp_settings(t), option_layout(t)), std::invalid_argument);
}

TEST(NominalCombo, UbarOfPlayerTwoComesFromTheSwappedSubgame) {
  // past px_lb the subgames differ, so which one provides ubar matters for L0
  Scenario s = load_shipped("e1_homogeneous.yaml");
  const JointState x = past_px_lb();
  const auto p = prepare(s, x);  // z: car 1 -> option 0, car 2 -> option 1
  ASSERT_EQ(p->q().nominal_combo(1, p->in.z), 2);
  Scenario t = s;
  t.options.swap_nominal_index = false;
  const auto p2 = prepare(t, x);
  ASSERT_EQ(p2->q().nominal_combo(1, p2->in.z), 1);
  // W (u - ubar) is the only difference: J_swapped - J_plain at u is
  // w (|u - ubar_2|^2 - |u - ubar_1|^2) with ubar from subgames 2 and 1
  const VehControl u(0.1, 0.02);
  const VehControl ub2 = p->in.games->solution(2).us[0].segment<2>(2);
  const VehControl ub1 = p->in.games->solution(1).us[0].segment<2>(2);
  const Eigen::Vector2d W(s.planner.w_a, s.planner.w_delta);
  const double want =
      (u - ub2).dot(W.cwiseProduct(u - ub2)) - (u - ub1).dot(W.cwiseProduct(u - ub1));
  const double got =
      p->q().l0_objective(1, p->in, u, nullptr) - p2->q().l0_objective(1, p2->in, u, nullptr);
  EXPECT_NEAR(got, want, 1e-9 * (1.0 + std::abs(p->q().l0_objective(1, p->in, u, nullptr))));
}

// ------------------------------------------------------------ robust model

TEST(SafetyFilter, HoldsTheCarOutOfACircleItIsAimedAt) {
  // a car 6 m before a circle of radius 3.5, driving straight at its centre
  // at full throttle: unfiltered it drives in; filtered, step by step, it
  // stays outside (to the allowed overlap) and keeps the road
  const std::vector<Circle> circle{{10.0, 0.0, 3.5}};
  const std::vector<VehicleParams> vp(1);
  SafetyConfig cfg;
  const SafetyFilter f(cfg, circle, -20.0, 20.0, vp, 0.2);
  const VehControl want(1.0, 0.0), w(5.0, 5.0);
  for (bool filtered : {false, true}) {
    JointState x(4);
    x << 0.5, 0.0, 0.0, 3.0;
    double deepest = -1e9;
    for (int k = 0; k < 40; ++k) {
      const VehControl u = filtered ? f.filter(0, x, want, w).u : want;
      x = joint_step(vp, x, u, 0.2);
      deepest = std::max(deepest, 3.5 - std::hypot(x(PX) - 10.0, x(PY)));
    }
    if (filtered) {
      EXPECT_LE(deepest, -cfg.circle_clearance + 1e-9);
    } else {
      EXPECT_GT(deepest, 1.0);
    }
  }
  // a control that is safe passes unchanged
  JointState far(4);
  far << -30.0, 0.0, 0.0, 3.0;
  const SafetyFilter::Result r = f.filter(0, far, want, w);
  EXPECT_FALSE(r.changed());
  EXPECT_EQ(r.u, want);
}

TEST(SafetyFilter, KeepsTheRoadAndTheOtherCar) {
  const std::vector<VehicleParams> vp(2);
  SafetyConfig cfg;
  const SafetyFilter f(cfg, {}, -1.5, 8.5, vp, 0.2);
  // heading for the upper edge at 0.3 rad: the filter turns the car back
  JointState x(8);
  x << 0.0, 6.5, 0.3, 3.0, -50.0, 0.0, 0.0, 3.0;
  const VehControl up(0.0, 0.1), w(5.0, 5.0);
  double highest = -1e9;
  for (int k = 0; k < 60; ++k) {
    JointControl u(4);
    u << f.filter(0, x, up, w).u, 0.0, 0.0;
    x = joint_step(vp, x, u, 0.2);
    highest = std::max(highest, x(PY));
  }
  EXPECT_LE(highest, 8.5 - cfg.road_margin + 1e-9);
  EXPECT_GT(x(PX), 20.0);  // and it kept going
  // a car stopped 6 m ahead in the lane: no full throttle into it
  JointState y(8);
  y << 0.0, 0.0, 0.0, 3.0, 6.0, 0.0, 0.0, 0.0;
  const SafetyFilter::Result r = f.filter(0, y, VehControl(1.0, 0.0), w);
  EXPECT_TRUE(r.changed());
  EXPECT_LT(r.u(ACC), 1.0);
}

TEST(SafetyFilter, WhereNothingPassesItKeepsOutOfTheStationRatherThanDodgeACar) {
  // car 1 stopped against the first station circle (as deep as the lanes'
  // clearance allows) while car 2 drives up the lower lane, drifting toward
  // it: at constant speed and heading car 2 is predicted to pass within the
  // 4 m car distance whatever car 1 does, so no control passes. Creeping
  // forward would make the predicted pass a little wider, by driving deeper
  // into the circle; the filter keeps the station (known exactly) first.
  // (Without the right of way: with it, car 1, ahead, predicts car 2 giving
  // way, and standing passes.)
  const std::vector<Circle> circles{{50.0, 3.5, 3.5}, {53.5, 3.5, 3.5}};
  const std::vector<VehicleParams> vp(2);
  SafetyConfig cfg;
  cfg.right_of_way = false;
  const SafetyFilter f(cfg, circles, -1.5, 8.5, vp, 0.2);
  JointState x(8);
  x << 46.787, 4.2566, 0.0747, 0.0, 36.403, -0.0203, 0.0335, 2.953;
  auto depth = [&](const JointState& s) { return -circles_margin(circles, s(PX), s(PY), 0.0); };
  const double start = depth(x);
  ASSERT_GT(start, 0.1);                               // the start is in the lanes' clearance
  ASSERT_LT(f.margin(0, x, VehControl::Zero()), 0.0);  // standing does not pass either
  const VehControl w(5.0, 5.0);
  double deepest = start;
  for (int k = 0; k < 15; ++k) {
    // the planner wants to go on, steering either way
    const VehControl want(1.0, k % 2 ? 0.1 : -0.1);
    JointControl u(4);
    u << f.filter(0, x, want, w).u, 0.0, 0.0;
    x = joint_step(vp, x, u, 0.2);
    deepest = std::max(deepest, depth(x));
  }
  EXPECT_LE(deepest, start + 1e-9);
}

TEST(SafetyFilter, ACarStoppedAtTheEdgeTurnedTowardItDrivesOn) {
  // stopped 0.01 m inside the road margin, heading 0.13 rad toward the upper
  // edge: any forward motion first takes the car another 0.25 m up (full
  // lock bends no tighter than 30 m), into the margin, so the only control
  // passing with the margin is braking; the filter uses up the margin
  // instead (never the edge itself) and the car drives on, back along the road
  const std::vector<VehicleParams> vp(1);
  SafetyConfig cfg;
  const SafetyFilter f(cfg, {}, -1.5, 8.5, vp, 0.2);
  JointState x(4);
  x << 42.1, 8.19, 0.13, 0.0;
  const VehControl w(5.0, 5.0);
  double highest = x(PY);
  for (int k = 0; k < 100; ++k) {
    // the planner wants to go, and to steer back toward its lane
    x = joint_step(vp, x, f.filter(0, x, VehControl(0.5, -0.1), w).u, 0.2);
    highest = std::max(highest, x(PY));
  }
  EXPECT_GT(x(PX), 52.0);             // it moved on
  EXPECT_LT(highest, 8.5);            // without leaving the road
  EXPECT_LT(std::abs(x(PHI)), 0.05);  // and turned back along it
}

TEST(VehicleParams, TurnBackOffsetIsTheFullLockArcsSidewaysExtent) {
  // from heading phi, full lock back to heading 0: the Euler path at a small
  // step ends (1 - cos phi) L / tan(delta) sideways, whatever the speed
  const VehicleParams p;
  for (double phi : {-0.45, -0.2, 0.1, 0.3}) {
    for (double v : {0.5, 3.0}) {
      VehState s(0.0, 0.0, phi, v);
      const double delta = phi < 0.0 ? p.delta_max : p.delta_min;
      for (int k = 0; k < 100000 && s(PHI) * phi > 0.0; ++k) {
        s = vehicle_step(p, s, VehControl(0.0, delta), 0.001);
      }
      EXPECT_NEAR(s(PY), p.turn_back_offset(phi), 2e-3) << "phi " << phi << " v " << v;
    }
  }
  EXPECT_EQ(p.turn_back_offset(0.0), 0.0);
  VehicleParams only_left = p;
  only_left.delta_min = 0.0;  // cannot turn down: turning back from phi > 0 is impossible
  EXPECT_EQ(only_left.turn_back_offset(0.2), std::numeric_limits<double>::infinity());
}

TEST(SafetyFilter, ASlowCarKeepsTheRoomToTurnBackAlongTheRoad) {
  // 0.6 m/s, 2.1 m above the lower edge, heading 0.3 rad down toward it, and
  // the planner keeps steering down. Within the 5 s horizon the car covers 3
  // m, too little to see that turning back takes 1.3 m sideways at full lock
  // (30 m radius): checking the horizon's states only, the filter lets it
  // steer on until it points off the road at the edge, where no forward
  // motion stays on the road (the random start behind this test stopped so,
  // for good). With safety_turn_room the turn's room is kept from the start.
  const std::vector<VehicleParams> vp(1);
  const VehControl down(0.0, -0.1), w(5.0, 5.0);
  for (bool room : {true, false}) {
    SafetyConfig cfg;
    cfg.turn_room = room;
    // this planner steers toward the edge for ever: the car ends braked to a
    // standstill, which drive_off would turn into creeping along the margin
    cfg.drive_off = false;
    const SafetyFilter f(cfg, {}, -1.5, 8.5, vp, 0.2);
    JointState x(4);
    x << 30.0, 0.6, -0.3, 0.6;
    double lowest = x(PY);
    for (int k = 0; k < 150; ++k) {
      x = joint_step(vp, x, f.filter(0, x, down, w).u, 0.2);
      lowest = std::min(lowest, x(PY));
    }
    // the lowest the car can still keep to from where it ends
    const double end_room = x(PY) + vp[0].turn_back_offset(x(PHI)) - -1.5;
    if (room) {
      EXPECT_GE(lowest, -1.5 + cfg.road_margin - 0.05);
      EXPECT_GE(end_room, cfg.road_margin - 0.05);
    } else {
      EXPECT_LT(end_room, 0.0);  // it cannot leave without leaving the road
    }
  }
}

TEST(SafetyFilter, ACarBelowItsLaneBeforeTheStationChangesIntoIt) {
  // 10 m before the first circle, 0.6 m below the upper booth lane (the lane
  // lies on the circles' tops), level, and the planner wants to keep
  // straight. Turning back to heading 0 keeps the car at y = 6.4, into the
  // first circle, and one step of steering changes that by millimetres: only
  // braking passes, and the car stops in front of the station. With
  // safety_lane_backup the check may also change to the lane, so the car
  // keeps going and the filter turns it up past the circles in time.
  std::vector<Circle> circles;
  for (int k = 0; k < 9; ++k) circles.push_back({50.0 + 3.5 * k, 3.5, 3.5});
  const std::vector<VehicleParams> vp(1);
  const VehControl straight(0.0, 0.0), w(5.0, 5.0);
  for (bool lane : {true, false}) {
    SafetyConfig cfg;
    cfg.lane_backup = lane;
    const SafetyFilter f(cfg, circles, -1.5, 8.5, vp, 0.2);
    JointState x(4);
    x << 36.5, 6.4, 0.0, 2.0;
    double deepest = -1e9;
    for (int k = 0; k < 150; ++k) {
      x = joint_step(vp, x, f.filter(0, x, straight, w, 7.0).u, 0.2);
      deepest = std::max(deepest, -circles_margin(circles, x(PX), x(PY), 0.0));
    }
    if (lane) {
      EXPECT_GT(x(PX), 85.0);  // through the station
      EXPECT_LE(deepest, -cfg.circle_clearance + 1e-9);
      EXPECT_LE(x(PY), 8.5 - cfg.road_margin + 1e-9);  // and on the road
    } else {
      EXPECT_LT(x(PX), 50.0);  // stopped in front of it
    }
  }
}

TEST(Commit, NearTheStationTheObjectiveIsTheNominalSubgameAlone) {
  Scenario s = load_shipped("e1_homogeneous.yaml");
  s.planner.commit = true;
  s.planner.commit_distance = 25.0;  // from x = 25 on
  const JointState x = past_px_lb();
  ASSERT_GE(x(PX), s.geometry.station_x_min - s.planner.commit_distance);
  const auto p = prepare(s, x);
  EXPECT_TRUE(p->q().committed(0, x));
  // the objective is the nominal subgame's term: the mixture weights one-hot
  const int nom = p->q().nominal_combo(0, p->in.z);
  const VehControl u(0.2, -0.03);
  Scenario t = s;
  t.planner.commit = false;
  const auto mixed = prepare(t, x);
  EXPECT_FALSE(mixed->q().committed(0, x));
  // with the opinions made certain of the nominal combination, the mixture
  // and the committed objective agree
  PlanningInput certain = mixed->in;
  const OptionLayout lay = option_layout(s);
  CombinationProbabilities pc(lay);
  VectorXd zc = certain.z;
  const std::vector<int> l = lay.combo(nom);
  for (int j = 0; j < 2; ++j) {
    zc.segment(2 * j, 2).setConstant(-50.0);
    zc(2 * j + l[j]) = 50.0;
  }
  pc.evaluate(zc, false);
  certain.probs_z = &pc;
  EXPECT_NEAR(p->q().l0_objective(0, p->in, u, nullptr),
              mixed->q().l0_objective(0, certain, u, nullptr), 1e-9);
}

}  // namespace
}  // namespace og
