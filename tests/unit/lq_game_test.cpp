// The LQ game's coupled Riccati recursion (lq_game.hpp) against hand
// solutions: a scalar two-player game solved in closed form, a one-player
// vector problem against the textbook discrete LQR recursion, and singular
// or non-finite data.
#include "game/lq_game.hpp"
#include "game/lq_block.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace og {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// x+ = a x + b1 u1 + b2 u2, stage cost of player i
//   1/2 q_i x^2 + l_i x + 1/2 R_i u_i^2 + r_i u_i, the same at every stage.
struct ScalarData {
  double a = 0.9, b[2] = {0.7, -0.4}, q[2] = {1.3, 0.6}, R[2] = {0.5, 2.0};
  double l[2] = {0.25, -0.8}, r[2] = {0.7, -0.3};
};

struct ScalarStage {
  double P[2], alpha[2], Z[2], zeta[2];
};

// Hand solution of the scalar game (kappa = 1 keeps the control gradient r_i,
// kappa = 0 drops it). Strategies u_i = -P_i x - alpha_i, value of player i
// from stage k on: 1/2 Z_i x^2 + zeta_i x + const, nothing after the last stage.
//
// Last stage (k = K-1): the continuation value is zero, so player i minimises
//   1/2 R_i u_i^2 + kappa r_i u_i     =>  u_i = -kappa r_i / R_i, independent of x:
//   P_i = 0, alpha_i = kappa r_i / R_i, Z_i = q_i, zeta_i = l_i.
//
// Stage k < K-1 with next value 1/2 Z'_i x+^2 + zeta'_i x+: player i's first-order
// condition, with u_j = -P_j x - alpha_j for the other player j,
//   R_i u_i + kappa r_i + b_i (Z'_i (a x + b_i u_i + b_j u_j) + zeta'_i) = 0.
// Its x-coefficient and constant give the 2 x 2 linear systems
//   [R_1 + Z'_1 b_1^2   Z'_1 b_1 b_2 ] [P_1]   [Z'_1 b_1 a]
//   [Z'_2 b_2 b_1       R_2 + Z'_2 b_2^2] [P_2] = [Z'_2 b_2 a]
// and the same matrix times (alpha_1, alpha_2) = (b_i zeta'_i + kappa r_i)_i,
// solved by Cramer's rule. With F = a - b_1 P_1 - b_2 P_2 and
// beta = -(b_1 alpha_1 + b_2 alpha_2) (x+ = F x + beta), substituting the
// strategies into 1/2 q_i x^2 + l_i x + 1/2 R_i u_i^2 + kappa r_i u_i
// + 1/2 Z'_i x+^2 + zeta'_i x+ and collecting powers of x:
//   Z_i    = q_i + R_i P_i^2 + Z'_i F^2
//   zeta_i = l_i + P_i (R_i alpha_i - kappa r_i) + F (zeta'_i + Z'_i beta).
std::vector<ScalarStage> scalar_hand_solution(const ScalarData& d, int K, bool keep) {
  const double kappa = keep ? 1.0 : 0.0;
  std::vector<ScalarStage> out(K);
  ScalarStage& last = out[K - 1];
  for (int i = 0; i < 2; ++i) {
    last.P[i] = 0.0;
    last.alpha[i] = kappa * d.r[i] / d.R[i];
    last.Z[i] = d.q[i];
    last.zeta[i] = d.l[i];
  }
  for (int k = K - 2; k >= 0; --k) {
    const ScalarStage& n = out[k + 1];
    ScalarStage& s = out[k];
    const double m11 = d.R[0] + n.Z[0] * d.b[0] * d.b[0], m12 = n.Z[0] * d.b[0] * d.b[1];
    const double m21 = n.Z[1] * d.b[1] * d.b[0], m22 = d.R[1] + n.Z[1] * d.b[1] * d.b[1];
    const double det = m11 * m22 - m12 * m21;
    const double y1 = n.Z[0] * d.b[0] * d.a, y2 = n.Z[1] * d.b[1] * d.a;
    s.P[0] = (y1 * m22 - m12 * y2) / det;
    s.P[1] = (m11 * y2 - m21 * y1) / det;
    const double c1 = d.b[0] * n.zeta[0] + kappa * d.r[0];
    const double c2 = d.b[1] * n.zeta[1] + kappa * d.r[1];
    s.alpha[0] = (c1 * m22 - m12 * c2) / det;
    s.alpha[1] = (m11 * c2 - m21 * c1) / det;
    const double F = d.a - d.b[0] * s.P[0] - d.b[1] * s.P[1];
    const double beta = -(d.b[0] * s.alpha[0] + d.b[1] * s.alpha[1]);
    for (int i = 0; i < 2; ++i) {
      s.Z[i] = d.q[i] + d.R[i] * s.P[i] * s.P[i] + n.Z[i] * F * F;
      s.zeta[i] = d.l[i] + s.P[i] * (d.R[i] * s.alpha[i] - kappa * d.r[i]) +
                  F * (n.zeta[i] + n.Z[i] * beta);
    }
  }
  return out;
}

