// How often a real-time world publishes its state, as an agent sees it: the
// agent waits for the others' subgame solutions for a share of this period.
//
// Each newer state gives a sample: the time since the last state seen over
// the steps between them (so an agent that skips states while it catches up
// still measures the period, not its own slowness). A sample longer than
// kMaxRise times the estimate counts as kMaxRise times it: a paused or
// descheduled agent (SIGSTOP, a long swap-in) reads a queued state seconds
// after the last one, and letting that in made the share wait six times the
// period, every later step late and the agent skip states for good. A world
// that really slows down is followed within a few states all the same.
#pragma once

namespace og {

class PeriodEstimate {
 public:
  static constexpr double kWeight = 0.2;   // of a new sample in the running mean
  static constexpr double kMaxRise = 2.0;  // the largest sample, in estimates

  // A state of step `step` seen at `ms` (any monotonic clock, milliseconds).
  void observe(long long step, double ms) {
    if (last_step_ >= 0 && step > last_step_) {
      double per_step = (ms - last_ms_) / static_cast<double>(step - last_step_);
      if (period_ms_ > 0.0 && per_step > kMaxRise * period_ms_) per_step = kMaxRise * period_ms_;
      if (per_step > 0.0) {
        period_ms_ =
            period_ms_ > 0.0 ? (1.0 - kWeight) * period_ms_ + kWeight * per_step : per_step;
      }
    }
    if (step > last_step_) {
      last_step_ = step;
      last_ms_ = ms;
    }
  }
  // A new episode: its steps start again.
  void restart() { last_step_ = -1; }
  // The estimate (ms per step); 0 until two states were seen.
  double period_ms() const { return period_ms_; }

 private:
  long long last_step_ = -1;
  double last_ms_ = 0.0;
  double period_ms_ = 0.0;
};

}  // namespace og
