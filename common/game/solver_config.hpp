// Settings of the iLQ feedback-Nash solver (model.md section 4).
#pragma once

#include <vector>

#include "util/fields.hpp"

namespace og {

inline constexpr int kMaxHorizon = 200;
inline constexpr int kMaxIterations = 1000;
inline constexpr int kMaxStepScalings = 16;

struct SolverConfig {
  int horizon = 15;     // stages of the subgame
  int iterations = 36;  // maximum number of iLQ iterations
  std::vector<double> step_scalings{0.01, 0.5075, 1.005, 1.5025, 2.0};
  double stop_tolerance = 0.0;  // > 0: stop once the relative change of the
                                //   social cost falls below it; 0: run all iterations
  bool warm_start = false;      // start from the previous step's solution
  // interaction groups (game/interaction_groups.hpp); 0: every game has every
  // car (exhaustive enumeration, the paper)
  int max_players = 0;
  double group_gap = 20.0;  // m: consecutive cars further apart never share a game

  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v({"horizon", "stages of every subgame (K)", between(2, kMaxHorizon)}, s.horizon);
    v({"iterations", "iLQ iterations (all of them unless stop_tolerance > 0)",
       between(1, kMaxIterations)},
      s.iterations);
    v({"step_scalings", "line search: the step scalings s tried each iteration (each > 0)",
       between(1, kMaxStepScalings)},
      s.step_scalings);
    v({"stop_tolerance", "> 0: stop once the social cost changes by less than this, relative",
       non_negative(1.0)},
      s.stop_tolerance);
    v({"warm_start", "start each step from the previous step's plan, shifted"}, s.warm_start);
    v({"max_players",
       "scale: 0 = every subgame has every car (exhaustive enumeration of all cars' options, "
       "the paper); K > 0 = each step the cars are split into interaction groups of at most K "
       "cars driving near each other and only each group's option combinations are solved, as "
       "games of its cars alone (cars of different groups do not see each other in the games)",
       between(0, 16)},
      s.max_players);
    v({"group_gap",
       "scale, with max_players > 0: cars further apart than this (m), taken in driving order, "
       "never share a game",
       positive(1e4)},
      s.group_gap);
  }
  template <class Report>
  void check(Report& r) const {
    for (std::size_t i = 0; i < step_scalings.size(); ++i) {
      if (!(step_scalings[i] > 0.0)) {
        r.element("step_scalings", i, "must be positive, got " + r.number(step_scalings[i]));
      } else if (!(step_scalings[i] <= 100.0)) {
        r.element("step_scalings", i, "must be at most 100, got " + r.number(step_scalings[i]));
      }
    }
  }
};

}  // namespace og
