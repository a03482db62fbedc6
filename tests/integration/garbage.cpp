// og_garbage: a test publisher of malformed samples. It joins a domain (this
// host, loopback, no security) with its own types registered under the
// contract's type names, so that its writers match the world's and the
// agents' readers, and writes bytes that no correct writer produces: a bool
// byte of 2, a sequence longer than its bound, a truncated sample. A reader
// must drop them; the process must not end.
//
//   og_garbage --domain N --vehicle K [K2 ...] --seconds S [--period-ms P]
//              [--burst B] [--topics LIST] [--opinion-kinds LIST] [--spray D]
//              [--report FILE]
//
// --vehicle: the partitions (og_vehicle<K>) it writes in, and the vehicle
// its samples claim there. --topics (default all): opinion, announce,
// control, state, solution. --opinion-kinds (default all), the opinions:
//   bad_bool  `modelled` is 2
//   long_seq  z of 1000 entries (the bound is 16)
//   cut       cut off after the agent id
//   str_huge  an agent id claiming 4 GB (lengths 2^32-1 and 4e9)
//   seq_huge  z claiming 2^31-1 and 2^32-1 entries (about vehicle K, and 41)
//   empty     no bytes at all
//   far_key   well formed, about vehicles 40..47 (no scenario has them):
//             a key a reader must not give an instance of its own
// Every period each writer writes B samples (its kinds in turn), so the
// rate is B * 1000 / P per writer and partition.
//
// --spray D: also, every period, D datagrams to each RTPS port a
// participant of the domain on this host may listen on (discovery, and the
// unicast ports of participants 0-7), each an RTPS message of this
// participant with a malformed opinion: what a process can send to the
// others without any writer of its own matched, e.g. under DDS Security,
// where it is not authenticated.
//
// Report (JSON): per topic the samples written and the remote readers
// matched at most; "spray": the datagrams sent.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <arpa/inet.h>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fstream>
#include <iostream>
#include <map>
#include <netinet/in.h>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <sys/socket.h>
#include <thread>
#include <unistd.h>
#include <vector>

namespace {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
using Bytes = std::vector<std::uint8_t>;
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

// A prepared sample: its bytes, and the instance its writer files it under
// (the writer's own bookkeeping; a reader computes the key itself).
struct Raw {
  Bytes bytes;
  std::uint8_t key = 1;
};

// A type that carries prepared bytes, registered under another type's name.
class RawType : public fdds::TopicDataType {
 public:
  explicit RawType(const char* name) {
    setName(name);
    m_typeSize = 4096;
    m_isGetKeyDefined = true;  // the contract's types are keyed
  }
  bool serialize(void* data, rtps::SerializedPayload_t* payload) override {
    const Bytes& b = static_cast<Raw*>(data)->bytes;
    if (b.size() > payload->max_size) return false;
    if (!b.empty()) std::memcpy(payload->data, b.data(), b.size());
    payload->length = static_cast<std::uint32_t>(b.size());
    return true;
  }
  bool deserialize(rtps::SerializedPayload_t*, void*) override { return false; }
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    const auto n = static_cast<std::uint32_t>(static_cast<Raw*>(data)->bytes.size());
    return [n] { return n; };
  }
  void* createData() override { return new Raw(); }
  void deleteData(void* data) override { delete static_cast<Raw*>(data); }
  bool getKey(void* data, rtps::InstanceHandle_t* h, bool) override {
    *h = rtps::InstanceHandle_t();
    h->value[15] = static_cast<Raw*>(data)->key;
    return true;
  }
};

