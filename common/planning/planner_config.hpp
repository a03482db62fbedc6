// Settings of the QMDP planners (model.md section 6) and the model options:
// the named places where the authors' implementation departs from the
// textbook mathematics (model.md section 8). Defaults are textbook.
#pragma once

#include <span>

#include "model/safe_control.hpp"
#include "util/fields.hpp"

namespace og {

enum class Policy { L0, L1 };
inline std::span<const EnumName<Policy>> enum_names(Policy) {
  static constexpr EnumName<Policy> k[] = {{"L0", Policy::L0}, {"L1", Policy::L1}};
  return k;
}

// How the Level-1 planner predicts the opinions one step ahead.
enum class L1OpinionStep {
  Ginod,  // the same GiNOD step the agents actually use
  Lemma3  // the authors' L1 shortcut: Lemma 3's Gamma minus its mean (2 x 2 only)
};
inline std::span<const EnumName<L1OpinionStep>> enum_names(L1OpinionStep) {
  static constexpr EnumName<L1OpinionStep> k[] = {{"ginod", L1OpinionStep::Ginod},
                                                  {"lemma3", L1OpinionStep::Lemma3}};
  return k;
}

struct ModelOptions {
  bool keep_control_gradient = true;  // departure 2 off: LQ affine terms keep r_i
  bool value_half = true;             // departure 3 off: V = 1/2 e'Ze + zeta'e + c
  bool swap_nominal_index = false;    // departure 5 on: player 2's ubar from the swapped subgame
  L1OpinionStep l1_opinion_step = L1OpinionStep::Ginod;  // departure 6

  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v({"keep_control_gradient",
       "true: the LQ game's affine terms keep the control gradient r_i (textbook); false: "
       "the authors' departure 2"},
      s.keep_control_gradient);
    v({"value_half", "true: V = 1/2 e'Ze + zeta'e + c (textbook); false: departure 3, no 1/2"},
      s.value_half);
    v({"swap_nominal_index",
       "true: player 2's nominal control from the subgame with the two most likely indices "
       "swapped (departure 5; two players with equal option counts only)"},
      s.swap_nominal_index);
    v({"l1_opinion_step",
       "ginod: the L1 planner predicts opinions with the agents' own GiNOD step; lemma3: the "
       "authors' shortcut (departure 6; two players with two options only)"},
      s.l1_opinion_step);
  }
};

// The robust model's safety layer (planning/safety_filter.hpp).
struct SafetyConfig {
  bool enabled = true;               // false: the QMDP control as planned (the authors')
  int horizon = 25;                  // steps of the check (one step of the control, then a backup)
  double road_margin = 0.3;          // m inside the soft road edges
  double circle_clearance = -0.2;    // m beyond a circle's radius (negative: that much overlap
                                     //   allowed; the booth lanes lie on the circles' edges)
  double car_distance = 4.0;         // m to every other car
  double backup_heading_gain = 2.0;  // the backup steers delta = -gain * phi
  int grid = 11;                     // candidates per control axis when the plan fails the check
  // the road check also counts the room a full-lock turn back to heading 0
  // needs from the horizon's last state (false: the horizon's states only)
  bool turn_room = true;
  // the backup may also change to the lane of the booth the car is heading
  // for (the quickest lane change), not only turn back to heading 0
  bool lane_backup = true;
  // between two cars, the one ahead (level: the lower vehicle index) has the
  // right of way: its check predicts the other braking to a stop, and inside
  // the car distance it may come way_slack closer (never below car_floor)
  // while it drives out; the other predicts it at constant speed and never
  // comes closer than it is (false: every car at constant speed, the car
  // distance for all)
  bool right_of_way = true;
  double way_slack = 0.3;  // m
  double car_floor = 3.0;  // m
  // a plan that leaves the car below stand_speed counts as failing the check
  // when a control that keeps it at stand_speed or more passes: a game in
  // which every car waits for the other (a Nash equilibrium of mutual
  // blocking) does not hold a car that can safely drive off
  bool drive_off = true;
  double stand_speed = 0.5;  // m/s
  // where no control keeps the soft road edges, a car at an edge angled out
  // takes its quickest way back (full lock back along the road, rolling at
  // stand_speed or more) if that keeps clear of the station and the other
  // cars, instead of braking where it is for good
  bool road_recovery = true;
};

// The robust model's booth reachability (planning/reachability.hpp).
struct ReachConfig {
  bool enabled = true;      // false: every option counts, reachable or not (the authors')
  double margin = 6.0;      // m of slack: the circles as if they began this much earlier
  double clearance = -0.2;  // m beyond each circle's radius (as safety_circle_clearance)
  double speed = 2.0;       // m/s of the rollout (the path hardly depends on it)
  // with interaction groups: each step a car's games have only the options it
  // can still reach by this check (planner.reachable_games); false: every
  // option of every car in every game (the paper)
  bool games = false;
};

