// The DDS adaptor shared by the world and the agents: one participant per
// process, the four topics of idl/opinion_game.idl, and their QoS. The
// planning library never links this (og_dds is a separate target).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "episode/messages.hpp"
#include "scenario/scenario.hpp"

namespace og::dds {

namespace fdds = eprosima::fastdds::dds;

// How a process joins the DDS network. Without a profile, discovery server,
// peers or --lan, the participant stays on this host (loopback UDP and
// shared memory): going multi-host is always an explicit choice.
// The largest Fast DDS profiles file (--profiles) and DDS Security file
// (--secure: certificates, keys, signed documents) a participant hands to
// Fast DDS, which reads each whole: 1 MiB, a hundred times the shipped
// profiles.xml (10 KB). A larger one is refused, naming it and its size.
inline constexpr std::uintmax_t kMaxDdsFileBytes = std::uintmax_t{1} << 20;

struct DdsOptions {
  int domain = 0;
  std::string profiles_file;        // Fast DDS XML profiles (QoS of topics, participants)
  std::string participant_profile;  // participant profile in that file
  std::string discovery_server;     // "IP:PORT": be a client of a `fastdds discovery` server
  std::string peers;                // comma-separated unicast initial peers (static discovery)
  bool lan = false;                 // builtin transports and multicast discovery on every interface
  std::string secure_dir;           // DDS Security material (see deploy/security)
  std::string identity;             // which identity in secure_dir ("world", "car1", ...)
};

enum class TopicKind { Announce, State, Control, Opinion, Solution };
const char* topic_name(TopicKind t);
const char* qos_profile_name(TopicKind t, bool writer);

// Every DDS queue and table is bounded, sized for the scenario: keys are
// instances, each keeps its history depth. Per partition reader, beside one
// instance for the samples it refuses (kRefusedInstances):
//   og/announce  kAgentsPerVehicle instances (keyed by agent id: an owner, a
//                standby, a restarting agent, one spare), 1 sample each
//   og/control   one instance per vehicle (keyed by vehicle), 8 samples each
//   og/opinion   one instance per vehicle (an agent publishes its own
//                opinion and models every vehicle without one), 8 each
//   og/state     kWorldsPerDomain instances (world ids), 1 sample each
//   og/solution  one instance per subgame (keyed by subgame), 2 samples each
// A sample past a bound is refused by DDS. Controls and opinions are keyed
// by vehicle, so a writer that makes up agent ids cannot exhaust their
// instances; made-up ids can fill a partition's announcement instances
// (then a new agent for that vehicle cannot announce until they leave), and
// only in partitions the writer may write in: under DDS Security, its own.
using og::kAgentsPerVehicle;  // episode/messages.hpp
inline constexpr int kWorldsPerDomain = 2;
// Readers of controls and opinions keep kReaderDepth samples per vehicle
// (writers 8): a flood of samples in a vehicle's partition must push the
// real one out of a reader's history before the process takes it.
inline constexpr int kReaderDepth = 32;
// The history depth (keep-last) of a topic's readers or writers.
int history_depth(TopicKind t, bool reader);
fdds::ResourceLimitsQosPolicy resource_limits(TopicKind t, int vehicles, int subgames, bool reader);
// The most subgames a scenario can have that shared solving carries (every
// option combination of kMaxSharedPlayers players with 3 options each).
inline constexpr int kMaxSharedSubgames = 729;

// A reader files every sample that does not deserialise, or whose key names
// no vehicle (subgame) of the scenario, under one reserved key (kRefusedKey
// as the vehicle or subgame, "" as the agent or world id): they push out
// only each other, never a real sample, nor take the real keys' instances.
inline constexpr int kRefusedInstances = 1;
inline constexpr std::uint32_t kRefusedKey = 0xFFFFFFFFu;
// The keys a reader gives an instance of their own: vehicles 1..vehicles,
// subgames 0..subgames-1 (Participant::size_for sets them).
struct KeyBounds {
  std::atomic<int> vehicles{kMaxVehicles};
  std::atomic<int> subgames{kMaxSharedSubgames};
};
// The type of a topic as this process registers it: malformed bytes are a
// refused sample (never an exception), filed by the rule above.
fdds::TypeSupport type_support(TopicKind t, std::shared_ptr<const KeyBounds> bounds);

// DDS partitions say who speaks: the world publishes in "og_world", the agent
// of vehicle K in "og_vehicleK" (its announcement, control and opinions).
// A reader in one vehicle's partition knows whose samples it gets, and DDS
// Security permissions confine each identity to its own partition.
inline constexpr const char* kWorldPartition = "og_world";
inline constexpr const char* kAnyVehiclePartition = "og_vehicle*";
inline std::string vehicle_partition(int vehicle_1based) {
  return "og_vehicle" + std::to_string(vehicle_1based);
}

class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Participant {
 public:
  Participant(const DdsOptions& opt, const std::string& name);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  // Endpoints in a partition (see vehicle_partition, kWorldPartition).
  fdds::DataWriter* make_writer(TopicKind t, const std::string& partition,
                                fdds::DataWriterListener* l = nullptr);
  fdds::DataReader* make_reader(TopicKind t, const std::string& partition,
                                fdds::DataReaderListener* l = nullptr);
  // The same with a history of `depth` samples per instance instead of the
  // topic's: an observer that must see every sample of a keep-last-1 topic
  // (og_bridge on og/state) even when it takes them a few samples late.
  fdds::DataReader* make_reader(TopicKind t, const std::string& partition,
                                fdds::DataReaderListener* l, int depth);

