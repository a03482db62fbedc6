// The time-varying discrete LQ game and its feedback Nash solution by the
// coupled Riccati recursion (Basar & Olsder, ch. 6; Fridovich-Keil et al. 2020).
//
// Stage k, in deviation coordinates:
//   x+ = A x + sum_j B_j u_j
//   cost_i = 1/2 x'Q_i x + l_i'x + 1/2 u_i'R_i u_i + r_i'u_i   (own control only)
// Strategies u_i = -P_i x - alpha_i. Value of player i from stage k on:
//   V_i(x) = 1/2 x'Z_i x + zeta_i'x + const,  Z_K = 0, zeta_K = 0.
// For each k = K-1 .. 0 (primes denote k+1):
//   [R_i + B_i'Z_i'B_i] P_i + B_i'Z_i' sum_{j!=i} B_j P_j     = B_i'Z_i' A
//   [R_i + B_i'Z_i'B_i] a_i + B_i'Z_i' sum_{j!=i} B_j a_j     = B_i'zeta_i' + r_i
//   F = A - sum_j B_j P_j,  beta = -sum_j B_j a_j
//   Z_i    = F'Z_i'F + Q_i + P_i'R_i P_i
//   zeta_i = F'(zeta_i' + Z_i' beta) + l_i + P_i'(R_i a_i - r_i)
// With keep_control_gradient = false, r_i is dropped from both affine lines
// (model.md section 8, departure 2).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace og {

// How a backward pass ended: ok, or the first stage (counted back from the
// end, k = K-1 .. 0) whose coupled Nash system was ill-conditioned or whose
// value was not finite.
struct LqStatus {
  bool ok = true;
  int stage = -1;      // the failing stage k
  double rcond = 0.0;  // its reciprocal condition number estimate (1-norm)
  const char* what = "";
  explicit operator bool() const { return ok; }
};

// Below this reciprocal condition number (of the row-equilibrated system,
// invert_nash_system) the stage's Nash system counts as singular to working
// precision, LAPACK's convention: its solution would be rounding. Above it
// LU with partial pivoting still solves it with a small backward error, as
// when a barrier's Hessian, 1e16 after a car left the road, makes a
// player's block nearly rank one (rcond 1e-14) beside its control weight.
inline constexpr double kMinNashRcond = std::numeric_limits<double>::epsilon();

// The coupled Nash system S of one stage is small (2N x 2N for N players)
// and solved for 4N + 1 right-hand sides, so its explicit inverse is formed:
// LU with partial pivoting (the first largest entry of the column below the
// diagonal is the pivot), carried out on [S | I], then the triangular
// substitutions on I's columns. Returns the exact reciprocal condition number
// in the 1-norm of the row-equilibrated system D S (D scales each row to a
// largest entry of 1): 1 / (|D S|_1 |S^-1 D^-1|_1). Equilibrated, because one
// player's rows can be on a scale far from another's (a barrier's Hessian
// against a control weight) without the solve losing accuracy: LU with
// partial pivoting is as accurate as the row-scaled system is conditioned.
// 0 when S is singular or not finite (then `inv` is not a valid inverse).
// `lu` is scratch of S's size; nothing is allocated when both are sized.
template <class MatS>
double invert_nash_system(const MatS& S, MatS& lu, MatS& inv) {
  constexpr int N = MatS::RowsAtCompileTime;  // fixed: the loops unroll
  const int n = N == Eigen::Dynamic ? static_cast<int>(S.rows()) : N;
  lu = S;
  inv.setIdentity(n, n);
  for (int k = 0; k < n; ++k) {
    int p = k;
    double best = std::abs(lu(k, k));
    for (int i = k + 1; i < n; ++i) {
      const double v = std::abs(lu(i, k));
      if (v > best) {
        best = v;
        p = i;
      }
    }
    if (!(best > 0.0) || !std::isfinite(best)) return 0.0;
    if (p != k) {
      lu.row(k).swap(lu.row(p));
      inv.row(k).swap(inv.row(p));
    }
    const double piv = lu(k, k);
    for (int i = k + 1; i < n; ++i) {
      const double l = lu(i, k) / piv;
      lu(i, k) = l;
      for (int j = k + 1; j < n; ++j) lu(i, j) -= l * lu(k, j);
      inv.row(i) -= l * inv.row(k);  // forward substitution, one row at a time
    }
  }
  for (int i = n - 1; i >= 0; --i) {  // back substitution
    for (int j = i + 1; j < n; ++j) inv.row(i) -= lu(i, j) * inv.row(j);
    inv.row(i) /= lu(i, i);
  }
  // |D S|_1: column sums of |S(i, j)| / rowmax_i; |S^-1 D^-1|_1: column j
  // of |S^-1| times rowmax_j
  // (the row maxima in a local array; a dynamic size past it recomputes them)
  constexpr int kRowsKept = N == Eigen::Dynamic ? 64 : N;
  double rowmax[kRowsKept];
  const auto row_max = [&](int i) {
    return i < kRowsKept ? rowmax[i] : S.row(i).cwiseAbs().maxCoeff();
  };
  for (int i = 0; i < std::min(n, kRowsKept); ++i) rowmax[i] = S.row(i).cwiseAbs().maxCoeff();
  double norm_ds = 0.0, norm_inv = 0.0;
  for (int j = 0; j < n; ++j) {
    double col = 0.0, icol = 0.0;
    for (int i = 0; i < n; ++i) {
      col += std::abs(S(i, j)) / row_max(i);
      icol += std::abs(inv(i, j));
    }
    norm_ds = std::max(norm_ds, col);
    norm_inv = std::max(norm_inv, icol * row_max(j));
  }
  const double rcond = 1.0 / (norm_ds * norm_inv);
  return std::isfinite(rcond) ? rcond : 0.0;
}

