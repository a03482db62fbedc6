// The coupled Riccati recursion of lq_game.hpp for the joint system the
// subgames linearise: every player moves its own vehicle, so A is block
// diagonal with one kNx x kNx block per vehicle and player i's B_i is zero
// outside the kNx rows of vehicle i. Only those blocks are stored.
//
// The result is the same bits as LqGame on the dense matrices: every sum is
// formed in the order the dense products form it, with the terms that are
// products with the structural zeros left out (adding them changes nothing
// but, at most, the sign of a zero result):
//  - a column-major lazy product (Zn B_i, Zn F, B_j P_j) sums its inner index
//    in ascending order;
//  - a lazy product with a row-major left side (B_i'Zn B_j, B_i'Zn A, F'Zn F)
//    forms each coefficient as Eigen's unrolled vectorised sum: packets of two
//    entries summed as a balanced tree (halves of the packet count, first
//    half first), then the two lanes added; a vehicle's kNx = 4 entries are
//    two neighbouring packets, which gives (t0 + t2) + (t1 + t3).
// tests/unit/lq_game_test.cpp compares it with LqGame entry by entry.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>
#include <vector>

#include "game/lq_game.hpp"
#include "model/vehicle.hpp"

namespace og {

template <int NP>
struct BlockLqGame {
  static_assert(NP != Eigen::Dynamic && NP >= 1, "fixed player counts only");
  static constexpr int NX = kNx * NP;
  static constexpr int NUT = kNu * NP;
  static constexpr int NPK = NX / 2;  // packets of two state entries
  using Dense = LqGame<NX, kNu, NP>;
  using MatX = typename Dense::MatX;
  using VecX = typename Dense::VecX;
  using MatU = typename Dense::MatU;
  using VecU = typename Dense::VecU;
  using MatP = typename Dense::MatP;
  using Solution = typename Dense::Solution;

  struct Stage {
    VehA A[NP];  // vehicle i's block of A
    VehB B[NP];  // vehicle i's rows of B_i
    MatX Q[NP];
    VecX l[NP];
    MatU R[NP];
    VecU r[NP];
  };

  struct Workspace {
    typename Dense::MatS S;
    Eigen::Matrix<double, NUT, NX + 1> rhs;  // [Y | y]
    Eigen::Matrix<double, NUT, NX + 1> sol;  // [P | alpha]
    typename Dense::MatS Sinv;
    Eigen::PartialPivLU<typename Dense::MatS> lu;
    MatX F, Ft, ZF;
    VecX beta, zn, Zn0, zn0;
    Eigen::Matrix<double, NX, kNu> ZB;
    MatP RP;
    MatX Zero = MatX::Zero();
    VecX zero = VecX::Zero();
    int nz[NX * NX];  // per column of F: its nonzero rows
    int nnz[NX];
    bool present[NP][NPK];  // per vehicle m: packet p of F's rows meets m's columns
    Eigen::Matrix<double, NX, kNu> Pt;
  };

  // The dense stage of LqGame with the same data (for tests).
  static void to_dense(const Stage& s, typename Dense::Stage& d) {
    Dense::resize_stage(d, NX, NP);
    d.A.setZero();
    for (int i = 0; i < NP; ++i) {
      d.A.template block<kNx, kNx>(kNx * i, kNx * i) = s.A[i];
      d.B[i].setZero();
      d.B[i].template block<kNx, kNu>(kNx * i, 0) = s.B[i];
      d.Q[i] = s.Q[i];
      d.l[i] = s.l[i];
      d.R[i] = s.R[i];
      d.r[i] = s.r[i];
    }
  }

  // (t0 + t2) + (t1 + t3) of t_q = a(q) * b(q): one vehicle's four entries as
  // two packets of a vectorised sum
  template <class VA, class VB>
  static double sum4(const VA& a, const VB& b) {
    return (a(0) * b(0) + a(2) * b(2)) + (a(1) * b(1) + a(3) * b(3));
  }

