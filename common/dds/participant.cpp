#include "dds/participant.hpp"

#include <algorithm>
#include <cstdlib>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <filesystem>
#include <memory>
#include <sstream>
#include <type_traits>

#include <fastdds/dds/log/Log.hpp>
#include <iostream>

#include "opinion_gamePubSubTypes.h"
#include "util/files.hpp"
#include "util/log_limit.hpp"

namespace og::dds {

namespace rtps = eprosima::fastrtps::rtps;

const char* topic_name(TopicKind t) {
  switch (t) {
    case TopicKind::Announce: return "og/announce";
    case TopicKind::State: return "og/state";
    case TopicKind::Control: return "og/control";
    case TopicKind::Opinion: return "og/opinion";
    case TopicKind::Solution: return "og/solution";
  }
  return "";
}

const char* qos_profile_name(TopicKind t, bool writer) {
  switch (t) {
    case TopicKind::Announce: return writer ? "og_announce_writer" : "og_announce_reader";
    case TopicKind::State: return writer ? "og_state_writer" : "og_state_reader";
    case TopicKind::Control: return writer ? "og_control_writer" : "og_control_reader";
    case TopicKind::Opinion: return writer ? "og_opinion_writer" : "og_opinion_reader";
    case TopicKind::Solution: return writer ? "og_solution_writer" : "og_solution_reader";
  }
  return "";
}

namespace {

// A sample is written by someone else: its bytes may be anything. The code
// fastddsgen generates catches only a buffer overrun while deserialising; any
// other Fast CDR exception (a bool byte that is not 0 or 1, a sequence longer
// than its bound) would escape the reader's take and end the process. This
// wrapper turns every failure into a refused sample, which Fast DDS drops.
//
// It also decides the instance a reader files a sample under. A writer sends
// no key hash (our readers ask for no inline QoS), so Fast DDS 2.9 computes
// the key itself when the sample arrives: it deserialises the payload into
// one scratch object per reader, ignores whether that failed, and takes the
// key of whatever the object then holds, i.e. the key of the last good
// sample, or of a half-read one (DataReaderHistory, compute_key_for_change).
// A malformed opinion thus landed in the real vehicle's instance, where a
// stream of them pushed the real opinions out of its keep-last history
// before the process took them; and one whose key field was read but wrong
// (or a well-formed sample about a vehicle the scenario lacks) took an
// instance of its own, until the reader's instances ran out and the real
// vehicle's sample was refused for good: the world then never saw an
// agent's first opinion and never started. Here a sample that does not
// deserialise, or whose key names nothing the scenario has, is filed under
// one reserved key (KeyRule::refuse), whose instance every reader has beside
// the scenario's (resource_limits): such samples push out only each other,
// and are dropped when taken (or refused by the referee or the agent core).
template <class Msg>
struct KeyRule;
template <>
struct KeyRule<og_msgs::Opinion> {  // keyed by vehicle (1-based)
  static bool valid(const og_msgs::Opinion& m, const KeyBounds& b) {
    return m.vehicle() >= 1 && m.vehicle() <= static_cast<std::uint32_t>(b.vehicles.load());
  }
  static void refuse(og_msgs::Opinion& m) {
    m = og_msgs::Opinion();
    m.vehicle(kRefusedKey);
  }
};
template <>
struct KeyRule<og_msgs::VehicleControl> {  // keyed by vehicle (1-based)
  static bool valid(const og_msgs::VehicleControl& m, const KeyBounds& b) {
    return m.vehicle() >= 1 && m.vehicle() <= static_cast<std::uint32_t>(b.vehicles.load());
  }
  static void refuse(og_msgs::VehicleControl& m) {
    m = og_msgs::VehicleControl();
    m.vehicle(kRefusedKey);
  }
};
template <>
struct KeyRule<og_msgs::SubgameSolution> {  // keyed by subgame (0-based)
  static bool valid(const og_msgs::SubgameSolution& m, const KeyBounds& b) {
    return m.subgame() < static_cast<std::uint32_t>(b.subgames.load());
  }
  static void refuse(og_msgs::SubgameSolution& m) {
    m = og_msgs::SubgameSolution();
    m.subgame(kRefusedKey);
  }
};
template <>
struct KeyRule<og_msgs::AgentAnnouncement> {  // keyed by agent id: any but ""
  static bool valid(const og_msgs::AgentAnnouncement& m, const KeyBounds&) {
    return m.agent_id().size() > 0;
  }
  static void refuse(og_msgs::AgentAnnouncement& m) { m = og_msgs::AgentAnnouncement(); }
};
template <>
struct KeyRule<og_msgs::WorldState> {  // keyed by world id: any but ""
  static bool valid(const og_msgs::WorldState& m, const KeyBounds&) {
    return m.world_id().size() > 0;
  }
  static void refuse(og_msgs::WorldState& m) { m = og_msgs::WorldState(); }
};

template <class Generated, class Msg>
class Guarded : public Generated {
 public:
  explicit Guarded(std::shared_ptr<const KeyBounds> bounds) : bounds_(std::move(bounds)) {}
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    bool ok = false;
    try {
      ok = Generated::deserialize(payload, data);
    } catch (const std::exception&) {
      ok = false;
    }
    if (!ok) KeyRule<Msg>::refuse(*static_cast<Msg*>(data));
    return ok;
  }
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle,
              bool force_md5) override {
    // the generated getKey writes into a buffer of the type object, which
    // every reader and writer of the topic in this process shares (the
    // receive thread computes keys while the process writes)
    std::lock_guard<std::mutex> g(key_mutex_);
    if (KeyRule<Msg>::valid(*static_cast<const Msg*>(data), *bounds_)) {
      return Generated::getKey(data, handle, force_md5);
    }
    Msg refused;
    KeyRule<Msg>::refuse(refused);
    return Generated::getKey(&refused, handle, force_md5);
  }

