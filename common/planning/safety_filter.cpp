#include "planning/safety_filter.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace og {

namespace {
// Braking as hard as the box allows, but no further than to a standstill.
double brake_to_stop(const VehicleParams& p, double v, double dt) {
  return std::max(p.a_min, -std::max(v, 0.0) / dt);
}
}  // namespace

SafetyFilter::SafetyFilter(const SafetyConfig& cfg, std::vector<Circle> circles, double road_y_min,
                           double road_y_max, std::vector<VehicleParams> vehicles, double dt)
    : cfg_(cfg), circles_(std::move(circles)), y_min_(road_y_min), y_max_(road_y_max),
      vehicles_(std::move(vehicles)), dt_(dt) {}

bool SafetyFilter::has_way(int i, int j, const JointState& x) {
  const double xi = x(kNx * i + PX), xj = x(kNx * j + PX);
  if (xi != xj) return xi > xj;
  return i < j;
}

double SafetyFilter::required_distance(double d0, bool way) const {
  const double full = cfg_.car_distance;
  if (!cfg_.right_of_way) return full;
  // giving way: never closer than now; with the right of way: at most the
  // slack closer, not below the floor (nor below now, once under it)
  if (!way) return std::min(full, d0);
  return std::min(full, std::max(std::min(cfg_.car_floor, d0), d0 - cfg_.way_slack));
}

SafetyFilter::Others SafetyFilter::predict_others(int ego, const JointState& x) const {
  Others o;
  o.n = vehicle_count(x);
  const int h = cfg_.horizon;
  o.px.assign(static_cast<std::size_t>(h) * static_cast<std::size_t>(o.n), 0.0);
  o.py = o.px;
  o.keep.assign(static_cast<std::size_t>(o.n), std::numeric_limits<double>::quiet_NaN());
  const VehState e = x.segment<kNx>(kNx * ego);
  for (int j = 0; j < o.n; ++j) {
    if (j == ego) continue;
    VehState s = x.segment<kNx>(kNx * j);
    const double d0 = std::hypot(e(PX) - s(PX), e(PY) - s(PY));
    const bool way = cfg_.right_of_way && has_way(ego, j, x);
    o.keep[j] = required_distance(d0, way);
    for (int k = 0; k < h; ++k) {
      // a car that must give way to the ego brakes to a stop, heading held;
      // any other holds its speed and heading
      const double a = way ? brake_to_stop(vehicles_[j], s(V), dt_) : 0.0;
      s = vehicle_step(vehicles_[j], s, VehControl(a, 0.0), dt_);
      o.px[k * o.n + j] = s(PX);
      o.py[k * o.n + j] = s(PY);
    }
  }
  return o;
}

double SafetyFilter::margin(int ego, const JointState& x, const VehControl& u, double lane) const {
  const Check c = check(ego, x, predict_others(ego, x), u, lane);
  return std::max(c.moving, c.brake);
}

SafetyFilter::Margins SafetyFilter::margin_with(int ego, const JointState& x, const Others& o,
                                                const VehControl& u, Backup backup,
                                                double lane) const {
  const VehicleParams& p = vehicles_[ego];
  VehState e = x.segment<kNx>(kNx * ego);
  Margins m;
  for (int k = 0; k < cfg_.horizon; ++k) {
    VehControl uk = u;
    if (k > 0 && backup == Backup::Lane) {
      uk = p.clip(VehControl(0.0, p.lane_change_steer(lane - e(PY), e(PHI), e(V), dt_)));
    } else if (k > 0) {
      const double a = backup == Backup::Brake ? brake_to_stop(p, e(V), dt_) : 0.0;
      uk = p.clip(VehControl(a, -cfg_.backup_heading_gain * e(PHI)));
    }
    e = vehicle_step(p, e, uk, dt_);
    m.road = std::min({m.road, e(PY) - y_min_, y_max_ - e(PY)});
    m.circle = std::min(m.circle, circles_margin(circles_, e(PX), e(PY), cfg_.circle_clearance));
    for (int j = 0; j < o.n; ++j) {
      if (j == ego) continue;
      const double d = std::hypot(e(PX) - o.px[k * o.n + j], e(PY) - o.py[k * o.n + j]);
      m.car = std::min(m.car, d - o.keep[j]);
    }
  }
  if (cfg_.turn_room) {
    // the horizon ends somewhere; from there on the car still needs the room
    // of a full-lock turn back along the road (a slow car covers little of
    // that turn within the horizon, and stopped pointing off the road it can
    // never leave without leaving the road)
    const double y = e(PY) + p.turn_back_offset(e(PHI));
    m.road = std::min({m.road, y - y_min_, y_max_ - y});
  }
  return m;
}

SafetyFilter::Check SafetyFilter::check(int ego, const JointState& x, const Others& o,
                                        const VehControl& u, double lane) const {
  const double rm = cfg_.road_margin;
  const Margins t = margin_with(ego, x, o, u, Backup::Turn, lane);
  const Margins b = margin_with(ego, x, o, u, Backup::Brake, lane);
  Check c{t.strict(rm), t.strict(0.0), b.strict(rm), false, std::max(rank(t, rm), rank(b, rm))};
  if (cfg_.lane_backup && std::isfinite(lane)) {
    const Margins l = margin_with(ego, x, o, u, Backup::Lane, lane);
    c.lane_won = l.strict(rm) > c.moving;
    c.moving = std::max(c.moving, l.strict(rm));
    c.moving_edge = std::max(c.moving_edge, l.strict(0.0));
    c.rank = std::max(c.rank, rank(l, rm));
  }
  return c;
}

