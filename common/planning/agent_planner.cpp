#include "planning/agent_planner.hpp"

namespace og {

namespace {

// The settings of the planner of a group's game: those of every car, with
// the vehicles and booth lanes of the group's cars and options only.
QmdpSettings group_settings(const QmdpSettings& s, const GroupGames& games) {
  QmdpSettings g = s;
  g.vehicles.clear();
  g.option_lanes.clear();
  for (std::size_t a = 0; a < games.members.size(); ++a) {
    const int i = games.members[a];
    g.vehicles.push_back(s.vehicles[i]);
    if (s.option_lanes.empty()) continue;
    std::vector<double> lanes;
    for (const int l : games.options[a]) lanes.push_back(s.option_lanes[i][l]);
    g.option_lanes.push_back(std::move(lanes));
  }
  return g;
}

std::size_t bytes(const Eigen::MatrixXd& m) { return sizeof(double) * m.size(); }

}  // namespace

AgentPlanner::Group::Group(const QmdpSettings& s, GroupGames g, double dt)
    : games(std::move(g)), qmdp(group_settings(s, games), games.layout),
      ginod(games.layout, s.ginod, dt), probs_z(games.layout), probs_zbar(games.layout) {}

AgentPlanner::AgentPlanner(const PlanningProblem& p)
    : s_(p.qmdp), games_(p.game), qmdp_(p.qmdp, games_.layout()),
      safety_(p.qmdp.planner.safety, p.qmdp.circles, p.qmdp.road_y_min, p.qmdp.road_y_max,
              p.qmdp.vehicles, p.qmdp.dt) {}

AgentPlanner::~AgentPlanner() = default;

bool AgentPlanner::prepare(const JointState& x, const OpinionState& o) {
  if (x.allFinite()) {
    games_.solve_all(x, threads_);
  } else {
    games_.begin_step();  // nothing to solve from
  }
  return finish(x, o);
}

bool AgentPlanner::finish(const JointState& x, const OpinionState& o) {
  ++step_;
  x_ = x;
  o_ = o;
  const OptionLayout& full = games_.layout();
  const int n = full.num_players();
  of_vehicle_.assign(n, nullptr);
  index_.assign(n, -1);
  bool ok = x.allFinite();
  for (GroupGames& gg : games_.by_group()) {
    if (!gg.solved()) continue;
    std::unique_ptr<Group>& slot = groups_[{gg.members, gg.options}];
    if (!slot) {
      slot = std::make_unique<Group>(s_, std::move(gg), s_.dt);
    } else {
      slot->games.solutions = std::move(gg.solutions);
    }
    Group& g = *slot;
    g.used = step_;
    const std::vector<int>& members = g.games.members;
    const OptionLayout& lay = g.games.layout;
    const int m = static_cast<int>(members.size());
    PlanningInput& in = g.input;
    in.games = &g.games;
    in.x = g.games.local(x);
    in.z.resize(lay.total());
    in.zbar.resize(lay.total());
    in.lambda.resize(m);
    for (int a = 0; a < m; ++a) {
      const int i = members[a];
      // the entries of the options the car has in these games
      for (int l = 0; l < lay.num_options(a); ++l) {
        const int at = full.offset(i) + g.games.options[a][l];
        in.z(lay.offset(a) + l) = o.z(at);
        in.zbar(lay.offset(a) + l) = o.zbar(at);
      }
      in.lambda(a) = o.lambda(i);
      of_vehicle_[i] = &g;
      index_[i] = a;
    }
    g.probs_z.evaluate(in.z, false);
    g.probs_zbar.evaluate(in.zbar, true);
    in.probs_z = &g.probs_z;
    in.probs_zbar = &g.probs_zbar;
    // under planner.reachable_games the group's options are already the
    // reachable ones (the same check), so every one of them would pass
    in.reachable = s_.planner.reach.games ? OptionMask() : g.qmdp.reachable(in.x);
    g.ok = x.allFinite() && g.games.all_ok();
    if (g.ok) {
      g.values = subgame_values(g.games, in.x, s_.ginod.lookahead, s_.options.value_half);
      g.ok = g.values.allFinite();
    }
    ok = ok && g.ok;
  }
  // the parts of groups that are gone
  for (auto it = groups_.begin(); it != groups_.end();) {
    it = it->second->used != step_ ? groups_.erase(it) : std::next(it);
  }
  return ok && games_.all_ok();
}

const AgentPlanner::Group* AgentPlanner::group_of(int vehicle, int* index) const {
  if (vehicle < 0 || vehicle >= static_cast<int>(of_vehicle_.size())) return nullptr;
  if (index) *index = index_[vehicle];
  return of_vehicle_[vehicle];
}

PlanResult AgentPlanner::control(int ego, Policy policy) const {
  int a = -1;
  const Group* g = group_of(ego, &a);
  if (!g) {
    PlanResult r;
    r.fallback = true;
    r.error = games_.failures();
    if (r.error.empty()) r.error = "no subgames";
    const VehState xe = x_.segment<kNx>(kNx * ego);
    r.u = qmdp_.safe_control(ego, xe.allFinite() ? xe : VehState::Zero());
    return r;
  }
  PlanResult r = g->qmdp.decide(a, policy, g->input);
  if (!r.fallback && s_.planner.safety.enabled) {
    // the one part of the step that sees every car
    const SafetyFilter::Result f =
        safety_.filter(ego, x_, r.u, VehControl(s_.planner.w_a, s_.planner.w_delta),
                       g->qmdp.heading_lane(a, g->input));
    r.u = f.u;
    r.safety = f.action;
  }
  return r;
}

OpinionUpdate AgentPlanner::opinion(int j) const {
  int a = -1;
  const Group* g = group_of(j, &a);
  if (g && g->ok) {
    const OptionLayout& full = games_.layout();
    const OpinionUpdate u = g->scenario_update(
        a, g->ginod.step(a, g->probs_zbar, g->values, g->input.z, g->input.lambda(a)),
        o_.z.segment(full.offset(j), full.num_options(j)));
    if (u.z_next.allFinite() && std::isfinite(u.lambda_next)) return u;
  }
  // no trustworthy values this step: hold the opinion and the attention
  const OptionLayout& lay = games_.layout();
  OpinionUpdate held;
  held.z_next = o_.z.segment(lay.offset(j), lay.num_options(j));
  held.lambda_next = o_.lambda(j);
  held.poi = 1.0;
  return held;
}

OpinionUpdate AgentPlanner::Group::scenario_update(int a, OpinionUpdate u,
                                                   const Eigen::VectorXd& z_full) const {
  if (u.z_next.size() == z_full.size()) return u;
  // planner.reachable_games: the options outside the car's games this step
  // hold their entries
  Eigen::VectorXd z = z_full;
  for (int l = 0; l < games.layout.num_options(a); ++l) z(games.options[a][l]) = u.z_next(l);
  u.z_next = std::move(z);
  return u;
}

std::size_t AgentPlanner::state_bytes() const {
  std::size_t b = games_.state_bytes();
  for (const auto& [members, g] : groups_) {
    b += bytes(g->values) + bytes(g->probs_z.p()) + bytes(g->probs_z.gradient()) +
         bytes(g->probs_zbar.p()) + bytes(g->probs_zbar.gradient());
    for (int c = 0; c < g->games.layout.num_combos(); ++c) {
      b += bytes(g->probs_z.hessian(c)) + bytes(g->probs_zbar.hessian(c));
    }
  }
  return b;
}

}  // namespace og
