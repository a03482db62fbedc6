// The episode core, without any transport: it owns the ground truth x_k and
// the recorded opinions z_k and attentions lambda_k, takes each vehicle's
// control for step k (or applies the documented safe control) and its
// opinion for k + 1, steps the joint physics and builds the step's record.
// og_sim drives it directly; og_world feeds it what arrived over DDS.
#pragma once

#include <optional>
#include <vector>

#include "episode/problem.hpp"
#include "record/record.hpp"

namespace og {

// An opinion sample: z^i_{k+1}, lambda^i_{k+1} and the PoI^i_k that drove it.
struct OpinionSample {
  Eigen::VectorXd z;
  double lambda = 0.0;
  double poi = 1.0;
};

// What step k gets for one vehicle.
struct VehicleInput {
  // The control for step k; none: the safe control is applied (a fallback).
  std::optional<VehControl> u;
  // The control given is itself its planner's safe control (also a fallback).
  bool fallback = false;
  // What the vehicle's safety filter did with its planned control
  // (SafetyAction, planning/safety_filter.hpp); -1: no filter or not reported.
  int safety = -1;
  // The vehicle's opinion for k + 1; none: unknown (NaN in the record).
  std::optional<OpinionSample> next;
};

class EpisodeStepper {
 public:
  explicit EpisodeStepper(const Scenario& s);

  // Back to k = 0: x_0, z_0 (with the symmetry breaking), lambda_0, an empty record.
  void reset();

  int step() const { return k_; }
  bool done() const { return k_ >= s_.steps; }
  const Scenario& scenario() const { return s_; }
  const OptionLayout& layout() const { return layout_; }
  const JointState& x() const { return x_; }
  VehState x(int v) const { return x_.segment<kNx>(kNx * v); }
  // z_k, z_{k-1} and lambda_k as recorded (NaN for a vehicle nobody spoke for).
  const OpinionState& opinions() const { return o_; }
  Eigen::VectorXd z(int v) const { return o_.z.segment(layout_.offset(v), layout_.num_options(v)); }
  double lambda(int v) const { return o_.lambda(v); }

  // The documented safe control of vehicle v at x_k.
  VehControl safe_control(int v) const;

  // Plays step k with one input per vehicle (a control outside a vehicle's box
  // is clipped) and returns its record row; then k + 1. plan_ms: the step's
  // planning time, for the record.
  const StepRecord& advance(const std::vector<VehicleInput>& in, double plan_ms);

  // Controls that were the safe control (applied here or by a planner).
  int fallbacks() const { return fallbacks_; }
  // The record so far; its final_state is x_k.
  const EpisodeRecord& record() const { return record_; }
  // The summary of the record so far (partial unless completed), with the
  // fallback counter.
  EpisodeSummary summary(bool completed);

 private:
  Scenario s_;
  OptionLayout layout_;
  std::vector<VehicleParams> dynamics_;
  int k_ = 0;
  JointState x_;
  OpinionState o_;
  int fallbacks_ = 0;
  EpisodeRecord record_;
};

}  // namespace og
