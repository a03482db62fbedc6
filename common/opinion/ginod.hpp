// Opinions, opinion-weighted values and GiNOD (model.md section 5; paper
// eqs. 6-12).
//
//   softmax (eq. 6)            softmax() in opinion/softmax.hpp
//   the value model of a       quadratic_value(): q e'Z e + zeta'e, the one formula
//     subgame                    of the subgame values and both QMDP planners
//   subgame values V^i_l       subgame_value(), subgame_values()
//   Vhat^i (eq. 7)             CombinationProbabilities + vhat()
//   Hessian of Vhat^i (eq. 9)  vhat_hessian(), hessian_rows(): sum_l V^i_l d^2 P_l / dz^2,
//                              P_l(z) = prod_j softmax_{l_j}(z^j) in closed form
//   Lemma 3 (2 x 2)            lemma3_gamma()
//   GiNOD, paper eq. 10 and
//   the operational form       Ginod::rhs()
//   the opinion Euler step     Ginod::z_step() (what the agents and the L1
//                              prediction both use), Ginod::lemma3_z_step() (the
//                              authors' L1 shortcut, departure 6)
//   PoI (eq. 11)               Ginod::price_of_indecision()
//   attention (eq. 12)         Ginod::attention_rhs()
//   one step of it all         Ginod::step()
#pragma once

#include <Eigen/Core>
#include <vector>

#include "game/subgames.hpp"
#include "opinion/ginod_config.hpp"
#include "opinion/softmax.hpp"

namespace og {

// The quadratic model of a subgame's cost-to-go about its nominal state:
// W(e) = q e'Z e + zeta'e, with Ze = Z e returned for the gradient
// dW/de = 2 q Z e + zeta (value_gradient; Z is symmetric). q = 1/2
// (textbook) or 1 (the authors' departure 3).
double quadratic_value(const Eigen::MatrixXd& Z, const Eigen::VectorXd& zeta, double q,
                       const Eigen::VectorXd& e, Eigen::VectorXd& Ze);
template <class A, class B>
typename A::PlainObject value_gradient(double q, const A& Ze, const B& zeta) {
  return 2.0 * q * Ze + zeta;
}

// V^i_l(x) = q e'Z e + zeta'e + cbar, e = x - xbar_l[L], with Z, zeta of
// player i at k = 0, cbar its nominal cost; q = 1/2 (textbook) or 1 (authors).
// grad, if given, receives dV/dx.
double subgame_value(const SubgameSolution& g, int player, const JointState& x, int lookahead,
                     bool value_half, Eigen::VectorXd* grad = nullptr);

// V(i, c) for every player i of a group and combination c of its options,
// at the group's state x (GroupGames::local).
Eigen::MatrixXd subgame_values(const GroupGames& games, const JointState& x, int lookahead,
                               bool value_half);

// P_c(z) = prod_j softmax_{l_j}(z^j) for every combination c, with its
// gradient and Hessian in the stacked opinion z.
class CombinationProbabilities {
 public:
  explicit CombinationProbabilities(const OptionLayout& layout);
  void evaluate(const Eigen::VectorXd& z, bool with_hessians = true);

  const Eigen::VectorXd& p() const { return p_; }                   // per combination
  const Eigen::MatrixXd& gradient() const { return grad_; }         // total x combos
  const Eigen::MatrixXd& hessian(int c) const { return hess_[c]; }  // total x total
  const OptionLayout& layout() const { return layout_; }

