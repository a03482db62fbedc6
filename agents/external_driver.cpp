// og_external_driver: an example of an agent written by someone else. It is
// built on the IDL types (idl/opinion_game.idl) and the Fast DDS API alone,
// nothing of common/: this is all an external agent needs.
//
// It drives one vehicle towards one booth lane with a feedback law
//   a     = clamp(k_v (v_ref - v), a_min, a_max)
//   delta = clamp(k_y (y_booth - py) - k_phi phi, -delta_max, delta_max)
// registers as AGENT_EXTERNAL and publishes no opinion: the GiNOD agents
// model its opinion themselves.
//
//   og_external_driver --vehicle 2 --booth-y 0.0 [--domain 0] [--v-ref 3]
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <unistd.h>

#include "opinion_gamePubSubTypes.h"

using namespace eprosima::fastdds::dds;

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

struct Args {
  int vehicle = 0;
  double booth_y = 0.0;
  int domain = 0;
  double v_ref = 3.0, k_v = 0.8, k_y = 0.06, k_phi = 0.8;
  double a_min = -2.0, a_max = 1.0, delta_max = 0.1;
  std::string digest;  // empty: accept the world's scenario
};

bool parse(int argc, char** argv, Args& a) {
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    auto next = [&](double& v) {
      if (i + 1 >= argc) return false;
      char* end = nullptr;
      v = std::strtod(argv[++i], &end);
      return end && *end == '\0' && std::isfinite(v);
    };
    double v = 0;
    if (k == "--vehicle" && next(v)) a.vehicle = static_cast<int>(v);
    else if (k == "--booth-y" && next(v)) a.booth_y = v;
    else if (k == "--domain" && next(v)) a.domain = static_cast<int>(v);
    else if (k == "--v-ref" && next(v)) a.v_ref = v;
    else if (k == "--digest" && i + 1 < argc) a.digest = argv[++i];
    else {
      std::fprintf(stderr, "og_external_driver: bad or incomplete argument '%s'\n", k.c_str());
      return false;
    }
  }
  if (a.vehicle < 1) {
    std::fprintf(stderr, "og_external_driver: --vehicle K (1-based) is required\n");
    return false;
  }
  if (a.digest.size() > 32) {  // the IDL's string<32>: a longer one would go out cut
    std::fprintf(stderr, "og_external_driver: --digest: at most 32 characters\n");
    return false;
  }
  return true;
}

