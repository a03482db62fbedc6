// The coupled Riccati recursion of lq_game.hpp for the joint system the
// subgames linearise: every player moves its own vehicle, so A is block
// diagonal with one kNx x kNx block per vehicle and player i's B_i is zero
// outside the kNx rows of vehicle i. Only those blocks are stored.
//
// Beyond the storage, the value update Z_i = F'Z_i'F + Q_i + P_i'R_i P_i
// (the bulk of the work) uses two more facts:
//  - the vehicle pattern: B_j is zero in the (px, py) rows of vehicle j (the
//    kinematic model's is), so rows 4j, 4j+1 of F = A - sum_j B_j P_j are
//    zero outside vehicle j's columns; the products skip those zeros;
//  - Z_i is symmetric: only its block upper triangle is formed, the rest is
//    its mirror.
//  - the kinematic model's B_j has one nonzero per column (acceleration
//    moves v, steering moves phi), and its A_j is the identity in the
//    (px, py) columns (the position does not enter the motion) and in the
//    (phi, v) rows of the phi column: where every vehicle's are so (solve
//    checks each stage), the products with B_j and those columns of A_j,
//    and Zn F with the (px, py), (py, px) zeros F then has, leave out the
//    known zeros and ones. The products left out are exact
//    zeros added to a sum (and x * 1 = x), so every nonzero result has the
//    same bits (only a zero's sign may differ, and no Z or zeta entry is
//    ever -0).
// The result agrees with LqGame on the dense matrices to rounding (the sums
// are formed in another order); tests/unit/lq_game_test.cpp compares them.
#pragma once