struct PlannerConfig {
  double w_a = 5.0;  // W = diag(w_a, w_delta)
  double w_delta = 5.0;
  int max_evaluations = 200;  // NLopt budget per solve
  double tolerance = 1e-10;   // NLopt relative x tolerance
  // the documented safe control, used when a solve fails or returns
  // non-finite numbers (and by the world for a missing control)
  SafeControlConfig fallback;
  SafetyConfig safety;
  // robust liveness: within commit_distance of the station (geometry.station_x_min),
  // the planners weigh only the subgame of everyone's most likely option instead of
  // the opinion-weighted mixture, whose minimum lies between the booths
  bool commit = true;
  double commit_distance = 15.0;
  ReachConfig reach;

  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v({"w_a", "W = diag(w_a, w_delta): pull towards the nominal control", positive(1e6)}, s.w_a);
    v({"w_delta", "see w_a", positive(1e6)}, s.w_delta);
    v({"max_evaluations", "NLopt evaluation budget per solve", between(1, 100000)},
      s.max_evaluations);
    v({"tolerance", "NLopt relative x tolerance", positive(1.0)}, s.tolerance);
    v({"fallback_accel",
       "safe control: brake at this acceleration (m/s^2), within every vehicle's box",
       magnitude(50.0)},
      s.fallback.accel);
    v({"fallback_heading_gain", "safe control: steer delta = -gain * phi", non_negative(100.0)},
      s.fallback.heading_gain);
    v({"safety_filter",
       "robust: check each control over a short horizon (then braking) against the station "
       "circles, the road edges and the other cars, and replace it by the nearest control "
       "that passes; false = the authors' (the plan as it is)"},
      s.safety.enabled);
    v({"safety_horizon", "safety check: steps (one of the control, then the braking backup)",
       between(1, 100)},
      s.safety.horizon);
    v({"safety_road_margin", "safety check: metres to stay inside the road edges", magnitude(10.0)},
      s.safety.road_margin);
    v({"safety_circle_clearance",
       "safety check: metres to keep beyond a station circle's radius (negative: overlap allowed)",
       magnitude(10.0)},
      s.safety.circle_clearance);
    v({"safety_car_distance", "safety check: metres to keep to every other car",
       non_negative(100.0)},
      s.safety.car_distance);
    v({"safety_backup_heading_gain", "safety check: the backup steers delta = -gain * phi",
       non_negative(100.0)},
      s.safety.backup_heading_gain);
    v({"safety_grid", "safety check: candidate controls per axis when the plan fails",
       between(2, 51)},
      s.safety.grid);
    v({"safety_turn_room",
       "robust: the safety check's road margin also counts the room a full-lock turn back along "
       "the road needs from the horizon's last state (a slow car's 5 s cover little of it); "
       "false = the horizon's states only"},
      s.safety.turn_room);
    v({"safety_lane_backup",
       "robust: the safety check's backups also include holding the speed and changing to the "
       "lane of the booth the car is heading for as quickly as the steering allows (a car in the "
       "station "
       "a little off its lane cannot pass the next circle by turning back to heading 0); false = "
       "braking and turning back to heading 0 only"},
      s.safety.lane_backup);
    v({"safety_right_of_way",
       "robust: between two cars the one ahead (level: the lower vehicle index) has the right of "
       "way: its safety check predicts the other braking, and inside safety_car_distance it may "
       "come safety_way_slack closer while it drives out; the other never comes closer than it "
       "is (two cars level and converging otherwise both brake for good); false = every other "
       "car predicted at constant speed, safety_car_distance for all"},
      s.safety.right_of_way);
    v({"safety_way_slack",
       "right of way: metres the car with the right of way may come closer to a car inside "
       "safety_car_distance while it drives out",
       non_negative(10.0)},
      s.safety.way_slack);
    v({"safety_car_floor", "right of way: the distance (m) the slack never takes a car below",
       non_negative(100.0)},
      s.safety.car_floor);
    v({"safety_drive_off",
       "robust: a plan that leaves the car below safety_stand_speed is replaced by the nearest "
       "control that keeps it at that speed or more and passes the check, where one does (the "
       "games of two cars stopped face to face can have both wait for good); false = a plan "
       "that passes is kept, standing or not"},
      s.safety.drive_off);
    v({"safety_road_recovery",
       "robust: where no control keeps the soft road edges (a car at an edge, angled out), "
       "take the quickest way back onto the road, full lock back along it, if that keeps clear "
       "of the station and the other cars; false = brake, and stand there for good"},
      s.safety.road_recovery);
    v({"safety_stand_speed", "drive off: below this speed (m/s) a car counts as standing",
       positive(10.0)},
      s.safety.stand_speed);
    v({"commit",
       "robust: near the station plan with the subgame of everyone's most likely option only, "
       "not the opinion-weighted mixture; false = the authors' mixture throughout"},
      s.commit);
    v({"commit_distance", "commit: how far before geometry.station_x_min (m)", non_negative(1e4)},
      s.commit_distance);
    v({"reachable_only",
       "robust: the planners weigh only combinations of booths each car can still reach before "
       "the station (a full-lock lane change clears the circles); false = every booth counts "
       "(the authors')"},
      s.reach.enabled);
    v({"reach_margin",
       "reachability: metres of slack (the station as if it began this much earlier; a car with "
       "no booth reachable so gets those reachable without it)",
       non_negative(100.0)},
      s.reach.margin);
    v({"reach_clearance",
       "reachability: metres to keep beyond a station circle's radius (negative: overlap allowed)",
       magnitude(10.0)},
      s.reach.clearance);
    v({"reach_speed", "reachability: speed of the lane-change rollout (m/s)", positive(50.0)},
      s.reach.speed);
    v({"reachable_games",
       "scale, with solver.max_players > 0: each step a car's games have only the booths it can "
       "still reach (the check of reachable_only), so a station of many booths does not give "
       "every car every booth in every game; false = every option of every car in every game "
       "(the paper)"},
      s.reach.games);
  }
};

}  // namespace og