constexpr int dim_mul(int a, int b) {
  return (a == Eigen::Dynamic || b == Eigen::Dynamic) ? Eigen::Dynamic : a * b;
}

// NX: state size, NU: control size of each player (fixed), NP: number of
// players. Eigen::Dynamic is allowed for NX and NP.
template <int NX, int NU, int NP>
struct LqGame {
  static constexpr int NUT = dim_mul(NU, NP);
  static constexpr int NX1 = NX == Eigen::Dynamic ? Eigen::Dynamic : NX + 1;
  using MatX = Eigen::Matrix<double, NX, NX>;
  using VecX = Eigen::Matrix<double, NX, 1>;
  using MatB = Eigen::Matrix<double, NX, NU>;
  using MatU = Eigen::Matrix<double, NU, NU>;
  using VecU = Eigen::Matrix<double, NU, 1>;
  using MatP = Eigen::Matrix<double, NU, NX>;
  using MatS = Eigen::Matrix<double, NUT, NUT>;
  using MatY = Eigen::Matrix<double, NUT, NX>;
  using VecY = Eigen::Matrix<double, NUT, 1>;

  // Problem data per stage k and player i (index k * np + i).
  struct Stage {
    MatX A;
    std::vector<MatB> B;  // per player
    std::vector<MatX> Q;  // per player
    std::vector<VecX> l;
    std::vector<MatU> R;
    std::vector<VecU> r;
  };
  // Solution per stage: strategies and the value at the START of stage k.
  struct Solution {
    std::vector<MatP> P;  // per player
    std::vector<VecU> alpha;
    std::vector<MatX> Z;
    std::vector<VecX> zeta;
  };

  // Workspace sized once for nx, np; solve() then does not allocate.
  struct Workspace {
    MatS S;
    MatY Y;
    VecY y;
    MatX F;
    VecX beta;
    MatX Zn;
    VecX zn;
    Eigen::Matrix<double, NUT, NX1> rhs;  // [Y | y]
    Eigen::Matrix<double, NUT, NX1> sol;  // [P | alpha], stacked over players
    MatB ZB;
    MatX ZF;
    MatP RP;
    MatS Sinv;
    MatS LU;  // scratch of invert_nash_system
    Workspace(int nx, int np)
        : S(NU * np, NU * np), Y(NU * np, nx), y(NU * np), F(nx, nx), beta(nx), Zn(nx, nx), zn(nx),
          rhs(NU * np, nx + 1), sol(NU * np, nx + 1), ZB(nx, NU), ZF(nx, nx), RP(NU, nx),
          Sinv(NU * np, NU * np), LU(NU * np, NU * np) {}
  };

  // (each buffer set to zeros in place: no uninitialised temporaries copied)
  static void resize_stage(Stage& s, int nx, int np) {
    s.A.setZero(nx, nx);
    s.B.resize(np);
    s.Q.resize(np);
    s.l.resize(np);
    s.R.assign(np, MatU::Zero());
    s.r.assign(np, VecU::Zero());
    for (int i = 0; i < np; ++i) {
      s.B[i].setZero(nx, NU);
      s.Q[i].setZero(nx, nx);
      s.l[i].setZero(nx);
    }
  }
  static void resize_solution(Solution& s, int nx, int np) {
    s.P.resize(np);
    s.alpha.assign(np, VecU::Zero());
    s.Z.resize(np);
    s.zeta.resize(np);
    for (int i = 0; i < np; ++i) {
      s.P[i].setZero(NU, nx);
      s.Z[i].setZero(nx, nx);
      s.zeta[i].setZero(nx);
    }
  }

