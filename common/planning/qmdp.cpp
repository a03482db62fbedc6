#include "planning/qmdp.hpp"

#include <cmath>
#include <limits>
#include <nlopt.hpp>

namespace og {

namespace {

VehControl ego_control(const SubgameSolution& g, int k, int ego) {
  return g.us[k].segment<kNu>(kNu * ego);
}

// x+ for every vehicle but the ego under the controls of step k of g; the
// ego's block is left as in `x`.
JointState step_others(const Scenario& s, const JointState& x, const SubgameSolution& g, int k,
                       int ego) {
  JointState out = x;
  for (int j = 0; j < s.num_vehicles(); ++j) {
    if (j == ego) continue;
    out.segment<kNx>(kNx * j) =
        vehicle_step(s.vehicle, x.segment<kNx>(kNx * j), g.us[k].segment<kNu>(kNu * j), s.dt);
  }
  return out;
}

}  // namespace

struct QmdpPlanner::L0Model {
  // J(u) = (u - ubar)'W(u - ubar) + y'A y + b'y + c0,  y = f(x_ego, u)
  Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
  Eigen::Vector4d b = Eigen::Vector4d::Zero();
  double c0 = 0.0;
  VehControl ubar = VehControl::Zero();
  VehState xe = VehState::Zero();
};

QmdpPlanner::QmdpPlanner(const Scenario& s)
    : s_(s), layout_(OptionLayout::from(s)), ginod_(layout_, s.ginod, s.dt),
      q_(s.options.value_half ? 0.5 : 1.0) {}

VehControl QmdpPlanner::safe_control(const VehState& x) const {
  const double a = std::max(s_.planner.fallback_accel, -std::max(x(V), 0.0) / s_.dt);
  const double d = -s_.planner.fallback_heading_gain * x(PHI);
  return s_.vehicle.clip(VehControl(a, d));
}

int QmdpPlanner::nominal_combo(int ego, const Eigen::VectorXd& z) const {
  std::vector<int> l(layout_.num_players());
  for (int j = 0; j < layout_.num_players(); ++j) {
    l[j] = argmax_lowest(z.segment(layout_.offset(j), layout_.num_options(j)));
  }
  if (s_.options.swap_nominal_index && layout_.num_players() == 2 && ego == 1 &&
      layout_.num_options(0) == layout_.num_options(1)) {
    std::swap(l[0], l[1]);
  }
  return layout_.combo_index(l);
}

QmdpPlanner::L0Model QmdpPlanner::l0_model(int ego, const PlanningInput& in) const {
  L0Model m;
  const SubgameSet& games = *in.games;
  const int L = s_.ginod.lookahead;
  const int e = kNx * ego;
  m.xe = in.x.segment<kNx>(e);
  m.ubar = ego_control(games.solution(nominal_combo(ego, in.z)), 0, ego);
  const Eigen::VectorXd& P = in.probs_z->p();
  for (int c = 0; c < games.num_combos(); ++c) {
    const SubgameSolution& g = games.solution(c);
    JointState d = step_others(s_, in.x, g, 0, ego);
    d.segment<kNx>(e).setZero();
    d -= g.xs[L];
    const Eigen::MatrixXd& Z = g.Z0[ego];
    const Eigen::VectorXd& zeta = g.zeta0[ego];
    const Eigen::VectorXd Zd = Z * d;
    m.A += P(c) * q_ * Z.block<kNx, kNx>(e, e);
    m.b += P(c) * (2.0 * q_ * Zd.segment<kNx>(e) + zeta.segment<kNx>(e));
    m.c0 += P(c) * (q_ * d.dot(Zd) + zeta.dot(d));
  }
  m.A = 0.5 * (m.A + m.A.transpose());
  return m;
}

double QmdpPlanner::l0_eval(const L0Model& m, const VehControl& u, VehControl* grad) const {
  const Eigen::Vector2d W(s_.planner.w_a, s_.planner.w_delta);
  const VehState y = vehicle_step(s_.vehicle, m.xe, u, s_.dt);
  const VehControl du = u - m.ubar;
  if (grad) {
    VehA A;
    VehB B;
    vehicle_step_jacobians(s_.vehicle, m.xe, u, s_.dt, A, B);
    *grad = 2.0 * W.cwiseProduct(du) + B.transpose() * (2.0 * m.A * y + m.b);
  }
  return du.dot(W.cwiseProduct(du)) + y.dot(m.A * y) + m.b.dot(y) + m.c0;
}

double QmdpPlanner::l0_objective(int ego, const PlanningInput& in, const VehControl& u,
                                 VehControl* grad) const {
  return l0_eval(l0_model(ego, in), u, grad);
}

Eigen::VectorXd QmdpPlanner::predict_opinions(int ego, const PlanningInput& in,
                                              const JointState& x1,
                                              Eigen::MatrixXd* dz1_dy) const {
  const SubgameSet& games = *in.games;
  const CombinationProbabilities& pb = *in.probs_zbar;
  const int n = layout_.num_players(), t = layout_.total(), e = kNx * ego;
  const int L = s_.ginod.lookahead;
  const double dt = s_.dt;
  // Hessian rows of every agent's Vhat at (zbar, x1) and their derivatives
  // along the ego's four state entries.
  std::vector<Eigen::MatrixXd> rows(n);
  std::vector<std::vector<Eigen::MatrixXd>> drows(n);
  Eigen::VectorXd grad;
  for (int j = 0; j < n; ++j) {
    const int mj = layout_.num_options(j), oj = layout_.offset(j);
    rows[j] = Eigen::MatrixXd::Zero(mj, t);
    drows[j].assign(kNx, Eigen::MatrixXd::Zero(mj, t));
    for (int c = 0; c < games.num_combos(); ++c) {
      const double v = subgame_value(games.solution(c), j, x1, L, s_.options.value_half, &grad);
      const auto Hc = pb.hessian(c).middleRows(oj, mj);
      rows[j] += v * Hc;
      for (int k = 0; k < kNx; ++k) drows[j][k] += grad(e + k) * Hc;
    }
  }
  Eigen::VectorXd z1(t);
  if (dz1_dy) dz1_dy->setZero(t, kNx);
  const bool lemma3 = s_.options.l1_opinion_step == L1OpinionStep::Lemma3 && n == 2 &&
                      layout_.num_options(0) == 2 && layout_.num_options(1) == 2;
  if (lemma3) {
    // The authors' L1 shortcut: M = (Gamma - mean(Gamma)) (x) [[1,-1],[-1,1]],
    // Gamma from the NEGATIVE Hessian (Lemma 3), no division by the deviation.
    auto centred = [&](const std::vector<Eigen::MatrixXd>& r) {
      Eigen::MatrixXd M(t, t);
      M << -r[0], -r[1];
      const double mean = (M(0, 0) + M(0, 2) + M(2, 0) + M(2, 2)) / 4.0;
      Eigen::Matrix4d K;
      K << 1, -1, 1, -1, -1, 1, -1, 1, 1, -1, 1, -1, -1, 1, -1, 1;
      return Eigen::MatrixXd(M - mean * K);
    };
    const Eigen::MatrixXd M = centred(rows);
    std::vector<Eigen::MatrixXd> dM(kNx);
    for (int k = 0; k < kNx; ++k) dM[k] = centred({drows[0][k], drows[1][k]});
    const Eigen::ArrayXd th = ((M * in.z).array() + s_.ginod.bias).tanh();
    for (int j = 0; j < n; ++j) {
      const int oj = layout_.offset(j);
      const auto zj = in.z.segment(oj, 2);
      z1.segment(oj, 2) =
          zj + dt * (-s_.ginod.damping * zj + in.lambda(j) * th.segment(oj, 2).matrix());
    }
    if (dz1_dy) {
      for (int k = 0; k < kNx; ++k) {
        Eigen::VectorXd col = (1.0 - th.square()) * (dM[k] * in.z).array();
        for (int j = 0; j < n; ++j) col.segment(layout_.offset(j), 2) *= dt * in.lambda(j);
        dz1_dy->col(k) = col;
      }
    }
    return z1;
  }
  for (int j = 0; j < n; ++j) {
    const int mj = layout_.num_options(j), oj = layout_.offset(j);
    Eigen::MatrixXd drhs;
    const Eigen::VectorXd r = ginod_.rhs(j, rows[j], in.z, in.lambda(j), dz1_dy ? &drows[j] : nullptr,
                                         dz1_dy ? &drhs : nullptr);
    z1.segment(oj, mj) = in.z.segment(oj, mj) + dt * r;
    if (dz1_dy) dz1_dy->middleRows(oj, mj) = dt * drhs;
  }
  return z1;
}

double QmdpPlanner::l1_objective(int ego, const PlanningInput& in, const Eigen::Vector4d& u01,
                                 Eigen::Vector4d* grad) const {
  const SubgameSet& games = *in.games;
  const int e = kNx * ego, L = s_.ginod.lookahead;
  const Eigen::Vector2d W(s_.planner.w_a, s_.planner.w_delta);
  const VehControl u0 = u01.head<2>(), u1 = u01.tail<2>();
  const SubgameSolution& gn = games.solution(nominal_combo(ego, in.z));
  const VehControl du0 = u0 - ego_control(gn, 0, ego), du1 = u1 - ego_control(gn, 1, ego);
  const VehState xe = in.x.segment<kNx>(e);

  JointState x1 = step_others(s_, in.x, gn, 0, ego);
  const VehState y = vehicle_step(s_.vehicle, xe, u0, s_.dt);
  x1.segment<kNx>(e) = y;
  Eigen::MatrixXd dz1;
  const Eigen::VectorXd z1 = predict_opinions(ego, in, x1, grad ? &dz1 : nullptr);
  CombinationProbabilities p1(layout_);
  p1.evaluate(z1, false);

  double J = du0.dot(W.cwiseProduct(du0)) + du1.dot(W.cwiseProduct(du1));
  Eigen::Vector4d dJdy = Eigen::Vector4d::Zero();
  VehControl dJdu1 = 2.0 * W.cwiseProduct(du1);
  VehA A2;
  VehB B2;
  vehicle_step_jacobians(s_.vehicle, y, u1, s_.dt, A2, B2);
  for (int c = 0; c < games.num_combos(); ++c) {
    const SubgameSolution& g = games.solution(c);
    JointState x2 = step_others(s_, x1, g, 1, ego);
    x2.segment<kNx>(e) = vehicle_step(s_.vehicle, y, u1, s_.dt);
    const Eigen::VectorXd err = x2 - g.xs[L + 1];
    const Eigen::VectorXd Ze = g.Z1[ego] * err;
    const double Wc = q_ * err.dot(Ze) + g.zeta1[ego].dot(err);
    const double Pc = p1.p()(c);
    J += Pc * Wc;
    if (!grad) continue;
    const Eigen::Vector4d w = 2.0 * q_ * Ze.segment<kNx>(e) + g.zeta1[ego].segment<kNx>(e);
    dJdu1 += Pc * B2.transpose() * w;
    dJdy += Pc * A2.transpose() * w + Wc * (dz1.transpose() * p1.gradient().col(c));
  }
  if (grad) {
    VehA A0;
    VehB B0;
    vehicle_step_jacobians(s_.vehicle, xe, u0, s_.dt, A0, B0);
    grad->head<2>() = 2.0 * W.cwiseProduct(du0) + B0.transpose() * dJdy;
    grad->tail<2>() = dJdu1;
  }
  return J;
}

// Minimises f over the box (repeated N / 2 times) from each start with
// NLopt's SLSQP and keeps the best point evaluated.
template <int N, class F>
PlanResult QmdpPlanner::minimise(const F& f,
                                 const std::vector<Eigen::Matrix<double, N, 1>>& starts) const {
  using Vec = Eigen::Matrix<double, N, 1>;
  struct Ctx {
    const F* f;
    double best = std::numeric_limits<double>::infinity();
    Vec best_x = Vec::Zero();
    int evals = 0;
  } ctx{&f};
  std::vector<double> lo(N), hi(N);
  for (int k = 0; k < N; k += 2) {
    lo[k] = s_.vehicle.a_min;
    hi[k] = s_.vehicle.a_max;
    lo[k + 1] = s_.vehicle.delta_min;
    hi[k + 1] = s_.vehicle.delta_max;
  }
  auto thunk = [](const std::vector<double>& xv, std::vector<double>& g, void* data) -> double {
    auto* c = static_cast<Ctx*>(data);
    const Vec x = Eigen::Map<const Vec>(xv.data());
    Vec gr;
    const double v = (*c->f)(x, g.empty() ? nullptr : &gr);
    ++c->evals;
    if (!g.empty()) Eigen::Map<Vec>(g.data()) = gr;
    if (std::isfinite(v) && (g.empty() || gr.allFinite()) && v < c->best) {
      c->best = v;
      c->best_x = x;
    }
    return std::isfinite(v) ? v : std::numeric_limits<double>::max();
  };
  for (const Vec& s0 : starts) {
    nlopt::opt opt(nlopt::LD_SLSQP, N);
    opt.set_lower_bounds(lo);
    opt.set_upper_bounds(hi);
    opt.set_min_objective(thunk, &ctx);
    opt.set_xtol_rel(s_.planner.tolerance);
    opt.set_ftol_abs(1e-12);
    opt.set_maxeval(s_.planner.max_evaluations);
    std::vector<double> x(N);
    for (int k = 0; k < N; ++k) x[k] = std::clamp(s0(k), lo[k], hi[k]);
    double fx = 0.0;
    try {
      opt.optimize(x, fx);
    } catch (const std::exception&) {
      // roundoff or a failed line search: the best point evaluated still counts
    }
  }
  PlanResult r;
  r.evaluations = ctx.evals;
  if (!std::isfinite(ctx.best)) {
    r.fallback = true;
    r.error = "the planner's objective was not finite at any point";
    return r;
  }
  r.objective = ctx.best;
  r.u = ctx.best_x.template head<2>();
  return r;
}

PlanResult QmdpPlanner::plan_l0(int ego, const PlanningInput& in) const {
  const L0Model m = l0_model(ego, in);
  auto f = [&](const Eigen::Vector2d& u, Eigen::Vector2d* g) { return l0_eval(m, u, g); };
  const VehControl lo = s_.vehicle.lower(), hi = s_.vehicle.upper();
  std::vector<Eigen::Vector2d> starts{s_.vehicle.clip(m.ubar), VehControl::Zero(),
                                      lo, hi, {lo(0), hi(1)}, {hi(0), lo(1)}};
  return minimise<2>(f, starts);
}

PlanResult QmdpPlanner::plan_l1(int ego, const PlanningInput& in) const {
  const SubgameSolution& gn = in.games->solution(nominal_combo(ego, in.z));
  auto f = [&](const Eigen::Vector4d& u, Eigen::Vector4d* g) { return l1_objective(ego, in, u, g); };
  const PlanResult l0 = plan_l0(ego, in);
  Eigen::Vector4d nominal, from_l0;
  nominal << ego_control(gn, 0, ego), ego_control(gn, 1, ego);
  from_l0 << l0.u, l0.u;
  std::vector<Eigen::Vector4d> starts{nominal, from_l0, Eigen::Vector4d::Zero()};
  return minimise<4>(f, starts);
}

PlanResult QmdpPlanner::plan(int ego, Policy policy, const PlanningInput& in) const {
  const VehState xe = in.x.segment<kNx>(kNx * ego);
  PlanResult r;
  if (!in.games || !in.games->all_ok()) {
    r.error = in.games ? in.games->failures() : "no subgames";
  } else if (!in.x.allFinite() || !in.z.allFinite() || !in.lambda.allFinite()) {
    r.error = "non-finite state, opinion or attention";
  } else {
    r = policy == Policy::L1 ? plan_l1(ego, in) : plan_l0(ego, in);
    if (!r.fallback && r.u.allFinite()) {
      r.u = s_.vehicle.clip(r.u);
      return r;
    }
    if (r.error.empty()) r.error = "the planner returned a non-finite control";
  }
  r.fallback = true;
  r.u = safe_control(xe.allFinite() ? xe : VehState::Zero());
  return r;
}

}  // namespace og