// The hand solution above for two stages, written out in full (Cramer's rule
// on the stage-0 system with Z' = q simplifies to P_1 = q_1 b_1 a R_2 / det,
// P_2 = q_2 b_2 a R_1 / det): an independent check of the helper itself.
TEST(ScalarHandSolution, AgreesWithTheTwoStageClosedForm) {
  const ScalarData d;
  const auto hs = scalar_hand_solution(d, 2, true);
  const double det = (d.R[0] + d.q[0] * d.b[0] * d.b[0]) * (d.R[1] + d.q[1] * d.b[1] * d.b[1]) -
                     d.q[0] * d.q[1] * d.b[0] * d.b[0] * d.b[1] * d.b[1];
  EXPECT_NEAR(hs[0].P[0], d.q[0] * d.b[0] * d.a * d.R[1] / det, 1e-14);
  EXPECT_NEAR(hs[0].P[1], d.q[1] * d.b[1] * d.a * d.R[0] / det, 1e-14);
}

template <class Lq>
bool solve_scalar(const ScalarData& d, int K, bool keep, std::vector<typename Lq::Solution>& sol) {
  std::vector<typename Lq::Stage> stages(K);
  for (auto& st : stages) {
    Lq::resize_stage(st, 1, 2);
    st.A(0, 0) = d.a;
    for (int i = 0; i < 2; ++i) {
      st.B[i](0, 0) = d.b[i];
      st.Q[i](0, 0) = d.q[i];
      st.l[i](0) = d.l[i];
      st.R[i](0, 0) = d.R[i];
      st.r[i](0) = d.r[i];
    }
  }
  sol.resize(K);
  for (auto& so : sol) Lq::resize_solution(so, 1, 2);
  typename Lq::Workspace ws(1, 2);
  return Lq::solve(stages, sol, keep, ws).ok;
}

template <class Lq>
void check_scalar_game(int K, bool keep) {
  const ScalarData d;
  std::vector<typename Lq::Solution> sol;
  ASSERT_TRUE(solve_scalar<Lq>(d, K, keep, sol));
  const auto hs = scalar_hand_solution(d, K, keep);
  for (int k = 0; k < K; ++k) {
    for (int i = 0; i < 2; ++i) {
      SCOPED_TRACE("K=" + std::to_string(K) + " k=" + std::to_string(k) +
                   " player=" + std::to_string(i) + " keep=" + std::to_string(keep));
      EXPECT_NEAR(sol[k].P[i](0, 0), hs[k].P[i], 1e-12);
      EXPECT_NEAR(sol[k].alpha[i](0), hs[k].alpha[i], 1e-12);
      EXPECT_NEAR(sol[k].Z[i](0, 0), hs[k].Z[i], 1e-12);
      EXPECT_NEAR(sol[k].zeta[i](0), hs[k].zeta[i], 1e-12);
    }
  }
}

TEST(LqGameScalar, TheDynamicSizeSolverMatchesTheHandSolutionForOneStage) {
  check_scalar_game<LqGameDyn<1>>(1, true);
  check_scalar_game<LqGameDyn<1>>(1, false);
}

