// Opinions, opinion-weighted values and GiNOD (model.md section 5, paper
// section IV): combination probabilities and the Hessian of Vhat against
// finite differences, Lemma 3's closed form, Theorems 1 and 2 and Corollary 1
// on the paper form, the operational form's neutral equilibrium (section
// 9.2), the row standardisation, the Price of Indecision and attention.
#include "opinion/ginod.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "episode/problem.hpp"
#include "game/subgames.hpp"
#include "scenario/scenario.hpp"

#include "support.hpp"

namespace og {
namespace {

using test::load_shipped;

using Eigen::MatrixXd;
using Eigen::VectorXd;

VectorXd random_vector(std::mt19937& gen, int n, double lo, double hi) {
  std::uniform_real_distribution<double> U(lo, hi);
  return VectorXd::NullaryExpr(n, [&] { return U(gen); });
}

MatrixXd random_matrix(std::mt19937& gen, int r, int c, double lo, double hi) {
  std::uniform_real_distribution<double> U(lo, hi);
  return MatrixXd::NullaryExpr(r, c, [&] { return U(gen); });
}

GinodConfig paper_config(double damping) {
  GinodConfig c;
  c.form = GinodForm::Paper;
  c.damping = damping;
  c.bias = 0.0;
  return c;
}

// The 2 x 2 kernel of Lemma 3.
MatrixXd kernel() {
  MatrixXd H(2, 2);
  H << 1, -1, -1, 1;
  return H;
}

MatrixXd kron(const MatrixXd& A, const MatrixXd& B) {
  MatrixXd K(A.rows() * B.rows(), A.cols() * B.cols());
  for (int i = 0; i < A.rows(); ++i) {
    for (int j = 0; j < A.cols(); ++j)
      K.block(i * B.rows(), j * B.cols(), B.rows(), B.cols()) = A(i, j) * B;
  }
  return K;
}

// Lemma 3's a_i, b_i written out from the paper, v_i = (V_11, V_12, V_21, V_22).
struct Lemma3 {
  double a1, a2, b1, b2;
};
Lemma3 lemma3_by_hand(const Eigen::Vector4d& v1, const Eigen::Vector4d& v2,
                      const Eigen::Vector2d& zb1, const Eigen::Vector2d& zb2) {
  const double e1 = std::exp(zb1(0)), f1 = std::exp(zb1(1));
  const double e2 = std::exp(zb2(0)), f2 = std::exp(zb2(1));
  const double s11 = e1 / (e1 + f1), s12 = f1 / (e1 + f1);
  const double s21 = e2 / (e2 + f2), s22 = f2 / (e2 + f2);
  const double phib1 = s11 * s12, phib2 = s21 * s22;
  const double phia1 = (s11 - s12) * phib1, phia2 = (s21 - s22) * phib2;
  Lemma3 r;
  r.a1 = phia1 * (s21 * (v1(0) - v1(2)) + s22 * (v1(1) - v1(3)));
  r.a2 = phia2 * (s11 * (v2(0) - v2(1)) + s12 * (v2(2) - v2(3)));
  r.b1 = phib1 * phib2 * (-v1(0) - v1(3) + v1(1) + v1(2));
  r.b2 = phib1 * phib2 * (-v2(0) - v2(3) + v2(1) + v2(2));
  return r;
}

// The two agents' Hessian rows (each 2 x 4) of Vhat^i at zbar.
std::vector<MatrixXd> hessian_rows_2x2(const Eigen::Vector4d& v1, const Eigen::Vector4d& v2,
                                       const VectorXd& zbar) {
  const OptionLayout lay({2, 2});
  CombinationProbabilities probs(lay);
  probs.evaluate(zbar);
  return {vhat_hessian(probs, v1).middleRows(0, 2), vhat_hessian(probs, v2).middleRows(2, 2)};
}

// Jacobian at dz = 0 of the stacked paper-form right-hand side, by central
// finite differences.
MatrixXd paper_rhs_jacobian(const Ginod& g, const std::vector<MatrixXd>& rows, double lambda) {
  const OptionLayout& lay = g.layout();
  const int t = lay.total();
  auto f = [&](const VectorXd& dz) {
    VectorXd out(t);
    for (int i = 0; i < lay.num_players(); ++i) {
      out.segment(lay.offset(i), lay.num_options(i)) = g.rhs_paper(i, rows[i], dz, lambda);
    }
    return out;
  };
  MatrixXd J(t, t);
  const double h = 1e-6;
  for (int c = 0; c < t; ++c) {
    VectorXd e = VectorXd::Zero(t);
    e(c) = h;
    J.col(c) = (f(e) - f(-e)) / (2 * h);
  }
  return J;
}

std::vector<std::complex<double>> sorted_eigenvalues(const MatrixXd& J) {
  Eigen::EigenSolver<MatrixXd> es(J);
  std::vector<std::complex<double>> ev(es.eigenvalues().data(),
                                       es.eigenvalues().data() + es.eigenvalues().size());
  std::sort(ev.begin(), ev.end(), [](auto a, auto b) {
    return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
  });
  return ev;
}

double max_real(const MatrixXd& J) {
  double m = -std::numeric_limits<double>::infinity();
  for (const auto& e : sorted_eigenvalues(J)) m = std::max(m, e.real());
  return m;
}

// ------------------------------------------------------------ softmax, argmax

TEST(Softmax, SumsToOneAndIsShiftInvariant) {
  std::mt19937 gen(1);
  for (int trial = 0; trial < 20; ++trial) {
    const VectorXd z = random_vector(gen, 1 + trial % 5, -4.0, 4.0);
    const VectorXd s = softmax(z);
    EXPECT_NEAR(s.sum(), 1.0, 1e-15);
    EXPECT_TRUE((s.array() > 0.0).all());
    const VectorXd e = z.array().exp();
    for (int i = 0; i < z.size(); ++i) EXPECT_NEAR(s(i), e(i) / e.sum(), 1e-15);
    for (double c : {-7.5, 0.3, 250.0}) {
      const VectorXd sc = softmax((z.array() + c).matrix());
      EXPECT_LT((sc - s).cwiseAbs().maxCoeff(), 1e-14) << "shift " << c;
    }
  }
  // no overflow for large opinions
  const VectorXd big = (VectorXd(3) << 1000.0, 999.0, -1000.0).finished();
  const VectorXd sb = softmax(big);
  EXPECT_TRUE(sb.allFinite());
  EXPECT_NEAR(sb(0), 1.0 / (1.0 + std::exp(-1.0)), 1e-15);
  // the neutral opinion is uniform
  EXPECT_LT((softmax(VectorXd::Zero(4)).array() - 0.25).abs().maxCoeff(), 1e-16);
}

TEST(ArgmaxLowest, TiesGoToTheLowestIndex) {
  EXPECT_EQ(argmax_lowest((VectorXd(2) << 0.5, 0.5).finished()), 0);
  EXPECT_EQ(argmax_lowest((VectorXd(4) << 1.0, 3.0, 3.0, 2.0).finished()), 1);
  EXPECT_EQ(argmax_lowest((VectorXd(3) << -1.0, -1.0, -0.5).finished()), 2);
  EXPECT_EQ(argmax_lowest((VectorXd(3) << 0.0, 0.0, 0.0).finished()), 0);
  EXPECT_EQ(argmax_lowest((VectorXd(1) << 7.0).finished()), 0);
}

// --------------------------------------------------- combination probabilities

TEST(CombinationProbabilities, ThreeAgentsThreeOptionsAgainstFiniteDifferences) {
  const OptionLayout lay({3, 3, 3});
  ASSERT_EQ(lay.num_combos(), 27);
  ASSERT_EQ(lay.total(), 9);
  CombinationProbabilities probs(lay), pp(lay), pm(lay), q(lay);
  std::mt19937 gen(42);
  auto p_at = [&](const VectorXd& z) {
    q.evaluate(z, false);
    return VectorXd(q.p());
  };
  for (int trial = 0; trial < 3; ++trial) {
    const VectorXd z = random_vector(gen, 9, -1.5, 1.5);
    probs.evaluate(z, true);
    // p = prod_j softmax_{l_j}(z^j), player 1's option varying slowest
    const VectorXd s1 = softmax(z.segment(0, 3)), s2 = softmax(z.segment(3, 3)),
                   s3 = softmax(z.segment(6, 3));
    for (int l1 = 0; l1 < 3; ++l1) {
      for (int l2 = 0; l2 < 3; ++l2) {
        for (int l3 = 0; l3 < 3; ++l3) {
          const int c = 9 * l1 + 3 * l2 + l3;
          EXPECT_EQ(lay.combo(c), (std::vector<int>{l1, l2, l3}));
          EXPECT_NEAR(probs.p()(c), s1(l1) * s2(l2) * s3(l3), 1e-15);
        }
      }
    }
    EXPECT_NEAR(probs.p().sum(), 1.0, 1e-14);
    // gradient: central differences of p
    const double h = 1e-6;
    for (int a = 0; a < 9; ++a) {
      VectorXd zp = z, zm = z;
      zp(a) += h;
      zm(a) -= h;
      const VectorXd fd = (p_at(zp) - p_at(zm)) / (2 * h);
      for (int c = 0; c < 27; ++c) {
        EXPECT_NEAR(probs.gradient()(a, c), fd(c), 1e-9) << "dp_" << c << "/dz_" << a;
      }
    }
    // Hessian: second differences of p
    const double k = 1e-4;
    const VectorXd p0 = p_at(z);
    for (int a = 0; a < 9; ++a) {
      for (int b = a; b < 9; ++b) {
        VectorXd fd(27);
        if (a == b) {
          VectorXd zp = z, zm = z;
          zp(a) += k;
          zm(a) -= k;
          fd = (p_at(zp) - 2 * p0 + p_at(zm)) / (k * k);
        } else {
          VectorXd zpp = z, zpm = z, zmp = z, zmm = z;
          zpp(a) += k, zpp(b) += k;
          zpm(a) += k, zpm(b) -= k;
          zmp(a) -= k, zmp(b) += k;
          zmm(a) -= k, zmm(b) -= k;
          fd = (p_at(zpp) - p_at(zpm) - p_at(zmp) + p_at(zmm)) / (4 * k * k);
        }
        for (int c = 0; c < 27; ++c) {
          EXPECT_NEAR(probs.hessian(c)(a, b), fd(c), 2e-6)
              << "c=" << c << " (" << a << "," << b << ")";
          EXPECT_NEAR(probs.hessian(c)(b, a), fd(c), 2e-6)
              << "c=" << c << " (" << b << "," << a << ")";
        }
      }
    }
  }
}

TEST(CombinationProbabilities, GradientMatchesFiniteDifferencesForMixedOptionCounts) {
  const OptionLayout lay({2, 3});
  EXPECT_EQ(lay.offset(1), 2);
  EXPECT_EQ(lay.num_combos(), 6);
  CombinationProbabilities probs(lay), q(lay);
  std::mt19937 gen(5);
  const VectorXd z = random_vector(gen, 5, -1.0, 1.0);
  probs.evaluate(z);
  const double h = 1e-6;
  for (int a = 0; a < 5; ++a) {
    VectorXd zp = z, zm = z;
    zp(a) += h;
    zm(a) -= h;
    q.evaluate(zp, false);
    const VectorXd pp = q.p();
    q.evaluate(zm, false);
    const VectorXd fd = (pp - q.p()) / (2 * h);
    for (int c = 0; c < 6; ++c) EXPECT_NEAR(probs.gradient()(a, c), fd(c), 1e-9);
  }
}

// ------------------------------------------------------------------ Vhat

void check_vhat_derivatives(const std::vector<int>& m, unsigned seed) {
  const OptionLayout lay(m);
  CombinationProbabilities probs(lay), q(lay);
  std::mt19937 gen(seed);
  const int t = lay.total();
  const VectorXd z = random_vector(gen, t, -1.0, 1.0);
  const VectorXd v = random_vector(gen, lay.num_combos(), -20.0, 50.0);
  probs.evaluate(z);
  auto f = [&](const VectorXd& zz) {
    q.evaluate(zz, false);
    return vhat(q, v);
  };
  EXPECT_NEAR(vhat(probs, v), probs.p().dot(v), 1e-12);
  const VectorXd g = vhat_gradient(probs, v);
  const MatrixXd H = vhat_hessian(probs, v);
  const double h = 1e-4;
  for (int a = 0; a < t; ++a) {
    VectorXd za = z, zb = z;
    za(a) += 1e-6;
    zb(a) -= 1e-6;
    EXPECT_NEAR(g(a), (f(za) - f(zb)) / 2e-6, 1e-7) << "gradient " << a;
    for (int b = 0; b < t; ++b) {
      VectorXd zpp = z, zpm = z, zmp = z, zmm = z;
      zpp(a) += h, zpp(b) += h;
      zpm(a) += h, zpm(b) -= h;
      zmp(a) -= h, zmp(b) += h;
      zmm(a) -= h, zmm(b) -= h;
      const double fd = (f(zpp) - f(zpm) - f(zmp) + f(zmm)) / (4 * h * h);
      EXPECT_NEAR(H(a, b), fd, 1e-4) << "Hessian (" << a << "," << b << ")";
    }
  }
}

TEST(VhatHessian, MatchesFiniteDifferencesWithThreeOptions) {
  check_vhat_derivatives({3, 3}, 11);
  check_vhat_derivatives({3, 3, 3}, 12);
  check_vhat_derivatives({2, 3, 2}, 13);
}

// ------------------------------------------------------------------ Lemma 3

TEST(Lemma3, NegativeHessianRowsAreGammaKronKernel) {
  std::mt19937 gen(3);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector4d v1 = random_vector(gen, 4, -10.0, 30.0);
    const Eigen::Vector4d v2 = random_vector(gen, 4, -10.0, 30.0);
    const VectorXd zbar = random_vector(gen, 4, -2.0, 2.0);
    const auto rows = hessian_rows_2x2(v1, v2, zbar);
    MatrixXd Hbold(4, 4);
    Hbold << -rows[0], -rows[1];
    const Eigen::Vector2d zb1 = zbar.head<2>(), zb2 = zbar.tail<2>();
    // the paper's closed form, written out here
    const Lemma3 l = lemma3_by_hand(v1, v2, zb1, zb2);
    MatrixXd Gamma(2, 2);
    Gamma << l.a1, l.b1, l.b2, l.a2;
    const MatrixXd expect = kron(Gamma, kernel());
    const double scale = 1.0 + expect.cwiseAbs().maxCoeff();
    EXPECT_LT((Hbold - expect).cwiseAbs().maxCoeff(), 1e-12 * scale) << "trial " << trial;
    // and the library's lemma3_gamma agrees
    const Eigen::Matrix2d G = lemma3_gamma(v1, v2, zb1, zb2);
    EXPECT_LT((MatrixXd(G) - Gamma).cwiseAbs().maxCoeff(), 1e-12 * scale);
    // spectrum {0, 0, a1 + a2 +- sqrt((a1 - a2)^2 + 4 b1 b2)}
    const double disc = (l.a1 - l.a2) * (l.a1 - l.a2) + 4 * l.b1 * l.b2;
    if (disc > 1e-6 * scale * scale) {
      const auto ev = sorted_eigenvalues(Hbold);
      std::vector<double> re;
      for (const auto& e : ev) re.push_back(e.real());
      std::vector<double> want{0.0, 0.0, l.a1 + l.a2 - std::sqrt(disc),
                               l.a1 + l.a2 + std::sqrt(disc)};
      std::sort(want.begin(), want.end());
      for (int i = 0; i < 4; ++i) EXPECT_NEAR(re[i], want[i], 1e-9 * scale);
    }
  }
}

// ------------------------------------------------------------- Theorem 1

TEST(Theorem1, TheNeutralOpinionHasTheStatedSpectrumAndIsUnstableBelowCriticalDamping) {
  std::mt19937 gen(8);
  const VectorXd zbar = VectorXd::Zero(4);
  const OptionLayout lay({2, 2});
  int tested = 0;
  while (tested < 10) {
    const Eigen::Vector4d v1 = random_vector(gen, 4, 0.0, 40.0);
    const Eigen::Vector4d v2 = random_vector(gen, 4, 0.0, 40.0);
    // at zbar = 0: phi_b = 1/4 for both agents, phi_a = 0
    const double b1 = (-v1(0) - v1(3) + v1(1) + v1(2)) / 16.0;
    const double b2 = (-v2(0) - v2(3) + v2(1) + v2(2)) / 16.0;
    if (b1 * b2 < 0.05) continue;  // the theorem's case b1 b2 > 0 (with some margin)
    ++tested;
    const double lambda = 0.5 + tested * 0.3;
    const double crit = 2.0 * lambda * std::sqrt(b1 * b2);
    const auto rows = hessian_rows_2x2(v1, v2, zbar);
    for (double d : {0.5 * crit, 0.9 * crit, 1.1 * crit, 2.0 * crit}) {
      const Ginod g(lay, paper_config(d), 0.2);
      const MatrixXd J = paper_rhs_jacobian(g, rows, lambda);
      const auto ev = sorted_eigenvalues(J);
      std::vector<double> want{-d - crit, -d, -d, -d + crit};
      std::sort(want.begin(), want.end());
      for (int i = 0; i < 4; ++i) {
        EXPECT_NEAR(ev[i].real(), want[i], 1e-6 * (1.0 + crit)) << "d=" << d;
        EXPECT_NEAR(ev[i].imag(), 0.0, 1e-6 * (1.0 + crit));
      }
      if (d < crit) {
        EXPECT_GT(max_real(J), 0.0) << "d=" << d << " < 2 lambda sqrt(b1 b2) = " << crit;
      } else {
        EXPECT_LT(max_real(J), 0.0) << "d=" << d << " > 2 lambda sqrt(b1 b2) = " << crit;
      }
    }
    // dz = 0 is an equilibrium
    const Ginod g(lay, paper_config(0.1), 0.2);
    EXPECT_EQ(g.rhs_paper(0, rows[0], VectorXd::Zero(4), lambda).cwiseAbs().maxCoeff(), 0.0);
  }
}

TEST(Theorem1, NegativeB1B2GivesOnlyDampedOscillations) {
  // b1 b2 < 0: sqrt(b1 b2) is imaginary, Re = 0, so dz = 0 stays stable for any d > 0
  const Eigen::Vector4d v1(1.0, 9.0, 7.0, 2.0);  // -V11 - V22 + V12 + V21 = 13 > 0
  const Eigen::Vector4d v2(8.0, 2.0, 1.0, 6.0);  // = -11 < 0
  const auto rows = hessian_rows_2x2(v1, v2, VectorXd::Zero(4));
  const Ginod g(OptionLayout({2, 2}), paper_config(1e-3), 0.2);
  const MatrixXd J = paper_rhs_jacobian(g, rows, 2.0);
  const auto ev = sorted_eigenvalues(J);
  const double w = 2.0 * 2.0 * std::sqrt(13.0 * 11.0) / 16.0;
  for (const auto& e : ev) EXPECT_NEAR(e.real(), -1e-3, 1e-7);
  EXPECT_NEAR(std::abs(ev[0].imag()) + std::abs(ev[3].imag()) + std::abs(ev[1].imag()) +
                  std::abs(ev[2].imag()),
              2.0 * w, 1e-6);
}

// ------------------------------------------------------------- Theorem 2

TEST(Theorem2, FormedOpinionsMatchingTheValuesAreStable) {
  std::mt19937 gen(21);
  std::uniform_int_distribution<int> pick(0, 1);
  std::uniform_real_distribution<double> strength(1.0, 4.0);
  const OptionLayout lay({2, 2});
  const double d = 1e-3;
  const Ginod g(lay, paper_config(d), 0.2);
  int tested = 0, tried = 0;
  while (tested < 25 && tried < 100000) {
    ++tried;
    const int l1 = pick(gen), l2 = pick(gen);
    VectorXd zbar = random_vector(gen, 4, -0.5, 0.5);
    zbar(l1) += strength(gen);      // agent 1 leans to option l1
    zbar(2 + l2) += strength(gen);  // agent 2 leans to option l2
    const Eigen::Vector4d v1 = random_vector(gen, 4, 0.0, 40.0);
    const Eigen::Vector4d v2 = random_vector(gen, 4, 0.0, 40.0);
    auto V = [](const Eigen::Vector4d& v, int a, int b) { return v(2 * a + b); };
    // the theorem's conditions
    const Eigen::Vector2d zb1 = zbar.head<2>(), zb2 = zbar.tail<2>();
    const VectorXd s1 = softmax(zb1), s2 = softmax(zb2);
    if (!(s1(l1) > s1(1 - l1) && s2(l2) > s2(1 - l2))) continue;
    if (!(V(v1, l1, l2) < V(v1, 1 - l1, l2) && V(v2, l1, l2) < V(v2, l1, 1 - l2))) continue;
    const Lemma3 L = lemma3_by_hand(v1, v2, zb1, zb2);
    if (!(L.a1 * L.a2 > L.b1 * L.b2)) continue;
    ++tested;
    EXPECT_LT(L.a1, 0.0);  // what the proof derives from the conditions
    EXPECT_LT(L.a2, 0.0);
    const double lambda = 0.5 + 0.1 * tested;
    const MatrixXd J = paper_rhs_jacobian(g, hessian_rows_2x2(v1, v2, zbar), lambda);
    EXPECT_LT(max_real(J), 0.0) << "trial " << tested << " l=(" << l1 << "," << l2 << ")";
    // the spectrum {-d, -d, -d + lambda (a1 + a2 +- sqrt((a1 - a2)^2 + 4 b1 b2))}
    const double disc = (L.a1 - L.a2) * (L.a1 - L.a2) + 4 * L.b1 * L.b2;
    if (disc > 1e-8) {
      std::vector<double> want{-d, -d, -d + lambda * (L.a1 + L.a2 - std::sqrt(disc)),
                               -d + lambda * (L.a1 + L.a2 + std::sqrt(disc))};
      std::sort(want.begin(), want.end());
      const auto ev = sorted_eigenvalues(J);
      for (int i = 0; i < 4; ++i) EXPECT_NEAR(ev[i].real(), want[i], 1e-6);
    }
  }
  EXPECT_EQ(tested, 25);
}

// ------------------------------------------------------------- Corollary 1

TEST(Corollary1, EqualValuesAcrossOwnOptionsGiveZeroHessianRows) {
  std::mt19937 gen(31);
  const OptionLayout lay({2, 2});
  for (int trial = 0; trial < 10; ++trial) {
    // V^1_{1p} = V^1_{2p}, V^2_{l1} = V^2_{l2}
    const double p1 = 5.0 + trial, p2 = 2.0 * trial - 3.0, q1 = 7.0 - trial, q2 = 1.0 + 0.5 * trial;
    const Eigen::Vector4d v1(p1, p2, p1, p2);
    const Eigen::Vector4d v2(q1, q1, q2, q2);
    const VectorXd zbar = random_vector(gen, 4, -2.0, 2.0);
    const auto rows = hessian_rows_2x2(v1, v2, zbar);
    EXPECT_LT(rows[0].cwiseAbs().maxCoeff(), 1e-13);
    EXPECT_LT(rows[1].cwiseAbs().maxCoeff(), 1e-13);
    const Lemma3 L = lemma3_by_hand(v1, v2, zbar.head<2>(), zbar.tail<2>());
    EXPECT_NEAR(L.a1, 0.0, 1e-14);
    EXPECT_NEAR(L.a2, 0.0, 1e-14);
    EXPECT_NEAR(L.b1, 0.0, 1e-14);
    EXPECT_NEAR(L.b2, 0.0, 1e-14);
    // the paper form reduces to -d dz
    const double d = 0.1;
    const Ginod g(lay, paper_config(d), 0.2);
    const VectorXd dz = random_vector(gen, 4, -1.0, 1.0);
    const VectorXd r0 = g.rhs_paper(0, rows[0], dz, 3.0), r1 = g.rhs_paper(1, rows[1], dz, 3.0);
    EXPECT_LT((r0 - (-d * dz.head<2>())).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((r1 - (-d * dz.tail<2>())).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(Corollary1, HoldsForThreeAgentsWithThreeOptions) {
  // V^i independent of agent i's own option => the rows of z^i vanish
  const OptionLayout lay({3, 3, 3});
  CombinationProbabilities probs(lay);
  std::mt19937 gen(32);
  probs.evaluate(random_vector(gen, 9, -1.5, 1.5));
  const VectorXd base = random_vector(gen, 27, 0.0, 30.0);
  for (int i = 0; i < 3; ++i) {
    VectorXd v(27);
    for (int c = 0; c < 27; ++c) v(c) = base(lay.with_option(c, i, 0));
    const MatrixXd H = vhat_hessian(probs, v);
    EXPECT_LT(H.middleRows(lay.offset(i), 3).cwiseAbs().maxCoeff(), 1e-12) << "agent " << i;
    EXPECT_GT(H.cwiseAbs().maxCoeff(), 1e-3);  // other agents' rows do not vanish
  }
}

TEST(Corollary1, E1SubgamesAreEqualBeforePxLb) {
  // E1 from its initial state: the lane costs stay off over the whole horizon,
  // so every subgame is the same game and the opinions feel only the damping.
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  SubgameSet games(game_spec(s));
  JointState x(8);
  x << s.vehicles[0].x0, s.vehicles[1].x0;
  ASSERT_TRUE(games.solve_all(x)) << games.failures();
  const MatrixXd V =
      subgame_values(games.by_group()[0], x, s.ginod.lookahead, s.options.value_half);
  for (int c = 1; c < games.num_combos(); ++c) {
    EXPECT_EQ(V(0, c), V(0, 0));
    EXPECT_EQ(V(1, c), V(1, 0));
  }
  const Ginod g(games.layout(), s.ginod, s.dt);
  CombinationProbabilities pz(games.layout());
  VectorXd z(4);
  z << 0.01, -0.01, -0.01, 0.01;
  pz.evaluate(z);
  for (int i = 0; i < 2; ++i) {
    const OpinionUpdate u = g.step(i, pz, V, z, 2.0);
    const VectorXd zi = z.segment(2 * i, 2);
    EXPECT_LT((u.z_next - (zi - s.dt * s.ginod.damping * zi)).cwiseAbs().maxCoeff(), 1e-10);
    EXPECT_NEAR(u.poi, 1.0, 1e-12);
  }
}

// ------------------------------------------------------ operational form

TEST(OperationalForm, UniformOpinionsAreAnExactEquilibriumOfTheHessianTerm) {
  std::mt19937 gen(41);
  for (const std::vector<int>& m :
       {std::vector<int>{2, 2}, std::vector<int>{3, 3, 3}, std::vector<int>{2, 3, 4}}) {
    const OptionLayout lay(m);
    CombinationProbabilities probs(lay);
    GinodConfig cfg;  // operational
    const Ginod g(lay, cfg, 0.2);
    for (int trial = 0; trial < 5; ++trial) {
      probs.evaluate(random_vector(gen, lay.total(), -2.0, 2.0));  // zbar anywhere
      VectorXd z(lay.total()), znu(lay.total());
      std::uniform_real_distribution<double> U(-3.0, 3.0);
      for (int j = 0; j < lay.num_players(); ++j) {
        z.segment(lay.offset(j), lay.num_options(j)).setConstant(U(gen));
      }
      znu = z;
      znu(0) += 0.5;  // one agent not uniform
      bool some_nonzero = false;
      for (int i = 0; i < lay.num_players(); ++i) {
        const VectorXd v = random_vector(gen, lay.num_combos(), 0.0, 100.0);
        const MatrixXd rows = vhat_hessian(probs, v).middleRows(lay.offset(i), lay.num_options(i));
        const MatrixXd S = standardise_rows(rows, cfg.std_epsilon);
        EXPECT_LT((S * z).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + z.cwiseAbs().maxCoeff()));
        // with b = 0 the whole right-hand side is the damping
        const VectorXd zi = z.segment(lay.offset(i), lay.num_options(i));
        const VectorXd r = g.rhs(i, rows, z, 4.0);
        EXPECT_LT((r + cfg.damping * zi).cwiseAbs().maxCoeff(), 1e-11);
        if ((S * znu).cwiseAbs().maxCoeff() > 1e-3) some_nonzero = true;
      }
      EXPECT_TRUE(some_nonzero) << "a non-uniform opinion should move";
    }
  }
}

TEST(OperationalForm, RhsIsTheStandardisedTanhFormula) {
  std::mt19937 gen(43);
  const OptionLayout lay({2, 3});
  GinodConfig cfg;
  cfg.bias = 0.05;
  cfg.damping = 0.3;
  const Ginod g(lay, cfg, 0.2);
  for (int i = 0; i < 2; ++i) {
    const int mi = lay.num_options(i);
    const MatrixXd rows = random_matrix(gen, mi, 5, -3.0, 3.0);
    const VectorXd z = random_vector(gen, 5, -1.0, 1.0);
    const double lambda = 1.7;
    VectorXd want = -cfg.damping * z.segment(lay.offset(i), mi);
    for (int r = 0; r < mi; ++r) {
      const double mean = rows.row(r).sum() / 5.0;
      double var = 0.0;
      for (int c = 0; c < 5; ++c) var += (rows(r, c) - mean) * (rows(r, c) - mean);
      var /= 5.0;
      double arg = cfg.bias;
      for (int c = 0; c < 5; ++c) arg += (rows(r, c) - mean) / std::sqrt(var + 1e-5) * z(c);
      want(r) += lambda * std::tanh(arg);
    }
    EXPECT_LT((g.rhs(i, rows, z, lambda) - want).cwiseAbs().maxCoeff(), 1e-14);
  }
}

TEST(PaperForm, RhsIsEquation10) {
  // two agents, two options: S1 over (alpha, gamma) on option l, S2 over
  // (beta, eta) on the other option, gains = minus the Hessian entries
  std::mt19937 gen(44);
  const OptionLayout lay({2, 2});
  const double d = 0.2, b = 0.0;
  const Ginod g(lay, paper_config(d), 0.2);
  const VectorXd dz = random_vector(gen, 4, -1.0, 1.0);
  for (int i = 0; i < 2; ++i) {
    const MatrixXd rows = random_matrix(gen, 2, 4, -2.0, 2.0);
    const int own = 2 * i, other = 2 * (1 - i);
    const double lambda = 1.3;
    VectorXd want(2);
    for (int l = 0; l < 2; ++l) {
      const int p = 1 - l;
      const double alpha = -rows(l, own + l), gamma = -rows(l, other + l);
      const double beta = -rows(l, own + p), eta = -rows(l, other + p);
      want(l) =
          -d * dz(own + l) + lambda * (std::tanh(alpha * dz(own + l) + gamma * dz(other + l)) +
                                       std::tanh(beta * dz(own + p) + eta * dz(other + p)) + b);
    }
    EXPECT_LT((g.rhs_paper(i, rows, dz, lambda) - want).cwiseAbs().maxCoeff(), 1e-14);
  }
}

TEST(GinodRhs, DerivativeAlongRowDirectionsMatchesFiniteDifferences) {
  std::mt19937 gen(45);
  const OptionLayout lay({3, 2, 3});
  for (GinodForm form : {GinodForm::Operational, GinodForm::Paper}) {
    GinodConfig cfg;
    cfg.form = form;
    cfg.bias = 0.1;
    const Ginod g(lay, cfg, 0.2);
    for (int i = 0; i < 3; ++i) {
      const int mi = lay.num_options(i);
      const MatrixXd rows = random_matrix(gen, mi, 8, -2.0, 2.0);
      const VectorXd z = random_vector(gen, 8, -1.0, 1.0);
      std::vector<MatrixXd> dirs{random_matrix(gen, mi, 8, -1.0, 1.0),
                                 random_matrix(gen, mi, 8, -1.0, 1.0)};
      MatrixXd drhs;
      const VectorXd r = g.rhs(i, rows, z, 2.5, &dirs, &drhs);
      EXPECT_LT((r - g.rhs(i, rows, z, 2.5)).cwiseAbs().maxCoeff(), 1e-15);
      ASSERT_EQ(drhs.rows(), mi);
      ASSERT_EQ(drhs.cols(), 2);
      const double h = 1e-6;
      for (int k = 0; k < 2; ++k) {
        const VectorXd fd =
            (g.rhs(i, rows + h * dirs[k], z, 2.5) - g.rhs(i, rows - h * dirs[k], z, 2.5)) / (2 * h);
        EXPECT_LT((drhs.col(k) - fd).cwiseAbs().maxCoeff(), 1e-7)
            << (form == GinodForm::Paper ? "paper" : "operational") << " agent " << i;
      }
    }
  }
}

// ----------------------------------------------------------- standardise_rows

TEST(StandardiseRows, ValuesAndDerivativeMatchFiniteDifferences) {
  std::mt19937 gen(51);
  const double eps = 1e-5;
  const MatrixXd R = random_matrix(gen, 3, 7, -2.0, 5.0);
  const MatrixXd S = standardise_rows(R, eps);
  for (int r = 0; r < 3; ++r) {
    EXPECT_NEAR(S.row(r).mean(), 0.0, 1e-14);
    const double mean = R.row(r).mean();
    const double var = (R.row(r).array() - mean).square().mean();
    EXPECT_NEAR(S.row(r).array().square().mean(), var / (var + eps), 1e-12);
    for (int c = 0; c < 7; ++c)
      EXPECT_NEAR(S(r, c), (R(r, c) - mean) / std::sqrt(var + eps), 1e-14);
  }
  std::vector<MatrixXd> dR{random_matrix(gen, 3, 7, -1.0, 1.0), random_matrix(gen, 3, 7, -1.0, 1.0),
                           random_matrix(gen, 3, 7, -1.0, 1.0)};
  std::vector<MatrixXd> dS;
  const MatrixXd S2 = standardise_rows(R, eps, &dR, &dS);
  EXPECT_EQ(S2, S);
  ASSERT_EQ(dS.size(), 3u);
  const double h = 1e-6;
  for (int k = 0; k < 3; ++k) {
    const MatrixXd fd =
        (standardise_rows(R + h * dR[k], eps) - standardise_rows(R - h * dR[k], eps)) / (2 * h);
    EXPECT_LT((dS[k] - fd).cwiseAbs().maxCoeff(), 1e-7) << "direction " << k;
  }
  // a small row: the epsilon dominates and the derivative is still right
  const MatrixXd small = 1e-4 * random_matrix(gen, 1, 4, -1.0, 1.0);
  std::vector<MatrixXd> ds{random_matrix(gen, 1, 4, -1e-4, 1e-4)}, dss;
  standardise_rows(small, eps, &ds, &dss);
  const MatrixXd fd =
      (standardise_rows(small + 1e-9 * ds[0], eps) - standardise_rows(small - 1e-9 * ds[0], eps)) /
      2e-9;
  EXPECT_LT((dss[0] - fd).cwiseAbs().maxCoeff(), 1e-6 * (1.0 + fd.cwiseAbs().maxCoeff()));
}

// ----------------------------------------------------------------- PoI

// The Price of Indecision by brute force over the opponents' combinations,
// for a layout of 2 players x 2 options (values indexed as (l1, l2) -> 2 l1 + l2).
double poi_by_hand_2x2(int i, const Eigen::Vector4d& v, const VectorXd& z, bool operational,
                       double cap) {
  const VectorXd s = softmax(z.segment(2 * i, 2));
  double worst = -std::numeric_limits<double>::infinity();
  for (int other = 0; other < 2; ++other) {
    Eigen::Vector2d w;
    for (int own = 0; own < 2; ++own) w(own) = i == 0 ? v(2 * own + other) : v(2 * other + own);
    if (operational) {
      const double mean = w.mean();
      const double var = ((w.array() - mean).square()).mean();
      const Eigen::Vector2d st = (w.array() - mean) / std::sqrt(var + 1e-5);
      w = softmax(st);
    }
    worst = std::max(worst, s.dot(w) / w.minCoeff());
  }
  return std::min(worst, cap);
}

TEST(PriceOfIndecision, MatchesTheDefinitionForTwoByTwo) {
  std::mt19937 gen(61);
  const OptionLayout lay({2, 2});
  for (PoiForm form : {PoiForm::Operational, PoiForm::Paper}) {
    GinodConfig cfg;
    cfg.poi_form = form;
    const Ginod g(lay, cfg, 0.2);
    for (int trial = 0; trial < 20; ++trial) {
      const Eigen::Vector4d v = random_vector(gen, 4, 5.0, 30.0);
      const VectorXd z = random_vector(gen, 4, -2.0, 2.0);
      for (int i = 0; i < 2; ++i) {
        const double want = poi_by_hand_2x2(i, v, z, form == PoiForm::Operational, cfg.poi_cap);
        const double got = g.price_of_indecision(i, v, z);
        EXPECT_NEAR(got, want, 1e-12) << "agent " << i;
        EXPECT_GE(got, 1.0 - 1e-12);
      }
    }
  }
}

TEST(PriceOfIndecision, WithThreeAgentsIsTheMaxOverTheOpponentsCombinations) {
  std::mt19937 gen(62);
  const OptionLayout lay({3, 3, 3});
  GinodConfig cfg;
  cfg.poi_form = PoiForm::Paper;
  cfg.poi_cap = 1e9;
  const Ginod g(lay, cfg, 0.2);
  const VectorXd v = random_vector(gen, 27, 1.0, 10.0);
  const VectorXd z = random_vector(gen, 9, -1.0, 1.0);
  for (int i = 0; i < 3; ++i) {
    const VectorXd s = softmax(z.segment(3 * i, 3));
    double worst = 0.0;
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) {  // the two opponents' options
        Eigen::Vector3d w;
        for (int own = 0; own < 3; ++own) {
          int l[3];
          l[i] = own;
          l[(i + 1) % 3] = a;
          l[(i + 2) % 3] = b;
          w(own) = v(9 * l[0] + 3 * l[1] + l[2]);
        }
        worst = std::max(worst, s.dot(w) / w.minCoeff());
      }
    }
    EXPECT_NEAR(g.price_of_indecision(i, v, z), worst, 1e-12) << "agent " << i;
  }
}

TEST(PriceOfIndecision, EqualValuesGiveOne) {
  std::mt19937 gen(63);
  const OptionLayout lay({2, 2});
  for (PoiForm form : {PoiForm::Operational, PoiForm::Paper}) {
    GinodConfig cfg;
    cfg.poi_form = form;
    const Ginod g(lay, cfg, 0.2);
    const VectorXd z = random_vector(gen, 4, -2.0, 2.0);
    // agent 1: V_{1p} = V_{2p}; agent 2: V_{l1} = V_{l2}
    EXPECT_NEAR(g.price_of_indecision(0, Eigen::Vector4d(3.0, 8.0, 3.0, 8.0), z), 1.0, 1e-12);
    EXPECT_NEAR(g.price_of_indecision(1, Eigen::Vector4d(3.0, 3.0, 8.0, 8.0), z), 1.0, 1e-12);
  }
}

TEST(PriceOfIndecision, IsCappedCountsNaNAsOneAndIsOneForAStrongOpinion) {
  const OptionLayout lay({2, 2});
  VectorXd z = VectorXd::Zero(4);
  {
    GinodConfig cfg;
    cfg.poi_form = PoiForm::Paper;
    const Ginod g(lay, cfg, 0.2);
    // uniform opinion, values 1 and 1000: ratio 500.5, capped at 10 (and said so)
    bool capped = false;
    EXPECT_DOUBLE_EQ(
        g.price_of_indecision(0, Eigen::Vector4d(1.0, 1.0, 1000.0, 1000.0), z, &capped), 10.0);
    EXPECT_TRUE(capped);
    EXPECT_DOUBLE_EQ(g.price_of_indecision(0, Eigen::Vector4d(1.0, 1.0, 2.0, 2.0), z, &capped),
                     1.5);
    EXPECT_FALSE(capped);
    // NaN values count as 1
    const double nan = std::nan("");
    EXPECT_DOUBLE_EQ(g.price_of_indecision(0, Eigen::Vector4d(nan, nan, nan, nan), z), 1.0);
  }
  {
    GinodConfig cfg;  // operational: ratio 0.5 / softmax(-1, 1)_0 = 4.2 for values (1, 1000)
    cfg.poi_cap = 1.5;
    const Ginod g(lay, cfg, 0.2);
    EXPECT_DOUBLE_EQ(g.price_of_indecision(0, Eigen::Vector4d(1.0, 1.0, 1000.0, 1000.0), z), 1.5);
    cfg.poi_cap = 10.0;
    const Ginod g10(lay, cfg, 0.2);
    const double st =
        499.5 / std::sqrt(499.5 * 499.5 + 1e-5);  // standardised (1, 1000) = (-st, st)
    const double s0 = 1.0 / (1.0 + std::exp(2.0 * st));
    EXPECT_NEAR(g10.price_of_indecision(0, Eigen::Vector4d(1.0, 1.0, 1000.0, 1000.0), z), 0.5 / s0,
                1e-9);
  }
  {
    GinodConfig cfg;
    const Ginod g(lay, cfg, 0.2);
    // the opinion leans to option 1, the values favour option 2
    const Eigen::Vector4d v(10.0, 10.0, 1.0, 1.0);
    z << 7.0, -7.0, 0.0, 0.0;  // ||z^1|| = 9.9 < 10
    EXPECT_GT(g.price_of_indecision(0, v, z), 2.0);
    z << 7.1, -7.1, 0.0, 0.0;  // ||z^1|| = 10.04 > 10
    EXPECT_DOUBLE_EQ(g.price_of_indecision(0, v, z), 1.0);
    // the cutoff looks at the agent's own opinion only
    EXPECT_GT(g.price_of_indecision(1, Eigen::Vector4d(10.0, 1.0, 10.0, 1.0), z), 1.0);
  }
}

// ------------------------------------------------------ attention and step

TEST(Attention, TheRhsAndItsEulerStepFollowTheFormula) {
  const OptionLayout lay({2, 2});
  GinodConfig cfg;
  cfg.value_bias = 0.0;  // the authors' single Euler step without a bias
  cfg.substeps = 1;
  const Ginod g(lay, cfg, 0.2);
  EXPECT_DOUBLE_EQ(g.attention_rhs(2.0, 3.5), -0.5 * 2.0 + 0.8 * 2.5);
  EXPECT_DOUBLE_EQ(g.attention_rhs(0.0, 1.0), 0.0);
  std::mt19937 gen(71);
  CombinationProbabilities pbar(lay);
  const VectorXd zbar = random_vector(gen, 4, -0.5, 0.5);
  pbar.evaluate(zbar);
  MatrixXd values(2, 4);
  values.row(0) = random_vector(gen, 4, 5.0, 30.0).transpose();
  values.row(1) = random_vector(gen, 4, 5.0, 30.0).transpose();
  const VectorXd z = random_vector(gen, 4, -0.5, 0.5);
  const double lambda = 1.2;
  for (int i = 0; i < 2; ++i) {
    const OpinionUpdate u = g.step(i, pbar, values, z, lambda);
    const Eigen::Vector4d vi = values.row(i).transpose();
    // PoI from (z, x): the current opinion, not the nominal one
    const double poi = poi_by_hand_2x2(i, vi, z, true, cfg.poi_cap);
    EXPECT_NEAR(u.poi, poi, 1e-12);
    EXPECT_NEAR(u.lambda_next, lambda + 0.2 * (-0.5 * lambda + 0.8 * (poi - 1.0)), 1e-12);
    // z-step: Hessian at zbar, the old attention, the full current opinion
    const MatrixXd rows = vhat_hessian(pbar, vi).middleRows(2 * i, 2);
    const VectorXd zi = z.segment(2 * i, 2);
    const VectorXd th = (standardise_rows(rows, 1e-5) * z).array().tanh();
    EXPECT_LT((u.z_next - (zi + 0.2 * (-0.1 * zi + lambda * th))).cwiseAbs().maxCoeff(), 1e-14);
  }
}

// ------------------------------------------------------------ subgame values

TEST(SubgameValue, IsTheQuadraticValueModelWithAMatchingGradient) {
  std::mt19937 gen(81);
  SubgameSolution g;
  g.ok = true;
  for (int k = 0; k <= 15; ++k) g.xs.push_back(random_vector(gen, 8, -5.0, 5.0));
  for (int i = 0; i < 2; ++i) {
    const MatrixXd M = random_matrix(gen, 8, 8, -1.0, 1.0);
    g.Z0.push_back(M + M.transpose());  // indefinite on purpose
    g.zeta0.push_back(random_vector(gen, 8, -2.0, 2.0));
  }
  g.cost = Eigen::Vector2d(120.0, 75.0);
  const JointState x = random_vector(gen, 8, -5.0, 5.0);
  for (bool half : {true, false}) {
    for (int i = 0; i < 2; ++i) {
      const VectorXd e = x - g.xs[5];
      const double q = half ? 0.5 : 1.0;
      VectorXd grad;
      const double v = subgame_value(g, i, x, 5, half, &grad);
      EXPECT_NEAR(v, q * e.dot(g.Z0[i] * e) + g.zeta0[i].dot(e) + g.cost(i), 1e-12);
      for (int c = 0; c < 8; ++c) {
        JointState xp = x, xm = x;
        xp(c) += 1e-6;
        xm(c) -= 1e-6;
        const double fd =
            (subgame_value(g, i, xp, 5, half) - subgame_value(g, i, xm, 5, half)) / 2e-6;
        EXPECT_NEAR(grad(c), fd, 1e-7);
      }
    }
  }
}

// ------------------------------------------------------------ robust model

// z_{k+1} = z_step(z_k) with the drive held: the increments of z^0_1 - z^0_2
// over `steps` steps, and how often they change sign in the last half.
int late_sign_flips(const Ginod& g, const OpinionDrive& d, VectorXd z, double lambda, int steps) {
  int flips = 0;
  double last = 0.0;
  for (int k = 0; k < steps; ++k) {
    const VectorXd z0 = z.head(2);
    z.head(2) = g.z_step(0, d, z, lambda);
    const double inc = (z(0) - z(1)) - (z0(0) - z0(1));
    if (k >= steps / 2 && last * inc < 0.0) ++flips;
    last = inc;
  }
  return flips;
}

TEST(RobustOpinions, SubstepsAreStableAtTheMeasuredAttention) {
  // Hessian rows whose own block has the contracting direction (1, -1) with
  // gain 2: attention 7 puts lambda * gain * dt = 2.8 past Euler's limit of 2,
  // the period-2 chatter of model.md 9.6; ten substeps stay well inside it
  const OptionLayout lay({2, 2});
  OpinionDrive d;
  d.rows = MatrixXd(2, 4);
  d.rows << -1.0, 1.0, 0.3, -0.3, 1.0, -1.0, -0.3, 0.3;
  VectorXd z(4);
  z << 0.4, -0.4, 0.1, -0.1;
  GinodConfig euler;
  euler.substeps = 1;
  GinodConfig sub;
  sub.substeps = 10;
  const Ginod ge(lay, euler, 0.2), gs(lay, sub, 0.2);
  EXPECT_GT(late_sign_flips(ge, d, z, 7.0, 40), 15);
  EXPECT_EQ(late_sign_flips(gs, d, z, 7.0, 40), 0);
  // substeps = 1 is exactly the single Euler step
  EXPECT_EQ(ge.z_step(0, d, z, 7.0), VectorXd(z.head(2) + 0.2 * ge.rhs(0, d.rows, z, 7.0)));
}

TEST(RobustOpinions, SubstepDerivativesMatchFiniteDifferences) {
  const OptionLayout lay({2, 2});
  std::mt19937 gen(99);
  for (GinodForm form : {GinodForm::Operational, GinodForm::Paper}) {
    GinodConfig cfg;
    cfg.form = form;
    cfg.substeps = 7;
    const Ginod g(lay, cfg, 0.2);
    OpinionDrive d;
    d.rows = random_matrix(gen, 2, 4, -3.0, 3.0);
    d.bias = random_vector(gen, 2, -0.5, 0.5);
    const MatrixXd dr = random_matrix(gen, 2, 4, -1.0, 1.0);
    const VectorXd db = random_vector(gen, 2, -1.0, 1.0);
    d.d_rows = {dr};
    d.d_bias = {db};
    const VectorXd z = random_vector(gen, 4, -0.5, 0.5);
    MatrixXd dz;
    g.z_step(0, d, z, 3.0, &dz);
    const double h = 1e-6;
    OpinionDrive p = d, m = d;
    p.rows += h * dr;
    p.bias += h * db;
    m.rows -= h * dr;
    m.bias -= h * db;
    const VectorXd fd = (g.z_step(0, p, z, 3.0) - g.z_step(0, m, z, 3.0)) / (2 * h);
    EXPECT_LT((dz.col(0) - fd).cwiseAbs().maxCoeff(), 1e-6) << static_cast<int>(form);
  }
}

TEST(RobustOpinions, ANeutralStartResolvesTowardsTheCheaperOption) {
  // agent 1's option 1 is cheaper whatever agent 2 does; from exactly neutral
  // opinions H z = 0, so without the bias nobody moves; with it agent 1 leans
  // to its cheaper option
  const OptionLayout lay({2, 2});
  CombinationProbabilities pbar(lay);
  const VectorXd z = VectorXd::Zero(4);
  pbar.evaluate(z);
  MatrixXd values(2, 4);
  values << 10.0, 10.0, 20.0, 20.0,  // agent 1: V(l1 = 1, .) < V(l1 = 2, .)
      15.0, 15.0, 15.0, 15.0;        // agent 2: indifferent
  GinodConfig off;
  off.value_bias = 0.0;
  GinodConfig on;
  on.value_bias = 1.0;
  const OpinionUpdate u_off = Ginod(lay, off, 0.2).step(0, pbar, values, z, 1.0);
  const OpinionUpdate u_on = Ginod(lay, on, 0.2).step(0, pbar, values, z, 1.0);
  EXPECT_EQ(u_off.z_next(0), u_off.z_next(1));
  EXPECT_GT(u_on.z_next(0), u_on.z_next(1));
  // equal values give no bias (Corollary 1 still holds)
  EXPECT_EQ(Ginod(lay, on, 0.2).value_bias(1, values.row(1).transpose(), z),
            VectorXd(VectorXd::Zero(2)));
}

}  // namespace
}  // namespace og
