// A reader listener that takes every sample the moment it arrives (in Fast
// DDS's receive thread) into an Inbox (episode/inbox.hpp). No sample waits in
// the reader's keep-last history, where samples of other writers arriving
// meanwhile (a flood in the vehicle's partition) would push it out: Fast DDS
// 2.9 bounds the history per instance, not per writer, and cannot ignore a
// participant (DomainParticipant::ignore_participant is unsupported). The
// process is woken as the inbox says: at once for the speaker's samples, at
// most every `others_wake` for everybody else's. It also counts the writers
// its reader matched, as Notifier does.
#pragma once

#include <atomic>
#include <chrono>

#include "dds/convert.hpp"
#include "dds/participant.hpp"
#include "episode/inbox.hpp"

namespace og::dds {

template <class T>
class Drain : public fdds::DataReaderListener {
 public:
  Drain(Wakeup& w, std::size_t capacity, std::chrono::steady_clock::duration others_wake)
      : wake_(w), inbox_(capacity, others_wake) {}

  void on_data_available(fdds::DataReader* r) override {
    T sample;
    fdds::SampleInfo info;
    bool wake = false;
    while (r->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      wake =
          inbox_.put(sample, key_of(info.publication_handle), std::chrono::steady_clock::now()) ||
          wake;
    }
    if (wake) wake_.bump();
  }
  void on_subscription_matched(fdds::DataReader*,
                               const fdds::SubscriptionMatchedStatus& s) override {
    matched_ = s.current_count;
    wake_.bump();
  }

  Inbox<T>& inbox() { return inbox_; }
  const Inbox<T>& inbox() const { return inbox_; }
  int matched() const { return matched_; }

 private:
  Wakeup& wake_;
  Inbox<T> inbox_;
  std::atomic<int> matched_{0};
};

// How many samples of a vehicle's partition a drain keeps per queue (the
// speaker's, the others'), and how often the others' wake the process.
inline constexpr std::size_t kInboxCapacity = kReaderDepth;
inline constexpr std::chrono::milliseconds kOthersWake{10};

}  // namespace og::dds
