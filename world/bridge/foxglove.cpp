#include "world/bridge/foxglove.hpp"

#include <nlohmann/json.hpp>

namespace og::bridge {

using nlohmann::json;

namespace {
void put_le(std::string& out, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
// A client's id as a JSON unsigned 32-bit integer, else nothing.
bool get_u32(const json& j, const char* key, std::uint32_t& out) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number_integer()) return false;
  const auto v = j[key].get<long long>();
  if (v < 0 || v > 0xffffffffLL) return false;
  out = static_cast<std::uint32_t>(v);
  return true;
}
}  // namespace

FoxgloveProtocol::FoxgloveProtocol(std::string server_name, std::string session_id)
    : name_(std::move(server_name)), session_(std::move(session_id)) {}

std::string FoxgloveProtocol::frame(std::uint32_t subscription, std::uint64_t time_ns,
                                    const std::string& payload) {
  std::string f;
  f.reserve(13 + payload.size());
  f.push_back(1);
  put_le(f, subscription, 4);
  put_le(f, time_ns, 8);
  f += payload;
  return f;
}

static json advertisement(const Channel& c) {
  return {{"id", c.id},
          {"topic", c.topic},
          {"encoding", "json"},
          {"schemaName", c.schema_name},
          {"schema", c.schema}};
}

std::uint32_t FoxgloveProtocol::add_channel(const std::string& topic,
                                            const std::string& schema_name,
                                            const std::string& schema) {
  std::lock_guard<std::mutex> g(m_);
  Channel c{static_cast<std::uint32_t>(channels_.size() + 1), topic, schema_name, schema};
  channels_.push_back(c);
  const std::string adv =
      json{{"op", "advertise"}, {"channels", json::array({advertisement(c)})}}.dump();
  for (const auto& [client, subs] : subs_) text(client, adv);
  return c.id;
}

bool FoxgloveProtocol::subscribed(std::uint32_t channel) const {
  std::lock_guard<std::mutex> g(m_);
  for (const auto& [client, subs] : subs_) {
    for (const auto& [sub, ch] : subs) {
      if (ch == channel) return true;
    }
  }
  return false;
}

void FoxgloveProtocol::publish(std::uint32_t channel, std::uint64_t time_ns,
                               const std::string& payload) {
  std::lock_guard<std::mutex> g(m_);
  if (!out_) return;
  for (const auto& [client, subs] : subs_) {
    for (const auto& [sub, ch] : subs) {
      if (ch != channel) continue;
      out_->send(client, std::make_shared<const std::string>(frame(sub, time_ns, payload)), true);
      ++counters_.published;
    }
  }
}

void FoxgloveProtocol::text(ClientId c, const std::string& s) {
  if (out_) out_->send(c, std::make_shared<const std::string>(s), false);
}

void FoxgloveProtocol::status(ClientId c, int level, const std::string& message) {
  // the message may quote a client's bytes: never let them break the JSON
  text(c, json{{"op", "status"}, {"level", level}, {"message", message}}.dump(
              -1, ' ', false, json::error_handler_t::replace));
}

void FoxgloveProtocol::on_open(ClientId c) {
  std::lock_guard<std::mutex> g(m_);
  subs_[c];
  text(c, json{{"op", "serverInfo"},
               {"name", name_},
               {"capabilities", json::array()},
               {"supportedEncodings", json::array()},
               {"metadata", json::object()},
               {"sessionId", session_}}
              .dump());
  json chans = json::array();
  for (const Channel& ch : channels_) chans.push_back(advertisement(ch));
  text(c, json{{"op", "advertise"}, {"channels", chans}}.dump());
}

void FoxgloveProtocol::on_close(ClientId c) {
  std::lock_guard<std::mutex> g(m_);
  subs_.erase(c);
}

void FoxgloveProtocol::on_binary(ClientId c, std::size_t bytes) {
  std::lock_guard<std::mutex> g(m_);
  ++counters_.refused;
  status(c, 2,
         "refused a binary message of " + std::to_string(bytes) +
             " bytes: this bridge takes no client data (it never publishes to DDS)");
}

void FoxgloveProtocol::on_text(ClientId c, const std::string& s) {
  std::lock_guard<std::mutex> g(m_);
  const auto client = subs_.find(c);
  if (client == subs_.end()) return;
  auto& subs = client->second;
  const json j = json::parse(s, nullptr, false);
  auto refuse = [&](const std::string& why) {
    ++counters_.refused;
    status(c, 2, why);
  };
  if (j.is_discarded() || !j.is_object() || !j.contains("op") || !j["op"].is_string()) {
    refuse("refused a message that is not a JSON object with an \"op\"");
    return;
  }
  const std::string op = j["op"].get<std::string>();
  if (op == "subscribe") {
    if (!j.contains("subscriptions") || !j["subscriptions"].is_array()) {
      refuse("subscribe: no \"subscriptions\" array");
      return;
    }
    for (const json& e : j["subscriptions"]) {
      std::uint32_t id = 0, ch = 0;
      if (!get_u32(e, "id", id) || !get_u32(e, "channelId", ch)) {
        refuse("subscribe: an entry without an integer \"id\" and \"channelId\"");
      } else if (ch == 0 || ch > channels_.size()) {
        refuse("subscribe: no channel " + std::to_string(ch));
      } else if (subs.count(id)) {
        refuse("subscribe: subscription id " + std::to_string(id) + " is in use");
      } else if (subs.size() >= kMaxSubscriptionsPerClient) {
        refuse("subscribe: at most " + std::to_string(kMaxSubscriptionsPerClient) +
               " subscriptions per client");
      } else {
        subs[id] = ch;
      }
    }
  } else if (op == "unsubscribe") {
    if (!j.contains("subscriptionIds") || !j["subscriptionIds"].is_array()) {
      refuse("unsubscribe: no \"subscriptionIds\" array");
      return;
    }
    for (const json& e : j["subscriptionIds"]) {
      if (!e.is_number_integer() || !subs.erase(e.get<long long>())) {
        refuse("unsubscribe: no such subscription");
      }
    }
  } else if (op == "advertise" || op == "unadvertise") {
    refuse(op + ": refused: this bridge takes no client channels (it never publishes to DDS)");
  } else {
    // the name is the client's: said back only as JSON (escaped), and short
    refuse("unknown or unsupported operation " +
           json(op.substr(0, 64)).dump(-1, ' ', false, json::error_handler_t::replace));
  }
}

FoxgloveProtocol::Counters FoxgloveProtocol::counters() const {
  std::lock_guard<std::mutex> g(m_);
  return counters_;
}

}  // namespace og::bridge
