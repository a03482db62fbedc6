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