TEST(LqGameScalar, TheDynamicSizeSolverMatchesTheHandSolutionForTwoStages) {
  check_scalar_game<LqGameDyn<1>>(2, true);
  check_scalar_game<LqGameDyn<1>>(2, false);
}

TEST(LqGameScalar, TheFixedSizeSolverMatchesTheHandSolutionForOneAndTwoStages) {
  check_scalar_game<LqGame<1, 1, 2>>(1, true);
  check_scalar_game<LqGame<1, 1, 2>>(2, true);
  check_scalar_game<LqGame<1, 1, 2>>(2, false);
}

TEST(LqGameScalar, BothSolversMatchTheHandSolutionOverSixStages) {
  check_scalar_game<LqGameDyn<1>>(6, true);
  check_scalar_game<LqGame<1, 1, 2>>(6, false);
}

TEST(LqGameScalar, KeepControlGradientFalseIgnoresR) {
  ScalarData d;
  std::vector<LqGameDyn<1>::Solution> with_r, without_r, kept;
  ASSERT_TRUE(solve_scalar<LqGameDyn<1>>(d, 3, false, with_r));
  ASSERT_TRUE(solve_scalar<LqGameDyn<1>>(d, 3, true, kept));
  ScalarData d0 = d;
  d0.r[0] = d0.r[1] = 0.0;
  ASSERT_TRUE(solve_scalar<LqGameDyn<1>>(d0, 3, false, without_r));
  for (int k = 0; k < 3; ++k) {
    for (int i = 0; i < 2; ++i) {
      EXPECT_EQ(with_r[k].alpha[i](0), without_r[k].alpha[i](0));
      EXPECT_EQ(with_r[k].zeta[i](0), without_r[k].zeta[i](0));
      EXPECT_EQ(with_r[k].P[i](0, 0), without_r[k].P[i](0, 0));
      EXPECT_EQ(with_r[k].Z[i](0, 0), without_r[k].Z[i](0, 0));
    }
  }
  // ... and r does matter when it is kept
  EXPECT_GT(std::abs(kept[2].alpha[0](0) - with_r[2].alpha[0](0)), 0.1);
  EXPECT_GT(std::abs(kept[0].zeta[1](0) - with_r[0].zeta[1](0)), 1e-3);
}

// ------------------------------------------------------ one player = LQR

struct LqrData {
  std::vector<MatrixXd> A, B, Q, R;
  std::vector<VectorXd> l, r;
};

LqrData random_lqr(int nx, int nu, int K, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> N(0.0, 1.0);
  auto rnd = [&](int r, int c) {
    return MatrixXd(MatrixXd::NullaryExpr(r, c, [&] { return N(gen); }));
  };
  LqrData d;
  for (int k = 0; k < K; ++k) {  // time-varying data
    d.A.push_back(MatrixXd::Identity(nx, nx) + 0.2 * rnd(nx, nx));
    d.B.push_back(0.5 * rnd(nx, nu));
    const MatrixXd M = rnd(nx, nx);
    d.Q.push_back(0.3 * M * M.transpose() + 0.1 * MatrixXd::Identity(nx, nx));
    const MatrixXd S = rnd(nu, nu);
    d.R.push_back(S * S.transpose() + MatrixXd::Identity(nu, nu));
    d.l.push_back(rnd(nx, 1));
    d.r.push_back(rnd(nu, 1));
  }
  return d;
}

bool solve_lqr(const LqrData& d, bool keep, std::vector<LqGameDyn<2>::Solution>& sol) {
  using Lq = LqGameDyn<2>;
  const int K = static_cast<int>(d.A.size()), nx = static_cast<int>(d.A[0].rows());
  std::vector<Lq::Stage> stages(K);
  for (int k = 0; k < K; ++k) {
    Lq::resize_stage(stages[k], nx, 1);
    stages[k].A = d.A[k];
    stages[k].B[0] = d.B[k];
    stages[k].Q[0] = d.Q[k];
    stages[k].l[0] = d.l[k];
    stages[k].R[0] = d.R[k];
    stages[k].r[0] = d.r[k];
  }
  sol.resize(K);
  for (auto& s : sol) Lq::resize_solution(s, nx, 1);
  Lq::Workspace ws(nx, 1);
  return Lq::solve(stages, sol, keep, ws).ok;
}