// Little-endian CDR, aligned from the end of the 4-byte encapsulation.
struct Cdr {
  Bytes b{0x00, 0x01, 0x00, 0x00};  // CDR_LE
  void align(std::size_t n) {
    while ((b.size() - 4) % n) b.push_back(0);
  }
  void u32(std::uint32_t v) {
    align(4);
    for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void u64(std::uint64_t v) {
    align(8);
    for (int i = 0; i < 8; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void str(const std::string& s) {
    u32(static_cast<std::uint32_t>(s.size() + 1));
    b.insert(b.end(), s.begin(), s.end());
    b.push_back(0);
  }
  void byte(std::uint8_t v) { b.push_back(v); }
};

// Keeps the most readers a writer matched at once, and says every change on
// stderr ("og_garbage: og/opinion in og_vehicle1: 3 readers"), so that a
// test can wait for the readers it means to reach.
class Matches : public fdds::DataWriterListener {
 public:
  void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& s) override {
    max_ = std::max(max_.load(), s.current_count);
    std::cerr << "og_garbage: " + label + ": " + std::to_string(s.current_count) + " readers\n";
  }
  std::string label;
  std::atomic<int> max_{0};
};

// Raw RTPS messages to every port a participant of the domain may listen on
// (Fast DDS's default port mapping): a header with this participant's GUID
// prefix, a timestamp and a DATA submessage to every reader, from a writer
// nobody matched, carrying a malformed opinion.
class Spray {
 public:
  Spray(int domain, const rtps::GuidPrefix_t& prefix, int per_period) : per_period_(per_period) {
    if (per_period_ <= 0) return;
    fd_ = socket(AF_INET, SOCK_DGRAM, 0);
    const int base = 7400 + 250 * domain;
    ports_.push_back(base);  // discovery (multicast, bound to every address)
    for (int pid = 0; pid < 8; ++pid) {
      ports_.push_back(base + 10 + 2 * pid);  // discovery, unicast
      ports_.push_back(base + 11 + 2 * pid);  // user data, unicast
    }
    Bytes& m = msg_;
    for (char c : {'R', 'T', 'P', 'S'}) m.push_back(static_cast<std::uint8_t>(c));
    for (std::uint8_t b : {2, 3, 1, 15}) m.push_back(b);  // version 2.3, vendor eProsima
    m.insert(m.end(), prefix.value, prefix.value + 12);
    // INFO_TS, little endian, 8 bytes of time
    for (std::uint8_t b : {0x09, 0x01, 8, 0}) m.push_back(b);
    for (int i = 0; i < 8; ++i) m.push_back(0);
    Cdr payload;
    payload.str("garbage");
    payload.u32(1);
    payload.u64(1);
    payload.u32(1);
    payload.byte(0);
    payload.u32(0xFFFFFFFFu);  // z of 2^32-1 entries
    const std::size_t len = 20 + payload.b.size();
    // DATA, little endian with data: extra flags, octets to inline QoS (16),
    // reader ENTITYID_UNKNOWN, writer 0x00ffff02 (a user writer nobody
    // matched), sequence number (set per send), then the payload
    const Bytes data{0x15,
                     0x05,
                     static_cast<std::uint8_t>(len & 0xff),
                     static_cast<std::uint8_t>(len >> 8),
                     0,
                     0,
                     16,
                     0,
                     0,
                     0,
                     0,
                     0,
                     0,
                     0xff,
                     0xff,
                     0x02};
    m.insert(m.end(), data.begin(), data.end());
    seq_at_ = m.size();
    for (int i = 0; i < 8; ++i) m.push_back(0);
    m.insert(m.end(), payload.b.begin(), payload.b.end());
  }
  ~Spray() {
    if (fd_ >= 0) close(fd_);
  }
  void send() {
    if (fd_ < 0) return;
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    for (int k = 0; k < per_period_; ++k) {
      ++seq_;  // high 4 bytes 0, low 4 bytes the counter
      for (int i = 0; i < 4; ++i)
        msg_[seq_at_ + 4 + i] = static_cast<std::uint8_t>(seq_ >> (8 * i));
      for (int port : ports_) {
        to.sin_port = htons(static_cast<std::uint16_t>(port));
        if (sendto(fd_, msg_.data(), msg_.size(), MSG_DONTWAIT, reinterpret_cast<sockaddr*>(&to),
                   sizeof to) > 0) {
          ++sent_;
        }
      }
    }
  }
  long sent() const { return sent_; }
  int ports() const { return static_cast<int>(ports_.size()); }

 private:
  int per_period_ = 0;
  int fd_ = -1;
  std::vector<int> ports_;
  Bytes msg_;
  std::size_t seq_at_ = 0;
  std::uint32_t seq_ = 0;
  long sent_ = 0;
};

// Comma-separated names, each one of `known`; exits with status 2 otherwise.
std::set<std::string> parse_list(const std::string& what, const std::string& list,
                                 const std::vector<std::string>& known) {
  std::set<std::string> out;
  std::stringstream ss(list);
  std::string t;
  while (std::getline(ss, t, ',')) {
    if (t.empty()) continue;
    if (std::find(known.begin(), known.end(), t) == known.end()) {
      std::cerr << "og_garbage: " << what << ": unknown '" << t << "'\n";
      std::exit(2);
    }
    out.insert(t);
  }
  return out;
}

// The malformed opinions of one kind, claiming vehicle v.
std::vector<Bytes> opinions(const std::string& kind, std::uint32_t v) {
  // agent_id, vehicle, episode, step, modelled: the head of a well-formed one
  auto head = [v](Cdr& c) {
    c.str("garbage");
    c.u32(v);
    c.u64(1);
    c.u32(1);
    c.byte(0);
  };
  std::vector<Bytes> out;
  if (kind == "bad_bool") {  // modelled = 2
    Cdr c;
    c.str("garbage");
    c.u32(v);
    c.u64(1);
    c.u32(1);
    c.byte(2);
    out.push_back(c.b);
  } else if (kind == "long_seq") {  // a z of 1000 entries (the bound is 16)
    Cdr c;
    head(c);
    c.u32(1000);
    for (int i = 0; i < 1000; ++i) c.u64(0);
    out.push_back(c.b);
  } else if (kind == "cut") {  // cut off after the agent id
    Cdr c;
    c.str("garbage");
    out.push_back(c.b);
  } else if (kind == "str_huge") {  // an agent id of 4 GB, then a few bytes
    for (std::uint32_t len : {0xFFFFFFFFu, 4000000000u}) {
      Cdr c;
      c.u32(len);
      for (int i = 0; i < 16; ++i) c.byte('x');
      out.push_back(c.b);
    }
  } else if (kind == "seq_huge") {
    // z of 2^31-1 and 2^32-1 entries, about vehicle v and about vehicle 41
    // (a reader reads the key before the sequence fails)
    for (std::uint32_t about : {v, 41u}) {
      for (std::uint32_t len : {0x7FFFFFFFu, 0xFFFFFFFFu}) {
        Cdr c;
        c.str("garbage");
        c.u32(about);
        c.u64(1);
        c.u32(1);
        c.byte(0);
        c.u32(len);
        for (int i = 0; i < 4; ++i) c.u64(0);
        out.push_back(c.b);
      }
    }
  } else if (kind == "empty") {
    out.emplace_back();
  } else if (kind == "far_key") {  // well formed, about vehicles no scenario has
    for (std::uint32_t far = 40; far < 48; ++far) {
      Cdr c;
      c.str("garbage");
      c.u32(far);
      c.u64(1);
      c.u32(1);
      c.byte(0);
      c.u32(2);
      c.u64(0);
      c.u64(0);
      c.u64(0);  // attention 0.0
      c.u64(0);  // poi 0.0
      c.u32(4);  // idl_version
      out.push_back(c.b);
    }
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"opinion-game malformed-sample publisher (tests only)"};
  int domain = 0, period_ms = 5, burst = 1;
  std::vector<int> vehicles{1};
  double seconds = 10.0;
  std::string report, topics_list = "opinion,announce,control,state,solution";
  const std::vector<std::string> all_kinds{"bad_bool", "long_seq", "cut",    "str_huge",
                                           "seq_huge", "empty",    "far_key"};
  std::string kinds_list;
  for (const auto& k : all_kinds) kinds_list += (kinds_list.empty() ? "" : ",") + k;
  app.add_option("--domain", domain)->check(CLI::Range(0, 232));
  app.add_option("--vehicle", vehicles, "publish in og_vehicle<K> (one or more)")
      ->check(CLI::Range(1, 64));
  app.add_option("--seconds", seconds)->check(CLI::Range(0.1, 3600.0));
  app.add_option("--period-ms", period_ms)->check(CLI::Range(1, 10000));
  app.add_option("--burst", burst, "samples per writer and period")->check(CLI::Range(1, 10000));
  app.add_option("--topics", topics_list, "opinion, announce, control, state, solution");
  app.add_option("--opinion-kinds", kinds_list, "the malformed opinions (see the source's head)");
  int spray = 0;
  app.add_option("--spray", spray, "raw RTPS datagrams per period to every RTPS port")
      ->check(CLI::Range(0, 10000));
  app.add_option("--report", report);
  CLI11_PARSE(app, argc, argv);
  const std::set<std::string> topics =
      parse_list("--topics", topics_list, {"opinion", "announce", "control", "state", "solution"});
  const std::set<std::string> kinds = parse_list("--opinion-kinds", kinds_list, all_kinds);

  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos qos = factory->get_default_participant_qos();
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList.emplace_back("127.0.0.1");
  qos.transport().user_transports.push_back(udp);
  qos.transport().use_builtin_transports = false;
  qos.name("og_garbage");
  fdds::DomainParticipant* p = factory->create_participant(domain, qos);
  if (!p) {
    std::cerr << "og_garbage: cannot create a participant\n";
    return 3;
  }
  auto publisher = [&](const std::string& partition) {
    fdds::PublisherQos pq = fdds::PUBLISHER_QOS_DEFAULT;
    pq.partition().push_back(partition.c_str());
    return p->create_publisher(pq);
  };
  fdds::Publisher* world_pub = publisher("og_world");

  // each writer: a topic in one partition, and its malformed samples
  struct Out {
    std::string topic;
    std::vector<Bytes> samples;
    fdds::DataWriter* w = nullptr;
    Matches m;
    long written = 0;
  };
  std::vector<std::unique_ptr<Out>> outs;
  std::map<std::string, fdds::Topic*> topic_of;
  const std::map<std::string, const char*> type_of{{"og/opinion", "og_msgs::Opinion"},
                                                   {"og/announce", "og_msgs::AgentAnnouncement"},
                                                   {"og/control", "og_msgs::VehicleControl"},
                                                   {"og/state", "og_msgs::WorldState"},
                                                   {"og/solution", "og_msgs::SubgameSolution"}};
  auto add = [&](const std::string& topic, fdds::Publisher* in, std::vector<Bytes> samples) {
    if (!topic_of.count(topic)) {
      const char* type = type_of.at(topic);
      fdds::TypeSupport ts(new RawType(type));
      ts.register_type(p);
      topic_of[topic] = p->create_topic(topic, type, fdds::TOPIC_QOS_DEFAULT);
    }
    auto o = std::make_unique<Out>();
    o->topic = topic;
    o->samples = std::move(samples);
    fdds::DataWriterQos wq = fdds::DATAWRITER_QOS_DEFAULT;
    wq.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    wq.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
    wq.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    wq.history().depth = 1;
    wq.resource_limits().max_instances = 256;
    wq.resource_limits().max_samples = 256;
    wq.resource_limits().max_samples_per_instance = 1;
    wq.liveliness().kind = fdds::AUTOMATIC_LIVELINESS_QOS;
    wq.liveliness().lease_duration = eprosima::fastrtps::Duration_t(2, 0);
    wq.liveliness().announcement_period = eprosima::fastrtps::Duration_t(0, 500000000);
    fdds::Topic* t = topic_of[topic];
    o->m.label = topic + " in " + in->get_qos().partition().names().front();
    o->w = t ? in->create_datawriter(t, wq, &o->m) : nullptr;
    if (!o->w) {
      std::cerr << "og_garbage: cannot create a writer on " << topic << "\n";
      std::exit(3);
    }
    outs.push_back(std::move(o));
  };
  for (const int vehicle : vehicles) {
    fdds::Publisher* pub = publisher("og_vehicle" + std::to_string(vehicle));
    const auto v = static_cast<std::uint32_t>(vehicle);
    if (topics.count("opinion")) {
      std::vector<Bytes> all;
      for (const auto& k : all_kinds) {
        if (!kinds.count(k)) continue;
        for (auto& b : opinions(k, v)) all.push_back(std::move(b));
      }
      if (!all.empty()) add("og/opinion", pub, std::move(all));
    }
    if (topics.count("announce")) {
      // AgentAnnouncement: id, vehicle, kind, policy, digest, version, then
      // publishes_opinion = 7
      Cdr a;
      a.str("garbage");
      a.u32(v);
      a.u32(0);
      a.u32(0);
      a.str("0123456789abcdef");
      a.str("x");
      a.byte(7);
      add("og/announce", pub, {a.b});
    }
    if (topics.count("control")) {
      // VehicleControl: id, vehicle, episode, step, accel, steer, plan_ms, fallback = 9
      Cdr c;
      c.str("garbage");
      c.u32(v);
      c.u64(1);
      c.u32(1);
      c.u64(0);
      c.u64(0);
      c.u64(0);
      c.byte(9);
      add("og/control", pub, {c.b});
    }
    if (topics.count("solution")) {
      // SubgameSolution: id, vehicle, episode, step, digest, subgame, no
      // options, ok = 4; and one whose xs claims 100000 doubles (bound 8192)
      Cdr a;
      a.str("garbage");
      a.u32(v);
      a.u64(1);
      a.u32(1);
      a.str("0123456789abcdef");
      a.u32(0);
      a.u32(0);
      a.byte(4);
      Cdr big;
      big.str("garbage");
      big.u32(v);
      big.u64(1);
      big.u32(1);
      big.str("0123456789abcdef");
      big.u32(0);
      big.u32(0);
      big.byte(1);
      big.str("");
      big.u32(1);
      big.u32(15);
      big.u32(100000);
      for (int i = 0; i < 64; ++i) big.u64(0);
      add("og/solution", pub, {a.b, big.b});
    }
  }
  if (topics.count("state")) {
    // WorldState (partition og_world): world_id, episode, step, sim_time, dt,
    // digest, no vehicles, one slot whose agent_present = 3
    Cdr w;
    w.str("garbage-world");
    w.u64(1);
    w.u32(1);
    w.u64(0);
    w.u64(0);
    w.str("0123456789abcdef");
    w.u32(0);
    w.u32(1);
    w.str("");
    for (int i = 0; i < 12; ++i) w.byte(0);
    w.byte(3);
    add("og/state", world_pub, {w.b});
  }
  Spray sprayer(domain, p->guid().guidPrefix, spray);
  std::cerr << "og_garbage: ready (domain " << domain << ")\n";
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  std::size_t i = 0;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  while (!g_stop && std::chrono::steady_clock::now() < end) {
    for (int b = 0; b < burst; ++b, ++i) {
      for (auto& o : outs) {
        const std::size_t j = i % o->samples.size();
        Raw r{o->samples[j], static_cast<std::uint8_t>(1 + j)};
        if (o->w->write(&r)) ++o->written;
      }
    }
    sprayer.send();
    std::this_thread::sleep_for(std::chrono::milliseconds(period_ms));
  }
  // per topic: the samples written (every partition) and the most remote
  // readers one of its writers matched
  nlohmann::json rep;
  for (auto& o : outs) {
    auto& t = rep[o->topic];
    if (t.is_null()) t = {{"written", 0L}, {"matched_max", 0}};
    t["written"] = t["written"].get<long>() + o->written;
    t["matched_max"] = std::max(t["matched_max"].get<int>(), o->m.max_.load());
  }
  if (spray > 0) rep["spray"] = {{"sent", sprayer.sent()}, {"ports", sprayer.ports()}};
  p->delete_contained_entities();
  factory->delete_participant(p);
  const std::string text = rep.dump();
  std::cout << text << std::endl;
  if (!report.empty()) std::ofstream(report) << text << '\n';
  return 0;
}
