// deploy/dds/profiles.xml and the built-in QoS of common/dds agree, topic by
// topic, so running with or without --profiles gives the same behaviour.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <vector>

#include "dds/participant.hpp"
#include "opinion_game.h"

#include "support.hpp"

namespace og::dds {
namespace {

using test::source_path;

void expect_same(const fdds::ReliabilityQosPolicy& a, const fdds::ReliabilityQosPolicy& b) {
  EXPECT_EQ(a.kind, b.kind);
}

TEST(DdsQos, ProfilesFileMatchesBuiltInDefaults) {
  DdsOptions plain;
  plain.domain = 97;
  DdsOptions from_file = plain;
  from_file.profiles_file = source_path("deploy/dds/profiles.xml");
  Participant a(plain, "qos_builtin");
  Participant b(from_file, "qos_profiles");
  for (TopicKind t : {TopicKind::Announce, TopicKind::State, TopicKind::Control, TopicKind::Opinion,
                      TopicKind::Solution}) {
    SCOPED_TRACE(topic_name(t));
    const fdds::DataWriterQos wa = a.writer_qos(t), wb = b.writer_qos(t);
    const fdds::DataReaderQos ra = a.reader_qos(t), rb = b.reader_qos(t);
    expect_same(wa.reliability(), wb.reliability());
    expect_same(ra.reliability(), rb.reliability());
    EXPECT_EQ(wa.durability().kind, wb.durability().kind);
    EXPECT_EQ(ra.durability().kind, rb.durability().kind);
    EXPECT_EQ(wa.history().kind, wb.history().kind);
    EXPECT_EQ(wa.history().depth, wb.history().depth);
    EXPECT_EQ(ra.history().depth, rb.history().depth);
    EXPECT_EQ(wa.liveliness().kind, wb.liveliness().kind);
    EXPECT_EQ(wa.liveliness().lease_duration, wb.liveliness().lease_duration);
    EXPECT_EQ(ra.liveliness().lease_duration, rb.liveliness().lease_duration);
    EXPECT_EQ(wa.resource_limits().max_instances, wb.resource_limits().max_instances);
    EXPECT_EQ(ra.resource_limits().max_instances, rb.resource_limits().max_instances);
    EXPECT_EQ(ra.resource_limits().max_samples, rb.resource_limits().max_samples);
    EXPECT_EQ(ra.resource_limits().max_samples_per_instance,
              rb.resource_limits().max_samples_per_instance);
    EXPECT_EQ(wa.reliable_writer_qos().times.heartbeatPeriod,
              wb.reliable_writer_qos().times.heartbeatPeriod);
    // every topic is reliable; state, announcements and opinions outlive a join
    EXPECT_EQ(wb.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
    EXPECT_EQ(wb.durability().kind == fdds::TRANSIENT_LOCAL_DURABILITY_QOS,
              t != TopicKind::Control && t != TopicKind::Solution);
    EXPECT_EQ(wa.endpoint().history_memory_policy, wb.endpoint().history_memory_policy);
    EXPECT_EQ(ra.endpoint().history_memory_policy, rb.endpoint().history_memory_policy);
  }
  // a solution's bound is far above its size: nothing preallocated at the bound
  EXPECT_EQ(b.reader_qos(TopicKind::Solution).endpoint().history_memory_policy,
            eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE);
}

// Every queue and table is bounded, and sized for the scenario: a profiles
// file sized for 64 vehicles is tightened to the scenario's, never loosened.
TEST(DdsQos, EveryQueueIsBoundedAndSizedForTheScenario) {
  DdsOptions from_file;
  from_file.domain = 97;
  from_file.profiles_file = source_path("deploy/dds/profiles.xml");
  DdsOptions plain;  // the built-in QoS
  plain.domain = 97;
  for (const DdsOptions& o : {plain, from_file}) {
    Participant p(o, "qos_bounds");
    p.size_for(2, 4);
    for (TopicKind t : {TopicKind::Announce, TopicKind::State, TopicKind::Control,
                        TopicKind::Opinion, TopicKind::Solution}) {
      SCOPED_TRACE(topic_name(t));
      for (const bool reader : {true, false}) {
        const fdds::ResourceLimitsQosPolicy r =
            reader ? p.reader_qos(t).resource_limits() : p.writer_qos(t).resource_limits();
        EXPECT_GT(r.max_instances, 0);
        EXPECT_GT(r.max_samples, 0);
        EXPECT_GT(r.max_samples_per_instance, 0);
        EXPECT_LE(r.max_samples, r.max_instances * r.max_samples_per_instance);
        EXPECT_EQ(r.max_instances, resource_limits(t, 2, 4, reader).max_instances);
        EXPECT_EQ(r.max_samples_per_instance,
                  resource_limits(t, 2, 4, reader).max_samples_per_instance);
      }
      EXPECT_GE(p.reader_qos(t).resource_limits().max_samples_per_instance,
                p.reader_qos(t).history().depth);
    }
    // keyed by vehicle: made-up agent ids cannot exhaust them; one more
    // instance, for the samples a reader refuses (KeyRule)
    EXPECT_EQ(p.reader_qos(TopicKind::Opinion).resource_limits().max_instances, 3);
    EXPECT_EQ(p.reader_qos(TopicKind::Control).resource_limits().max_instances, 3);
    // keyed by subgame
    EXPECT_EQ(p.reader_qos(TopicKind::Solution).resource_limits().max_instances, 5);
    // writers write real keys only
    EXPECT_EQ(p.writer_qos(TopicKind::Opinion).resource_limits().max_instances, 2);
  }
  // the state reaches a late reader within 0.1 s, not Fast DDS's 3 s heartbeat
  Participant p(plain, "qos_heartbeat");
  EXPECT_EQ(p.writer_qos(TopicKind::State).reliable_writer_qos().times.heartbeatPeriod,
            eprosima::fastrtps::Duration_t(0, 100000000));
}

// Fast DDS 2.9 files an arriving sample under the key of its reader's
// scratch object after deserialising into it, whether that worked or not.
// A sample that does not deserialise, or whose key names no vehicle or
// subgame of the scenario, must get the one reserved key: not the last good
// sample's (it would push the real samples out), nor one of its own (such
// keys would use up the reader's instances).
namespace rtps = eprosima::fastrtps::rtps;

// Deserialises bytes into m (SerializedPayload_t owns its buffer and does
// not copy well: one per call).
template <class Msg>
bool from_bytes(fdds::TypeSupport& ts, const std::vector<std::uint8_t>& b, Msg& m) {
  rtps::SerializedPayload_t p(static_cast<std::uint32_t>(b.size() + 4));
  std::copy(b.begin(), b.end(), p.data);
  p.length = static_cast<std::uint32_t>(b.size());
  return ts->deserialize(&p, &m);
}

template <class Msg>
rtps::InstanceHandle_t key(fdds::TypeSupport& ts, Msg m) {
  rtps::InstanceHandle_t h;
  EXPECT_TRUE(ts->getKey(&m, &h));
  return h;
}

TEST(DdsTypes, MalformedSamplesAndForeignKeysGetTheRefusedKey) {
  auto bounds = std::make_shared<KeyBounds>();
  bounds->vehicles = 2;
  bounds->subgames = 4;
  fdds::TypeSupport ts = type_support(TopicKind::Opinion, bounds);
  og_msgs::Opinion good;
  good.agent_id("car1");
  good.vehicle(1);
  good.z({0.5, -0.5});
  good.idl_version(og_msgs::CONTRACT_VERSION);
  const rtps::InstanceHandle_t k1 = key(ts, good);
  og_msgs::Opinion two = good;
  two.vehicle(2);
  const rtps::InstanceHandle_t k2 = key(ts, two);
  og_msgs::Opinion refused;
  refused.vehicle(kRefusedKey);
  const rtps::InstanceHandle_t kr = key(ts, refused);
  EXPECT_TRUE(k1.isDefined());
  EXPECT_TRUE(kr.isDefined());
  EXPECT_NE(k1, k2);
  EXPECT_NE(k1, kr);
  EXPECT_NE(k2, kr);

  // a good sample round trip keeps its key
  rtps::SerializedPayload_t wire(ts->getSerializedSizeProvider(&good)());
  ASSERT_TRUE(ts->serialize(&good, &wire));
  og_msgs::Opinion scratch;
  ASSERT_TRUE(ts->deserialize(&wire, &scratch));
  EXPECT_EQ(key(ts, scratch), k1);
  // malformed bytes into the scratch object that held vehicle 1's sample
  const std::vector<std::vector<std::uint8_t>> malformed{
      {0, 1, 0, 0, 0xff, 0xff, 0xff, 0xff, 'x', 'x'},  // an agent id of 4 GB
      // id "g", vehicle 1, episode, step, modelled, then z of 2^31-1 entries
      {0, 1, 0, 0, 2, 0, 0, 0, 'g', 0, 0, 0, 1, 0, 0, 0, 0,    0,    0,    0,
       1, 0, 0, 0, 0, 0, 0, 0, 1,   0, 0, 0, 0, 0, 0, 0, 0xff, 0xff, 0xff, 0x7f},
      {},            // empty
      {0, 1, 0, 0},  // the encapsulation only
  };
  for (const auto& b : malformed) {
    SCOPED_TRACE(b.size());
    scratch = good;
    EXPECT_FALSE(from_bytes(ts, b, scratch));
    EXPECT_EQ(key(ts, scratch), kr);
  }
  // well formed, about a vehicle the scenario lacks
  og_msgs::Opinion far = good;
  for (std::uint32_t v : {0u, 3u, 40u, 0xfffffffeu}) {
    far.vehicle(v);
    EXPECT_EQ(key(ts, far), kr) << v;
  }

  // subgames: 0..3 their own, the rest refused
  fdds::TypeSupport sol = type_support(TopicKind::Solution, bounds);
  og_msgs::SubgameSolution s0, s4, sr;
  s0.subgame(0);
  s4.subgame(4);
  sr.subgame(kRefusedKey);
  EXPECT_NE(key(sol, s0), key(sol, sr));
  EXPECT_EQ(key(sol, s4), key(sol, sr));
  // a cut-off announcement gets the empty id's key, not the last one's
  fdds::TypeSupport ann = type_support(TopicKind::Announce, bounds);
  og_msgs::AgentAnnouncement a;
  a.agent_id("car1-ginod-1");
  const rtps::InstanceHandle_t ka = key(ann, a);
  EXPECT_FALSE(from_bytes(ann, {0, 1, 0, 0, 13, 0, 0, 0, 'c', 'a'}, a));
  EXPECT_NE(key(ann, a), ka);
  EXPECT_EQ(key(ann, a), key(ann, og_msgs::AgentAnnouncement()));
}

TEST(DdsQos, MissingProfilesFileIsAnError) {
  DdsOptions o;
  o.domain = 97;
  o.profiles_file = "/nonexistent/profiles.xml";
  EXPECT_THROW(Participant(o, "qos_missing"), DdsError);
}

TEST(DdsQos, UnknownParticipantProfileIsAnError) {
  DdsOptions o;
  o.domain = 97;
  o.profiles_file = source_path("deploy/dds/profiles.xml");
  o.participant_profile = "no_such_profile";
  try {
    Participant p(o, "qos_unknown");
    FAIL() << "expected DdsError";
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_profile"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace og::dds
