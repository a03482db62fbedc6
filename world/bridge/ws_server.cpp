// WsServer on websocketpp with standalone asio. Compiled as C++17 (see
// ws_server.hpp); everything of the library stays in this file. ASIO_STANDALONE
// (CMake) selects asio without boost.
#include "world/bridge/ws_server.hpp"

#include <atomic>
#include <chrono>
#include <deque>
#include <map>
#include <mutex>
#include <thread>
#include <utility>
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

namespace og::bridge {

namespace {
using Server = websocketpp::server<websocketpp::config::asio>;
using Hdl = websocketpp::connection_hdl;
constexpr std::chrono::milliseconds kFlushPeriod{20};
constexpr std::chrono::milliseconds kCloseWait{500};
}  // namespace

struct WsServer::Impl {
  struct Client {
    Hdl hdl;
    std::string remote;
    std::deque<std::pair<std::shared_ptr<const std::string>, bool>> queue;
    std::uint64_t sent = 0, dropped = 0;
    bool flush_posted = false;
  };

  WsServerOptions opt;
  WsHandlers h;
  asio::io_context io;
  Server srv;
  asio::steady_timer timer{io};
  std::thread thread;
  int bound_port = 0;

  mutable std::mutex m;  // clients, by_hdl, next_id
  std::map<ClientId, Client> clients;
  std::map<Hdl, ClientId, std::owner_less<Hdl>> by_hdl;
  ClientId next_id = 1;
  std::atomic<std::uint64_t> dropped_gone{0};

  ClientId id_of(const Hdl& hdl) {
    std::lock_guard<std::mutex> g(m);
    const auto it = by_hdl.find(hdl);
    return it == by_hdl.end() ? 0 : it->second;
  }

  // On the I/O thread: hands queued messages to the socket while it has
  // less than max_buffered_bytes outstanding. Called with m held.
  void flush_locked(Client& c) {
    c.flush_posted = false;
    if (c.queue.empty()) return;
    websocketpp::lib::error_code ec;
    const Server::connection_ptr con = srv.get_con_from_hdl(c.hdl, ec);
    if (ec || !con || con->get_state() != websocketpp::session::state::open) return;
    while (!c.queue.empty() && con->get_buffered_amount() < opt.max_buffered_bytes) {
      auto [payload, binary] = std::move(c.queue.front());
      c.queue.pop_front();
      con->send(payload->data(), payload->size(),
                binary ? websocketpp::frame::opcode::binary : websocketpp::frame::opcode::text);
      ++c.sent;
    }
  }

  void tick() {
    {
      std::lock_guard<std::mutex> g(m);
      for (auto& [id, c] : clients) flush_locked(c);
    }
    timer.expires_after(kFlushPeriod);
    timer.async_wait([this](const asio::error_code& ec) {
      if (!ec) tick();
    });
  }
};

WsServer::WsServer(const WsServerOptions& opt, WsHandlers handlers)
    : impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.opt = opt;
  d.h = std::move(handlers);
  const std::string where = opt.address + ":" + std::to_string(opt.port);
  d.srv.clear_access_channels(websocketpp::log::alevel::all);
  d.srv.clear_error_channels(websocketpp::log::elevel::all);
  d.srv.set_error_channels(websocketpp::log::elevel::fatal);
  d.srv.init_asio(&d.io);
  d.srv.set_reuse_addr(true);
  d.srv.set_max_message_size(opt.max_incoming_bytes);
  d.srv.set_max_http_body_size(opt.max_incoming_bytes);

  if (opt.socket_send_buffer > 0) {
    d.srv.set_socket_init_handler([&d](Hdl, asio::ip::tcp::socket& sock) {
      asio::error_code ignored;
      sock.set_option(asio::socket_base::send_buffer_size(d.opt.socket_send_buffer), ignored);
    });
  }
  d.srv.set_validate_handler([&d](Hdl hdl) {
    const Server::connection_ptr con = d.srv.get_con_from_hdl(hdl);
    bool full;
    {
      std::lock_guard<std::mutex> g(d.m);
      full = static_cast<int>(d.clients.size()) >= d.opt.max_clients;
    }
    if (full) {
      con->set_status(websocketpp::http::status_code::service_unavailable);
      con->set_body("the bridge serves at most " + std::to_string(d.opt.max_clients) +
                    " clients\n");
      if (d.h.on_refused) d.h.on_refused(con->get_remote_endpoint());
      return false;
    }
    for (const std::string& p : con->get_requested_subprotocols()) {
      if (p == d.opt.subprotocol) {
        con->select_subprotocol(p);
        break;
      }
    }
    return true;
  });
  d.srv.set_open_handler([&d](Hdl hdl) {
    const Server::connection_ptr con = d.srv.get_con_from_hdl(hdl);
    ClientId id;
    {
      std::lock_guard<std::mutex> g(d.m);
      id = d.next_id++;
      Impl::Client c;
      c.hdl = hdl;
      c.remote = con->get_remote_endpoint();
      d.clients.emplace(id, std::move(c));
      d.by_hdl.emplace(hdl, id);
    }
    if (d.h.on_open) d.h.on_open(id, con->get_remote_endpoint());
  });
  auto gone = [&d](Hdl hdl) {
    ClientId id = 0;
    {
      std::lock_guard<std::mutex> g(d.m);
      const auto it = d.by_hdl.find(hdl);
      if (it == d.by_hdl.end()) return;
      id = it->second;
      d.by_hdl.erase(it);
      const auto c = d.clients.find(id);
      if (c != d.clients.end()) {
        d.dropped_gone += c->second.dropped;
        d.clients.erase(c);
      }
    }
    if (d.h.on_close) d.h.on_close(id);
  };
  d.srv.set_close_handler(gone);
  d.srv.set_fail_handler(gone);
  d.srv.set_message_handler([&d](Hdl hdl, Server::message_ptr msg) {
    const ClientId id = d.id_of(hdl);
    if (id == 0) return;
    if (msg->get_opcode() == websocketpp::frame::opcode::text) {
      if (d.h.on_text) d.h.on_text(id, msg->get_payload());
    } else if (d.h.on_binary) {
      d.h.on_binary(id, msg->get_payload().size());
    }
  });
  d.srv.set_http_handler([&d](Hdl hdl) {
    const Server::connection_ptr con = d.srv.get_con_from_hdl(hdl);
    const HttpReply r = d.h.on_http ? d.h.on_http(con->get_resource()) : HttpReply{};
    con->set_status(static_cast<websocketpp::http::status_code::value>(r.status));
    con->replace_header("Content-Type", r.content_type);
    con->replace_header("Cache-Control", "no-store");
    con->set_body(r.body);
  });