  fdds::DomainParticipant* raw() { return participant_; }

  // Sizes the endpoints made from now on for a scenario of this many
  // vehicles and subgames (resource_limits); until then, for kMaxVehicles
  // and kMaxSharedSubgames.
  void size_for(int vehicles, int subgames = kMaxSharedSubgames) {
    vehicles_ = vehicles;
    subgames_ = subgames;
    keys_->vehicles = vehicles;
    keys_->subgames = subgames;
  }

  // Deletes every reader, writer, publisher, subscriber and topic. An owner
  // of listeners calls this before its listeners die, so that no reader
  // calls into a destroyed listener. Idempotent; the destructor calls it too.
  void delete_entities();

  // The QoS a topic's endpoints use: the XML profile of that name when a
  // profiles file is loaded and has it, else the built-in default.
  fdds::DataWriterQos writer_qos(TopicKind t) const;
  fdds::DataReaderQos reader_qos(TopicKind t) const;

 private:
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher(const std::string& partition);
  fdds::Subscriber* subscriber(const std::string& partition);

  fdds::Publisher* publisher_ = nullptr;  // default partition: QoS profile look-ups
  fdds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, fdds::Publisher*> publishers_;
  std::map<std::string, fdds::Subscriber*> subscribers_;
  std::vector<fdds::Topic*> topics_;
  bool have_profiles_ = false;
  int vehicles_ = kMaxVehicles;
  int subgames_ = kMaxSharedSubgames;
  std::shared_ptr<KeyBounds> keys_ = std::make_shared<KeyBounds>();
};

// A condition a process waits on; every reader listener bumps it.
class Wakeup {
 public:
  void bump() {
    {
      std::lock_guard<std::mutex> g(m_);
      ++events_;
    }
    cv_.notify_all();
  }

  // Waits until pred() holds or the deadline passes; returns pred(). pred is
  // called without the lock held (it may take samples from readers), on
  // every event and at least every kPoll, so a condition no reader signals
  // (a stop signal) is seen within kPoll.
  static constexpr std::chrono::milliseconds kPoll{100};
  template <class TimePoint, class Pred>
  bool wait_until(const TimePoint& deadline, Pred pred) {
    for (;;) {
      unsigned long seen;
      {
        std::lock_guard<std::mutex> g(m_);
        seen = events_;
      }
      if (pred()) return true;
      const auto now = TimePoint::clock::now();
      if (now >= deadline) return pred();
      const auto until = deadline - now > kPoll ? now + kPoll : deadline;
      std::unique_lock<std::mutex> lk(m_);
      cv_.wait_until(lk, until, [&] { return events_ != seen; });
    }
  }