TEST(LqGameOnePlayer, MatchesTheDiscreteLqrRiccatiRecursion) {
  const int nx = 4, nu = 2, K = 20;
  const LqrData d = random_lqr(nx, nu, K, 2024);
  std::vector<LqGameDyn<2>::Solution> sol;
  ASSERT_TRUE(solve_lqr(d, true, sol));
  // textbook: Z_K = 0, P = (R + B'ZB)^-1 B'ZA, Z = Q + A'Z(A - BP)
  MatrixXd Z = MatrixXd::Zero(nx, nx);
  for (int k = K - 1; k >= 0; --k) {
    const MatrixXd P =
        (d.R[k] + d.B[k].transpose() * Z * d.B[k]).ldlt().solve(d.B[k].transpose() * Z * d.A[k]);
    const MatrixXd Zk = d.Q[k] + d.A[k].transpose() * Z * (d.A[k] - d.B[k] * P);
    const double scale = 1.0 + Zk.cwiseAbs().maxCoeff();
    EXPECT_LT((sol[k].P[0] - P).cwiseAbs().maxCoeff(), 1e-9 * (1.0 + P.cwiseAbs().maxCoeff()))
        << "P at k=" << k;
    EXPECT_LT((sol[k].Z[0] - Zk).cwiseAbs().maxCoeff(), 1e-9 * scale) << "Z at k=" << k;
    Z = Zk;
  }
}

// The feedback policy's cost from x0, rolled out with the true dynamics:
//   J(x0) = sum_k 1/2 x'Qx + l'x + 1/2 u'Ru + r'u,  u = -P x - alpha
double policy_cost(const LqrData& d, const std::vector<LqGameDyn<2>::Solution>& sol,
                   const VectorXd& x0, std::vector<VectorXd>* us = nullptr) {
  VectorXd x = x0;
  double J = 0.0;
  for (std::size_t k = 0; k < d.A.size(); ++k) {
    const VectorXd u = -sol[k].P[0] * x - sol[k].alpha[0];
    if (us) us->push_back(u);
    J += 0.5 * x.dot(d.Q[k] * x) + d.l[k].dot(x) + 0.5 * u.dot(d.R[k] * u) + d.r[k].dot(u);
    x = d.A[k] * x + d.B[k] * u;
  }
  return J;
}

double open_loop_cost(const LqrData& d, const VectorXd& x0, const std::vector<VectorXd>& us) {
  VectorXd x = x0;
  double J = 0.0;
  for (std::size_t k = 0; k < d.A.size(); ++k) {
    J += 0.5 * x.dot(d.Q[k] * x) + d.l[k].dot(x) + 0.5 * us[k].dot(d.R[k] * us[k]) +
         d.r[k].dot(us[k]);
    x = d.A[k] * x + d.B[k] * us[k];
  }
  return J;
}

