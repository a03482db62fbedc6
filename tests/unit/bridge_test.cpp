// The bridge's Foxglove protocol (world/bridge/foxglove.hpp) against a fake
// outlet, and its scene and opinion messages (world/bridge/scene.hpp).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "scenario/scenario.hpp"
#include "support.hpp"
#include "world/bridge/foxglove.hpp"
#include "world/bridge/scene.hpp"

namespace og::bridge {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

struct Sent {
  ClientId client;
  std::string payload;
  bool binary;
};
struct FakeOutlet : Outlet {
  std::vector<Sent> sent;
  bool send(ClientId c, std::shared_ptr<const std::string> p, bool binary) override {
    sent.push_back({c, *p, binary});
    return true;
  }
  std::vector<json> texts(ClientId c) const {
    std::vector<json> out;
    for (const Sent& s : sent) {
      if (s.client == c && !s.binary) out.push_back(json::parse(s.payload));
    }
    return out;
  }
};

struct ProtocolTest : ::testing::Test {
  FakeOutlet out;
  FoxgloveProtocol p{"test", "session"};
  std::uint32_t a = 0, b = 0;
  void SetUp() override {
    p.set_outlet(&out);
    a = p.add_channel("/a", "og.A", R"({"type":"object"})");
    b = p.add_channel("/b", "og.B", R"({"type":"object"})");
  }
};

TEST_F(ProtocolTest, SaysWhoItIsAndAdvertisesEveryChannelOnOpen) {
  p.on_open(7);
  const auto t = out.texts(7);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0]["op"], "serverInfo");
  EXPECT_EQ(t[0]["name"], "test");
  EXPECT_TRUE(t[0]["capabilities"].empty()) << "no client publishing, parameters or services";
  EXPECT_EQ(t[1]["op"], "advertise");
  ASSERT_EQ(t[1]["channels"].size(), 2u);
  EXPECT_EQ(t[1]["channels"][0]["topic"], "/a");
  EXPECT_EQ(t[1]["channels"][0]["encoding"], "json");
  EXPECT_EQ(t[1]["channels"][0]["schemaName"], "og.A");
  EXPECT_EQ(t[1]["channels"][1]["id"], b);
}

TEST_F(ProtocolTest, SendsOnlySubscribedChannelsFramedWithSubscriptionAndTime) {
  p.on_open(1);
  p.on_open(2);
  p.on_text(1,
            json{{"op", "subscribe"}, {"subscriptions", {{{"id", 42}, {"channelId", b}}}}}.dump());
  EXPECT_TRUE(p.subscribed(b));
  EXPECT_FALSE(p.subscribed(a));
  out.sent.clear();
  p.publish(a, 5, "{\"x\":1}");
  EXPECT_TRUE(out.sent.empty());
  p.publish(b, 0x0102030405060708ULL, "{\"y\":2}");
  ASSERT_EQ(out.sent.size(), 1u);
  const Sent& s = out.sent[0];
  EXPECT_EQ(s.client, 1u);
  EXPECT_TRUE(s.binary);
  ASSERT_EQ(s.payload.size(), 13u + 7u);
  EXPECT_EQ(s.payload[0], 1);
  std::uint32_t sub;
  std::uint64_t ts;
  std::memcpy(&sub, s.payload.data() + 1, 4);  // little-endian host
  std::memcpy(&ts, s.payload.data() + 5, 8);
  EXPECT_EQ(sub, 42u);
  EXPECT_EQ(ts, 0x0102030405060708ULL);
  EXPECT_EQ(s.payload.substr(13), "{\"y\":2}");
  p.on_text(1, json{{"op", "unsubscribe"}, {"subscriptionIds", {42}}}.dump());
  out.sent.clear();
  p.publish(b, 1, "{}");
  EXPECT_TRUE(out.sent.empty());
}

TEST_F(ProtocolTest, RefusesClientChannelsUnknownOperationsAndGarbageWithAStatus) {
  p.on_open(3);
  out.sent.clear();
  const std::string bad[] = {
      json{{"op", "advertise"}, {"channels", {{{"id", 1}, {"topic", "/x"}}}}}.dump(),
      json{{"op", "callService"}}.dump(),
      "not json",
      "[1,2]",
      json{{"op", "subscribe"}, {"subscriptions", {{{"id", 1}, {"channelId", 99}}}}}.dump(),
      json{{"op", "subscribe"}, {"subscriptions", {{{"id", -1}, {"channelId", 1}}}}}.dump(),
      json{{"op", "unsubscribe"}, {"subscriptionIds", {5}}}.dump(),
  };
  for (const std::string& m : bad) p.on_text(3, m);
  p.on_binary(3, 100);
  const auto t = out.texts(3);
  ASSERT_EQ(t.size(), std::size(bad) + 1);
  for (const json& s : t) {
    EXPECT_EQ(s["op"], "status");
    EXPECT_EQ(s["level"], 2);
  }
  EXPECT_THAT(t[0]["message"].get<std::string>(), HasSubstr("no client channels"));
  EXPECT_THAT(t[1]["message"].get<std::string>(), HasSubstr("\"callService\""));
  EXPECT_THAT(t[4]["message"].get<std::string>(), HasSubstr("no channel 99"));
  EXPECT_EQ(p.counters().refused, std::size(bad) + 1);
  EXPECT_FALSE(p.subscribed(a));
}

