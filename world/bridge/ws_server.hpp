// The bridge's WebSocket and HTTP server: one port, WebSocket clients that
// speak a subprotocol, plain HTTP GETs answered by a handler. Its one
// implementation file is compiled as C++17 (Debian's websocketpp 0.8.2 does
// not compile as C++20), so this header is C++17-clean and shows nothing of
// the library.
//
// Threads: the server runs its own I/O thread. The handlers are called on
// it. send() may be called from any thread: it puts the message in the
// client's bounded queue (the oldest message is dropped, and counted, when
// the queue is full) and returns at once, so a slow or stalled client never
// slows the caller or the other clients.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace og::bridge {

using ClientId = std::uint64_t;

struct WsServerOptions {
  std::string address = "127.0.0.1";
  int port = 8765;  // 0: any free port (port() says which)
  std::string subprotocol = "foxglove.websocket.v1";
  int max_clients = 8;                       // further WebSocket clients are refused (HTTP 503)
  std::size_t queue_messages = 256;          // per client, waiting for the socket
  std::size_t max_buffered_bytes = 1 << 20;  // per client, handed to the socket, not yet sent
  int socket_send_buffer = 0;  // SO_SNDBUF of each client's socket (0: the system's, autotuned)
  std::size_t max_incoming_bytes = 64 * 1024;  // a larger client message closes the connection
};

struct HttpReply {
  int status = 404;
  std::string content_type = "text/plain";
  std::string body = "not found\n";
};

struct WsHandlers {
  std::function<void(ClientId, const std::string& remote)> on_open;
  std::function<void(ClientId, const std::string& text)> on_text;
  std::function<void(ClientId, std::size_t bytes)> on_binary;
  std::function<void(ClientId)> on_close;
  std::function<HttpReply(const std::string& resource)> on_http;
  std::function<void(const std::string& what)> on_refused;  // a client over max_clients
};

struct ClientStats {
  ClientId id = 0;
  std::string remote;
  std::uint64_t sent = 0;     // messages handed to the socket
  std::uint64_t dropped = 0;  // messages dropped from a full queue
  std::size_t queued = 0;     // messages waiting now
};

// Cannot listen: the message names the address and port and says why.
class ListenError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class WsServer {
 public:
  // Binds and listens (throws ListenError); start() serves on its own thread.
  WsServer(const WsServerOptions& opt, WsHandlers handlers);
  void start();
  ~WsServer();  // closes every connection and joins the thread
  WsServer(const WsServer&) = delete;
  WsServer& operator=(const WsServer&) = delete;

  // Thread-safe; false when the client is gone. The payload is shared, not
  // copied, between clients' queues.
  bool send(ClientId c, std::shared_ptr<const std::string> payload, bool binary);
  void close(ClientId c, const std::string& reason);

  int port() const;  // the port bound
  int clients() const;
  std::vector<ClientStats> stats() const;
  std::uint64_t dropped_total() const;  // over every client, the gone ones included

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace og::bridge