TEST(LqGameOnePlayer, AffineTermsGiveTheOptimalCostToGo) {
  const int nx = 4, nu = 2, K = 20;
  const LqrData d = random_lqr(nx, nu, K, 77);
  std::vector<LqGameDyn<2>::Solution> sol;
  ASSERT_TRUE(solve_lqr(d, true, sol));
  // J is an exact quadratic in x0: its Hessian is Z_0 and its gradient at 0 is zeta_0
  const double h = 1.0;
  const VectorXd zero = VectorXd::Zero(nx);
  const double J0 = policy_cost(d, sol, zero);
  const double scale = 1.0 + sol[0].Z[0].cwiseAbs().maxCoeff();
  for (int i = 0; i < nx; ++i) {
    VectorXd ei = zero;
    ei(i) = h;
    const double g = (policy_cost(d, sol, ei) - policy_cost(d, sol, -ei)) / (2 * h);
    EXPECT_NEAR(g, sol[0].zeta[0](i), 1e-8 * scale) << "zeta_0(" << i << ")";
    for (int j = 0; j < nx; ++j) {
      VectorXd ej = zero;
      ej(j) = h;
      const double Hij =
          (policy_cost(d, sol, ei + ej) - policy_cost(d, sol, ei) - policy_cost(d, sol, ej) + J0) /
          (h * h);
      EXPECT_NEAR(Hij, sol[0].Z[0](i, j), 1e-8 * scale) << "Z_0(" << i << "," << j << ")";
    }
  }
  // optimality: the policy's controls from x0 are a stationary point of the
  // open-loop total cost (strictly convex here), so no control perturbation helps
  VectorXd x0(nx);
  x0 << 1.0, -2.0, 0.5, 3.0;
  std::vector<VectorXd> us;
  const double J = policy_cost(d, sol, x0, &us);
  EXPECT_NEAR(open_loop_cost(d, x0, us), J, 1e-9 * (1.0 + std::abs(J)));
  for (int k = 0; k < K; ++k) {
    for (int c = 0; c < nu; ++c) {
      std::vector<VectorXd> up = us, um = us;
      up[k](c) += 1e-3;
      um[k](c) -= 1e-3;
      const double g = (open_loop_cost(d, x0, up) - open_loop_cost(d, x0, um)) / 2e-3;
      EXPECT_NEAR(g, 0.0, 1e-6 * (1.0 + std::abs(J))) << "dJ/du_" << k << "(" << c << ")";
      EXPECT_GT(open_loop_cost(d, x0, up), J);
    }
  }
}

// ---------------------------------------------------------- failure cases

TEST(LqGameFailure, SingularGameReturnsFalse) {
  using Lq = LqGameDyn<2>;
  const int nx = 3, np = 2, K = 4;
  std::vector<Lq::Stage> stages(K);
  for (auto& st : stages) {
    Lq::resize_stage(st, nx, np);
    st.A = MatrixXd::Identity(nx, nx);
    for (int i = 0; i < np; ++i) {
      st.B[i].setZero();
      st.Q[i] = MatrixXd::Identity(nx, nx);
      st.l[i].setZero();
      st.R[i].setZero();
      st.r[i].setZero();
    }
  }
  std::vector<Lq::Solution> sol(K);
  for (auto& s : sol) Lq::resize_solution(s, nx, np);
  Lq::Workspace ws(nx, np);
  EXPECT_FALSE(Lq::solve(stages, sol, true, ws));
  EXPECT_FALSE(Lq::solve(stages, sol, false, ws));
  // the same game with R = I is fine
  for (auto& st : stages) {
    for (int i = 0; i < np; ++i) st.R[i].setIdentity();
  }
  EXPECT_TRUE(Lq::solve(stages, sol, true, ws));
}

TEST(LqGameFailure, IllConditionedStageIsReportedWithItsIndex) {
  // Nash systems that are singular only up to rounding (two rows equal but
  // for the last bit, even after scaling): inverting them would hand out
  // numbers made of rounding. The solve fails at the stage and says which,
  // with its condition number.
  using Lq = LqGameDyn<2>;
  const int nx = 2, np = 1, K = 3;
  std::vector<Lq::Stage> stages(K);
  for (int k = 0; k < K; ++k) {
    auto& st = stages[k];
    Lq::resize_stage(st, nx, np);
    st.A = MatrixXd::Identity(nx, nx);
    st.B[0].setZero();
    st.Q[0] = MatrixXd::Identity(nx, nx);
    st.l[0].setZero();
    st.R[0].setIdentity();
    st.r[0].setZero();
  }
  stages[1].R[0] << 1.0, 1.0, 1.0, 1.0 + 2.3e-16;  // the middle stage only (1 + eps)
  std::vector<Lq::Solution> sol(K);
  for (auto& so : sol) Lq::resize_solution(so, nx, np);
  Lq::Workspace ws(nx, np);
  const LqStatus st = Lq::solve(stages, sol, true, ws);
  EXPECT_FALSE(st.ok);
  EXPECT_EQ(st.stage, 1);
  EXPECT_LT(st.rcond, kMinNashRcond);
  EXPECT_STREQ(st.what, "ill-conditioned Nash system");
  // well conditioned again: solved
  stages[1].R[0] << 1e-3, 0.0, 0.0, 1.0;
  EXPECT_TRUE(Lq::solve(stages, sol, true, ws).ok);
}