TEST_F(ProtocolTest, BoundsTheSubscriptionsOfAClientAndForgetsItWhenItLeaves) {
  p.on_open(4);
  json subs = json::array();
  for (std::size_t i = 0; i < FoxgloveProtocol::kMaxSubscriptionsPerClient + 5; ++i) {
    subs.push_back({{"id", i}, {"channelId", a}});
  }
  out.sent.clear();
  p.on_text(4, json{{"op", "subscribe"}, {"subscriptions", subs}}.dump());
  EXPECT_EQ(out.texts(4).size(), 5u) << "the five past the bound are refused";
  p.on_close(4);
  EXPECT_FALSE(p.subscribed(a));
}

Scenario e1() { return og::test::load_shipped("e1_homogeneous.yaml"); }

TEST(Scene, PutsEachCarAtItsPoseInItsLikelyBoothsColourWithALabel) {
  const Scenario s = e1();
  Frame f;
  f.step = 12;
  f.t = 2.4;
  f.x = {VehState(10.5, 5.25, 0.3, 3.0), VehState(15.0, 2.0, -0.1, 3.1)};
  Eigen::VectorXd z1(2), z2(2);
  z1 << 2.0, -2.0;
  z2 << -1.0, 1.0;
  f.z = {z1, z2};
  const json m = json::parse(scene_json(s, f));
  ASSERT_EQ(m["entities"].size(), 3u);
  EXPECT_EQ(m["entities"][0]["id"], "road");
  EXPECT_EQ(m["entities"][0]["cylinders"].size(), s.geometry.all_circles().size());
  for (int i = 0; i < 2; ++i) {
    const json& car = m["entities"][i + 1];
    EXPECT_EQ(car["id"], "car" + std::to_string(i + 1));
    EXPECT_EQ(car["timestamp"]["sec"], 2);
    EXPECT_EQ(car["timestamp"]["nsec"], 400000000);
    const json& pose = car["cubes"][0]["pose"];
    EXPECT_EQ(pose["position"]["x"].get<double>(), f.x[i](0));
    EXPECT_EQ(pose["position"]["y"].get<double>(), f.x[i](1));
    const json& q = pose["orientation"];
    EXPECT_NEAR(2 * std::atan2(q["z"].get<double>(), q["w"].get<double>()), f.x[i](2), 1e-12);
  }
  // car 1 leans to its option 1 (booth 1), car 2 to its option 2 (booth 2)
  const json& c1 = m["entities"][1]["cubes"][0]["color"];
  const json& c2 = m["entities"][2]["cubes"][0]["color"];
  EXPECT_NE(c1, c2);
  EXPECT_THAT(m["entities"][1]["texts"][0]["text"].get<std::string>(), HasSubstr("booth 1 0.98"));
  EXPECT_THAT(m["entities"][2]["texts"][0]["text"].get<std::string>(), HasSubstr("booth 2 0.88"));
}

TEST(Scene, OpinionHasSoftmaxFormedAndUnknownPoiAsNull) {
  const Scenario s = e1();
  Frame f;
  f.step = 3;
  f.x = {VehState::Zero(), VehState::Zero()};
  Eigen::VectorXd z(2);
  z << 3.0, 0.0;
  f.z = {z, Eigen::VectorXd()};
  f.attention = {0.5, std::nan("")};
  f.poi = {std::nan(""), std::nan("")};
  const json o = json::parse(opinion_json(s, f, 0));
  EXPECT_NEAR(o["p"][0].get<double>(), 1 / (1 + std::exp(-3.0)), 1e-15);
  EXPECT_TRUE(o["formed"].get<bool>());
  EXPECT_EQ(o["attention"], 0.5);
  EXPECT_TRUE(o["poi"].is_null());
  EXPECT_EQ(opinion_json(s, f, 1), "") << "no opinion known: no message";
}

TEST(Scene, SchemasAreJsonObjectsNamingTheirTitle) {
  EXPECT_EQ(json::parse(scene_schema())["title"], "foxglove.SceneUpdate");
  EXPECT_EQ(json::parse(opinion_schema())["title"], "og.Opinion");
  EXPECT_EQ(json::parse(episode_schema())["title"], "og.Episode");
  EXPECT_EQ(json::parse(world_state_schema())["title"], "og.WorldState");
}

}  // namespace
}  // namespace og::bridge
