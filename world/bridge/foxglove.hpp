// The server side of the Foxglove WebSocket protocol (subprotocol
// foxglove.websocket.v1), as far as a read-only bridge needs it: it says
// who it is (serverInfo), advertises its channels (JSON encoding, a JSON
// schema each), takes subscribe and unsubscribe, and sends every message of
// a subscribed channel as a binary frame: opcode 1, the subscription id
// (uint32), the timestamp (uint64, ns), the payload; little-endian. Any other
// client operation (a client channel, parameters, services, ...) and any
// message that is not one is refused with a status message. No transport
// here: the frames go to an Outlet (the WebSocket server).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "world/bridge/ws_server.hpp"

namespace og::bridge {

class Outlet {
 public:
  virtual ~Outlet() = default;
  virtual bool send(ClientId c, std::shared_ptr<const std::string> payload, bool binary) = 0;
};

struct Channel {
  std::uint32_t id = 0;
  std::string topic, schema_name, schema;
};

class FoxgloveProtocol {
 public:
  static constexpr std::size_t kMaxSubscriptionsPerClient = 256;

  FoxgloveProtocol(std::string server_name, std::string session_id);
  void set_outlet(Outlet* out) {
    std::lock_guard<std::mutex> g(m_);
    out_ = out;
  }

  // Channels are known before clients come; one added later is advertised
  // to the clients connected then.
  std::uint32_t add_channel(const std::string& topic, const std::string& schema_name,
                            const std::string& schema);
  bool subscribed(std::uint32_t channel) const;  // by any client
  // Sends payload to every subscription of the channel.
  void publish(std::uint32_t channel, std::uint64_t time_ns, const std::string& payload);

  // The WebSocket server's events (any thread).
  void on_open(ClientId c);
  void on_text(ClientId c, const std::string& text);
  void on_binary(ClientId c, std::size_t bytes);
  void on_close(ClientId c);

  struct Counters {
    std::uint64_t refused = 0;    // client operations refused (status messages sent)
    std::uint64_t published = 0;  // frames handed to the outlet
  };
  Counters counters() const;

  // The frame of one message (opcode 1), for tests.
  static std::string frame(std::uint32_t subscription, std::uint64_t time_ns,
                           const std::string& payload);

 private:
  void status(ClientId c, int level, const std::string& message);
  void text(ClientId c, const std::string& s);

  std::string name_, session_;
  Outlet* out_ = nullptr;
  mutable std::mutex m_;
  std::vector<Channel> channels_;
  // per client: subscription id -> channel id
  std::map<ClientId, std::map<std::uint32_t, std::uint32_t>> subs_;
  Counters counters_;
};

}  // namespace og::bridge
