// The robust model's booth reachability (planner.reachable_only).
//
// The subgames look 3 s ahead, so a car can hold to a booth long after the
// station has made it impossible: a car still in the upper lane 18 m before
// the first circle cannot get to the lower lane (the steering box bends the
// path no tighter than L / tan(delta_max) = 30 m, and a 7 m lane change takes
// some 28 m), and it ends up braking in front of the circles for good. The
// check: a booth is reachable by a car when the quickest lane change toward
// its lane that the steering box allows - full lock toward the lane, then full
// lock back so as to arrive level with it - driven at constant speed, keeps
// every point of the path at least reach_clearance beyond each station
// circle's radius until the car is past the last circle, with the circles
// moved reach_margin metres toward the car (slack, so that a car gives up a
// booth while another one is still open to it). A car with no booth reachable
// with that slack gets those reachable without it. The planners then weigh only combinations of
// reachable options (planning/qmdp.hpp).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "game/subgames.hpp"
#include "model/road.hpp"
#include "model/vehicle.hpp"
#include "planning/planner_config.hpp"

namespace og {

// Per stacked option (the OptionLayout's order): true if its car can reach it.
using OptionMask = Eigen::Array<bool, Eigen::Dynamic, 1>;

// Whether vehicle p at x can still reach the lane at lane_y past `circles`,
// as if they began `margin` metres earlier.
bool lane_reachable(const VehicleParams& p, const VehState& x, double lane_y,
                    const std::vector<Circle>& circles, const ReachConfig& cfg, double margin,
                    double dt);

// The options (indices into `lanes`, ascending) vehicle p at x can still
// reach: those reachable with cfg.margin of slack; for a car with no such
// option, those reachable at all (margin 0); for a car with neither, all of
// them (the check then says nothing about its choice). Never empty.
std::vector<int> reachable_lanes(const VehicleParams& p, const VehState& x,
                                 const std::vector<double>& lanes,
                                 const std::vector<Circle>& circles, const ReachConfig& cfg,
                                 double dt);

// reachable_lanes() of every car, as a mask over the stacked options.
OptionMask reachable_options(const OptionLayout& layout, const JointState& x,
                             const std::vector<std::vector<double>>& option_lanes,
                             const std::vector<VehicleParams>& vehicles,
                             const std::vector<Circle>& circles, const ReachConfig& cfg, double dt);

}  // namespace og
