// Weights of the stage cost (model.md section 3) and the constants inside its
// terms. All players share them; the option-dependent lane weights belong to
// each vehicle's options.
#pragma once

#include <span>

#include "util/fields.hpp"

namespace og {

// How the option-dependent part c_D of a player's cost is written.
//  tracking: w (py - y_booth)^2 once px >= px_lb (the authors' form; a LARGER
//            w makes that option MORE costly, i.e. less preferred)
//  reward:   -w exp(-((py - y_booth)/width)^2) once px >= px_lb (a smooth
//            version of the paper's -w 1[x in T]; a larger w is preferred)
enum class LaneCostForm { Tracking, Reward };
inline std::span<const EnumName<LaneCostForm>> enum_names(LaneCostForm) {
  static constexpr EnumName<LaneCostForm> k[] = {{"tracking", LaneCostForm::Tracking},
                                                 {"reward", LaneCostForm::Reward}};
  return k;
}

struct CostConfig {
  double w_heading = 1.0;
  double w_speed = 1.0;
  double v_ref = 3.0;
  double w_road = 50.0;
  double w_min_speed = 50.0;
  double v_min = 2.0;
  double w_proximity = 150.0;
  double d_prox = 7.0;
  double proximity_cap = 1e5;
  double w_obstacle = 150.0;
  double w_steer = 10.0;
  double w_accel = 1.0;
  double w_barrier = 50.0;
  double barrier_q1 = 1.0;
  double barrier_q2 = 5.0;
  // option-dependent part
  LaneCostForm lane_form = LaneCostForm::Tracking;
  double px_lb = 30.0;
  double reward_width = 1.5;    // only for LaneCostForm::Reward
  double lane_centering = 0.3;  // only for LaneCostForm::Reward: + c (py - y_booth)^2

  // A weight must not be negative: that would turn a penalty into a reward
  // (the reward lane form is a separate, explicit option).
  template <class Self, class V>
  static void fields(Self& s, V& v) {
    constexpr double W = 1e6;  // largest weight
    v({"w_heading", "weight of phi^2", non_negative(W)}, s.w_heading);
    v({"w_speed", "weight of (v - v_ref)^2", non_negative(W)}, s.w_speed);
    v({"v_ref", "speed the cars track (m/s)", magnitude(100.0)}, s.v_ref);
    v({"w_road", "weight of exp((py - edge)^2) beyond either road edge", non_negative(W)},
      s.w_road);
    v({"w_min_speed", "weight of exp((v - v_min)^2) below v_min", non_negative(W)}, s.w_min_speed);
    v({"v_min", "minimum speed (m/s)", magnitude(100.0)}, s.v_min);
    v({"w_proximity", "weight, per ordered car pair, of min(exp(min(d - d_prox, 0)^2), cap)",
       non_negative(W)},
      s.w_proximity);
    v({"d_prox", "distance below which the proximity cost rises (m)", non_negative(1000.0),
       kRequired},
      s.d_prox);
    v({"proximity_cap", "cap of the proximity term", positive(1e300)}, s.proximity_cap);
    v({"w_obstacle", "weight, per station circle, of exp(min(dist - radius, 0)^2)",
       non_negative(W)},
      s.w_obstacle);
    v({"w_steer", "weight of delta^2", non_negative(W)}, s.w_steer);
    v({"w_accel", "weight of a^2", non_negative(W)}, s.w_accel);
    v({"w_barrier", "weight of the soft control-box barrier", non_negative(W)}, s.w_barrier);
    v({"barrier_q1", "barrier q1 (exp(q2 (u - u_max)) - 1) + ...", non_negative(W)}, s.barrier_q1);
    v({"barrier_q2", "barrier steepness q2", positive(100.0)}, s.barrier_q2);
    v({"lane_form",
       "option-dependent cost: tracking = w (py - booth_y)^2 (a LARGER weight makes a booth "
       "MORE costly), reward = -w exp(-((py - booth_y)/reward_width)^2) (larger = preferred)"},
      s.lane_form);
    v({"px_lb", "the lane cost switches on once px >= px_lb (m)", magnitude(kMaxLaneGate),
       kRequired},
      s.px_lb);
    v({"reward_width", "lane width of the reward form (m)", positive(100.0)}, s.reward_width);
    v({"lane_centering",
       "reward form only: weight c of a centring term c (py - booth_y)^2 beside the reward, "
       "equal for every booth (a wide reward says which booth, this keeps the car in its lane)",
       non_negative(1e6)},
      s.lane_centering);
  }

  static constexpr double kMaxLaneGate = 1e5;
};

}  // namespace og
