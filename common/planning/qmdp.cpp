#include "planning/qmdp.hpp"

#include <cmath>
#include <limits>
#include <nlopt.hpp>

namespace og {

namespace {

VehControl ego_control(const SubgameSolution& g, int k, int ego) {
  return g.us[k].segment<kNu>(kNu * ego);
}

}  // namespace

JointState QmdpPlanner::step_others(const JointState& x, const SubgameSolution& g, int k,
                                    int ego) const {
  JointState out = x;
  for (int j = 0; j < layout_.num_players(); ++j) {
    if (j == ego) continue;
    out.segment<kNx>(kNx * j) =
        vehicle_step(s_.vehicles[j], x.segment<kNx>(kNx * j), g.us[k].segment<kNu>(kNu * j), s_.dt);
  }
  return out;
}

struct QmdpPlanner::L0Model {
  // J(u) = (u - ubar)'W(u - ubar) + y'A y + b'y + c0,  y = f(x_ego, u)
  VehA A = VehA::Zero();
  VehState b = VehState::Zero();
  double c0 = 0.0;
  VehControl ubar = VehControl::Zero();
  VehState xe = VehState::Zero();
  int ego = 0;
};

QmdpPlanner::QmdpPlanner(const QmdpSettings& s, const OptionLayout& layout)
    : s_(s), layout_(layout),
      safety_(s.planner.safety, s.circles, s.road_y_min, s.road_y_max, s.vehicles, s.dt),
      ginod_(layout_, s.ginod, s.dt), q_(s.options.value_half ? 0.5 : 1.0) {
  if (static_cast<int>(s_.vehicles.size()) != layout_.num_players()) {
    throw std::invalid_argument("QmdpPlanner: " + std::to_string(layout_.num_players()) +
                                " players but " + std::to_string(s_.vehicles.size()) +
                                " vehicle models");
  }
  if (!s_.option_lanes.empty()) {
    bool shape = static_cast<int>(s_.option_lanes.size()) == layout_.num_players();
    for (int i = 0; shape && i < layout_.num_players(); ++i) {
      shape = static_cast<int>(s_.option_lanes[i].size()) == layout_.num_options(i);
    }
    if (!shape) {
      throw std::invalid_argument("QmdpPlanner: option_lanes does not list one lane per option");
    }
  }
  // options defined for one shape of the game only: refused, never replaced
  const int n = layout_.num_players();
  if (s_.options.swap_nominal_index &&
      !(n == 2 && layout_.num_options(0) == layout_.num_options(1))) {
    throw std::invalid_argument(
        "QmdpPlanner: swap_nominal_index needs two players with the same number of options");
  }
  if (s_.options.l1_opinion_step == L1OpinionStep::Lemma3 &&
      !(n == 2 && layout_.num_options(0) == 2 && layout_.num_options(1) == 2)) {
    throw std::invalid_argument(
        "QmdpPlanner: l1_opinion_step lemma3 needs two players with two options each");
  }
}

bool QmdpPlanner::committed(int ego, const JointState& x) const {
  return s_.planner.commit && x(kNx * ego + PX) >= s_.station_x_min - s_.planner.commit_distance;
}

VehControl QmdpPlanner::safe_control(int ego, const VehState& x) const {
  return og::safe_control(s_.vehicles[ego], s_.planner.fallback, x, s_.dt);
}

int QmdpPlanner::nominal_combo(int ego, const Eigen::VectorXd& z,
                               const OptionMask& reachable) const {
  std::vector<int> l(layout_.num_players());
  for (int j = 0; j < layout_.num_players(); ++j) {
    const int o = layout_.offset(j);
    int best = -1;
    for (int k = 0; k < layout_.num_options(j); ++k) {
      if (reachable.size() != 0 && !reachable(o + k)) continue;
      if (best < 0 || z(o + k) > z(o + best)) best = k;  // ties: the lowest index
    }
    l[j] = best < 0 ? argmax_lowest(z.segment(o, layout_.num_options(j))) : best;
  }
  // (the loader refuses the option for any other shape of the game)
  if (s_.options.swap_nominal_index && ego == 1) std::swap(l[0], l[1]);
  return layout_.combo_index(l);
}

double QmdpPlanner::heading_lane(int ego, const PlanningInput& in) const {
  if (s_.option_lanes.empty()) return SafetyFilter::kNoLane;
  const int l = layout_.combo(nominal_combo(ego, in.z, in.reachable))[ego];
  return s_.option_lanes[ego][l];
}

OptionMask QmdpPlanner::reachable(const JointState& x) const {
  // (no lanes given: a planner set up by hand, outside a scenario)
  if (!s_.planner.reach.enabled || s_.option_lanes.empty() || !x.allFinite()) {
    return OptionMask();
  }
  return reachable_options(layout_, x, s_.option_lanes, s_.vehicles, s_.circles, s_.planner.reach,
                           s_.dt);
}

void QmdpPlanner::restrict_mixture(const OptionMask& reachable, Eigen::VectorXd& P,
                                   Eigen::MatrixXd* G) const {
  if (reachable.size() == 0 || reachable.all()) return;
  const int nc = layout_.num_combos();
  Eigen::VectorXd m(nc);
  for (int c = 0; c < nc; ++c) {
    bool ok = true;
    for (int j = 0; j < layout_.num_players(); ++j) {
      ok = ok && reachable(layout_.offset(j) + layout_.combo(c)[j]);
    }
    m(c) = ok ? 1.0 : 0.0;
  }
  const double S = m.dot(P);
  // every car keeps at least one option, so some combination is allowed; only
  // its weight can underflow, and then the mixture is left as it is
  if (!(S > std::numeric_limits<double>::min())) return;
  const Eigen::VectorXd Pm = m.cwiseProduct(P) / S;
  if (G) {
    // d(m_c P_c / S) = m_c dP_c / S - Pm_c (sum_k m_k dP_k) / S
    const Eigen::VectorXd dS = *G * m;
    Eigen::MatrixXd Gm = (*G * m.asDiagonal()) / S;
    Gm.noalias() -= (dS / S) * Pm.transpose();
    *G = std::move(Gm);
  }
  P = Pm;
}

QmdpPlanner::L0Model QmdpPlanner::l0_model(int ego, const PlanningInput& in) const {
  L0Model m;
  const GroupGames& games = *in.games;
  const int L = s_.ginod.lookahead;
  const int e = kNx * ego;
  m.xe = in.x.segment<kNx>(e);
  m.ego = ego;
  const int nominal = nominal_combo(ego, in.z, in.reachable);
  m.ubar = ego_control(games.solution(nominal), 0, ego);
  Eigen::VectorXd P = in.probs_z->p();
  if (committed(ego, in.x)) {
    P.setZero();
    P(nominal) = 1.0;
  } else {
    restrict_mixture(in.reachable, P, nullptr);
  }
  for (int c = 0; c < games.num_combos(); ++c) {
    const SubgameSolution& g = games.solution(c);
    // e_l = y - xbar_l[L] in the ego's block, d elsewhere: W(e_l) expanded in y
    JointState d = step_others(in.x, g, 0, ego);
    d.segment<kNx>(e).setZero();
    d -= g.xs[L];
    const Eigen::MatrixXd& Z = g.Z0[ego];
    const Eigen::VectorXd& zeta = g.zeta0[ego];
    Eigen::VectorXd Zd;
    const double w = quadratic_value(Z, zeta, q_, d, Zd);
    m.A += P(c) * q_ * Z.block<kNx, kNx>(e, e);
    m.b += P(c) * value_gradient(q_, Zd.segment<kNx>(e), zeta.segment<kNx>(e));
    m.c0 += P(c) * w;
  }
  m.A = 0.5 * (m.A + m.A.transpose());
  return m;
}

double QmdpPlanner::l0_eval(const L0Model& m, const VehControl& u, VehControl* grad) const {
  const VehControl W(s_.planner.w_a, s_.planner.w_delta);
  const VehState y = vehicle_step(s_.vehicles[m.ego], m.xe, u, s_.dt);
  const VehControl du = u - m.ubar;
  if (grad) {
    VehA A;
    VehB B;
    vehicle_step_jacobians(s_.vehicles[m.ego], m.xe, u, s_.dt, A, B);
    *grad = 2.0 * W.cwiseProduct(du) + B.transpose() * (2.0 * m.A * y + m.b);
  }
  return du.dot(W.cwiseProduct(du)) + y.dot(m.A * y) + m.b.dot(y) + m.c0;
}

double QmdpPlanner::l0_objective(int ego, const PlanningInput& in, const VehControl& u,
                                 VehControl* grad) const {
  return l0_eval(l0_model(ego, in), u, grad);
}

Eigen::VectorXd QmdpPlanner::predict_opinions(int ego, const PlanningInput& in,
                                              const JointState& x1, Eigen::MatrixXd* dz1_dy) const {
  const GroupGames& games = *in.games;
  const int n = layout_.num_players(), t = layout_.total(), e = kNx * ego;
  const int L = s_.ginod.lookahead;
  // What drives every agent's opinion at (zbar, x1), with its derivatives
  // along the ego's four state entries (through the values' gradients).
  std::vector<OpinionDrive> drives(n);
  Eigen::VectorXd v(games.num_combos()), grad;
  Eigen::MatrixXd dv(games.num_combos(), kNx);
  for (int j = 0; j < n; ++j) {
    for (int c = 0; c < games.num_combos(); ++c) {
      v(c) = subgame_value(games.solution(c), j, x1, L, s_.options.value_half, &grad);
      dv.row(c) = grad.segment<kNx>(e).transpose();
    }
    drives[j] = ginod_.drive(j, *in.probs_zbar, v, in.z, &dv);
  }
  if (s_.options.l1_opinion_step == L1OpinionStep::Lemma3) {
    std::vector<Eigen::MatrixXd> rows(n);
    std::vector<std::vector<Eigen::MatrixXd>> drows(n);
    for (int j = 0; j < n; ++j) {
      rows[j] = drives[j].rows;
      drows[j] = drives[j].d_rows;
    }
    return ginod_.lemma3_z_step(rows, in.z, in.lambda, dz1_dy ? &drows : nullptr, dz1_dy);
  }
  Eigen::VectorXd z1(t);
  if (dz1_dy) dz1_dy->setZero(t, kNx);
  for (int j = 0; j < n; ++j) {
    const int mj = layout_.num_options(j), oj = layout_.offset(j);
    Eigen::MatrixXd dz;
    z1.segment(oj, mj) = ginod_.z_step(j, drives[j], in.z, in.lambda(j), dz1_dy ? &dz : nullptr);
    if (dz1_dy) dz1_dy->middleRows(oj, mj) = dz;
  }
  return z1;
}

double QmdpPlanner::l1_objective(int ego, const PlanningInput& in, const L1Decision& u01,
                                 L1Decision* grad) const {
  const GroupGames& games = *in.games;
  const int e = kNx * ego, L = s_.ginod.lookahead;
  const VehControl W(s_.planner.w_a, s_.planner.w_delta);
  const VehControl u0 = u01.head<kNu>(), u1 = u01.tail<kNu>();
  const SubgameSolution& gn = games.solution(nominal_combo(ego, in.z, in.reachable));
  const VehControl du0 = u0 - ego_control(gn, 0, ego), du1 = u1 - ego_control(gn, 1, ego);
  const VehState xe = in.x.segment<kNx>(e);

  const VehicleParams& pe = s_.vehicles[ego];
  JointState x1 = step_others(in.x, gn, 0, ego);
  const VehState y = vehicle_step(pe, xe, u0, s_.dt);
  x1.segment<kNx>(e) = y;
  Eigen::MatrixXd dz1;
  const Eigen::VectorXd z1 = predict_opinions(ego, in, x1, grad ? &dz1 : nullptr);
  CombinationProbabilities p1(layout_);
  p1.evaluate(z1, false);
  Eigen::VectorXd P1 = p1.p();
  Eigen::MatrixXd G1 = grad ? p1.gradient() : Eigen::MatrixXd();
  restrict_mixture(in.reachable, P1, grad ? &G1 : nullptr);
  // committed: the nominal subgame alone, whatever the opinions do
  const bool commit = committed(ego, in.x);
  const int nominal = commit ? nominal_combo(ego, in.z, in.reachable) : -1;

  double J = du0.dot(W.cwiseProduct(du0)) + du1.dot(W.cwiseProduct(du1));
  VehState dJdy = VehState::Zero();
  VehControl dJdu1 = 2.0 * W.cwiseProduct(du1);
  VehA A2;
  VehB B2;
  vehicle_step_jacobians(pe, y, u1, s_.dt, A2, B2);
  for (int c = 0; c < games.num_combos(); ++c) {
    const SubgameSolution& g = games.solution(c);
    JointState x2 = step_others(x1, g, 1, ego);
    x2.segment<kNx>(e) = vehicle_step(pe, y, u1, s_.dt);
    const Eigen::VectorXd err = x2 - g.xs[L + 1];
    Eigen::VectorXd Ze;
    const double Wc = quadratic_value(g.Z1[ego], g.zeta1[ego], q_, err, Ze);
    const double Pc = commit ? (c == nominal ? 1.0 : 0.0) : P1(c);
    J += Pc * Wc;
    if (!grad) continue;
    const VehState w = value_gradient(q_, Ze.segment<kNx>(e), g.zeta1[ego].segment<kNx>(e));
    dJdu1 += Pc * B2.transpose() * w;
    if (commit) {
      dJdy += Pc * A2.transpose() * w;
    } else {
      dJdy += Pc * A2.transpose() * w + Wc * (dz1.transpose() * G1.col(c));
    }
  }
  if (grad) {
    VehA A0;
    VehB B0;
    vehicle_step_jacobians(pe, xe, u0, s_.dt, A0, B0);
    grad->head<kNu>() = 2.0 * W.cwiseProduct(du0) + B0.transpose() * dJdy;
    grad->tail<kNu>() = dJdu1;
  }
  return J;
}

// Minimises f over the box at the ego's state xe (repeated N / 2 times) from each start with
// NLopt's SLSQP and keeps the best point evaluated.
template <int N, class F>
PlanResult QmdpPlanner::minimise(int ego, const VehState& xe, const F& f,
                                 const std::vector<Eigen::Matrix<double, N, 1>>& starts) const {
  using Vec = Eigen::Matrix<double, N, 1>;
  struct Ctx {
    const F* f;
    double best = std::numeric_limits<double>::infinity();
    Vec best_x = Vec::Zero();
    int evals = 0;
  } ctx{&f};
  int solver_errors = 0;
  std::string solver_error;
  // the ego's control box, once per control of the decision: at the ego's
  // state for the first (vehicle.no_reverse), the static box for the later
  // ones (L1's u1, whose state depends on u0)
  const VehicleParams& p = s_.vehicles[ego];
  std::vector<double> lo(N), hi(N);
  for (int k = 0; k < N; k += kNu) {
    Eigen::Map<VehControl>{&lo[k]} = k == 0 ? p.lower(xe, s_.dt) : p.lower();
    Eigen::Map<VehControl>{&hi[k]} = p.upper();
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
    } catch (const nlopt::roundoff_limited&) {
      // NLopt's documented benign stop: roundoff kept it from a better point
    } catch (const std::exception& e) {
      // a failed run: counted and reported; the best point evaluated still counts
      if (solver_errors++ == 0) solver_error = e.what();
    }
  }
  PlanResult r;
  r.evaluations = ctx.evals;
  r.solver_errors = solver_errors;
  r.solver_error = solver_error;
  if (!std::isfinite(ctx.best)) {
    r.fallback = true;
    r.error = "the planner's objective was not finite at any point" +
              (solver_error.empty() ? std::string() : " (NLopt: " + solver_error + ")");
    return r;
  }
  r.objective = ctx.best;
  r.u = ctx.best_x.template head<kNu>();
  return r;
}