  using Vec4 = Eigen::Matrix<double, kNx, 1>;

  // Vehicle m's rows of column c of Z = F'(Zn F): the tree of packets over k
  // of F(k, r) ZF(k, c), the even and odd lanes apart, for the four rows r at
  // once; a packet whose entries of F are all zero for these rows is left out
  // of the tree (present[p] false). Returns false if every packet is.
  template <int Start, int Len>
  struct Tree {
    static bool run(const bool* present, const MatX& Ft, const MatX& ZF, int row0, int c,
                    Vec4& even, Vec4& odd) {
      if constexpr (Len == 1) {
        if (!present[Start]) return false;
        even.noalias() = Ft.template block<kNx, 1>(row0, 2 * Start) * ZF(2 * Start, c);
        odd.noalias() = Ft.template block<kNx, 1>(row0, 2 * Start + 1) * ZF(2 * Start + 1, c);
        return true;
      } else {
        constexpr int H = Len / 2;
        Vec4 e2, o2;
        const bool a = Tree<Start, H>::run(present, Ft, ZF, row0, c, even, odd);
        const bool b =
            Tree<Start + H, Len - H>::run(present, Ft, ZF, row0, c, a ? e2 : even, a ? o2 : odd);
        if (a && b) {
          even += e2;
          odd += o2;
        }
        return a || b;
      }
    }
  };

