#include "episode/stepper.hpp"

#include <limits>
#include <stdexcept>

namespace og {

EpisodeStepper::EpisodeStepper(const Scenario& s)
    : s_(s), layout_(option_layout(s)), dynamics_(s.dynamics()) {
  reset();
}

void EpisodeStepper::reset() {
  k_ = 0;
  x_ = initial_state(s_);
  o_ = initial_opinion_state(s_);
  fallbacks_ = 0;
  record_ = EpisodeRecord{};
  for (int v = 0; v < s_.num_vehicles(); ++v) record_.final_state.push_back(x(v));
  record_.partial = true;
}

VehControl EpisodeStepper::safe_control(int v) const {
  return og::safe_control(dynamics_[v], s_.planner.fallback, x(v), s_.dt);
}

const StepRecord& EpisodeStepper::advance(const std::vector<VehicleInput>& in, double plan_ms) {
  const int n = s_.num_vehicles();
  if (static_cast<int>(in.size()) != n) {
    throw std::invalid_argument("EpisodeStepper::advance: " + std::to_string(in.size()) +
                                " inputs for " + std::to_string(n) + " vehicles");
  }
  if (done()) throw std::logic_error("EpisodeStepper::advance: the episode is over");
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  StepRecord row;
  row.step = k_;
  row.t = k_ * s_.dt;
  row.plan_ms = plan_ms;
  JointControl u(kNu * n);
  Eigen::VectorXd z_next(layout_.total()), lambda_next(n);
  for (int v = 0; v < n; ++v) {
    const VehicleInput& iv = in[v];
    // a missing or non-finite control never drives a vehicle: the safe one does
    const bool usable = iv.u && iv.u->allFinite();
    if (!usable || iv.fallback) ++fallbacks_;
    const VehControl uv = usable ? dynamics_[v].clip(*iv.u, x(v), s_.dt) : safe_control(v);
    u.segment<kNu>(kNu * v) = uv;
    const int m = layout_.num_options(v), off = layout_.offset(v);
    if (iv.next && iv.next->z.size() == m) {
      z_next.segment(off, m) = iv.next->z;
      lambda_next(v) = iv.next->lambda;
    } else {
      z_next.segment(off, m).setConstant(kNaN);
      lambda_next(v) = kNaN;
    }
    row.x.push_back(x(v));
    row.u.push_back(uv);
    row.z.push_back(z(v));
    row.lambda.push_back(o_.lambda(v));
    row.poi.push_back(iv.next ? iv.next->poi : kNaN);
    row.safety.push_back(usable ? iv.safety : -1);
  }
  record_.steps.push_back(std::move(row));
  o_.zbar = o_.z;
  o_.z = z_next;
  o_.lambda = lambda_next;
  x_ = joint_step(dynamics_, x_, u, s_.dt);
  for (int v = 0; v < n; ++v) record_.final_state[v] = x(v);
  ++k_;
  return record_.steps.back();
}

EpisodeSummary EpisodeStepper::summary(bool completed) {
  record_.partial = !completed;
  EpisodeSummary sum = summarize(s_, record_);
  sum.extra_counters.emplace_back("fallbacks", fallbacks_);
  return sum;
}

}  // namespace og
