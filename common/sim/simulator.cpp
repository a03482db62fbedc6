#include "sim/simulator.hpp"

#include <chrono>

namespace og {

Simulator::Simulator(const Scenario& s, int threads) : episode_(s), planner_(planning_problem(s)) {
  planner_.set_threads(threads);
}

EpisodeResult Simulator::run(const std::function<void(const StepRecord&)>& on_step) {
  const Scenario& s = episode_.scenario();
  const int n = s.num_vehicles();
  episode_.reset();
  EpisodeResult res;
  std::vector<VehicleInput> in(n);
  while (!episode_.done()) {
    const auto t0 = std::chrono::steady_clock::now();
    planner_.prepare(episode_.x(), episode_.opinions());
    for (int i = 0; i < n; ++i) {
      const PlanResult p = planner_.control(i, s.vehicles[i].policy);
      res.solver_errors += p.solver_errors;
      if (p.fallback &&
          static_cast<int>(res.fallback_reasons.size()) < EpisodeResult::kFallbackReasons) {
        res.fallback_reasons.push_back("step " + std::to_string(episode_.step()) + ", car " +
                                       std::to_string(i + 1) + ": " + p.error);
      }
      const OpinionUpdate up = planner_.opinion(i);
      in[i] = VehicleInput{p.u, p.fallback, static_cast<int>(p.safety),
                           OpinionSample{up.z_next, up.lambda_next, up.poi}};
    }
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const StepRecord& row = episode_.advance(in, ms);
    if (on_step) on_step(row);
  }
  res.summary = episode_.summary(true);
  res.record = episode_.record();
  res.summary.extra_counters.emplace_back("nlopt_errors", res.solver_errors);
  if (planner_.games().grouped()) {
    // what the episode solved: interaction groups' games of every step
    res.summary.extra_counters.emplace_back("group_games_solved",
                                            planner_.games().group_games_solved());
  }
  res.fallbacks = episode_.fallbacks();
  return res;
}

}  // namespace og
