#include "opinion/ginod.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace og {

double quadratic_value(const Eigen::MatrixXd& Z, const Eigen::VectorXd& zeta, double q,
                       const Eigen::VectorXd& e, Eigen::VectorXd& Ze) {
  Ze.noalias() = Z * e;
  return q * e.dot(Ze) + zeta.dot(e);
}

double subgame_value(const SubgameSolution& g, int player, const JointState& x, int lookahead,
                     bool value_half, Eigen::VectorXd* grad) {
  const Eigen::VectorXd e = x - g.xs[lookahead];
  Eigen::VectorXd Ze;
  const double q = value_half ? 0.5 : 1.0;
  const double w = quadratic_value(g.Z0[player], g.zeta0[player], q, e, Ze);
  if (grad) *grad = value_gradient(q, Ze, g.zeta0[player]);
  return w + g.cost(player);
}

Eigen::MatrixXd subgame_values(const GroupGames& games, const JointState& x, int lookahead,
                               bool value_half) {
  const int np = games.layout.num_players();
  Eigen::MatrixXd V(np, games.num_combos());
  for (int c = 0; c < games.num_combos(); ++c) {
    for (int i = 0; i < np; ++i) {
      V(i, c) = subgame_value(games.solution(c), i, x, lookahead, value_half);
    }
  }
  return V;
}

// ------------------------------------------------------------ probabilities

CombinationProbabilities::CombinationProbabilities(const OptionLayout& layout)
    : layout_(layout), p_(layout.num_combos()), grad_(layout.total(), layout.num_combos()),
      hess_(layout.num_combos(), Eigen::MatrixXd(layout.total(), layout.total())) {}

void CombinationProbabilities::evaluate(const Eigen::VectorXd& z, bool with_hessians) {
  const int n = layout_.num_players();
  // per agent: softmax sigma^j and its Jacobian J^j = diag(sigma) - sigma sigma'
  std::vector<Eigen::VectorXd> s(n);
  std::vector<Eigen::MatrixXd> J(n);
  for (int j = 0; j < n; ++j) {
    s[j] = softmax(z.segment(layout_.offset(j), layout_.num_options(j)));
    J[j] = Eigen::MatrixXd(s[j].asDiagonal()) - s[j] * s[j].transpose();
  }
  // product of sigma^j_{l_j} over j not in {a, b}
  auto prod_except = [&](const std::vector<int>& l, int a, int b) {
    double p = 1.0;
    for (int j = 0; j < n; ++j) {
      if (j != a && j != b) p *= s[j](l[j]);
    }
    return p;
  };
  for (int c = 0; c < layout_.num_combos(); ++c) {
    const std::vector<int>& l = layout_.combo(c);
    p_(c) = prod_except(l, -1, -1);
    for (int a = 0; a < n; ++a) {
      grad_.col(c).segment(layout_.offset(a), layout_.num_options(a)) =
          J[a].row(l[a]).transpose() * prod_except(l, a, -1);
    }
    if (!with_hessians) continue;
    Eigen::MatrixXd& H = hess_[c];
    for (int a = 0; a < n; ++a) {
      const int ma = layout_.num_options(a), oa = layout_.offset(a);
      // d^2 sigma_l / dz_p dz_q = J[l,q] (delta_lp - sigma_p) - sigma_l J[p,q]
      const int la = l[a];
      Eigen::MatrixXd T(ma, ma);
      for (int p = 0; p < ma; ++p) {
        for (int q = 0; q < ma; ++q) {
          T(p, q) = J[a](la, q) * ((la == p ? 1.0 : 0.0) - s[a](p)) - s[a](la) * J[a](p, q);
        }
      }
      H.block(oa, oa, ma, ma) = T * prod_except(l, a, -1);
      for (int b = 0; b < n; ++b) {
        if (b == a) continue;
        H.block(oa, layout_.offset(b), ma, layout_.num_options(b)) =
            J[a].row(la).transpose() * J[b].row(l[b]) * prod_except(l, a, b);
      }
    }
  }
}