PlanResult QmdpPlanner::plan_l0(int ego, const PlanningInput& in) const {
  const L0Model m = l0_model(ego, in);
  auto f = [&](const VehControl& u, VehControl* g) { return l0_eval(m, u, g); };
  const VehicleParams& p = s_.vehicles[ego];
  const VehControl lo = p.lower(m.xe, s_.dt), hi = p.upper();
  std::vector<VehControl> starts{p.clip(m.ubar), VehControl::Zero(), lo, hi,
                                 {lo(0), hi(1)}, {hi(0), lo(1)}};
  return minimise<kNu>(ego, m.xe, f, starts);
}

PlanResult QmdpPlanner::plan_l1(int ego, const PlanningInput& in) const {
  const SubgameSolution& gn = in.games->solution(nominal_combo(ego, in.z, in.reachable));
  auto f = [&](const L1Decision& u, L1Decision* g) { return l1_objective(ego, in, u, g); };
  const PlanResult l0 = plan_l0(ego, in);
  L1Decision nominal, from_l0;
  nominal << ego_control(gn, 0, ego), ego_control(gn, 1, ego);
  from_l0 << l0.u, l0.u;
  std::vector<L1Decision> starts{nominal, from_l0, L1Decision::Zero()};
  return minimise<2 * kNu>(ego, in.x.segment<kNx>(kNx * ego), f, starts);
}

