// og_garbage: a test publisher of malformed samples. It joins a domain (this
// host, loopback, no security) with its own types registered under the
// contract's type names, so that its writers match the world's and the
// agents' readers, and writes bytes that no correct writer produces: a bool
// byte of 2, a sequence longer than its bound, a truncated sample. A reader
// must drop them; the process must not end.
//
//   og_garbage --domain N --vehicle K --seconds S [--period-ms P] [--report FILE]
//
// Report (JSON): per topic the samples written and the remote readers
// matched at most.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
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
#include <nlohmann/json.hpp>
#include <thread>
#include <vector>

namespace {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
using Bytes = std::vector<std::uint8_t>;
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

// A type that carries prepared bytes, registered under another type's name.
class RawType : public fdds::TopicDataType {
 public:
  explicit RawType(const char* name) {
    setName(name);
    m_typeSize = 4096;
    m_isGetKeyDefined = true;  // the contract's types are keyed
  }
  bool serialize(void* data, rtps::SerializedPayload_t* payload) override {
    const Bytes& b = *static_cast<Bytes*>(data);
    if (b.size() > payload->max_size) return false;
    std::memcpy(payload->data, b.data(), b.size());
    payload->length = static_cast<std::uint32_t>(b.size());
    return true;
  }
  bool deserialize(rtps::SerializedPayload_t*, void*) override { return false; }
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    const auto n = static_cast<std::uint32_t>(static_cast<Bytes*>(data)->size());
    return [n] { return n; };
  }
  void* createData() override { return new Bytes(); }
  void deleteData(void* data) override { delete static_cast<Bytes*>(data); }
  bool getKey(void* data, rtps::InstanceHandle_t* h, bool) override {
    const Bytes& b = *static_cast<Bytes*>(data);
    for (std::size_t i = 0; i < 16; ++i) h->value[i] = i < b.size() ? b[b.size() - 1 - i] : 0;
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

class Matches : public fdds::DataWriterListener {
 public:
  void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& s) override {
    max_ = std::max(max_.load(), s.current_count);
  }
  std::atomic<int> max_{0};
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"opinion-game malformed-sample publisher (tests only)"};
  int domain = 0, vehicle = 1, period_ms = 5;
  double seconds = 10.0;
  std::string report;
  app.add_option("--domain", domain)->check(CLI::Range(0, 232));
  app.add_option("--vehicle", vehicle, "publish in og_vehicle<K>")->check(CLI::Range(1, 64));
  app.add_option("--seconds", seconds)->check(CLI::Range(0.1, 600.0));
  app.add_option("--period-ms", period_ms)->check(CLI::Range(1, 10000));
  app.add_option("--report", report);
  CLI11_PARSE(app, argc, argv);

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
  fdds::PublisherQos pq = fdds::PUBLISHER_QOS_DEFAULT;
  pq.partition().push_back(("og_vehicle" + std::to_string(vehicle)).c_str());
  fdds::Publisher* pub = p->create_publisher(pq);
  fdds::PublisherQos wpq = fdds::PUBLISHER_QOS_DEFAULT;
  wpq.partition().push_back("og_world");
  fdds::Publisher* world_pub = p->create_publisher(wpq);