#include <Eigen/Core>
#include <utility>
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
    typename Dense::MatS LU;  // scratch of invert_nash_system
    MatX F, Ft, ZF;
    VecX beta, zn, Zn0, zn0;
    Eigen::Matrix<double, NX, kNu> ZB;
    MatP RP;
    MatX Zero = MatX::Zero();
    VecX zero = VecX::Zero();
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

  // (t0 + t2) + (t1 + t3) of t_q = a(q) * b(q) over one vehicle's entries
  template <class VA, class VB>
  static double sum4(const VA& a, const VB& b) {
    return (a(0) * b(0) + a(2) * b(2)) + (a(1) * b(1) + a(3) * b(3));
  }

  // The row of the only nonzero of column c of every B_j under the
  // kinematic model (acceleration: v, steering: phi).
  static constexpr int kBRow[kNu] = {V, PHI};
  // Whether every B_j of the stage is zero outside the kBRow entries.
  static bool single_entry_b(const Stage& st) {
    bool ok = true;
    for (int j = 0; j < NP; ++j) {
      for (int c = 0; c < kNu; ++c) {
        for (int q = 0; q < kNx; ++q) ok = ok && (q == kBRow[c] || st.B[j](q, c) == 0.0);
      }
    }
    return ok;
  }
  // Whether every A_j of the stage is the identity in its px and py columns
  // and in the (phi, v) rows of its phi column.
  static bool kinematic_a(const Stage& st) {
    bool ok = true;
    for (int j = 0; j < NP; ++j) {
      const VehA& A = st.A[j];
      ok = ok &&
           (A.template leftCols<2>().array() == VehA::Identity().template leftCols<2>().array())
               .all() &&
           A(PHI, PHI) == 1.0 && A(V, PHI) == 0.0;
    }
    return ok;
  }
  // y(c) = sum4(z, A.col(c)) for every c, leaving out the known entries of
  // a kinematic A (z: vehicle j's entries of a row of B_i'Z_i')
  template <class VZ, class VY>
  static void za_kinematic(const VZ& z, const VehA& A, VY& y) {
    y(PX) = z(PX);
    y(PY) = z(PY);
    y(PHI) = (z(PX) * A(PX, PHI) + z(PHI)) + z(PY) * A(PY, PHI);
    y(V) = sum4(z, A.col(V));
  }

  // (every column of a fixed-size matrix with an even row count starts
  // 16-byte aligned, and so does every segment at an even row offset)
  template <int N>
  using MapV = Eigen::Map<Eigen::Matrix<double, N, 1>, Eigen::Aligned16>;
  template <int N>
  using MapCV = Eigen::Map<const Eigen::Matrix<double, N, 1>, Eigen::Aligned16>;

  // The rows of F that may be nonzero in vehicle m's columns under the
  // vehicle pattern, ascending: vehicle m's own rows and every other
  // vehicle's (phi, v) rows.
  static constexpr int kRows = kNx + 2 * (NP - 1);
  struct RowTable {
    int row[NP][kRows];
  };
  static constexpr RowTable make_rows() {
    RowTable t{};
    for (int m = 0; m < NP; ++m) {
      int n = 0;
      for (int k = 0; k < NX; ++k) {
        if (k / kNx == m || k % kNx >= 2) t.row[m][n++] = k;
      }
    }
    return t;
  }
  static constexpr RowTable kNear = make_rows();

  // zf += Zn.col(Row) F(Row, c), unless Row is the row Skip known to hold a
  // zero of F (that product would add exact zeros to sums that are never -0)
  template <int Row, int Skip>
  static void add_zf_row(VecX& zf, const double* zn, const double* f) {
    if constexpr (Row != Skip) zf += MapCV<NX>(zn + NX * Row) * f[Row];
  }
  // Column c of Zn F over the rows of F that may be nonzero in vehicle M's
  // columns (compile-time rows: the offsets are constants), but the row Skip
  template <int M, int Skip, std::size_t... T>
  static VecX zf_column(const double* zn, const double* f, std::index_sequence<T...>) {
    VecX zf = VecX::Zero();
    (add_zf_row<kNear.row[M][T], Skip>(zf, zn, f), ...);
    return zf;
  }
  // Vehicle B's rows of column c of F'(Zn F), from w.Ft = F' and ZF's column
  template <int B, std::size_t... T>
  static void ft_zf_rows(const double* ft, const double* zf, Eigen::Matrix<double, kNx, 1>& acc,
                         std::index_sequence<T...>) {
    ((acc += MapCV<kNx>(ft + NX * kNear.row[B][T] + kNx * B) * zf[kNear.row[B][T]]), ...);
  }
  // Vehicle M's columns: ZF, then the blocks B = 0 .. M above the diagonal
  template <int M, int B = 0>
  static void upper_blocks(const MatX& Q, Workspace& w, MatX& Z) {
    constexpr int r = kNx * B;
    for (int cc = 0; cc < kNx; ++cc) {
      const int c = kNx * M + cc;
      Eigen::Matrix<double, kNx, 1> acc = MapCV<kNx>(Q.data() + NX * c + r);
      acc +=
          MapCV<kNx>(w.Pt.data() + r) * w.RP(0, c) + MapCV<kNx>(w.Pt.data() + NX + r) * w.RP(1, c);
      ft_zf_rows<B>(w.Ft.data(), w.ZF.data() + NX * c, acc, std::make_index_sequence<kRows>{});
      MapV<kNx>(Z.data() + NX * c + r) = acc;
    }
    if constexpr (B < M) upper_blocks<M, B + 1>(Q, w, Z);
  }
  // (Kin: every A_j is kinematic, so F is zero in each vehicle's (py, px)
  // and (px, py) entries)
  template <bool Kin, int M>
  static void value_columns(const MatX& Zn, const MatX& Q, Workspace& w, MatX& Z) {
    constexpr auto rows = std::make_index_sequence<kRows>{};
    constexpr int a = kNx * M;
    // (summed in a local: stores into w.ZF could alias the reads of w.F)
    const double* f = w.F.data() + NX * a;
    w.ZF.col(a + PX) = zf_column < M, Kin ? a + PY : -1 > (Zn.data(), f + NX * PX, rows);
    w.ZF.col(a + PY) = zf_column < M, Kin ? a + PX : -1 > (Zn.data(), f + NX * PY, rows);
    w.ZF.col(a + PHI) = zf_column<M, -1>(Zn.data(), f + NX * PHI, rows);
    w.ZF.col(a + V) = zf_column<M, -1>(Zn.data(), f + NX * V, rows);
    upper_blocks<M>(Q, w, Z);
    if constexpr (M + 1 < NP) value_columns<Kin, M + 1>(Zn, Q, w, Z);
  }

  // Z = F'(Zn F) + Q + P'(R P) under the vehicle pattern, with w.Ft = F'
  // and w.Pt = P', w.RP = R P set (Kin: every A_j is kinematic).
  template <bool Kin>
#if defined(__GNUC__)
  __attribute__((flatten))  // the folds above are one unrolled loop nest
