#include "cost/player_cost.hpp"

#include <stdexcept>

namespace og {

void PlayerCost::add(double weight, std::string name, CostTerm term) {
  if (static_cast<int>(terms_.size()) >= kMaxTerms) {
    throw std::length_error("a player's stage cost may have at most " + std::to_string(kMaxTerms) +
                            " terms; adding '" + name + "' would make " +
                            std::to_string(terms_.size() + 1));
  }
  terms_.push_back({weight, std::move(name), std::move(term)});
}

double PlayerCost::value(const XRef& x, const VehControl& u, int self) const {
  double sum = 0.0;
  for (const WeightedTerm& t : terms_) {
    double keep = 0.0;
    sum += t.weight *
           std::visit([&](const auto& term) { return term_value(term, x, u, self, keep); }, t.term);
  }
  return sum;
}

double PlayerCost::quadratise(const XRef& x, const VehControl& u, int self, QuadRefs q) const {
  q.lx.setZero();
  q.lxx.setZero();
  q.lu.setZero();
  q.luu.setZero();
  double sum = 0.0;
  for (const WeightedTerm& t : terms_) {
    sum += t.weight * std::visit(
                          [&](const auto& term) {
                            return term_accumulate(term, x, u, self, t.weight, q.lx, q.lxx, q.lu,
                                                   q.luu, nullptr);
                          },
                          t.term);
  }
  return sum;
}

PlayerCost make_independent_cost(const TollCostInputs& in) {
  using Side = ExpBarrier::Side;
  const CostConfig& c = in.costs;
  const VehicleParams& v = in.vehicle;
  const Geometry& g = in.geometry;
  PlayerCost pc;
  pc.add(c.w_heading, "heading", Square{.arg = Entry::state(PHI), .ref = 0.0});
  pc.add(c.w_speed, "speed", Square{.arg = Entry::state(V), .ref = c.v_ref});
  pc.add(c.w_road, "road_lower",
         ExpBarrier{.arg = Entry::state(PY), .limit = g.road_y_min, .beyond = Side::Below});
  pc.add(c.w_road, "road_upper",
         ExpBarrier{.arg = Entry::state(PY), .limit = g.road_y_max, .beyond = Side::Above});
  pc.add(c.w_min_speed, "min_speed",
         ExpBarrier{.arg = Entry::state(V), .limit = c.v_min, .beyond = Side::Below});
  if (in.num_vehicles > 1) {
    pc.add(c.w_proximity, "proximity", Proximity{.d_prox = c.d_prox, .cap = c.proximity_cap});
  }
  std::vector<Circle> circles = g.all_circles();
  if (!circles.empty()) pc.add(c.w_obstacle, "obstacles", Obstacles(std::move(circles)));
  pc.add(c.w_steer, "steer", Square{.arg = Entry::control(STEER), .ref = 0.0});
  pc.add(c.w_accel, "accel", Square{.arg = Entry::control(ACC), .ref = 0.0});
  pc.add(c.w_barrier, "accel_box",
         ControlBox({.arg = Entry::control(ACC),
                     .lo = v.a_min,
                     .hi = v.a_max,
                     .q1 = c.barrier_q1,
                     .q2 = c.barrier_q2}));
  pc.add(c.w_barrier, "steer_box",
         ControlBox({.arg = Entry::control(STEER),
                     .lo = v.delta_min,
                     .hi = v.delta_max,
                     .q1 = c.barrier_q1,
                     .q2 = c.barrier_q2}));
  return pc;
}

PlayerCost make_player_cost(const TollCostInputs& in, double lane_y, double weight) {
  PlayerCost pc = make_independent_cost(in);
  const CostConfig& c = in.costs;
  const Square tracking{.arg = Entry::state(PY), .ref = lane_y, .gate_px = c.px_lb};
  if (c.lane_form == LaneCostForm::Tracking) {
    pc.add(weight, "lane", tracking);
  } else {
    pc.add(
        weight, "lane",
        LaneReward{
            .arg = Entry::state(PY), .ref = lane_y, .width = c.reward_width, .gate_px = c.px_lb});
    if (c.lane_centering > 0.0) pc.add(c.lane_centering, "lane_centering", tracking);
  }
  return pc;
}

}  // namespace og