  asio::error_code aec;
  const asio::ip::address addr = asio::ip::make_address(opt.address, aec);
  if (aec)
    throw ListenError("cannot listen on " + where + ": '" + opt.address + "' is not an IP address");
  websocketpp::lib::error_code ec;
  d.srv.listen(asio::ip::tcp::endpoint(addr, static_cast<unsigned short>(opt.port)), ec);
  if (ec) throw ListenError("cannot listen on " + where + ": " + ec.message());
  d.srv.start_accept(ec);
  if (ec) throw ListenError("cannot accept on " + where + ": " + ec.message());
  d.bound_port = d.srv.get_local_endpoint(aec).port();
}

void WsServer::start() {
  Impl& d = *impl_;
  if (d.thread.joinable()) return;
  d.tick();
  d.thread = std::thread([&d] {
    // a handler that throws must not take the thread down with it
    for (int i = 0; i < 1000000; ++i) {
      try {
        d.srv.run();
        return;
      } catch (const std::exception&) {
      }
    }
  });
}

WsServer::~WsServer() {
  Impl& d = *impl_;
  asio::post(d.io, [&d] {
    websocketpp::lib::error_code ec;
    d.srv.stop_listening(ec);
    d.timer.cancel();
    std::vector<Hdl> all;
    {
      std::lock_guard<std::mutex> g(d.m);
      for (auto& [id, c] : d.clients) all.push_back(c.hdl);
    }
    // without the lock: a close may call the close handler, which takes it
    for (const Hdl& h : all) {
      d.srv.close(h, websocketpp::close::status::going_away, "bridge stopping", ec);
    }
  });
  // the closing handshakes, for a while; then the rest is cut off
  const auto until = std::chrono::steady_clock::now() + kCloseWait;
  while (clients() > 0 && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  d.srv.stop();
  if (d.thread.joinable()) d.thread.join();
}

bool WsServer::send(ClientId id, std::shared_ptr<const std::string> payload, bool binary) {
  Impl& d = *impl_;
  std::lock_guard<std::mutex> g(d.m);
  const auto it = d.clients.find(id);
  if (it == d.clients.end()) return false;
  Impl::Client& c = it->second;
  c.queue.emplace_back(std::move(payload), binary);
  while (c.queue.size() > d.opt.queue_messages) {
    c.queue.pop_front();
    ++c.dropped;
  }
  if (!c.flush_posted) {
    c.flush_posted = true;
    asio::post(d.io, [&d, id] {
      std::lock_guard<std::mutex> g2(d.m);
      const auto c2 = d.clients.find(id);
      if (c2 != d.clients.end()) d.flush_locked(c2->second);
    });
  }
  return true;
}

void WsServer::close(ClientId id, const std::string& reason) {
  Impl& d = *impl_;
  asio::post(d.io, [&d, id, reason] {
    Hdl hdl;
    {
      std::lock_guard<std::mutex> g(d.m);
      const auto it = d.clients.find(id);
      if (it == d.clients.end()) return;
      hdl = it->second.hdl;
    }
    websocketpp::lib::error_code ec;
    d.srv.close(hdl, websocketpp::close::status::policy_violation, reason, ec);
  });
}

int WsServer::port() const { return impl_->bound_port; }

int WsServer::clients() const {
  std::lock_guard<std::mutex> g(impl_->m);
  return static_cast<int>(impl_->clients.size());
}

std::vector<ClientStats> WsServer::stats() const {
  std::lock_guard<std::mutex> g(impl_->m);
  std::vector<ClientStats> out;
  for (const auto& [id, c] : impl_->clients) {
    out.push_back({id, c.remote, c.sent, c.dropped, c.queue.size()});
  }
  return out;
}

std::uint64_t WsServer::dropped_total() const {
  std::lock_guard<std::mutex> g(impl_->m);
  std::uint64_t n = impl_->dropped_gone;
  for (const auto& [id, c] : impl_->clients) n += c.dropped;
  return n;
}

}  // namespace og::bridge