Eigen::MatrixXd hessian_rows(const CombinationProbabilities& probs,
                             const Eigen::Ref<const Eigen::VectorXd>& v, int i,
                             const Eigen::MatrixXd* dv, std::vector<Eigen::MatrixXd>* d_rows) {
  const OptionLayout& lay = probs.layout();
  const int mi = lay.num_options(i), oi = lay.offset(i), t = lay.total();
  const bool deriv = dv && d_rows;
  Eigen::MatrixXd rows = Eigen::MatrixXd::Zero(mi, t);
  if (deriv) d_rows->assign(dv->cols(), Eigen::MatrixXd::Zero(mi, t));
  for (int c = 0; c < lay.num_combos(); ++c) {
    const auto Hc = probs.hessian(c).middleRows(oi, mi);
    rows += v(c) * Hc;
    for (int k = 0; deriv && k < dv->cols(); ++k) (*d_rows)[k] += (*dv)(c, k) * Hc;
  }
  return rows;
}

double vhat(const CombinationProbabilities& probs, const Eigen::Ref<const Eigen::VectorXd>& v) {
  return probs.p().dot(v);
}

Eigen::VectorXd vhat_gradient(const CombinationProbabilities& probs,
                              const Eigen::Ref<const Eigen::VectorXd>& v) {
  return probs.gradient() * v;
}

Eigen::MatrixXd vhat_hessian(const CombinationProbabilities& probs,
                             const Eigen::Ref<const Eigen::VectorXd>& v) {
  const int t = probs.layout().total();
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(t, t);
  for (int c = 0; c < probs.layout().num_combos(); ++c) H += v(c) * probs.hessian(c);
  return H;
}

Eigen::Matrix2d lemma3_gamma(const Eigen::Vector4d& v1, const Eigen::Vector4d& v2,
                             const Eigen::Vector2d& zb1, const Eigen::Vector2d& zb2) {
  const Eigen::Vector2d s1 = softmax(zb1), s2 = softmax(zb2);
  const double phib1 = s1(0) * s1(1), phib2 = s2(0) * s2(1);
  const double phia1 = (s1(0) - s1(1)) * phib1, phia2 = (s2(0) - s2(1)) * phib2;
  // v = (V_11, V_12, V_21, V_22)
  const double a1 = phia1 * (s2(0) * (v1(0) - v1(2)) + s2(1) * (v1(1) - v1(3)));
  const double a2 = phia2 * (s1(0) * (v2(0) - v2(1)) + s1(1) * (v2(2) - v2(3)));
  const double b1 = phib1 * phib2 * (-v1(0) - v1(3) + v1(1) + v1(2));
  const double b2 = phib1 * phib2 * (-v2(0) - v2(3) + v2(1) + v2(2));
  Eigen::Matrix2d G;
  G << a1, b1, b2, a2;
  return G;
}

Eigen::MatrixXd standardise_rows(const Eigen::MatrixXd& R, double eps,
                                 const std::vector<Eigen::MatrixXd>* dR,
                                 std::vector<Eigen::MatrixXd>* dS) {
  const double n = static_cast<double>(R.cols());
  Eigen::MatrixXd S(R.rows(), R.cols());
  if (dR && dS) dS->assign(dR->size(), Eigen::MatrixXd(R.rows(), R.cols()));
  for (int r = 0; r < R.rows(); ++r) {
    const Eigen::RowVectorXd c = R.row(r).array() - R.row(r).mean();
    const double var = c.squaredNorm() / n;
    const double sd = std::sqrt(var + eps);
    S.row(r) = c / sd;
    if (!dR || !dS) continue;
    for (std::size_t k = 0; k < dR->size(); ++k) {
      const Eigen::RowVectorXd dc = (*dR)[k].row(r).array() - (*dR)[k].row(r).mean();
      const double dvar = 2.0 * c.dot(dc) / n;
      const double dsd = dvar / (2.0 * sd);
      (*dS)[k].row(r) = dc / sd - c * (dsd / (sd * sd));
    }
  }
  return S;
}