  static LqStatus solve(const std::vector<Stage>& stages, std::vector<Solution>& sol,
                        bool keep_control_gradient, Workspace& w) {
    const int K = static_cast<int>(stages.size());
    for (int k = K - 1; k >= 0; --k) {
      const Stage& st = stages[k];
      Solution& out = sol[k];
      const bool last = (k == K - 1);
      for (int i = 0; i < NP; ++i) {
        const MatX& Zn = last ? w.Zero : sol[k + 1].Z[i];
        const VecX& zn = last ? w.zero : sol[k + 1].zeta[i];
        const int a = kNx * i;
        // Z_i' B_i: only vehicle i's columns of Z_i' meet B_i
        for (int c = 0; c < kNu; ++c) {
          w.ZB.col(c) = Zn.col(a) * st.B[i](0, c) + Zn.col(a + 1) * st.B[i](1, c) +
                        Zn.col(a + 2) * st.B[i](2, c) + Zn.col(a + 3) * st.B[i](3, c);
        }
        // row block i of the coupled system: B_i'Z_i'B_j, B_i'Z_i'A, B_i'zeta_i'
        for (int j = 0; j < NP; ++j) {
          const int b = kNx * j;
          for (int r = 0; r < kNu; ++r) {
            for (int c = 0; c < kNu; ++c) {
              w.S(kNu * i + r, kNu * j + c) =
                  sum4(w.ZB.col(r).template segment<kNx>(b), st.B[j].col(c));
            }
            for (int c = 0; c < kNx; ++c) {
              w.rhs(kNu * i + r, b + c) =
                  sum4(w.ZB.col(r).template segment<kNx>(b), st.A[j].col(c));
            }
          }
        }
        w.S.template block<kNu, kNu>(kNu * i, kNu * i) += st.R[i];
        for (int r = 0; r < kNu; ++r) {
          w.rhs(kNu * i + r, NX) = sum4(st.B[i].col(r), zn.template segment<kNx>(a));
        }
        if (keep_control_gradient) {
          w.rhs.col(NX).template segment<kNu>(kNu * i) += st.r[i];
        }
      }
      // The system is 2N x 2N: an explicit inverse beats a blocked solve.
      w.lu.compute(w.S);
      const double rcond = w.S.allFinite() ? w.lu.rcond() : 0.0;
      if (!(rcond >= kMinNashRcond)) return {false, k, rcond, "ill-conditioned Nash system"};
      w.Sinv = w.lu.inverse();
      w.sol.noalias() = w.Sinv.lazyProduct(w.rhs);
      // F = A - sum_j B_j P_j (row block j holds vehicle j's rows),
      // beta = -sum_j B_j alpha_j
      for (int j = 0; j < NP; ++j) {
        out.P[j] = w.sol.template block<kNu, NX>(kNu * j, 0);
        out.alpha[j] = w.sol.template block<kNu, 1>(kNu * j, NX);
        auto Fj = w.F.template middleRows<kNx>(kNx * j);
        Fj.setZero();
        Fj.template middleCols<kNx>(kNx * j) = st.A[j];
        Fj.noalias() -= st.B[j].lazyProduct(out.P[j]);
        auto bj = w.beta.template segment<kNx>(kNx * j);
        bj.setZero();
        bj.noalias() -= st.B[j] * out.alpha[j];
      }
      if (!last) {
        // the nonzero rows of every column of F (a structural zero row of
        // some B_j leaves zeros outside vehicle j's diagonal block)
        for (int c = 0; c < NX; ++c) {
          int n = 0;
          for (int r = 0; r < NX; ++r) {
            if (w.F(r, c) != 0.0) w.nz[NX * c + n++] = r;
          }
          w.nnz[c] = n;
        }
        w.Ft = w.F.transpose();
        for (int m = 0; m < NP; ++m) {
          for (int p = 0; p < NPK; ++p) {
            w.present[m][p] = (w.F.template block<2, kNx>(2 * p, kNx * m).array() != 0.0).any();
          }
        }
      }
      for (int i = 0; i < NP; ++i) {
        if (last) {
          out.Z[i] = st.Q[i];
          out.zeta[i] = st.l[i];
        } else {
          const MatX& Zn = sol[k + 1].Z[i];
          const VecX& zn = sol[k + 1].zeta[i];
          // Zn F, its inner index ascending over the nonzero rows of F
          for (int c = 0; c < NX; ++c) {
            const int* nz = &w.nz[NX * c];
            const int n = w.nnz[c];
            if (n == 0) {
              w.ZF.col(c).setZero();
              continue;
            }
            w.ZF.col(c) = Zn.col(nz[0]) * w.F(nz[0], c);
            for (int t = 1; t < n; ++t) w.ZF.col(c) += Zn.col(nz[t]) * w.F(nz[t], c);
          }
          // F'(Zn F), column by column, vehicle by vehicle
          for (int c = 0; c < NX; ++c) {
            for (int m = 0; m < NP; ++m) {
              Vec4 even, odd;
              if (Tree<0, NPK>::run(w.present[m], w.Ft, w.ZF, kNx * m, c, even, odd)) {
                out.Z[i].template block<kNx, 1>(kNx * m, c) = even + odd;
              } else {
                out.Z[i].template block<kNx, 1>(kNx * m, c).setZero();
              }
            }
          }
          out.Z[i] += st.Q[i];
          w.zn = zn;
          w.zn.noalias() += Zn * w.beta;
          out.zeta[i].noalias() = w.F.transpose() * w.zn;
          out.zeta[i] += st.l[i];
        }
        w.RP.noalias() = st.R[i] * out.P[i];
        // += P_i'(R_i P_i): each coefficient is the two-term sum t0 + t1
        w.Pt = out.P[i].transpose();
        for (int c = 0; c < NX; ++c) {
          out.Z[i].col(c) += w.Pt.col(0) * w.RP(0, c) + w.Pt.col(1) * w.RP(1, c);
        }
        VecU ra = st.R[i] * out.alpha[i];
        if (keep_control_gradient) ra -= st.r[i];
        out.zeta[i].noalias() += out.P[i].transpose() * ra;
        if (!out.Z[i].allFinite() || !out.zeta[i].allFinite()) {
          return {false, k, rcond, "value not finite"};
        }
      }
    }
    return {};
  }
};

}  // namespace og
