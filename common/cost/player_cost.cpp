#include "cost/player_cost.hpp"

namespace og {

double PlayerCost::value(const XRef& x, const VehControl& u, int self) const {
  double sum = 0.0;
  for (const auto& [w, term] : terms_) sum += w * term->value(x, u, self);
  return sum;
}

double PlayerCost::quadratise(const XRef& x, const VehControl& u, int self, QuadRefs q) const {
  q.lx.setZero();
  q.lxx.setZero();
  q.lu.setZero();
  q.luu.setZero();
  double sum = 0.0;
  for (const auto& [w, term] : terms_) sum += w * term->accumulate(x, u, self, w, q);
  return sum;
}

PlayerCost make_independent_cost(const TollCostInputs& in) {
  using Src = ScalarTerm::Source;
  const CostConfig& c = in.costs;
  const VehicleParams& v = in.vehicle;
  PlayerCost pc;
  pc.add(c.w_heading, std::make_shared<SquareTerm>("heading", Src::State, PHI, 0.0));
  pc.add(c.w_speed, std::make_shared<SquareTerm>("speed", Src::State, V, c.v_ref));
  pc.add(c.w_road, std::make_shared<ExpBarrierTerm>("road_lower", Src::State, PY,
                                                    in.geometry.road_y_min, true));
  pc.add(c.w_road, std::make_shared<ExpBarrierTerm>("road_upper", Src::State, PY,
                                                    in.geometry.road_y_max, false));
  pc.add(c.w_min_speed,
         std::make_shared<ExpBarrierTerm>("min_speed", Src::State, V, c.v_min, true));
  if (in.num_vehicles > 1) {
    pc.add(c.w_proximity, std::make_shared<ProximityTerm>(c.d_prox, c.proximity_cap));
  }
  std::vector<Circle> circles = in.geometry.all_circles();
  if (!circles.empty()) pc.add(c.w_obstacle, std::make_shared<ObstacleTerm>(std::move(circles)));
  pc.add(c.w_steer, std::make_shared<SquareTerm>("steer", Src::Control, STEER, 0.0));
  pc.add(c.w_accel, std::make_shared<SquareTerm>("accel", Src::Control, ACC, 0.0));
  pc.add(c.w_barrier, std::make_shared<ControlBoxBarrierTerm>("accel_box", ACC, v.a_min,
                                                              v.a_max, c.barrier_q1,
                                                              c.barrier_q2));
  pc.add(c.w_barrier, std::make_shared<ControlBoxBarrierTerm>("steer_box", STEER, v.delta_min,
                                                              v.delta_max, c.barrier_q1,
                                                              c.barrier_q2));
  return pc;
}

PlayerCost make_player_cost(const TollCostInputs& in, double lane_y, double weight) {
  PlayerCost pc = make_independent_cost(in);
  const CostConfig& c = in.costs;
  if (c.lane_form == LaneCostForm::Tracking) {
    pc.add(weight, std::make_shared<SquareTerm>("lane", ScalarTerm::Source::State, PY, lane_y,
                                                c.px_lb));
  } else {
    pc.add(weight, std::make_shared<LaneRewardTerm>("lane", lane_y, c.reward_width, c.px_lb));
    if (c.lane_centering > 0.0) {
      pc.add(c.lane_centering, std::make_shared<SquareTerm>("lane_centering",
                                                            ScalarTerm::Source::State, PY,
                                                            lane_y, c.px_lb));
    }
  }
  return pc;
}

}  // namespace og