// --------------------------------------------------------------------- GiNOD

Ginod::Ginod(const OptionLayout& layout, const GinodConfig& cfg, double dt)
    : layout_(layout), cfg_(cfg), dt_(dt) {}

Eigen::VectorXd Ginod::rhs_paper(int i, const Eigen::MatrixXd& rows, const Eigen::VectorXd& dz,
                                 double lambda) const {
  return rhs_form(GinodForm::Paper, i, rows, nullptr, dz, lambda, nullptr, nullptr, nullptr);
}

Eigen::VectorXd Ginod::rhs(int i, const Eigen::MatrixXd& rows, const Eigen::VectorXd& z,
                           double lambda, const std::vector<Eigen::MatrixXd>* d_rows,
                           Eigen::MatrixXd* d_rhs) const {
  return rhs_form(cfg_.form, i, rows, nullptr, z, lambda, d_rows, nullptr, d_rhs);
}

namespace {

// Argument of the paper form's saturation for own option l and group p.
double paper_group_arg(const OptionLayout& lay, const Eigen::MatrixXd& rows, int l, int p,
                       const Eigen::VectorXd& z) {
  double arg = 0.0;
  for (int j = 0; j < lay.num_players(); ++j) {
    if (p >= lay.num_options(j)) continue;
    const int col = lay.offset(j) + p;
    arg -= rows(l, col) * z(col);
  }
  return arg;
}

}  // namespace

Eigen::VectorXd Ginod::rhs_form(GinodForm form, int i, const Eigen::MatrixXd& rows,
                                const Eigen::VectorXd* b, const Eigen::VectorXd& z, double lambda,
                                const std::vector<Eigen::MatrixXd>* d_rows,
                                const std::vector<Eigen::VectorXd>* d_b,
                                Eigen::MatrixXd* d_rhs) const {
  const int mi = layout_.num_options(i);
  const Eigen::VectorXd zi = z.segment(layout_.offset(i), mi);
  const bool deriv = d_rows && d_rhs;
  const int nd = deriv ? static_cast<int>(d_rows->size()) : 0;
  const bool biased = b && b->size() == mi;
  const bool d_biased = biased && d_b && static_cast<int>(d_b->size()) == nd;
  if (deriv) d_rhs->setZero(mi, nd);
  Eigen::VectorXd out = -cfg_.damping * zi;
  if (form == GinodForm::Operational) {
    std::vector<Eigen::MatrixXd> dS;
    const Eigen::MatrixXd S =
        standardise_rows(rows, cfg_.std_epsilon, deriv ? d_rows : nullptr, deriv ? &dS : nullptr);
    const Eigen::ArrayXd th = biased ? ((S * z).array() + cfg_.bias + b->array()).tanh().eval()
                                     : ((S * z).array() + cfg_.bias).tanh().eval();
    out += lambda * th.matrix();
    for (int k = 0; k < nd; ++k) {
      Eigen::ArrayXd darg = (dS[k] * z).array();
      if (d_biased) darg += (*d_b)[k].array();
      d_rhs->col(k) = lambda * ((1.0 - th.square()) * darg).matrix();
    }
    return out;
  }
  for (int l = 0; l < mi; ++l) {
    double sat = cfg_.bias;
    if (biased) sat += (*b)(l);
    for (int k = 0; d_biased && k < nd; ++k) (*d_rhs)(l, k) += lambda * (*d_b)[k](l);
    for (int p = 0; p < mi; ++p) {
      const double th = std::tanh(paper_group_arg(layout_, rows, l, p, z));
      sat += th;
      for (int k = 0; k < nd; ++k) {
        const Eigen::MatrixXd& dr = (*d_rows)[k];
        (*d_rhs)(l, k) += lambda * (1.0 - th * th) * paper_group_arg(layout_, dr, l, p, z);
      }
    }
    out(l) += lambda * sat;
  }
  return out;
}