 private:
  OptionLayout layout_;
  Eigen::VectorXd p_;
  Eigen::MatrixXd grad_;
  std::vector<Eigen::MatrixXd> hess_;
};

// Rows of agent i's block of the Hessian of Vhat (the M_i x total rows of
// z^i) for values v per combination, at the opinion `probs` was evaluated at.
// With dv (combinations x directions: derivatives of v along some
// directions), d_rows receives the rows' derivatives along them.
Eigen::MatrixXd hessian_rows(const CombinationProbabilities& probs,
                             const Eigen::Ref<const Eigen::VectorXd>& v, int i,
                             const Eigen::MatrixXd* dv = nullptr,
                             std::vector<Eigen::MatrixXd>* d_rows = nullptr);

// Vhat^i = sum_c P_c V_c, V_c = values.row(i)
double vhat(const CombinationProbabilities& probs, const Eigen::Ref<const Eigen::VectorXd>& v);
Eigen::VectorXd vhat_gradient(const CombinationProbabilities& probs,
                              const Eigen::Ref<const Eigen::VectorXd>& v);
Eigen::MatrixXd vhat_hessian(const CombinationProbabilities& probs,
                             const Eigen::Ref<const Eigen::VectorXd>& v);

// Lemma 3's Gamma = [[a1, b1], [b2, a2]] for two players with two options:
// v1, v2 = (V_11, V_12, V_21, V_22) of player 1 and 2, zb1, zb2 the opinions.
Eigen::Matrix2d lemma3_gamma(const Eigen::Vector4d& v1, const Eigen::Vector4d& v2,
                             const Eigen::Vector2d& zb1, const Eigen::Vector2d& zb2);

// Row-wise standardisation r <- (r - mean(r)) / sqrt(var(r) + eps) (population
// variance). With dR given (one matrix per direction), dS receives the
// directional derivatives of the result.
Eigen::MatrixXd standardise_rows(const Eigen::MatrixXd& R, double eps,
                                 const std::vector<Eigen::MatrixXd>* dR = nullptr,
                                 std::vector<Eigen::MatrixXd>* dS = nullptr);

// What drives agent i's opinion over one step: the Hessian rows of z^i
// (M_i x total) and the value bias (M_i; empty: none), with their
// derivatives along some directions (for the L1 planner's gradient).
struct OpinionDrive {
  Eigen::MatrixXd rows;
  Eigen::VectorXd bias;
  std::vector<Eigen::MatrixXd> d_rows;
  std::vector<Eigen::VectorXd> d_bias;
};

struct OpinionUpdate {
  Eigen::VectorXd z_next;  // z^i_{k+1}
  double lambda_next = 0.0;
  double poi = 1.0;         // PoI^i_k
  bool poi_capped = false;  // the price of indecision was held at ginod.poi_cap
};

class Ginod {
 public:
  Ginod(const OptionLayout& layout, const GinodConfig& cfg, double dt);

  const OptionLayout& layout() const { return layout_; }
  const GinodConfig& config() const { return cfg_; }

  // The configured form's right-hand side (below, rhs()):
  //  operational (the authors'): z^i' = -d z^i + lambda tanh(std(rows) z + b),
  //    std() standardising each row;
  // Paper eq. 10: gains (alpha, beta, gamma, eta) = minus the entries of the
  // Hessian rows of z^i (`rows`, M_i x total); the entries of option p of
  // every agent form one group under tanh (p = own option: S1, others: S2);
  // acting on dz. Options are matched across agents by index.
  Eigen::VectorXd rhs_paper(int i, const Eigen::MatrixXd& rows, const Eigen::VectorXd& dz,
                            double lambda) const;

  // The configured form's right-hand side for agent i from the Hessian rows
  // of z^i (M_i x total) at the opinion z. With d_rows (derivatives of the
  // rows along some directions), d_rhs receives the right-hand side's
  // derivatives along them (M_i x directions), z held fixed.
  Eigen::VectorXd rhs(int i, const Eigen::MatrixXd& rows, const Eigen::VectorXd& z, double lambda,
                      const std::vector<Eigen::MatrixXd>* d_rows = nullptr,
                      Eigen::MatrixXd* d_rhs = nullptr) const;

  // The value bias of robust option ginod.value_bias = kappa (0: none):
  // b^i = -kappa standardise(vbar^i), vbar^i_l = agent i's expected value of
  // its option l under the others' softmax opinions at z (v: agent i's value
  // per combination). Zero while those values are equal (Corollary 1 holds),
  // so an undecided agent drifts to its cheaper option, not the Hessian's
  // arbitrary direction. ginod.value_bias_form best_rival compares each vbar_l
  // with the best other option instead: b_l = -kappa d_l / sqrt(d_l^2 + 4 eps),
  // d_l = vbar_l - min_{m != l} vbar_m (the same as standardising for two
  // options; with three or more the cheapest gets about +kappa, the rest
  // about -kappa). With dv (combinations x directions), d_bias gets its
  // derivatives.
  Eigen::VectorXd value_bias(int i, const Eigen::Ref<const Eigen::VectorXd>& v,
                             const Eigen::VectorXd& z, const Eigen::MatrixXd* dv = nullptr,
                             std::vector<Eigen::VectorXd>* d_bias = nullptr) const;

