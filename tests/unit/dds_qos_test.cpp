// deploy/dds/profiles.xml and the built-in QoS of common/dds agree, topic by
// topic, so running with or without --profiles gives the same behaviour.
#include <gtest/gtest.h>

#include "dds/participant.hpp"

namespace og::dds {
namespace {

void expect_same(const fdds::ReliabilityQosPolicy& a, const fdds::ReliabilityQosPolicy& b) {
  EXPECT_EQ(a.kind, b.kind);
}

TEST(DdsQos, ProfilesFileMatchesBuiltInDefaults) {
  DdsOptions plain;
  plain.domain = 97;
  DdsOptions from_file = plain;
  from_file.profiles_file = std::string(OG_SOURCE_DIR) + "/deploy/dds/profiles.xml";
  Participant a(plain, "qos_builtin");
  Participant b(from_file, "qos_profiles");
  for (TopicKind t : {TopicKind::Announce, TopicKind::State, TopicKind::Control,
                      TopicKind::Opinion}) {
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
    // every topic is reliable; state, announcements and opinions outlive a join
    EXPECT_EQ(wb.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
    EXPECT_EQ(wb.durability().kind == fdds::TRANSIENT_LOCAL_DURABILITY_QOS,
              t != TopicKind::Control);
  }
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
  o.profiles_file = std::string(OG_SOURCE_DIR) + "/deploy/dds/profiles.xml";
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
