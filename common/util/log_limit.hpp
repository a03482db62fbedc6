// A rate limit for log lines about rejected input: a flood of bad samples
// must not flood the log (which sits beside the episode record). At most
// `per_second` events are logged per one-second window; the others are
// counted, and the caller says how many were left out once the window closes.
#pragma once

#include <chrono>

namespace og {

class LogLimit {
 public:
  using Clock = std::chrono::steady_clock;
  static constexpr int kDefaultPerSecond = 20;

  explicit LogLimit(int per_second = kDefaultPerSecond) : per_second_(per_second) {}

  // One event at `now`: whether to log it. `*left_out` receives how many
  // events the window that just closed left out (0 while it is open).
  bool allow(int* left_out, Clock::time_point now = Clock::now()) {
    *left_out = 0;
    if (now - window_ >= std::chrono::seconds(1)) {
      *left_out = in_window_suppressed_;
      window_ = now;
      in_window_logged_ = 0;
      in_window_suppressed_ = 0;
    }
    if (in_window_logged_ < per_second_) {
      ++in_window_logged_;
      return true;
    }
    ++in_window_suppressed_;
    ++suppressed_;
    return false;
  }

  // Events left out so far.
  long long suppressed() const { return suppressed_; }

 private:
  int per_second_;
  Clock::time_point window_{};
  int in_window_logged_ = 0, in_window_suppressed_ = 0;
  long long suppressed_ = 0;
};

}  // namespace og