Eigen::MatrixXd Ginod::own_jacobian(int i, const Eigen::MatrixXd& rows, const Eigen::VectorXd* b,
                                    const Eigen::VectorXd& z, double lambda) const {
  const int mi = layout_.num_options(i), oi = layout_.offset(i);
  Eigen::MatrixXd J = -cfg_.damping * Eigen::MatrixXd::Identity(mi, mi);
  const bool biased = b && b->size() == mi;
  if (cfg_.form == GinodForm::Operational) {
    const Eigen::MatrixXd S = standardise_rows(rows, cfg_.std_epsilon);
    Eigen::ArrayXd arg = (S * z).array() + cfg_.bias;
    if (biased) arg += b->array();
    const Eigen::ArrayXd g = 1.0 - arg.tanh().square();
    J += lambda * (g.matrix().asDiagonal() * S.middleCols(oi, mi));
    return J;
  }
  // arg(l, p) holds z(oi + p) with coefficient -rows(l, oi + p)
  for (int l = 0; l < mi; ++l) {
    for (int q = 0; q < mi; ++q) {
      const double th = std::tanh(paper_group_arg(layout_, rows, l, q, z));
      J(l, q) += lambda * (1.0 - th * th) * -rows(l, oi + q);
    }
  }
  return J;
}

Eigen::VectorXd Ginod::value_bias(int i, const Eigen::Ref<const Eigen::VectorXd>& v,
                                  const Eigen::VectorXd& z, const Eigen::MatrixXd* dv,
                                  std::vector<Eigen::VectorXd>* d_bias) const {
  const int mi = layout_.num_options(i), n = layout_.num_players();
  if (cfg_.value_bias == 0.0) return Eigen::VectorXd();
  std::vector<Eigen::VectorXd> s(n);
  for (int j = 0; j < n; ++j) s[j] = softmax(z.segment(layout_.offset(j), layout_.num_options(j)));
  // vbar_l: agent i's expected value of its option l under the others' opinions
  const int nd = dv ? static_cast<int>(dv->cols()) : 0;
  Eigen::MatrixXd vbar = Eigen::MatrixXd::Zero(1, mi);
  std::vector<Eigen::MatrixXd> dvbar(nd, Eigen::MatrixXd::Zero(1, mi));
  for (int c = 0; c < layout_.num_combos(); ++c) {
    const std::vector<int>& l = layout_.combo(c);
    double w = 1.0;
    for (int j = 0; j < n; ++j) {
      if (j != i) w *= s[j](l[j]);
    }
    vbar(0, l[i]) += w * v(c);
    for (int k = 0; k < nd; ++k) dvbar[k](0, l[i]) += w * (*dv)(c, k);
  }
  if (cfg_.value_bias_form == ValueBiasForm::BestRival && mi >= 2) {
    // d_l = vbar_l - (best other), b_l = -kappa d_l / sqrt(d_l^2 + 4 eps): for two
    // options this is the standardised form
    const double e4 = 4.0 * cfg_.std_epsilon;
    Eigen::VectorXd b(mi);
    if (d_bias) d_bias->assign(nd, Eigen::VectorXd(mi));
    for (int l = 0; l < mi; ++l) {
      int r = l == 0 ? 1 : 0;
      for (int m = 0; m < mi; ++m) {
        if (m != l && vbar(0, m) < vbar(0, r)) r = m;
      }
      const double d = vbar(0, l) - vbar(0, r), s2 = d * d + e4;
      b(l) = -cfg_.value_bias * d / std::sqrt(s2);
      const double slope = -cfg_.value_bias * e4 / (s2 * std::sqrt(s2));
      for (int k = 0; d_bias && k < nd; ++k) {
        (*d_bias)[k](l) = slope * (dvbar[k](0, l) - dvbar[k](0, r));
      }
    }
    return b;
  }
  std::vector<Eigen::MatrixXd> dstd;
  const Eigen::MatrixXd st =
      standardise_rows(vbar, cfg_.std_epsilon, d_bias ? &dvbar : nullptr, d_bias ? &dstd : nullptr);
  if (d_bias) {
    d_bias->assign(nd, Eigen::VectorXd());
    for (int k = 0; k < nd; ++k) (*d_bias)[k] = -cfg_.value_bias * dstd[k].row(0).transpose();
  }
  return -cfg_.value_bias * st.row(0).transpose();
}