PlanResult QmdpPlanner::decide(int ego, Policy policy, const PlanningInput& in) const {
  const VehState xe = in.x.segment<kNx>(kNx * ego);
  PlanResult r;
  if (!in.games || !in.games->all_ok()) {
    r.error = in.games ? in.games->failures() : "no subgames";
  } else if (!in.x.allFinite() || !in.z.allFinite() || !in.lambda.allFinite()) {
    r.error = "non-finite state, opinion or attention";
  } else {
    r = policy == Policy::L1 ? plan_l1(ego, in) : plan_l0(ego, in);
    if (!r.fallback && r.u.allFinite()) {
      r.u = s_.vehicles[ego].clip(r.u, xe, s_.dt);
      return r;
    }
    if (r.error.empty()) r.error = "the planner returned a non-finite control";
  }
  r.fallback = true;
  r.u = safe_control(ego, xe.allFinite() ? xe : VehState::Zero());
  return r;
}

PlanResult QmdpPlanner::plan(int ego, Policy policy, const PlanningInput& in) const {
  PlanResult r = decide(ego, policy, in);
  if (!r.fallback && s_.planner.safety.enabled) {
    const SafetyFilter::Result f = safety_.filter(
        ego, in.x, r.u, VehControl(s_.planner.w_a, s_.planner.w_delta), heading_lane(ego, in));
    r.u = f.u;
    r.safety = f.action;
  }
  return r;
}

}  // namespace og