// The Nash system's inverse: against Eigen's, with pivoting where the
// diagonal starts at zero, and the exact 1-norm condition.
TEST(NashSystemInverse, MatchesEigenWithPivotingAndGivesTheExactCondition) {
  using M6 = Eigen::Matrix<double, 6, 6>;
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    M6 S = M6::NullaryExpr([&] { return u(gen); });
    if (trial % 2 == 0) S(0, 0) = 0.0;  // the first pivot must come from below
    M6 lu, inv;
    const double rcond = invert_nash_system(S, lu, inv);
    const M6 ref = S.inverse();
    EXPECT_LT((inv - ref).cwiseAbs().maxCoeff(), 1e-9 * ref.cwiseAbs().maxCoeff()) << trial;
    EXPECT_LT((S * inv - M6::Identity()).cwiseAbs().maxCoeff(), 1e-10) << trial;
    // the row-equilibrated condition: D S with each row's largest entry 1
    const Eigen::Matrix<double, 6, 1> rmax = S.cwiseAbs().rowwise().maxCoeff();
    const M6 DS = rmax.cwiseInverse().asDiagonal() * S;
    const M6 DSinv = DS.inverse();
    const double exact = 1.0 / (DS.cwiseAbs().colwise().sum().maxCoeff() *
                                DSinv.cwiseAbs().colwise().sum().maxCoeff());
    EXPECT_NEAR(rcond, exact, 1e-9 * exact) << trial;
    // rows on very different scales are not ill-conditioned for that
    M6 scaled = S;
    scaled.row(2) *= 1e12;
    scaled.row(4) *= 1e-9;
    M6 lu2, inv2;
    EXPECT_NEAR(invert_nash_system(scaled, lu2, inv2), exact, 1e-6 * exact) << trial;
  }
  // dynamic size, the same as fixed
  Eigen::MatrixXd D = Eigen::MatrixXd::Random(4, 4) + 4.0 * Eigen::MatrixXd::Identity(4, 4);
  Eigen::MatrixXd dlu(4, 4), dinv(4, 4);
  EXPECT_GT(invert_nash_system(D, dlu, dinv), 0.0);
  EXPECT_LT((D * dinv - Eigen::MatrixXd::Identity(4, 4)).cwiseAbs().maxCoeff(), 1e-12);
  // singular and not finite: 0
  Eigen::Matrix2d sing;
  sing << 1.0, 2.0, 2.0, 4.0;
  Eigen::Matrix2d l2, i2;
  EXPECT_EQ(invert_nash_system(sing, l2, i2), 0.0);
  sing(1, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(invert_nash_system(sing, l2, i2), 0.0);
}

TEST(LqGameFailure, NonFiniteDataReturnsFalse) {
  ScalarData d;
  d.q[1] = std::nan("");
  std::vector<LqGameDyn<1>::Solution> sol;
  EXPECT_FALSE(solve_scalar<LqGameDyn<1>>(d, 2, true, sol));
  ScalarData e;
  e.R[0] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(solve_scalar<LqGameDyn<1>>(e, 2, true, sol));
}

TEST(LqGameFailure, EmptyHorizonIsTrivial) {
  using Lq = LqGameDyn<1>;
  std::vector<Lq::Stage> stages;
  std::vector<Lq::Solution> sol;
  Lq::Workspace ws(1, 2);
  EXPECT_TRUE(Lq::solve(stages, sol, true, ws));
}

}  // namespace
// ------------------------------------------------ block-structured joint system