// QoS as idl/README.md specifies it for each topic.
DataWriterQos writer_qos(Publisher* pub, bool transient, int depth, bool liveliness) {
  DataWriterQos q = pub->get_default_datawriter_qos();
  q.reliability().kind = RELIABLE_RELIABILITY_QOS;
  q.durability().kind = transient ? TRANSIENT_LOCAL_DURABILITY_QOS : VOLATILE_DURABILITY_QOS;
  q.history().kind = KEEP_LAST_HISTORY_QOS;
  q.history().depth = depth;
  if (liveliness) {
    q.liveliness().kind = AUTOMATIC_LIVELINESS_QOS;
    q.liveliness().lease_duration = eprosima::fastrtps::Duration_t(2, 0);
    q.liveliness().announcement_period = eprosima::fastrtps::Duration_t(0, 500000000);
  }
  return q;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  if (!parse(argc, argv, a)) return 2;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  // this host only, like the other processes' default
  DomainParticipantQos pq = DomainParticipantFactory::get_instance()->get_default_participant_qos();
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList.emplace_back("127.0.0.1");
  pq.transport().user_transports.push_back(udp);
  pq.transport().use_builtin_transports = false;
  // a participant lease of 2 s, renewed every 0.4 s, as the world's and the
  // GiNOD agents': Fast DDS 2.9 notices a dead writer only when its
  // participant's lease runs out, whatever the writer's liveliness lease
  // says, so with Fast DDS's default (20 s) a killed driver would leave its
  // vehicle on the safe control for 20 s before another agent may take over
  auto& disc = pq.wire_protocol().builtin.discovery_config;
  disc.leaseDuration = eprosima::fastrtps::Duration_t(2, 0);
  disc.leaseDuration_announcementperiod = eprosima::fastrtps::Duration_t(0, 400000000);
  pq.name("og_external_driver");
  DomainParticipant* dp =
      DomainParticipantFactory::get_instance()->create_participant(a.domain, pq);
  if (!dp) {
    std::fprintf(stderr, "og_external_driver: cannot create a participant\n");
    return 1;
  }
  TypeSupport t_ann(new og_msgs::AgentAnnouncementPubSubType());
  TypeSupport t_state(new og_msgs::WorldStatePubSubType());
  TypeSupport t_ctrl(new og_msgs::VehicleControlPubSubType());
  t_ann.register_type(dp);
  t_state.register_type(dp);
  t_ctrl.register_type(dp);
  Topic* ann_topic = dp->create_topic("og/announce", t_ann.get_type_name(), TOPIC_QOS_DEFAULT);
  Topic* state_topic = dp->create_topic("og/state", t_state.get_type_name(), TOPIC_QOS_DEFAULT);
  Topic* ctrl_topic = dp->create_topic("og/control", t_ctrl.get_type_name(), TOPIC_QOS_DEFAULT);
  // partitions: the world speaks in "og_world", vehicle K's agent in "og_vehicleK"
  PublisherQos pubq = PUBLISHER_QOS_DEFAULT;
  pubq.partition().push_back(("og_vehicle" + std::to_string(a.vehicle)).c_str());
  Publisher* pub = dp->create_publisher(pubq);
  SubscriberQos subq = SUBSCRIBER_QOS_DEFAULT;
  subq.partition().push_back("og_world");
  Subscriber* sub = dp->create_subscriber(subq);
  DataReaderQos rq = sub->get_default_datareader_qos();
  rq.reliability().kind = RELIABLE_RELIABILITY_QOS;
  rq.durability().kind = TRANSIENT_LOCAL_DURABILITY_QOS;
  rq.history().kind = KEEP_LAST_HISTORY_QOS;
  rq.history().depth = 1;
  DataReader* state_r = sub->create_datareader(state_topic, rq);
  DataWriter* ctrl_w = pub->create_datawriter(ctrl_topic, writer_qos(pub, false, 8, false));
  DataWriter* ann_w = pub->create_datawriter(ann_topic, writer_qos(pub, true, 1, true));

  char host[64] = {0};
  gethostname(host, sizeof host - 1);
  const std::string id =
      "car" + std::to_string(a.vehicle) + "-external-" + host + "-" + std::to_string(getpid());
  bool announced = false;
  int last_step = -1, rc = 3;
  auto last_seen = std::chrono::steady_clock::now();
  std::printf("og_external_driver %s: vehicle %d towards y = %.2f\n", id.c_str(), a.vehicle,
              a.booth_y);
  while (!g_stop) {
    og_msgs::WorldState st;
    SampleInfo info;
    bool fresh = false;
    while (state_r->take_next_sample(&st, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) fresh = true;
    }
    if (!fresh) {
      if (std::chrono::steady_clock::now() - last_seen >
          std::chrono::seconds(announced ? 10 : 60)) {
        std::fprintf(stderr, "og_external_driver: no world state for a while: stopping\n");
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      continue;
    }
    last_seen = std::chrono::steady_clock::now();
    if (!announced) {
      // join the world's scenario (or insist on ours with --digest)
      og_msgs::AgentAnnouncement ann;
      ann.agent_id(id);
      ann.vehicle(static_cast<uint32_t>(a.vehicle));
      ann.kind(og_msgs::AGENT_EXTERNAL);
      ann.policy(og_msgs::POLICY_OTHER);
      ann.scenario_digest(a.digest.empty() ? st.scenario_digest() : a.digest);
      ann.software_version("external_driver 1.0");
      ann.publishes_opinion(false);
      ann.idl_version(og_msgs::CONTRACT_VERSION);
      ann_w->write(&ann);
      announced = true;
    }
    if (st.status() == og_msgs::STATUS_FINISHED || st.status() == og_msgs::STATUS_ABORTED) {
      std::printf("og_external_driver: episode %s\n",
                  st.status() == og_msgs::STATUS_FINISHED ? "finished" : "aborted");
      rc = st.status() == og_msgs::STATUS_FINISHED ? 0 : 4;
      break;
    }
    if (st.status() != og_msgs::STATUS_RUNNING || static_cast<int>(st.step()) <= last_step)
      continue;
    if (static_cast<int>(st.vehicles().size()) < a.vehicle) {
      std::fprintf(stderr, "og_external_driver: the world has only %zu vehicles\n",
                   st.vehicles().size());
      rc = 2;
      break;
    }
    const og_msgs::VehicleState& x = st.vehicles()[a.vehicle - 1];
    og_msgs::VehicleControl c;
    c.agent_id(id);
    c.vehicle(static_cast<uint32_t>(a.vehicle));
    c.episode_id(st.episode_id());
    c.step(st.step());
    c.accel(std::clamp(a.k_v * (a.v_ref - x.v()), a.a_min, a.a_max));
    c.steer(
        std::clamp(a.k_y * (a.booth_y - x.py()) - a.k_phi * x.phi(), -a.delta_max, a.delta_max));
    c.plan_ms(0.0);
    c.fallback(false);
    c.safety_action(255);  // no safety filter
    c.idl_version(og_msgs::CONTRACT_VERSION);
    ctrl_w->write(&c);
    last_step = static_cast<int>(st.step());
  }
  dp->delete_contained_entities();
  DomainParticipantFactory::get_instance()->delete_participant(dp);
  return rc;
}
