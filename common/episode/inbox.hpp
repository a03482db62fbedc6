// What arrives in one vehicle's partition, kept for the planning thread and
// sorted by who sent it, without any transport. The transport's receive
// thread puts every sample in the moment it arrives, with its writer's key;
// the planning thread (the world's loop, an agent's step) takes them when it
// looks. The participant that speaks for the vehicle (its agent, as the
// registry last said: set_speaker) has a queue of its own; everybody else
// shares one. Each keeps its newest `capacity` samples, so a flood from
// another participant pushes out only samples of its own kind, never the
// speaker's; and such samples wake the planning thread at most once every
// `others_wake`, the speaker's at once. Until a speaker is set every sample
// is another's. Which samples count is still the referee's and the agent
// core's to decide (they check every sample they are given): this only keeps
// a flood from costing the speaker's samples and the planning thread's time.
#pragma once

#include <chrono>
#include <cstddef>
#include <deque>
#include <mutex>
#include <utility>
#include <vector>

#include "episode/messages.hpp"

namespace og {

template <class T>
class Inbox {
 public:
  using Clock = std::chrono::steady_clock;
  struct Item {
    T sample;
    EndpointKey writer{};
  };

  Inbox(std::size_t capacity, Clock::duration others_wake)
      : capacity_(capacity < 1 ? 1 : capacity), others_wake_(others_wake) {}

  // The participant that speaks for the vehicle (the first 12 bytes count,
  // same_participant); all zeros: nobody (yet).
  void set_speaker(const EndpointKey& participant) {
    std::lock_guard<std::mutex> g(m_);
    speaker_ = participant;
    have_speaker_ = participant != EndpointKey{};
  }

  // Keeps the sample; returns whether the planning thread is to be woken now.
  bool put(T sample, const EndpointKey& writer, Clock::time_point now) {
    std::lock_guard<std::mutex> g(m_);
    const bool speaker = have_speaker_ && same_participant(writer, speaker_);
    auto& q = speaker ? speaker_q_ : others_q_;
    q.push_back({next_++, Item{std::move(sample), writer}});
    if (q.size() > capacity_) {
      q.pop_front();
      ++pushed_out_;
    }
    if (speaker) return true;
    if (others_woke_ && now - last_others_wake_ < others_wake_) return false;
    others_woke_ = true;
    last_others_wake_ = now;
    return true;
  }

  // Everything kept, in the order it arrived.
  std::vector<Item> take() {
    std::lock_guard<std::mutex> g(m_);
    std::vector<Item> out;
    out.reserve(speaker_q_.size() + others_q_.size());
    auto a = speaker_q_.begin(), b = others_q_.begin();
    while (a != speaker_q_.end() || b != others_q_.end()) {
      const bool from_a = b == others_q_.end() || (a != speaker_q_.end() && a->first < b->first);
      out.push_back(std::move(from_a ? (a++)->second : (b++)->second));
    }
    speaker_q_.clear();
    others_q_.clear();
    return out;
  }

  // Samples pushed out of a full queue so far (never taken).
  long long pushed_out() const {
    std::lock_guard<std::mutex> g(m_);
    return pushed_out_;
  }

 private:
  mutable std::mutex m_;
  std::size_t capacity_;
  Clock::duration others_wake_;
  EndpointKey speaker_{};
  bool have_speaker_ = false;
  std::deque<std::pair<unsigned long long, Item>> speaker_q_, others_q_;
  unsigned long long next_ = 0;
  bool others_woke_ = false;
  Clock::time_point last_others_wake_{};
  long long pushed_out_ = 0;
};

}  // namespace og