#endif
  static void
  value_update(const MatX& Zn, const MatX& Q, Workspace& w, MatX& Z) {
    value_columns<Kin, 0>(Zn, Q, w, Z);
    // the mirror: the blocks below the diagonal, and the lower half of each
    // diagonal block (formed, but its own sums round differently)
    for (int m = 0; m < NP; ++m) {
      for (int b = 0; b < m; ++b) {
        Z.template block<kNx, kNx>(kNx * m, kNx * b) =
            Z.template block<kNx, kNx>(kNx * b, kNx * m).transpose();
      }
      for (int c = 0; c < kNx; ++c) {
        for (int r = c + 1; r < kNx; ++r) Z(kNx * m + r, kNx * m + c) = Z(kNx * m + c, kNx * m + r);
      }
    }
  }

  // Z.allFinite() && z.allFinite() without a branch per entry: x - x is +0
  // for every finite x and NaN for an infinity or a NaN, so the sum of the
  // differences is 0 exactly when every entry is finite (a sum of zeros
  // cannot overflow, and one NaN makes it NaN)
  static bool all_finite(const MatX& Z, const VecX& z) {
    return (Z.array() - Z.array()).sum() + (z.array() - z.array()).sum() == 0.0;
  }
  // The same for a Z whose blocks below the diagonal are copies of those
  // above (value_update's): the upper blocks alone, column block by block.
  template <int M = 0>
  static double upper_differences(const MatX& Z) {
    const auto blk = Z.template block<kNx*(M + 1), kNx>(0, kNx * M);
    const double d = (blk.array() - blk.array()).sum();
    if constexpr (M + 1 < NP) {
      return d + upper_differences<M + 1>(Z);
    } else {
      return d;
    }
  }
  static bool all_finite_mirrored(const MatX& Z, const VecX& z) {
    return upper_differences(Z) + (z.array() - z.array()).sum() == 0.0;
  }

  // shortcuts = false: the general products at every stage, whatever the
  // Jacobians' shape (tests/unit/lq_game_test.cpp checks that the kinematic
  // shortcuts give the same values).
  static LqStatus solve(const std::vector<Stage>& stages, std::vector<Solution>& sol,
                        bool keep_control_gradient, Workspace& w, bool shortcuts = true);
};

