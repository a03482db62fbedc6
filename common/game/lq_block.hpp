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

  // (t0 + t2) + (t1 + t3) of t_q = a(q) * b(q): one vehicle's four entries as
  // two packets of a vectorised sum
  template <class VA, class VB>
  static double sum4(const VA& a, const VB& b) {
    return (a(0) * b(0) + a(2) * b(2)) + (a(1) * b(1) + a(3) * b(3));
  }

#if defined(__GNUC__)
#define OG_LQ_INLINE __attribute__((always_inline)) inline
#else
#define OG_LQ_INLINE inline
#endif

  // y = s x and y += s x on N doubles (elementwise, so any vectorisation
  // gives the same bits)
  // (every pointer is 16-byte aligned: columns of fixed-size matrices with
  // an even row count, at even row offsets)
  template <int N>
  using MapV = Eigen::Map<Eigen::Matrix<double, N, 1>, Eigen::Aligned16>;
  template <int N>
  using MapCV = Eigen::Map<const Eigen::Matrix<double, N, 1>, Eigen::Aligned16>;
  template <int N>
  OG_LQ_INLINE static void set_scaled(double* y, const double* x, double s) {
    MapV<N> yy(y);
    yy = MapCV<N>(x) * s;
  }
  template <int N>
  OG_LQ_INLINE static void add_scaled(double* y, const double* x, double s) {
    MapV<N> yy(y);
    yy += MapCV<N>(x) * s;
  }

  // The vehicle pattern: every B_j is zero in its vehicle's first two rows
  // (px, py), as the kinematic model's is. Then rows 4j, 4j+1 of F are zero
  // outside vehicle j's columns, so of the packets (rows 2p, 2p+1 of F) that
  // meet vehicle m's columns only the (phi, v) packets of every vehicle and
  // m's own (px, py) packet can be nonzero.
  static constexpr bool packet_may_meet(int p, int m) { return p % 2 == 1 || p / 2 == m; }
  static constexpr bool any_may_meet(int start, int len, int m) {
    for (int p = start; p < start + len; ++p) {
      if (packet_may_meet(p, m)) return true;
    }
    return false;
  }

  // Vehicle m's four rows of column c of Z = F'(Zn F) under the vehicle
  // pattern: the tree of packets over k of F(k, r) ZF(k, c) (Eigen's unrolled
  // vectorised sum), the even and odd lanes apart, for the four rows at once,
  // with the packets that are zero for these rows left out.
  template <int M, int Start, int Len>
  OG_LQ_INLINE static void tree(const double* Ft, const double* zf, double* even, double* odd) {
    if constexpr (Len == 1) {
      set_scaled<kNx>(even, Ft + NX * (2 * Start) + kNx * M, zf[2 * Start]);
      set_scaled<kNx>(odd, Ft + NX * (2 * Start + 1) + kNx * M, zf[2 * Start + 1]);
    } else {
      constexpr int H = Len / 2;
      constexpr bool a = any_may_meet(Start, H, M), b = any_may_meet(Start + H, Len - H, M);
      if constexpr (a && b) {
        alignas(16) double e2[kNx], o2[kNx];
        tree<M, Start, H>(Ft, zf, even, odd);
        tree<M, Start + H, Len - H>(Ft, zf, e2, o2);
        MapV<kNx> ev(even), od(odd);
        ev += MapCV<kNx>(e2);
        od += MapCV<kNx>(o2);
      } else if constexpr (a) {
        tree<M, Start, H>(Ft, zf, even, odd);
      } else {
        tree<M, Start + H, Len - H>(Ft, zf, even, odd);
      }
    }
  }
  template <int M>
  OG_LQ_INLINE static void z_rows(const double* Ft, const double* zf, double* z) {
    alignas(16) double even[kNx], odd[kNx];
    tree<M, 0, NPK>(Ft, zf, even, odd);
    MapV<kNx> zz(z + kNx * M);
    zz = MapCV<kNx>(even) + MapCV<kNx>(odd);
    if constexpr (M + 1 < NP) z_rows<M + 1>(Ft, zf, z);
  }

  // Z = F'(Zn F) under the vehicle pattern. Zn F sums its inner index in
  // ascending order over the rows of F that may be nonzero in the column.
  static void ftzf(const MatX& Zn, Workspace& w, MatX& Z) {
    const double* zn = Zn.data();
    for (int m = 0; m < NP; ++m) {
      for (int cc = 0; cc < kNx; ++cc) {
        const int c = kNx * m + cc;
        double* zf = w.ZF.data() + NX * c;
        bool first = true;
        for (int j = 0; j < NP; ++j) {
          for (int q = (j == m ? 0 : 2); q < kNx; ++q) {
            const int k = kNx * j + q;
            if (first) {
              set_scaled<NX>(zf, zn + NX * k, w.F(k, c));
              first = false;
            } else {
              add_scaled<NX>(zf, zn + NX * k, w.F(k, c));
            }
          }
        }
      }
    }
    for (int c = 0; c < NX; ++c) z_rows<0>(w.Ft.data(), w.ZF.data() + NX * c, Z.data() + NX * c);
  }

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
        Fj.noalias() -= st.B[j].lazyProduct(out.P[j]);
        auto bj = w.beta.template segment<kNx>(kNx * j);
        bj.setZero();
        bj.noalias() -= st.B[j] * out.alpha[j];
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
        if (last) {
          out.Z[i] = st.Q[i];
          out.zeta[i] = st.l[i];
        } else {
          const MatX& Zn = sol[k + 1].Z[i];
          const VecX& zn = sol[k + 1].zeta[i];
          if (pattern) {
            ftzf(Zn, w, out.Z[i]);
          } else {  // the dense products themselves
            w.ZF.noalias() = Zn.lazyProduct(w.F);
            out.Z[i].noalias() = w.F.transpose().lazyProduct(w.ZF);
          }
          out.Z[i] += st.Q[i];
          w.zn = zn;
          w.zn.noalias() += Zn.lazyProduct(w.beta);
          out.zeta[i].noalias() = w.F.transpose().lazyProduct(w.zn);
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
        out.zeta[i].noalias() += out.P[i].transpose().lazyProduct(ra);
        if (!out.Z[i].allFinite() || !out.zeta[i].allFinite()) {
          return {false, k, rcond, "value not finite"};
        }
      }
    }
    return {};
  }
};

}  // namespace og