 private:
  std::shared_ptr<const KeyBounds> bounds_;
  std::mutex key_mutex_;
};

}  // namespace

fdds::TypeSupport type_support(TopicKind t, std::shared_ptr<const KeyBounds> bounds) {
  switch (t) {
    case TopicKind::Announce:
      return fdds::TypeSupport(
          new Guarded<og_msgs::AgentAnnouncementPubSubType, og_msgs::AgentAnnouncement>(bounds));
    case TopicKind::State:
      return fdds::TypeSupport(
          new Guarded<og_msgs::WorldStatePubSubType, og_msgs::WorldState>(bounds));
    case TopicKind::Control:
      return fdds::TypeSupport(
          new Guarded<og_msgs::VehicleControlPubSubType, og_msgs::VehicleControl>(bounds));
    case TopicKind::Opinion:
      return fdds::TypeSupport(new Guarded<og_msgs::OpinionPubSubType, og_msgs::Opinion>(bounds));
    case TopicKind::Solution:
      return fdds::TypeSupport(
          new Guarded<og_msgs::SubgameSolutionPubSubType, og_msgs::SubgameSolution>(bounds));
  }
  return {};
}

int history_depth(TopicKind t, bool reader) {
  switch (t) {
    case TopicKind::Announce:  // the newest sample, kept for late joiners
    case TopicKind::State: return 1;
    case TopicKind::Control:
    case TopicKind::Opinion: return reader ? kReaderDepth : 8;
    case TopicKind::Solution:  // this step's and the next (an agent a step ahead)
      return 2;
  }
  return 1;
}

fdds::ResourceLimitsQosPolicy resource_limits(TopicKind t, int vehicles, int subgames,
                                              bool reader) {
  fdds::ResourceLimitsQosPolicy r;
  switch (t) {
    case TopicKind::Announce: r.max_instances = kAgentsPerVehicle; break;
    case TopicKind::State: r.max_instances = kWorldsPerDomain; break;
    case TopicKind::Control:  // keyed by vehicle
    case TopicKind::Opinion: r.max_instances = std::max(1, vehicles); break;
    case TopicKind::Solution:  // keyed by subgame
      r.max_instances = std::max(1, subgames);
      break;
  }
  // a reader's instance for the samples it refuses (KeyRule in participant.cpp)
  if (reader) r.max_instances += kRefusedInstances;
  const int depth = history_depth(t, reader);
  r.max_samples_per_instance = depth;
  r.max_samples = r.max_instances * depth;
  r.allocated_samples = std::min(r.max_samples, 16);
  return r;
}