 private:
  std::mutex m_;
  std::condition_variable cv_;
  unsigned long events_ = 0;
};

// A reader listener: wakes the process and keeps the matched-writer and
// alive-writer counts of its reader.
class Notifier : public fdds::DataReaderListener {
 public:
  explicit Notifier(Wakeup& w) : wake_(w) {}
  void on_data_available(fdds::DataReader*) override { wake_.bump(); }
  void on_subscription_matched(fdds::DataReader*,
                               const fdds::SubscriptionMatchedStatus& s) override {
    matched_ = s.current_count;
    if (s.current_count > 0) ever_matched_ = true;
    wake_.bump();
  }
  void on_liveliness_changed(fdds::DataReader*, const fdds::LivelinessChangedStatus& s) override {
    alive_ = s.alive_count;
    ++liveliness_changes_;
    // Fast DDS 2.9 reports a killed process's writers when its participant
    // lease expires, as alive_count_change < 0 (not as not_alive); a paused
    // process that resumes comes back as alive_count_change > 0
    {
      std::lock_guard<std::mutex> g(m_);
      if (s.not_alive_count_change > 0 || s.alive_count_change < 0) {
        events_.push_back({s.last_publication_handle, false});
      } else if (s.alive_count_change > 0) {
        events_.push_back({s.last_publication_handle, true});
      }
    }
    wake_.bump();
  }
  // A writer's liveliness lost (alive = false) or (re)gained, by the handle
  // that is SampleInfo::publication_handle of its samples.
  struct LivelinessEvent {
    fdds::InstanceHandle_t writer;
    bool alive = false;
  };
  // The liveliness changes since the last call, in the order they came.
  std::vector<LivelinessEvent> take_liveliness() {
    std::lock_guard<std::mutex> g(m_);
    return std::exchange(events_, {});
  }
  int matched() const { return matched_; }
  bool ever_matched() const { return ever_matched_; }
  int alive_writers() const { return alive_; }
  unsigned long liveliness_changes() const { return liveliness_changes_; }

 private:
  Wakeup& wake_;
  std::atomic<int> matched_{0};
  std::atomic<bool> ever_matched_{false};
  std::atomic<int> alive_{0};
  std::atomic<unsigned long> liveliness_changes_{0};
  std::mutex m_;
  std::vector<LivelinessEvent> events_;
};

// A writer listener: wakes the process and keeps the matched-reader count.
class WriterNotifier : public fdds::DataWriterListener {
 public:
  explicit WriterNotifier(Wakeup& w) : wake_(w) {}
  void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& s) override {
    matched_ = s.current_count;
    wake_.bump();
  }
  int matched() const { return matched_; }

 private:
  Wakeup& wake_;
  std::atomic<int> matched_{0};
};

// Takes every valid sample waiting in a reader.
template <class T>
std::vector<T> take_all(fdds::DataReader* r, std::vector<fdds::SampleInfo>* infos = nullptr) {
  std::vector<T> out;
  T sample;
  fdds::SampleInfo info;
  while (r->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
    if (!info.valid_data) continue;
    out.push_back(sample);
    if (infos) infos->push_back(info);
  }
  return out;
}

// Takes every sample waiting in a reader; `gone` receives the instances
// whose writers left or died (not-alive instance states), by handle.
template <class T>
std::vector<T> take_all(fdds::DataReader* r, std::vector<fdds::SampleInfo>& infos,
                        std::vector<fdds::InstanceHandle_t>& gone) {
  std::vector<T> out;
  T sample;
  fdds::SampleInfo info;
  while (r->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
    if (info.valid_data) {
      out.push_back(sample);
      infos.push_back(info);
    } else if (info.instance_state != fdds::ALIVE_INSTANCE_STATE) {
      gone.push_back(info.instance_handle);
    }
  }
  return out;
}

}  // namespace og::dds