  // each topic: its malformed samples
  struct Out {
    const char* topic;
    const char* type;
    std::vector<Bytes> samples;
    fdds::DataWriter* w = nullptr;
    Matches m;
    long written = 0;
  };
  std::vector<std::unique_ptr<Out>> outs;
  auto add = [&](const char* topic, const char* type, std::vector<Bytes> samples) {
    auto o = std::make_unique<Out>();
    o->topic = topic;
    o->type = type;
    o->samples = std::move(samples);
    outs.push_back(std::move(o));
  };
  {
    // Opinion: agent_id, vehicle, episode, step, then modelled = 2
    Cdr bad_bool;
    bad_bool.str("garbage");
    bad_bool.u32(static_cast<std::uint32_t>(vehicle));
    bad_bool.u64(1);
    bad_bool.u32(1);
    bad_bool.byte(2);
    // a z of 1000 entries (the bound is 16)
    Cdr long_seq;
    long_seq.str("garbage");
    long_seq.u32(static_cast<std::uint32_t>(vehicle));
    long_seq.u64(1);
    long_seq.u32(1);
    long_seq.byte(0);
    long_seq.u32(1000);
    for (int i = 0; i < 1000; ++i) long_seq.u64(0);
    // cut off after the agent id
    Cdr cut;
    cut.str("garbage");
    add("og/opinion", "og_msgs::Opinion", {bad_bool.b, long_seq.b, cut.b});
  }
  {
    // AgentAnnouncement: id, vehicle, kind, policy, digest, version, then
    // publishes_opinion = 7
    Cdr a;
    a.str("garbage");
    a.u32(static_cast<std::uint32_t>(vehicle));
    a.u32(0);
    a.u32(0);
    a.str("0123456789abcdef");
    a.str("x");
    a.byte(7);
    add("og/announce", "og_msgs::AgentAnnouncement", {a.b});
  }
  {
    // VehicleControl: id, vehicle, episode, step, accel, steer, plan_ms, fallback = 9
    Cdr c;
    c.str("garbage");
    c.u32(static_cast<std::uint32_t>(vehicle));
    c.u64(1);
    c.u32(1);
    c.u64(0);
    c.u64(0);
    c.u64(0);
    c.byte(9);
    add("og/control", "og_msgs::VehicleControl", {c.b});
  }
  {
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
    add("og/state", "og_msgs::WorldState", {w.b});
  }
  {
    // SubgameSolution: id, vehicle, episode, step, digest, subgame, no
    // options, ok = 4; and one whose xs claims 100000 doubles (bound 8192)
    Cdr a;
    a.str("garbage");
    a.u32(static_cast<std::uint32_t>(vehicle));
    a.u64(1);
    a.u32(1);
    a.str("0123456789abcdef");
    a.u32(0);
    a.u32(0);
    a.byte(4);
    Cdr big;
    big.str("garbage");
    big.u32(static_cast<std::uint32_t>(vehicle));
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
    add("og/solution", "og_msgs::SubgameSolution", {a.b, big.b});
  }
  for (auto& o : outs) {
    fdds::TypeSupport ts(new RawType(o->type));
    ts.register_type(p);
    fdds::Topic* t = p->create_topic(o->topic, o->type, fdds::TOPIC_QOS_DEFAULT);
    fdds::DataWriterQos wq = fdds::DATAWRITER_QOS_DEFAULT;
    wq.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    wq.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
    wq.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    wq.history().depth = 1;
    wq.liveliness().kind = fdds::AUTOMATIC_LIVELINESS_QOS;
    wq.liveliness().lease_duration = eprosima::fastrtps::Duration_t(2, 0);
    wq.liveliness().announcement_period = eprosima::fastrtps::Duration_t(0, 500000000);
    fdds::Publisher* in = std::strcmp(o->topic, "og/state") == 0 ? world_pub : pub;
    o->w = t ? in->create_datawriter(t, wq, &o->m) : nullptr;
    if (!o->w) {
      std::cerr << "og_garbage: cannot create a writer on " << o->topic << "\n";
      return 3;
    }
  }
  std::cerr << "og_garbage: ready (domain " << domain << ")\n";
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  std::size_t i = 0;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  while (!g_stop && std::chrono::steady_clock::now() < end) {
    for (auto& o : outs) {
      Bytes b = o->samples[i % o->samples.size()];
      if (o->w->write(&b)) ++o->written;
    }
    ++i;
    std::this_thread::sleep_for(std::chrono::milliseconds(period_ms));
  }
  nlohmann::json rep;
  for (auto& o : outs) rep[o->topic] = {{"written", o->written}, {"matched_max", o->m.max_.load()}};
  p->delete_contained_entities();
  factory->delete_participant(p);
  const std::string text = rep.dump();
  std::cout << text << std::endl;
  if (!report.empty()) std::ofstream(report) << text << '\n';
  return 0;
}