// (out of the class, so not inline: the engines' player counts are
// instantiated once, in game/ilq_solver.cpp, and other files use those)
template <int NP>
LqStatus BlockLqGame<NP>::solve(const std::vector<Stage>& stages, std::vector<Solution>& sol,
                                bool keep_control_gradient, Workspace& w, bool shortcuts) {
  const int K = static_cast<int>(stages.size());
  for (int k = K - 1; k >= 0; --k) {
    const Stage& st = stages[k];
    Solution& out = sol[k];
    const bool last = (k == K - 1);
    const bool single = shortcuts && single_entry_b(st);
    const bool kin_a = shortcuts && kinematic_a(st);
    for (int i = 0; i < NP; ++i) {
      const MatX& Zn = last ? w.Zero : sol[k + 1].Z[i];
      const VecX& zn = last ? w.zero : sol[k + 1].zeta[i];
      const int a = kNx * i;
      // Z_i' B_i: only vehicle i's columns of Z_i' meet B_i
      for (int c = 0; c < kNu; ++c) {
        if (single) {
          w.ZB.col(c) = Zn.col(a + kBRow[c]) * st.B[i](kBRow[c], c);
        } else {
          w.ZB.col(c) = Zn.col(a) * st.B[i](0, c) + Zn.col(a + 1) * st.B[i](1, c) +
                        Zn.col(a + 2) * st.B[i](2, c) + Zn.col(a + 3) * st.B[i](3, c);
        }
      }
      // row block i of the coupled system: B_i'Z_i'B_j, B_i'Z_i'A, B_i'zeta_i'
      for (int j = 0; j < NP; ++j) {
        const int b = kNx * j;
        for (int r = 0; r < kNu; ++r) {
          for (int c = 0; c < kNu; ++c) {
            w.S(kNu * i + r, kNu * j + c) =
                single ? w.ZB(b + kBRow[c], r) * st.B[j](kBRow[c], c)
                       : sum4(w.ZB.col(r).template segment<kNx>(b), st.B[j].col(c));
          }
          const auto z = w.ZB.col(r).template segment<kNx>(b);
          auto y = w.rhs.row(kNu * i + r).template segment<kNx>(b);
          if (kin_a) {
            za_kinematic(z, st.A[j], y);
          } else {
            for (int c = 0; c < kNx; ++c) y(c) = sum4(z, st.A[j].col(c));
          }
        }
      }
      w.S.template block<kNu, kNu>(kNu * i, kNu * i) += st.R[i];
      for (int r = 0; r < kNu; ++r) {
        w.rhs(kNu * i + r, NX) = single ? st.B[i](kBRow[r], r) * zn(a + kBRow[r])
                                        : sum4(st.B[i].col(r), zn.template segment<kNx>(a));
      }
      if (keep_control_gradient) {
        w.rhs.col(NX).template segment<kNu>(kNu * i) += st.r[i];
      }
    }
    const double rcond = invert_nash_system(w.S, w.LU, w.Sinv);
    if (!(rcond >= kMinNashRcond)) return {false, k, rcond, "ill-conditioned Nash system"};
    w.sol.noalias() = w.Sinv.lazyProduct(w.rhs);
    // F = A - sum_j B_j P_j (row block j holds vehicle j's rows),
    // beta = -sum_j B_j alpha_j
    for (int j = 0; j < NP; ++j) {
      out.P[j] = w.sol.template block<kNu, NX>(kNu * j, 0);
      out.alpha[j] = w.sol.template block<kNu, 1>(kNu * j, NX);
      auto Fj = w.F.template middleRows<kNx>(kNx * j);
      Fj.setZero();
      Fj.template middleCols<kNx>(kNx * j) = st.A[j];
      auto bj = w.beta.template segment<kNx>(kNx * j);
      bj.setZero();
      if (single) {
        for (int c = 0; c < kNu; ++c) {
          const double bq = st.B[j](kBRow[c], c);
          Fj.row(kBRow[c]) -= bq * out.P[j].row(c);
          bj(kBRow[c]) -= bq * out.alpha[j](c);
        }
      } else {
        Fj.noalias() -= st.B[j].lazyProduct(out.P[j]);
        bj.noalias() -= st.B[j] * out.alpha[j];
      }
    }
    bool pattern = false;
    if (!last) {
      pattern = true;
      for (int j = 0; j < NP; ++j) {
        pattern = pattern && (st.B[j].template topRows<2>().array() == 0.0).all();
      }
      if (pattern) w.Ft = w.F.transpose();
    }
    for (int i = 0; i < NP; ++i) {
      w.RP.noalias() = st.R[i] * out.P[i];
      w.Pt = out.P[i].transpose();
      if (last) {
        out.Z[i] = st.Q[i];
        out.zeta[i] = st.l[i];
      } else {
        const MatX& Zn = sol[k + 1].Z[i];
        const VecX& zn = sol[k + 1].zeta[i];
        w.zn = zn;
        w.zn.noalias() += Zn.lazyProduct(w.beta);
        out.zeta[i].noalias() = w.F.transpose().lazyProduct(w.zn);
        out.zeta[i] += st.l[i];
        if (pattern) {
          if (kin_a) {
            value_update<true>(Zn, st.Q[i], w, out.Z[i]);
          } else {
            value_update<false>(Zn, st.Q[i], w, out.Z[i]);
          }
        } else {  // the dense products themselves
          w.ZF.noalias() = Zn.lazyProduct(w.F);
          out.Z[i].noalias() = w.F.transpose().lazyProduct(w.ZF);
          out.Z[i] += st.Q[i];
        }
      }
      if (last || !pattern) out.Z[i].noalias() += w.Pt.lazyProduct(w.RP);
      VecU ra = st.R[i] * out.alpha[i];
      if (keep_control_gradient) ra -= st.r[i];
      out.zeta[i].noalias() += out.P[i].transpose().lazyProduct(ra);
      const bool mirrored = !last && pattern;
      if (!(mirrored ? all_finite_mirrored(out.Z[i], out.zeta[i])
                     : all_finite(out.Z[i], out.zeta[i]))) {
        return {false, k, rcond, "value not finite"};
      }
    }
  }
  return {};
}

// The player counts of the fixed-size engines (game/ilq_solver.cpp, which
// instantiates them): a file that includes this one compiles none of them.
#ifndef OG_LQ_BLOCK_INSTANTIATE
extern template struct BlockLqGame<1>;
extern template struct BlockLqGame<2>;
extern template struct BlockLqGame<3>;
extern template struct BlockLqGame<4>;
extern template struct BlockLqGame<5>;
#endif

}  // namespace og