SafetyFilter::Result SafetyFilter::filter(int ego, const JointState& x, const VehControl& u_desired,
                                          const VehControl& w, double lane) const {
  // Three tiers: a control after which the car can keep its speed and turn
  // back along the road (or, with the lane backup, change to a booth lane)
  // keeps it moving; failing that, one that does so using the road margin
  // (up to the soft edge itself: a car stopped close to the edge and turned
  // toward it could otherwise only ever brake); one after which only braking
  // is safe comes third (it may stop the car); none safe: the one least deep
  // into the circles and the road margin, then the one with the largest
  // margin (rank()).
  const Others others = predict_others(ego, x);
  const Check want = check(ego, x, others, u_desired, lane);
  const VehicleParams& p = vehicles_[ego];
  const double v0 = x(kNx * ego + V);
  // drive_off: a plan that leaves a standing car standing passes only where
  // no control that sets it going does
  // (driving off: toward stand_speed as quickly as the box allows)
  const bool stands =
      cfg_.drive_off && v0 < cfg_.stand_speed && v0 + u_desired(ACC) * dt_ < cfg_.stand_speed;
  const double v_go = std::min(cfg_.stand_speed, v0 + p.a_max * dt_) - 1e-9;
  if (want.moving >= 0.0 && !stands) {
    return Result{u_desired, want.moving, SafetyAction::Kept};
  }
  // the grid spans the box at the car's state (vehicle.no_reverse)
  const double a_lo = p.lower(x.segment<kNx>(kNx * ego), dt_)(ACC);
  const int na = std::max(cfg_.grid, 2), nd = std::max(cfg_.grid, 2);
  double best_turn = std::numeric_limits<double>::infinity();
  double best_edge = best_turn, best_brake = best_turn;
  Result by_turn{u_desired, want.moving, SafetyAction::Turn}, by_edge = by_turn, by_brake = by_turn,
                                                              by_margin = by_turn;
  by_edge.action = SafetyAction::Edge;
  by_brake.action = SafetyAction::Brake;
  by_margin.action = SafetyAction::LeastBad;
  if (want.moving_edge >= 0.0 && !stands) {
    by_edge.margin = want.moving_edge;
    best_edge = 0.0;
  }
  if (want.brake >= 0.0 || want.moving >= 0.0) {
    // the plan itself passes (with braking after it, or standing where the
    // car could only drive off into the road margin): kept as planned
    by_brake = Result{u_desired, std::max(want.brake, want.moving), SafetyAction::Kept};
    best_brake = 0.0;
  }
  std::pair<double, double> best_rank = want.rank;
  by_margin.margin = best_rank.second;
  // the grid over the box, and the desired control's own values on each axis
  for (int ia = 0; ia <= na; ++ia) {
    for (int id = 0; id <= nd; ++id) {
      const VehControl u(
          ia < na ? a_lo + (p.a_max - a_lo) * ia / (na - 1) : u_desired(ACC),
          id < nd ? p.delta_min + (p.delta_max - p.delta_min) * id / (nd - 1) : u_desired(STEER));
      const VehControl du = u - u_desired;
      const double dist = du.dot(w.cwiseProduct(du));
      const Check c = check(ego, x, others, u, lane);
      // a control that leaves the car standing, or sets it rolling backwards
      // (or faster backwards), does not keep it moving: standing or creeping
      // back at an edge is safe but never gets past the station
      // (a standing car driving off: at stand_speed or more)
      const double v1 = v0 + u(ACC) * dt_;
      const bool forward = stands ? v1 >= v_go : (v1 > 0.0 || (v0 < 0.0 && v1 >= v0));
      const double mt = forward ? c.moving : -1.0, me = forward ? c.moving_edge : -1.0;
      if (mt >= 0.0 && dist < best_turn) {
        best_turn = dist;
        by_turn = Result{u, mt, c.lane_won ? SafetyAction::Lane : SafetyAction::Turn};
      }
      if (me >= 0.0 && dist < best_edge) {
        best_edge = dist;
        by_edge = Result{u, me, SafetyAction::Edge};
      }
      if (c.brake >= 0.0 && dist < best_brake) {
        best_brake = dist;
        by_brake = Result{u, c.brake, SafetyAction::Brake};
      }
      if (c.rank > best_rank) {
        best_rank = c.rank;
        by_margin = Result{u, c.rank.second, SafetyAction::LeastBad};
      }
    }
  }
  if (std::isfinite(best_turn)) return by_turn;
  if (std::isfinite(best_edge)) return by_edge;
  if (cfg_.road_recovery) {
    // No control keeps the soft road edges. Where that is because the car is
    // already at an edge, angled out, so that even its quickest way back
    // crosses it, take that way (the quickest lane change toward the booth's
    // lane, or the nearest point inside the margin, rolling), provided it
    // keeps clear of the station and the other cars.
    const VehState e = x.segment<kNx>(kNx * ego);
    const double to = std::isfinite(lane)
                          ? lane
                          : std::clamp(e(PY), y_min_ + cfg_.road_margin, y_max_ - cfg_.road_margin);
    const VehControl back =
        p.clip(VehControl(std::max(u_desired(ACC), (cfg_.stand_speed - v0) / dt_),
                          p.lane_change_steer(to - e(PY), e(PHI), std::max(e(V), 0.0), dt_)),
               e, dt_);
    const Margins m = margin_with(ego, x, others, back, Backup::Lane, to);
    if (m.road < 0.0 && m.circle >= 0.0 && m.car >= 0.0 && v0 + back(ACC) * dt_ > 0.0) {
      return Result{back, m.strict(0.0), SafetyAction::Recover};
    }
  }
  if (std::isfinite(best_brake)) return by_brake;
  return by_margin;
}

}  // namespace og
