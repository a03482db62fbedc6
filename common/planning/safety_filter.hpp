// The robust model's safety layer on the QMDP control (planner.safety_filter):
// a control is accepted when, applied for one step and followed by a backup
// manoeuvre over a short horizon (braking hard, holding the speed and
// turning back along the road, or with safety_lane_backup holding the speed
// and changing to the lane of the booth it is heading for; whichever keeps
// more room), the car stays out
// of the station's circles, on the road (with safety_turn_room: still with
// the room to turn back along it at full lock once the horizon ends) and
// away from the other cars
// (predicted at constant speed and heading; with right_of_way, a car that
// must give way to the ego predicted braking to a stop, see below). Otherwise the nearest control
// of a grid over the box (in the planner's W metric) that passes is used; failing that, the nearest
// that passes with the road margin used up (to the soft edges themselves: a
// car stopped near an edge and turned toward it could otherwise only brake,
// for good); failing that, where no control keeps the road edges because
// the car is already at one, angled out (safety_road_recovery), its quickest
// way back onto the road if that keeps clear of the station and the other
// cars; failing that, one after which braking passes; and where none
// passes, the one that goes least deep into the station's circles and past
// the road margin (the parts of the world known exactly, unlike the other
// cars' predicted motion), and among those the one whose worst margin is
// largest. Braking is always among the candidates,
// so a control always exists. Off, the QMDP control is applied as planned
// (the authors' behaviour).
#pragma once

#include <algorithm>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "model/joint.hpp"
#include "model/road.hpp"
#include "planning/planner_config.hpp"

namespace og {

// What the filter did with a planned control, as trajectory.csv records it
// (carN_filter) and summary.json counts it. The numbers are part of the
// record format.
enum class SafetyAction : std::uint8_t {
  Kept = 0,      // the planned control passed
  Turn = 1,      // replaced: the nearest control that passes, backup turning back along the road
  Lane = 2,      // replaced: the same, backup changing to the booth's lane
  Edge = 3,      // replaced: the nearest that passes with the road margin used up
  Brake = 4,     // replaced: one after which only braking passes (it may stop the car)
  LeastBad = 5,  // replaced: none passes; the least deep into the station and road margin
  Recover = 6,   // replaced: none keeps the road edges; back onto the road at full lock
};
inline constexpr int kSafetyActions = 7;
inline const char* safety_action_name(SafetyAction a) {
  static constexpr const char* k[kSafetyActions] = {"kept",  "turn",      "lane",   "edge",
                                                    "brake", "least_bad", "recover"};
  const int i = static_cast<int>(a);
  return i >= 0 && i < kSafetyActions ? k[i] : "unknown";
}

class SafetyFilter {
 public:
  SafetyFilter(const SafetyConfig& cfg, std::vector<Circle> circles, double road_y_min,
               double road_y_max, std::vector<VehicleParams> vehicles, double dt);

  // lane: the y of the booth lane the car is heading for, the target of the
  // lane backup (safety_lane_backup); NaN: no lane backup.
  static constexpr double kNoLane = std::numeric_limits<double>::quiet_NaN();

  // The worst margin (m; >= 0: safe) of control u for vehicle ego at x: over
  // the horizon, min of circle, road and car margins, after the backup that
  // keeps the most.
  double margin(int ego, const JointState& x, const VehControl& u, double lane = kNoLane) const;

  struct Result {
    VehControl u;
    double margin = 0.0;    // of the control returned
    SafetyAction action{};  // how the control was chosen (record/record.hpp)
    // the desired control did not pass
    bool changed() const { return action != SafetyAction::Kept; }
  };
  // The control closest to u_desired (weights w on (a, delta)) that passes.
  Result filter(int ego, const JointState& x, const VehControl& u_desired, const VehControl& w,
                double lane = kNoLane) const;

  // Whether vehicle i has the right of way over vehicle j at x (right_of_way).
  static bool has_way(int i, int j, const JointState& x);
  // The distance the check keeps between the ego and another car that are d0
  // apart now; way: the ego has the right of way.
  double required_distance(double d0, bool way) const;

 private:
  // The worst margins over the horizon: to the soft road edges themselves,
  // to the circles and to the other cars (with their clearances).
  struct Margins {
    double road = std::numeric_limits<double>::infinity();
    double circle = std::numeric_limits<double>::infinity();
    double car = std::numeric_limits<double>::infinity();
    // the worst of all, with road_margin metres kept inside the edges
    double strict(double road_margin) const { return std::min({road - road_margin, circle, car}); }
    // the worst of the station's and the road's (known exactly; the other
    // cars' margin rests on a guess of their motion)
    double fixed(double road_margin) const { return std::min(road - road_margin, circle); }
  };
  // How a control ranks where none passes: the fixed margin's shortfall
  // first, then the worst margin (larger is better).
  static std::pair<double, double> rank(const Margins& m, double road_margin) {
    return {std::min(m.fixed(road_margin), 0.0), m.strict(road_margin)};
  }
  // The other cars over the horizon as the ego predicts them, and the
  // distance to keep to each: the same for every control of one filter call.
  struct Others {
    int n = 0;
    std::vector<double> px, py;  // [k * n + j], after step k + 1
    std::vector<double> keep;    // [j]; NaN for the ego
  };
  Others predict_others(int ego, const JointState& x) const;
  // The backups after the control's step: braking hard while turning back
  // to heading 0; holding the speed and turning back to heading 0; holding
  // the speed and changing to the lane the car is heading for as quickly as
  // the steering box allows.
  enum class Backup { Brake, Turn, Lane };
  Margins margin_with(int ego, const JointState& x, const Others& o, const VehControl& u, Backup b,
                      double lane) const;
  // What the filter needs of one control: the best of the backups that keep
  // the car moving (turning, or to a lane), with the road margin and without
  // it; the braking backup; and the rank where none passes.
  struct Check {
    double moving = 0.0, moving_edge = 0.0, brake = 0.0;
    bool lane_won = false;  // the lane backup gave `moving` its value
    std::pair<double, double> rank;
  };
  Check check(int ego, const JointState& x, const Others& o, const VehControl& u,
              double lane) const;

  SafetyConfig cfg_;
  std::vector<Circle> circles_;
  double y_min_, y_max_;
  std::vector<VehicleParams> vehicles_;
  double dt_;
};

}  // namespace og
