#include "planning/reachability.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace og {

bool lane_reachable(const VehicleParams& p, const VehState& x, double lane_y,
                    const std::vector<Circle>& circles, const ReachConfig& cfg, double margin,
                    double dt) {
  double x_end = -std::numeric_limits<double>::infinity();
  for (const Circle& c : circles) x_end = std::max(x_end, c.cx + c.radius);
  VehState s = x;
  s(PX) += margin;  // as if the station began `margin` metres earlier
  s(V) = cfg.speed;
  // bounded: the path advances at least speed * dt * cos(phi) per step, and
  // the lane change keeps |phi| well below pi / 2
  const int max_steps = 10000;
  for (int k = 0; k < max_steps && s(PX) <= x_end; ++k) {
    if (circles_margin(circles, s(PX), s(PY), cfg.clearance) < 0.0) return false;
    const double delta = p.lane_change_steer(lane_y - s(PY), s(PHI), s(V), dt);
    s = vehicle_step(p, s, VehControl(0.0, delta), dt);
    if (std::abs(s(PHI)) > 1.5) return false;  // turned across the road: no lane change
  }
  return true;
}

std::vector<int> reachable_lanes(const VehicleParams& p, const VehState& x,
                                 const std::vector<double>& lanes,
                                 const std::vector<Circle>& circles, const ReachConfig& cfg,
                                 double dt) {
  std::vector<int> out;
  // with the margin; failing every option, without it; failing that, all
  for (const double margin : {cfg.margin, 0.0}) {
    for (int l = 0; l < static_cast<int>(lanes.size()); ++l) {
      if (lane_reachable(p, x, lanes[l], circles, cfg, margin, dt)) out.push_back(l);
    }
    if (!out.empty()) return out;
  }
  for (int l = 0; l < static_cast<int>(lanes.size()); ++l) out.push_back(l);
  return out;
}

OptionMask reachable_options(const OptionLayout& layout, const JointState& x,
                             const std::vector<std::vector<double>>& option_lanes,
                             const std::vector<VehicleParams>& vehicles,
                             const std::vector<Circle>& circles, const ReachConfig& cfg,
                             double dt) {
  OptionMask m = OptionMask::Constant(layout.total(), false);
  for (int i = 0; i < layout.num_players(); ++i) {
    const VehState xi = x.segment<kNx>(kNx * i);
    for (const int l : reachable_lanes(vehicles[i], xi, option_lanes[i], circles, cfg, dt)) {
      m(layout.offset(i) + l) = true;
    }
  }
  return m;
}

}  // namespace og