  // The Hessian rows of agent i (at the opinion probs was evaluated at) and
  // its value bias (at z), from its values v per combination.
  OpinionDrive drive(int i, const CombinationProbabilities& probs_at_zbar,
                     const Eigen::Ref<const Eigen::VectorXd>& v, const Eigen::VectorXd& z,
                     const Eigen::MatrixXd* dv = nullptr) const;

  // z^i_{k+1}: agent i's opinion after one step dt of the configured form,
  // integrated by ginod.substeps Euler steps (1: the authors' single Euler
  // step) with the drive and the others' opinions held. With dz, the step's
  // derivatives along the drive's directions (M_i x directions), z_k held.
  Eigen::VectorXd z_step(int i, const OpinionDrive& d, const Eigen::VectorXd& z, double lambda,
                         Eigen::MatrixXd* dz = nullptr) const;
  // The same without a value bias, from the Hessian rows alone.
  Eigen::VectorXd z_step(int i, const Eigen::MatrixXd& rows, const Eigen::VectorXd& z,
                         double lambda, const std::vector<Eigen::MatrixXd>* d_rows = nullptr,
                         Eigen::MatrixXd* dz = nullptr) const;

  // d rhs^i / d z^i at z (M_i x M_i), for the substeps' derivatives.
  Eigen::MatrixXd own_jacobian(int i, const Eigen::MatrixXd& rows, const Eigen::VectorXd* b,
                               const Eigen::VectorXd& z, double lambda) const;

  // The authors' L1 shortcut (departure 6), two agents with two options: both
  // opinions stepped with M = (Gamma - mean(Gamma)) (x) [[1,-1],[-1,1]],
  // Gamma from the NEGATIVE Hessian (Lemma 3: the Hessian rows are
  // -Gamma (x) [[1,-1],[-1,1]], so M is read off them), no division by the
  // deviation. rows[j], d_rows[j][k] as for z_step; returns z_{k+1} of both,
  // dz (4 x directions) its derivatives.
  Eigen::VectorXd lemma3_z_step(const std::vector<Eigen::MatrixXd>& rows, const Eigen::VectorXd& z,
                                const Eigen::VectorXd& lambda,
                                const std::vector<std::vector<Eigen::MatrixXd>>* d_rows,
                                Eigen::MatrixXd* dz) const;

  // Eq. 11 in the configured form (operational or paper), capped, NaN -> 1,
  // and 1 while ||z^i|| exceeds the cutoff. *capped says whether the cap held it.
  double price_of_indecision(int i, const Eigen::Ref<const Eigen::VectorXd>& values_i,
                             const Eigen::VectorXd& z, bool* capped = nullptr) const;

  double attention_rhs(double lambda, double poi) const {
    return -cfg_.attention_decay * lambda + cfg_.attention_gain * (poi - 1.0);
  }

  // One Euler step for agent i: PoI from (z, x) through `values` (V at x_k),
  // z-step with the Hessian at zbar (probs_at_zbar) and lambda_k, then the
  // lambda-step.
  OpinionUpdate step(int i, const CombinationProbabilities& probs_at_zbar,
                     const Eigen::MatrixXd& values, const Eigen::VectorXd& z, double lambda) const;

 private:
  Eigen::VectorXd rhs_form(GinodForm form, int i, const Eigen::MatrixXd& rows,
                           const Eigen::VectorXd* b, const Eigen::VectorXd& z, double lambda,
                           const std::vector<Eigen::MatrixXd>* d_rows,
                           const std::vector<Eigen::VectorXd>* d_b, Eigen::MatrixXd* d_rhs) const;

  OptionLayout layout_;
  GinodConfig cfg_;
  double dt_;
};

}  // namespace og
