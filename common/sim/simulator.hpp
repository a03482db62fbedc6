// The single-process receding-horizon simulator (model.md section 7,
// Algorithm 1): every agent and the world in one process, no DDS. Per step k:
// solve all subgames from x_k; every agent computes its control from
// (x_k, z_k, lambda_k); opinions and attentions step to k+1 (subgames at x_k,
// zbar = z_{k-1}); the episode core (episode/stepper.hpp) steps the physics
// to x_{k+1} and records the step.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "episode/stepper.hpp"

namespace og {

struct EpisodeResult {
  EpisodeRecord record;
  EpisodeSummary summary;
  int fallbacks = 0;      // controls that fell back to the safe control
  int solver_errors = 0;  // NLopt runs that failed (their best point still counted)
  // why the first kFallbackReasons fallbacks happened ("step k, car i: ...")
  std::vector<std::string> fallback_reasons;
  static constexpr int kFallbackReasons = 10;
};

class Simulator {
 public:
  // threads: the subgames of a step are solved on this many threads (the
  // same result; a sweep runs its episodes one thread each).
  explicit Simulator(const Scenario& s, int threads = 1);

  // Runs s.steps steps. on_step sees every finished row (streaming, progress).
  EpisodeResult run(const std::function<void(const StepRecord&)>& on_step = {});

  const Scenario& scenario() const { return episode_.scenario(); }

 private:
  EpisodeStepper episode_;
  AgentPlanner planner_;
};

}  // namespace og