// Random stages of the joint system: per vehicle a kNx x kNx block of A and
// the vehicle's rows of B_i, either shaped like the kinematic model's
// Jacobians (vehicle_like: identity plus five entries, two nonzeros in B) or
// fully dense blocks; random symmetric Q_i, positive R_i.
template <int NP>
std::vector<typename BlockLqGame<NP>::Stage> random_block_stages(int K, bool vehicle_like,
                                                                 unsigned seed) {
  using G = BlockLqGame<NP>;
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::vector<typename G::Stage> st(K);
  for (auto& s : st) {
    for (int i = 0; i < NP; ++i) {
      if (vehicle_like) {
        VehicleParams p;
        VehState x;
        x << 30.0 * U(gen), 4.0 * U(gen), 0.3 * U(gen), 3.0 + U(gen);
        vehicle_step_jacobians(p, x, VehControl(U(gen), 0.1 * U(gen)), 0.2, s.A[i], s.B[i]);
      } else {
        s.A[i] = VehA::Identity() + 0.3 * VehA::NullaryExpr([&] { return U(gen); });
        s.B[i] = 0.5 * VehB::NullaryExpr([&] { return U(gen); });
      }
      const typename G::MatX M = G::MatX::NullaryExpr([&] { return U(gen); });
      s.Q[i] = M.transpose() * M;
      s.Q[i].diagonal().array() += 0.1;
      s.l[i] = G::VecX::NullaryExpr([&] { return U(gen); });
      s.R[i] << 2.0 + U(gen), 0.1 * U(gen), 0.0, 5.0 + U(gen);
      s.R[i](1, 0) = s.R[i](0, 1);
      s.r[i] << U(gen), U(gen);
    }
  }
  return st;
}

// The reference is the dense recursion at run-time sizes (LqGameDyn, the
// engines' path past five players), on the same data: the same algorithm,
// without compiling a fixed-size dense solver for every player count here.
template <int NP>
void expect_block_equals_dense(bool vehicle_like, bool keep, unsigned seed) {
  using G = BlockLqGame<NP>;
  using F = typename G::Dense;
  using D = LqGameDyn<kNu>;
  const int K = 15;
  const auto bst = random_block_stages<NP>(K, vehicle_like, seed);
  std::vector<D::Stage> dst(K);
  for (int k = 0; k < K; ++k) {
    typename F::Stage fixed;
    G::to_dense(bst[k], fixed);
    D::Stage& d = dst[k];
    d.A = fixed.A;
    d.B.assign(fixed.B.begin(), fixed.B.end());
    d.Q.assign(fixed.Q.begin(), fixed.Q.end());
    d.l.assign(fixed.l.begin(), fixed.l.end());
    d.R.assign(fixed.R.begin(), fixed.R.end());
    d.r.assign(fixed.r.begin(), fixed.r.end());
  }
  std::vector<D::Solution> s1(K);
  std::vector<typename F::Solution> s2(K);
  for (int k = 0; k < K; ++k) {
    D::resize_solution(s1[k], G::NX, NP);
    F::resize_solution(s2[k], G::NX, NP);
  }
  D::Workspace dw(G::NX, NP);
  typename G::Workspace bw;
  ASSERT_TRUE(D::solve(dst, s1, keep, dw));
  ASSERT_TRUE(G::solve(bst, s2, keep, bw));
  const std::string what = std::to_string(NP) + " players, " +
                           (vehicle_like ? "vehicle Jacobians" : "dense blocks") +
                           (keep ? ", r kept" : ", r dropped") + ", seed " + std::to_string(seed);
  // to rounding: relative to the largest entry of the dense result
  const auto close = [](const auto& a, const auto& b) {
    return (a - b).cwiseAbs().maxCoeff() <= 1e-11 * std::max(1.0, a.cwiseAbs().maxCoeff());
  };
  for (int k = 0; k < K; ++k) {
    for (int i = 0; i < NP; ++i) {
      EXPECT_TRUE(close(s1[k].P[i], s2[k].P[i])) << what << ": P, stage " << k << " player " << i;
      EXPECT_TRUE(close(s1[k].alpha[i], s2[k].alpha[i])) << what << ": alpha, stage " << k;
      EXPECT_TRUE(close(s1[k].Z[i], s2[k].Z[i]))
          << what << ": Z, stage " << k << " player " << i << "\n"
          << (s1[k].Z[i] - s2[k].Z[i]);
      EXPECT_TRUE(close(s1[k].zeta[i], s2[k].zeta[i])) << what << ": zeta, stage " << k;
      // the block form's Z is exactly symmetric
      EXPECT_TRUE(s2[k].Z[i] == s2[k].Z[i].transpose() || k == K - 1 || !vehicle_like)
          << what << ": Z not symmetric, stage " << k;
    }
  }
}