namespace {

// Built-in QoS (model of deploy/dds/profiles.xml, which may override it):
// every topic reliable; state and announcements keep the last sample for
// late joiners; opinions keep theirs so a restarted agent recovers its own.
// The state writer's heartbeat period: a reader that joins late (or of
// another vendor, which waits for a heartbeat before it asks for the
// transient-local sample) gets the state within 0.1 s, not Fast DDS's 3 s.
const eprosima::fastrtps::Duration_t kStateHeartbeat(0, 100000000);

template <class Qos>
void default_qos(TopicKind t, Qos& q) {
  constexpr bool writer = std::is_same_v<Qos, fdds::DataWriterQos>;
  fdds::DurabilityQosPolicy& dur = q.durability();
  fdds::LivelinessQosPolicy& live = q.liveliness();
  q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = history_depth(t, !writer);
  if constexpr (writer) {
    if (t == TopicKind::State) q.reliable_writer_qos().times.heartbeatPeriod = kStateHeartbeat;
  }
  switch (t) {
    case TopicKind::Announce:  // announcements and state: the newest sample, kept
    case TopicKind::State:
      dur.kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
      live.kind = fdds::AUTOMATIC_LIVELINESS_QOS;
      live.lease_duration = eprosima::fastrtps::Duration_t(2, 0);
      live.announcement_period = eprosima::fastrtps::Duration_t(0, 500000000);
      break;
    case TopicKind::Control: dur.kind = fdds::VOLATILE_DURABILITY_QOS; break;
    case TopicKind::Opinion: dur.kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS; break;
    case TopicKind::Solution:
      // a solution is of use within its step only; a sample's bound (about
      // 260 KB) is far above its usual size (10-20 KB): allocate what comes
      dur.kind = fdds::VOLATILE_DURABILITY_QOS;
      q.endpoint().history_memory_policy =
          eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
      break;
  }
}

void split_host_port(const std::string& s, std::string& host, int& port) {
  const auto c = s.rfind(':');
  host = c == std::string::npos ? s : s.substr(0, c);
  port = c == std::string::npos ? 11811 : std::stoi(s.substr(c + 1));
}

// DDS Security (deploy/security/make_security.sh writes this layout):
//   DIR/ca.pem                   identity CA and permissions CA
//   DIR/governance.p7s           governance document signed by the CA
//   DIR/NAME/cert.pem, key.pem   the identity NAME
//   DIR/NAME/permissions.p7s     its permissions signed by the CA
constexpr std::uint32_t kSecureSocketBuffer = 4u << 20;  // bursts overflow 208 KB (measured)
constexpr std::uint32_t kSocketBuffer = kSecureSocketBuffer;

void add_security(fdds::DomainParticipantQos& qos, const DdsOptions& opt) {
  namespace fs = std::filesystem;
  using DP = rtps::DiscoveryProtocol_t;
  const DP protocol = qos.wire_protocol().builtin.discovery_config.discoveryProtocol;
  const char* env_ds = std::getenv("ROS_DISCOVERY_SERVER");
  std::string via;
  if (!opt.discovery_server.empty()) {
    via = "--discovery-server " + opt.discovery_server;
  } else if (env_ds && *env_ds) {
    via = std::string("ROS_DISCOVERY_SERVER=") + env_ds;
  } else if (protocol == DP::CLIENT || protocol == DP::SUPER_CLIENT || protocol == DP::SERVER ||
             protocol == DP::BACKUP) {
    via = "participant profile '" + opt.participant_profile + "'";
  }
  if (!via.empty()) {
    throw DdsError(
        "DDS Security cannot be combined with a discovery server in Fast DDS 2.9.1 (an "
        "assertion in its security manager; fixed only in later releases), asked for by " +
        via + ": use multicast discovery (--lan) or unicast initial peers (--peers) with --secure");
  }
  if (opt.identity.empty()) throw DdsError("--secure needs an identity (--identity NAME)");
  std::error_code ec;
  const fs::path dir = fs::absolute(opt.secure_dir, ec);
  if (ec || !fs::is_directory(dir)) {
    throw DdsError("DDS Security directory '" + opt.secure_dir + "' not found");
  }
  const fs::path id = dir / opt.identity;
  auto file = [&](const fs::path& p) {
    const fs::path c = fs::weakly_canonical(p, ec);
    if (!fs::is_regular_file(c, ec)) {
      throw DdsError("DDS Security file missing: " + p.string() + " (identity '" + opt.identity +
                     "' in " + dir.string() + "; make it with deploy/security/make_security.sh)");
    }
    try {
      check_file_size(c.string(), kMaxDdsFileBytes, "DDS Security");
    } catch (const FileError& e) {
      throw DdsError(e.what());
    }
    return "file://" + c.string();
  };
  const std::string ca = file(dir / "ca.pem");
  const std::string governance = file(dir / "governance.p7s");
  const std::string cert = file(id / "cert.pem");
  const std::string key = file(id / "key.pem");
  const std::string permissions = file(id / "permissions.p7s");
  auto& props = qos.properties().properties();
  auto set = [&](const std::string& name, const std::string& value) {
    for (auto& p : props) {
      if (p.name() == name) {
        p.value(value);
        return;
      }
    }
    props.emplace_back(name, value);
  };
  set("dds.sec.auth.plugin", "builtin.PKI-DH");
  set("dds.sec.auth.builtin.PKI-DH.identity_ca", ca);
  set("dds.sec.auth.builtin.PKI-DH.identity_certificate", cert);
  set("dds.sec.auth.builtin.PKI-DH.private_key", key);
  set("dds.sec.access.plugin", "builtin.Access-Permissions");
  set("dds.sec.access.builtin.Access-Permissions.permissions_ca", ca);
  set("dds.sec.access.builtin.Access-Permissions.governance", governance);
  set("dds.sec.access.builtin.Access-Permissions.permissions", permissions);
  set("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
  // Transports: UDP only, with 4 MiB socket buffers. Secure traffic comes in
  // bursts (every pair of participants runs a handshake and exchanges keys at
  // start) that overflow the default 208 KB socket buffers and, over shared
  // memory, the segment ("Buffer is being invalidated, segment_size may be
  // insufficient": samples lost, the best-effort handshake messages among
  // them). Loopback UDP is no slower on one host. (An occasional pair of
  // secure participants that never matches remains with Fast DDS 2.9.1 even
  // so: deploy/security/README.md, "Known issue".)
  auto& tr = qos.transport();
  tr.send_socket_buffer_size = kSecureSocketBuffer;
  tr.listen_socket_buffer_size = kSecureSocketBuffer;
  namespace ft = eprosima::fastdds::rtps;
  if (tr.use_builtin_transports) {
    // builtin = UDPv4 on every interface plus shared memory: UDPv4 alone
    tr.use_builtin_transports = false;
    tr.user_transports.push_back(std::make_shared<ft::UDPv4TransportDescriptor>());
  }
  auto& ut = tr.user_transports;
  ut.erase(std::remove_if(ut.begin(), ut.end(),
                          [](const auto& t) {
                            return dynamic_cast<ft::SharedMemTransportDescriptor*>(t.get()) !=
                                   nullptr;
                          }),
           ut.end());
  if (ut.empty()) {  // a profile with shared memory only: this host over loopback UDP
    auto udp = std::make_shared<ft::UDPv4TransportDescriptor>();
    udp->interfaceWhiteList.emplace_back("127.0.0.1");
    ut.push_back(udp);
  }
  for (auto& t : ut) {
    if (auto* sock = dynamic_cast<ft::SocketTransportDescriptor*>(t.get())) {
      sock->sendBufferSize = std::max(sock->sendBufferSize, kSecureSocketBuffer);
      sock->receiveBufferSize = std::max(sock->receiveBufferSize, kSecureSocketBuffer);
    }
  }
}

}  // namespace

namespace {

// Fast DDS logs an error line per refused sample (an oversize payload, say):
// a flood of them would flood the log beside the record. Its log goes
// through this consumer, which writes at most LogLimit's lines a second to
// stderr and says how many it left out.
class LimitedLogConsumer : public fdds::LogConsumer {
 public:
  void Consume(const fdds::Log::Entry& e) override {
    int left_out = 0;
    const bool log = limit_.allow(&left_out);
    if (left_out > 0) {
      std::cerr << "[Fast DDS] " << left_out << " more log lines in the last second, not shown\n";
    }
    if (!log) return;
    std::cerr << e.timestamp << " [Fast DDS " << (e.kind == fdds::Log::Error ? "error" : "warning")
              << "] " << (e.context.category ? e.context.category : "") << ": " << e.message
              << "\n";
  }