OpinionDrive Ginod::drive(int i, const CombinationProbabilities& probs_at_zbar,
                          const Eigen::Ref<const Eigen::VectorXd>& v, const Eigen::VectorXd& z,
                          const Eigen::MatrixXd* dv) const {
  OpinionDrive d;
  d.rows = hessian_rows(probs_at_zbar, v, i, dv, dv ? &d.d_rows : nullptr);
  d.bias = value_bias(i, v, z, dv, dv ? &d.d_bias : nullptr);
  return d;
}

Eigen::VectorXd Ginod::z_step(int i, const Eigen::MatrixXd& rows, const Eigen::VectorXd& z,
                              double lambda, const std::vector<Eigen::MatrixXd>* d_rows,
                              Eigen::MatrixXd* dz) const {
  OpinionDrive d;
  d.rows = rows;
  if (d_rows) d.d_rows = *d_rows;
  return z_step(i, d, z, lambda, d_rows ? dz : nullptr);
}

Eigen::VectorXd Ginod::z_step(int i, const OpinionDrive& d, const Eigen::VectorXd& z, double lambda,
                              Eigen::MatrixXd* dz) const {
  const int mi = layout_.num_options(i), oi = layout_.offset(i);
  const Eigen::VectorXd* b = d.bias.size() == mi ? &d.bias : nullptr;
  const std::vector<Eigen::MatrixXd>* drows = dz ? &d.d_rows : nullptr;
  const std::vector<Eigen::VectorXd>* db = dz && b ? &d.d_bias : nullptr;
  if (cfg_.substeps <= 1) {
    // one Euler step of dt (the authors' integration)
    const Eigen::VectorXd r = rhs_form(cfg_.form, i, d.rows, b, z, lambda, drows, db, dz);
    if (dz) *dz *= dt_;
    return z.segment(oi, mi) + dt_ * r;
  }
  // substeps Euler steps of dt / substeps for the own opinion, the drive and
  // the others' opinions held at their step-k values; dz carried along
  // (forward mode: D <- D + h (J D + d rhs))
  const double h = dt_ / cfg_.substeps;
  Eigen::VectorXd zw = z;
  Eigen::MatrixXd D, drhs;
  if (dz) D = Eigen::MatrixXd::Zero(mi, static_cast<Eigen::Index>(d.d_rows.size()));
  for (int m = 0; m < cfg_.substeps; ++m) {
    const Eigen::VectorXd r =
        rhs_form(cfg_.form, i, d.rows, b, zw, lambda, drows, db, dz ? &drhs : nullptr);
    if (dz) D += h * (own_jacobian(i, d.rows, b, zw, lambda) * D + drhs);
    zw.segment(oi, mi) += h * r;
  }
  if (dz) *dz = D;
  return zw.segment(oi, mi);
}

