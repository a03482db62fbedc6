// deploy/dds/profiles.xml and the built-in QoS of common/dds agree, topic by
// topic, so running with or without --profiles gives the same behaviour.
#include <gtest/gtest.h>

#include "dds/participant.hpp"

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
// file sized for 16 vehicles is tightened to the scenario's, never loosened.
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
    // keyed by vehicle: made-up agent ids cannot exhaust them
    EXPECT_EQ(p.reader_qos(TopicKind::Opinion).resource_limits().max_instances, 2);
    EXPECT_EQ(p.reader_qos(TopicKind::Control).resource_limits().max_instances, 2);
    // keyed by subgame
    EXPECT_EQ(p.reader_qos(TopicKind::Solution).resource_limits().max_instances, 4);
  }
  // the state reaches a late reader within 0.1 s, not Fast DDS's 3 s heartbeat
  Participant p(plain, "qos_heartbeat");
  EXPECT_EQ(p.writer_qos(TopicKind::State).reliable_writer_qos().times.heartbeatPeriod,
            eprosima::fastrtps::Duration_t(0, 100000000));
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