 private:
  LogLimit limit_;  // called on Fast DDS's one logging thread
};

void install_log_limit() {
  static const bool installed = [] {
    fdds::Log::ClearConsumers();
    fdds::Log::RegisterConsumer(std::make_unique<LimitedLogConsumer>());
    return true;
  }();
  (void)installed;
}

}  // namespace

Participant::Participant(const DdsOptions& opt, const std::string& name) {
  install_log_limit();
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  if (!opt.profiles_file.empty()) {
    try {
      check_file_size(opt.profiles_file, kMaxDdsFileBytes, "Fast DDS profiles");
    } catch (const FileError& e) {
      throw DdsError(e.what());
    }
    if (factory->load_XML_profiles_file(opt.profiles_file) != ReturnCode_t::RETCODE_OK) {
      throw DdsError("cannot load Fast DDS profiles file '" + opt.profiles_file + "'");
    }
    have_profiles_ = true;
  }
  fdds::DomainParticipantQos qos = factory->get_default_participant_qos();
  if (!opt.participant_profile.empty()) {
    if (!have_profiles_ || factory->get_participant_qos_from_profile(
                               opt.participant_profile, qos) != ReturnCode_t::RETCODE_OK) {
      throw DdsError("participant profile '" + opt.participant_profile + "' not found in '" +
                     opt.profiles_file + "'");
    }
  } else if (!opt.lan && opt.discovery_server.empty() && opt.peers.empty()) {
    // this host only: loopback UDP. No shared memory: a process restarted
    // after a SIGKILL may take the dead one's port, whose stale segment
    // Fast DDS only gives up after a second's health check, and a restarted
    // agent must rejoin faster than that (loopback UDP is as fast here).
    auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
    udp->interfaceWhiteList.emplace_back("127.0.0.1");
    // 4 MiB socket buffers (the kernel caps them at net.core.rmem_max): a
    // flood from another process on this host fills the default 208 KB in
    // a few milliseconds, and the kernel then drops the honest samples too
    udp->receiveBufferSize = kSocketBuffer;
    udp->sendBufferSize = kSocketBuffer;
    qos.transport().user_transports.push_back(udp);
    qos.transport().use_builtin_transports = false;
  }
  qos.name(name);
  // Quick discovery (a restarted agent rejoins within a second) and a short
  // participant lease: a killed process is unmatched, and its agent known to
  // be gone, within 2 s (Fast DDS 2.9 detects a dead writer by its
  // participant's lease, whatever the writer's liveliness lease says).
  auto& disc = qos.wire_protocol().builtin.discovery_config;
  disc.initial_announcements.count = 10;
  disc.initial_announcements.period = eprosima::fastrtps::Duration_t(0, 50000000);
  disc.leaseDuration = eprosima::fastrtps::Duration_t(2, 0);
  disc.leaseDuration_announcementperiod = eprosima::fastrtps::Duration_t(0, 400000000);
  if (!opt.peers.empty()) {
    std::stringstream ss(opt.peers);
    std::string ip;
    while (std::getline(ss, ip, ',')) {
      rtps::Locator_t loc;
      rtps::IPLocator::setIPv4(loc, ip);
      qos.wire_protocol().builtin.initialPeersList.push_back(loc);
    }
  }
  if (!opt.discovery_server.empty()) {
    std::string host;
    int port = 11811;
    split_host_port(opt.discovery_server, host, port);
    rtps::RemoteServerAttributes server;
    server.ReadguidPrefix("44.53.00.5f.45.50.52.4f.53.49.4d.41");  // `fastdds discovery -i 0`
    rtps::Locator_t loc;
    rtps::IPLocator::setIPv4(loc, host);
    loc.port = static_cast<uint32_t>(port);
    server.metatrafficUnicastLocatorList.push_back(loc);
    disc.discoveryProtocol = rtps::DiscoveryProtocol_t::CLIENT;
    disc.m_DiscoveryServers.push_back(server);
  }
  if (!opt.secure_dir.empty()) add_security(qos, opt);
  participant_ = factory->create_participant(opt.domain, qos);
  if (!participant_) {
    throw DdsError("cannot create the DDS participant '" + name + "'" +
                   (opt.secure_dir.empty()
                        ? std::string()
                        : " with DDS Security (identity '" + opt.identity + "' in " +
                              opt.secure_dir + "): see the Fast DDS SECURITY errors above"));
  }
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  for (TopicKind t : {TopicKind::Announce, TopicKind::State, TopicKind::Control, TopicKind::Opinion,
                      TopicKind::Solution}) {
    fdds::TypeSupport ts = type_support(t, keys_);
    ts.register_type(participant_);
    topics_.push_back(
        participant_->create_topic(topic_name(t), ts.get_type_name(), fdds::TOPIC_QOS_DEFAULT));
    if (!topics_.back()) throw DdsError(std::string("cannot create topic ") + topic_name(t));
  }
}

void Participant::delete_entities() {
  if (!participant_) return;
  participant_->delete_contained_entities();
  publishers_.clear();
  subscribers_.clear();
  topics_.clear();
  publisher_ = nullptr;
  subscriber_ = nullptr;
}

Participant::~Participant() {
  if (participant_) {
    delete_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
}

namespace {

// The built-in QoS of a topic's endpoint, replaced by the XML profile of the
// same name when a profiles file is loaded and has it.
// A bound from a profiles file may be tighter than the scenario's sizing,
// never looser (nor unlimited).
void tighten(fdds::ResourceLimitsQosPolicy& have, const fdds::ResourceLimitsQosPolicy& bound) {
  auto lim = [](int32_t& v, int32_t b) { v = v <= 0 ? b : std::min(v, b); };
  lim(have.max_instances, bound.max_instances);
  lim(have.max_samples_per_instance, bound.max_samples_per_instance);
  lim(have.max_samples, bound.max_samples);
  have.allocated_samples = std::min(have.allocated_samples, have.max_samples);
}

template <class Qos, class Lookup>
Qos endpoint_qos(Qos q, TopicKind t, bool writer, bool have_profiles, int vehicles, int subgames,
                 Lookup lookup) {
  default_qos(t, q);
  const fdds::ResourceLimitsQosPolicy bound = resource_limits(t, vehicles, subgames, !writer);
  q.resource_limits() = bound;
  Qos from_file;
  if (have_profiles && lookup(qos_profile_name(t, writer), from_file) == ReturnCode_t::RETCODE_OK) {
    q = from_file;
    tighten(q.resource_limits(), bound);
  }
  return q;
}

}  // namespace

fdds::DataWriterQos Participant::writer_qos(TopicKind t) const {
  return endpoint_qos(fdds::DataWriterQos(fdds::DATAWRITER_QOS_DEFAULT), t, true, have_profiles_,
                      vehicles_, subgames_, [this](const std::string& n, fdds::DataWriterQos& q) {
                        return publisher_->get_datawriter_qos_from_profile(n, q);
                      });
}

fdds::DataReaderQos Participant::reader_qos(TopicKind t) const {
  return endpoint_qos(fdds::DataReaderQos(fdds::DATAREADER_QOS_DEFAULT), t, false, have_profiles_,
                      vehicles_, subgames_, [this](const std::string& n, fdds::DataReaderQos& q) {
                        return subscriber_->get_datareader_qos_from_profile(n, q);
                      });
}

fdds::Publisher* Participant::publisher(const std::string& partition) {
  auto it = publishers_.find(partition);
  if (it != publishers_.end()) return it->second;
  fdds::PublisherQos q = fdds::PUBLISHER_QOS_DEFAULT;
  q.partition().push_back(partition.c_str());
  fdds::Publisher* p = participant_->create_publisher(q);
  if (!p) throw DdsError("cannot create a publisher in partition " + partition);
  return publishers_[partition] = p;
}

fdds::Subscriber* Participant::subscriber(const std::string& partition) {
  auto it = subscribers_.find(partition);
  if (it != subscribers_.end()) return it->second;
  fdds::SubscriberQos q = fdds::SUBSCRIBER_QOS_DEFAULT;
  q.partition().push_back(partition.c_str());
  fdds::Subscriber* s = participant_->create_subscriber(q);
  if (!s) throw DdsError("cannot create a subscriber in partition " + partition);
  return subscribers_[partition] = s;
}

fdds::DataWriter* Participant::make_writer(TopicKind t, const std::string& partition,
                                           fdds::DataWriterListener* l) {
  auto* w = publisher(partition)->create_datawriter(topics_[static_cast<int>(t)], writer_qos(t), l);
  if (!w) throw DdsError(std::string("cannot create a writer on ") + topic_name(t));
  return w;
}

fdds::DataReader* Participant::make_reader(TopicKind t, const std::string& partition,
                                           fdds::DataReaderListener* l) {
  auto* r =
      subscriber(partition)->create_datareader(topics_[static_cast<int>(t)], reader_qos(t), l);
  if (!r) throw DdsError(std::string("cannot create a reader on ") + topic_name(t));
  return r;
}

fdds::DataReader* Participant::make_reader(TopicKind t, const std::string& partition,
                                           fdds::DataReaderListener* l, int depth) {
  fdds::DataReaderQos q = reader_qos(t);
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = depth;
  fdds::ResourceLimitsQosPolicy& r = q.resource_limits();
  r.max_samples_per_instance = depth;
  r.max_samples = r.max_instances * depth;
  r.allocated_samples = std::min(r.max_samples, 16);
  auto* reader = subscriber(partition)->create_datareader(topics_[static_cast<int>(t)], q, l);
  if (!reader) throw DdsError(std::string("cannot create a reader on ") + topic_name(t));
  return reader;
}

}  // namespace og::dds