Eigen::VectorXd Ginod::lemma3_z_step(const std::vector<Eigen::MatrixXd>& rows,
                                     const Eigen::VectorXd& z, const Eigen::VectorXd& lambda,
                                     const std::vector<std::vector<Eigen::MatrixXd>>* d_rows,
                                     Eigen::MatrixXd* dz) const {
  if (!(layout_.num_players() == 2 && layout_.num_options(0) == 2 && layout_.num_options(1) == 2)) {
    throw std::invalid_argument("lemma3_z_step: defined for two agents with two options");
  }
  const int t = layout_.total();
  auto centred = [&](const Eigen::MatrixXd& r0, const Eigen::MatrixXd& r1) {
    Eigen::MatrixXd M(t, t);
    M << -r0, -r1;
    const double mean = (M(0, 0) + M(0, 2) + M(2, 0) + M(2, 2)) / 4.0;
    Eigen::Matrix4d K;
    K << 1, -1, 1, -1, -1, 1, -1, 1, 1, -1, 1, -1, -1, 1, -1, 1;
    return Eigen::MatrixXd(M - mean * K);
  };
  const Eigen::MatrixXd M = centred(rows[0], rows[1]);
  const Eigen::ArrayXd th = ((M * z).array() + cfg_.bias).tanh();
  Eigen::VectorXd z1(t);
  for (int j = 0; j < 2; ++j) {
    const int oj = layout_.offset(j);
    const auto zj = z.segment(oj, 2);
    z1.segment(oj, 2) = zj + dt_ * (-cfg_.damping * zj + lambda(j) * th.segment(oj, 2).matrix());
  }
  if (d_rows && dz) {
    const int nd = static_cast<int>((*d_rows)[0].size());
    dz->setZero(t, nd);
    for (int k = 0; k < nd; ++k) {
      const Eigen::MatrixXd dM = centred((*d_rows)[0][k], (*d_rows)[1][k]);
      Eigen::VectorXd col = (1.0 - th.square()) * (dM * z).array();
      for (int j = 0; j < 2; ++j) col.segment(layout_.offset(j), 2) *= dt_ * lambda(j);
      dz->col(k) = col;
    }
  }
  return z1;
}

double Ginod::price_of_indecision(int i, const Eigen::Ref<const Eigen::VectorXd>& values_i,
                                  const Eigen::VectorXd& z, bool* capped) const {
  if (capped) *capped = false;
  const int mi = layout_.num_options(i);
  const Eigen::VectorXd zi = z.segment(layout_.offset(i), mi);
  if (zi.norm() > cfg_.poi_opinion_norm_cutoff) return 1.0;
  const Eigen::VectorXd si = softmax(zi);
  double worst = -std::numeric_limits<double>::infinity();
  Eigen::VectorXd v(mi);
  for (int c = 0; c < layout_.num_combos(); ++c) {
    if (layout_.combo(c)[i] != 0) continue;  // one c per combination of the others
    for (int l = 0; l < mi; ++l) v(l) = values_i(layout_.with_option(c, i, l));
    if (cfg_.poi_form == PoiForm::Operational) {
      Eigen::MatrixXd row = v.transpose();
      v = softmax(standardise_rows(row, cfg_.std_epsilon).row(0).transpose());
    }
    const double ratio = si.dot(v) / v.minCoeff();
    if (std::isnan(ratio)) continue;
    worst = std::max(worst, ratio);
  }
  const bool over = std::isinf(worst) ? worst > 0 : worst > cfg_.poi_cap;
  if (capped) *capped = over;
  if (!std::isfinite(worst)) return over ? cfg_.poi_cap : 1.0;
  return std::min(worst, cfg_.poi_cap);
}

OpinionUpdate Ginod::step(int i, const CombinationProbabilities& probs_at_zbar,
                          const Eigen::MatrixXd& values, const Eigen::VectorXd& z,
                          double lambda) const {
  OpinionUpdate u;
  const Eigen::VectorXd vi = values.row(i).transpose();
  u.poi = price_of_indecision(i, vi, z, &u.poi_capped);
  // the paper form acts on dz = z: an Euler step about the neutral opinion
  u.z_next = z_step(i, drive(i, probs_at_zbar, vi, z), z, lambda);
  u.lambda_next = lambda + dt_ * attention_rhs(lambda, u.poi);
  return u;
}

}  // namespace og
