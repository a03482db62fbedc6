// The opinions a distributed GiNOD agent keeps, without any transport: z_k,
// z_{k-1} and lambda_k of every agent, its own model of every agent's next
// opinion, and the opinions the other agents published. Each step's z_k is
// what an agent published for k where it did, else this agent's model of
// it (the same GiNOD step it uses for itself).
#pragma once

#include <map>
#include <optional>
#include <set>
#include <vector>

#include "episode/stepper.hpp"

namespace og {

class OpinionBook {
 public:
  OpinionBook(const Scenario& s, int self);

  // k = 0 of an episode: the initial opinion state.
  void start();

  // Joining an episode at a later step (a restart, a missed step): per
  // vehicle the opinion z_k, lambda_k the world recorded (empty or
  // non-finite entries keep what this book had, or the initial opinion), and
  // for this agent's own vehicle the last opinion it published itself, which
  // wins. Samples before k are dropped. Returns whether that own opinion was used.
  bool resume(int k, const std::vector<std::optional<OpinionSample>>& recorded,
              const std::optional<OpinionSample>& own_last);

  // Another agent's own opinion z^v_step, lambda^v_step (checked by the
  // caller). Ignored for a step already forfeited.
  void receive(int v, int step, const Eigen::VectorXd& z, double lambda);
  bool has(int v, int step) const;
  // Vehicle v's owner sent an invalid opinion for `step`: its opinion for the
  // step is missing (advance() does for it what it does for any missing
  // opinion), and a later sample for the step is not taken. The first own
  // sample of a step decides: a valid one already in stays.
  void forfeit(int v, int step);
  // Nothing more is to come for vehicle v at `step`: its sample is in, or it
  // was forfeited.
  bool settled(int v, int step) const { return has(v, step) || forfeited_[v].count(step) > 0; }

  // Step k after step k - 1: z_{k-1} <- z_k, and z_k of every agent from its
  // sample for k, or (exact_only false: real time) its newest sample before
  // k, or else this book's model. Samples before k are dropped.
  void advance(int k, bool exact_only);

  // The model of vehicle v's next opinion, from this agent's own GiNOD step
  // (it starts each step as the current opinion).
  void predicted(int v, const OpinionUpdate& u);

  const OpinionState& state() const { return o_; }
  bool started() const { return o_.z.size() > 0; }
  // forget the episode (samples and model)
  void clear();

 private:
  Scenario s_;
  OptionLayout layout_;
  int self_;
  OpinionState o_;
  Eigen::VectorXd z_pred_, lambda_pred_;  // the model of step k + 1 of every agent
  struct Sample {
    Eigen::VectorXd z;
    double lambda = 0.0;
  };
  std::vector<std::map<int, Sample>> received_;  // per vehicle: step -> sample
  std::vector<std::set<int>> forfeited_;         // per vehicle: steps forfeited
  void drop_before(int k);
};

}  // namespace og