  // Solves the game backwards over stages[0..K-1] into sol[0..K-1]. Fails
  // at the first stage whose Nash system is ill-conditioned (its exact
  // 1-norm condition) or whose value is not finite.
  static LqStatus solve(const std::vector<Stage>& stages, std::vector<Solution>& sol,
                        bool keep_control_gradient, Workspace& w) {
    const int K = static_cast<int>(stages.size());
    if (K == 0) return {};
    const int np = static_cast<int>(stages[0].B.size());
    const int nx = static_cast<int>(stages[0].A.rows());
    for (int k = K - 1; k >= 0; --k) {
      const Stage& st = stages[k];
      Solution& out = sol[k];
      const bool last = (k == K - 1);
      if (last) {
        w.Zn.setZero(nx, nx);
        w.zn.setZero(nx);
      }
      // (all products below are tiny: coefficient-wise lazy products beat
      // the blocked kernels Eigen would pick)
      for (int i = 0; i < np; ++i) {
        // next-stage value of player i (zero after the last stage)
        const MatX& Zn = last ? w.Zn : sol[k + 1].Z[i];
        const VecX& zn = last ? w.zn : sol[k + 1].zeta[i];
        // row block i of the coupled system
        w.ZB.noalias() = Zn.lazyProduct(st.B[i]);  // Z_i' B_i, so B_i' Z_i' = ZB' (Z symmetric)
        for (int j = 0; j < np; ++j) {
          w.S.template block<NU, NU>(NU * i, NU * j).noalias() =
              w.ZB.transpose().lazyProduct(st.B[j]);
        }
        w.S.template block<NU, NU>(NU * i, NU * i) += st.R[i];
        w.Y.template middleRows<NU>(NU * i).noalias() = w.ZB.transpose().lazyProduct(st.A);
        w.y.template segment<NU>(NU * i).noalias() = st.B[i].transpose() * zn;
        if (keep_control_gradient) w.y.template segment<NU>(NU * i) += st.r[i];
      }
      const double rcond = invert_nash_system(w.S, w.LU, w.Sinv);
      if (!(rcond >= kMinNashRcond)) return {false, k, rcond, "ill-conditioned Nash system"};
      w.rhs.leftCols(nx) = w.Y;
      w.rhs.col(nx) = w.y;
      w.sol.noalias() = w.Sinv.lazyProduct(w.rhs);
      w.F = st.A;
      w.beta.setZero(nx);
      for (int j = 0; j < np; ++j) {
        out.P[j] = w.sol.template block<NU, NX>(NU * j, 0, NU, nx);
        out.alpha[j] = w.sol.template block<NU, 1>(NU * j, nx);
        w.F.noalias() -= st.B[j].lazyProduct(out.P[j]);
        w.beta.noalias() -= st.B[j] * out.alpha[j];
      }
      for (int i = 0; i < np; ++i) {
        if (last) {
          out.Z[i] = st.Q[i];
          out.zeta[i] = st.l[i];
        } else {
          const MatX& Zn = sol[k + 1].Z[i];
          const VecX& zn = sol[k + 1].zeta[i];
          w.ZF.noalias() = Zn.lazyProduct(w.F);
          out.Z[i].noalias() = w.F.transpose().lazyProduct(w.ZF);
          out.Z[i] += st.Q[i];
          w.zn = zn;
          w.zn.noalias() += Zn.lazyProduct(w.beta);
          out.zeta[i].noalias() = w.F.transpose().lazyProduct(w.zn);
          out.zeta[i] += st.l[i];
        }
        w.RP.noalias() = st.R[i] * out.P[i];
        out.Z[i].noalias() += out.P[i].transpose().lazyProduct(w.RP);
        VecU ra = st.R[i] * out.alpha[i];
        if (keep_control_gradient) ra -= st.r[i];
        out.zeta[i].noalias() += out.P[i].transpose().lazyProduct(ra);
        if (!out.Z[i].allFinite() || !out.zeta[i].allFinite()) {
          return {false, k, rcond, "value not finite"};
        }
      }
    }
    return {};
  }
};

// Dynamic-size instances for tests and small problems of any state size.
template <int NU>
using LqGameDyn = LqGame<Eigen::Dynamic, NU, Eigen::Dynamic>;

}  // namespace og