TEST(BlockLqGame, AgreesWithTheDenseRecursion) {
  for (unsigned seed : {1u, 2u, 3u}) {
    for (bool vehicle_like : {true, false}) {
      for (bool keep : {true, false}) {
        expect_block_equals_dense<1>(vehicle_like, keep, seed);
        expect_block_equals_dense<2>(vehicle_like, keep, seed);
        expect_block_equals_dense<3>(vehicle_like, keep, seed);
        expect_block_equals_dense<4>(vehicle_like, keep, seed);
        expect_block_equals_dense<5>(vehicle_like, keep, seed);
      }
    }
  }
}

// The kinematic shortcuts leave out products with exact zeros and ones only,
// so they must give the general products' values exactly (== also equates
// +0 and -0, the one difference they may make).
template <int NP>
void expect_shortcuts_exact(bool keep, unsigned seed) {
  using G = BlockLqGame<NP>;
  const int K = 15;
  const auto st = random_block_stages<NP>(K, true, seed);
  ASSERT_TRUE(G::single_entry_b(st[0]) && G::kinematic_a(st[0]));  // the shortcuts apply
  using D = typename G::Dense;
  std::vector<typename D::Solution> fast(K), general(K);
  for (int k = 0; k < K; ++k) {
    D::resize_solution(fast[k], G::NX, NP);
    D::resize_solution(general[k], G::NX, NP);
  }
  typename G::Workspace w;
  ASSERT_TRUE(G::solve(st, fast, keep, w));
  ASSERT_TRUE(G::solve(st, general, keep, w, false));
  const std::string what = std::to_string(NP) + " players, seed " + std::to_string(seed) +
                           (keep ? ", r kept" : ", r dropped");
  for (int k = 0; k < K; ++k) {
    for (int i = 0; i < NP; ++i) {
      EXPECT_TRUE((fast[k].P[i].array() == general[k].P[i].array()).all()) << what << ": P " << k;
      EXPECT_TRUE((fast[k].alpha[i].array() == general[k].alpha[i].array()).all())
          << what << ": alpha " << k;
      EXPECT_TRUE((fast[k].Z[i].array() == general[k].Z[i].array()).all()) << what << ": Z " << k;
      EXPECT_TRUE((fast[k].zeta[i].array() == general[k].zeta[i].array()).all())
          << what << ": zeta " << k;
    }
  }
}

TEST(BlockLqGame, KinematicShortcutsGiveTheGeneralProductsExactly) {
  for (unsigned seed : {1u, 2u, 3u}) {
    for (bool keep : {true, false}) {
      expect_shortcuts_exact<1>(keep, seed);
      expect_shortcuts_exact<2>(keep, seed);
      expect_shortcuts_exact<3>(keep, seed);
      expect_shortcuts_exact<5>(keep, seed);
    }
  }
}

TEST(BlockLqGame, SingularSystemIsReportedLikeTheDenseOne) {
  using G = BlockLqGame<2>;
  auto st = random_block_stages<2>(3, true, 4);
  for (auto& s : st) s.R[0].setZero();  // player 1's control is free at the last stage
  std::vector<G::Solution> sol(3);
  for (auto& so : sol) G::Dense::resize_solution(so, G::NX, 2);
  G::Workspace w;
  const LqStatus s = G::solve(st, sol, true, w);
  EXPECT_FALSE(s.ok);
  EXPECT_EQ(s.stage, 2);
}

}  // namespace og
