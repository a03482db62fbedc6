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

OptionMask reachable_options(const OptionLayout& layout, const JointState& x,
                             const std::vector<std::vector<double>>& option_lanes,
                             const std::vector<VehicleParams>& vehicles,
                             const std::vector<Circle>& circles, const ReachConfig& cfg,
                             double dt) {
  OptionMask m = OptionMask::Constant(layout.total(), true);
  for (int i = 0; i < layout.num_players(); ++i) {
    const VehState xi = x.segment<kNx>(kNx * i);
    const int o = layout.offset(i), mi = layout.num_options(i);
    // with the margin; failing every option, without it; failing that, all
    for (const double margin : {cfg.margin, 0.0}) {
      for (int l = 0; l < mi; ++l) {
        m(o + l) = lane_reachable(vehicles[i], xi, option_lanes[i][l], circles, cfg, margin, dt);
      }
      if (m.segment(o, mi).any()) break;
    }
    if (!m.segment(o, mi).any()) m.segment(o, mi) = true;
  }
  return m;
}

}  // namespace og
