// The Foxglove WebSocket server on websocketpp (foxglove_server.hpp). Compiled as C++17.
#include "foxglove_server.hpp"

#include <unistd.h>
#include <atomic>
#include <deque>
#include <mutex>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <thread>
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

namespace blf::bridge {

namespace {

using Server = websocketpp::server<websocketpp::config::asio>;
using Handle = websocketpp::connection_hdl;
namespace asio = websocketpp::lib::asio;

constexpr const char* kSubprotocol = "foxglove.websocket.v1";
// Bytes a connection may hold in websocketpp's own send buffer; the rest waits in our bounded
// queue, where dropping is ours to decide.
constexpr std::size_t kSocketBacklogBytes = 256 * 1024;

void put_le(std::string& b, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) b.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

struct Client {
  Handle hdl;
  std::size_t stats_index = 0;
  std::map<std::uint32_t, std::uint32_t> subscriptions;  // subscription id -> channel id
  std::deque<std::string> queue;                         // binary frames, oldest first
};

}  // namespace

struct FoxgloveServer::Impl {
  ServerOptions options;
  std::vector<ChannelSpec> channels;
  Server server;
  std::thread io;
  mutable std::mutex mutex;  // clients, stats
  std::map<Handle, Client, std::owner_less<Handle>> clients;
  std::vector<ClientStats> stats;
  std::atomic<bool> pump_posted{false};
  std::unique_ptr<asio::steady_timer> timer;
  std::uint16_t port = 0;

  std::string server_info() const {
    nlohmann::json caps = nlohmann::json::array();
    if (options.time_capability) caps.push_back("time");
    nlohmann::json meta = nlohmann::json::object();
    for (const auto& [k, v] : options.metadata) meta[k] = v;
    return nlohmann::json{{"op", "serverInfo"},   {"name", options.name},
                          {"capabilities", caps}, {"supportedEncodings", nlohmann::json::array()},
                          {"metadata", meta},     {"sessionId", std::to_string(::getpid())}}
        .dump();
  }

  std::string advertise() const {
    nlohmann::json list = nlohmann::json::array();
    for (const ChannelSpec& c : channels) {
      list.push_back({{"id", c.id},
                      {"topic", c.topic},
                      {"encoding", c.encoding},
                      {"schemaName", c.schema_name},
                      {"schemaEncoding", c.schema_encoding},
                      {"schema", c.schema}});
    }
    return nlohmann::json{{"op", "advertise"}, {"channels", list}}.dump();
  }

  void status(Handle h, int level, const std::string& message) {
    websocketpp::lib::error_code ec;
    server.send(h, nlohmann::json{{"op", "status"}, {"level", level}, {"message", message}}.dump(),
                websocketpp::frame::opcode::text, ec);
  }

  bool known_channel(std::uint32_t id) const {
    for (const ChannelSpec& c : channels) {
      if (c.id == id) return true;
    }
    return false;
  }

  // Client requests: subscribe and unsubscribe. Anything else is answered with a warning status.
  void on_message(Handle h, Server::message_ptr msg) {
    if (msg->get_opcode() != websocketpp::frame::opcode::text) {
      status(h, 1, "binary client messages are not supported (no clientPublish)");
      return;
    }
    const nlohmann::json j = nlohmann::json::parse(msg->get_payload(), nullptr, false);
    if (!j.is_object() || !j.contains("op") || !j["op"].is_string()) {
      status(h, 2, "not a JSON object with an \"op\"");
      return;
    }
    const std::string op = j["op"];
    std::lock_guard<std::mutex> lock(mutex);
    auto it = clients.find(h);
    if (it == clients.end()) return;
    Client& c = it->second;
    if (op == "subscribe" && j.contains("subscriptions") && j["subscriptions"].is_array()) {
      for (const auto& s : j["subscriptions"]) {
        if (!s.is_object() || !s.contains("id") || !s.contains("channelId") ||
            !s["id"].is_number_unsigned() || !s["channelId"].is_number_unsigned()) {
          status(h, 2, "subscribe: each subscription needs an unsigned id and channelId");
          continue;
        }
        const std::uint32_t channel = s["channelId"];
        if (!known_channel(channel)) {
          status(h, 1, "subscribe: no channel " + std::to_string(channel));
          continue;
        }
        c.subscriptions[s["id"].get<std::uint32_t>()] = channel;
      }
    } else if (op == "unsubscribe" && j.contains("subscriptionIds") &&
               j["subscriptionIds"].is_array()) {
      for (const auto& id : j["subscriptionIds"]) {
        if (id.is_number_unsigned()) c.subscriptions.erase(id.get<std::uint32_t>());
      }
    } else {
      status(h, 1, "unsupported op '" + op + "'");
    }
    stats[c.stats_index].subscriptions = c.subscriptions.size();
  }

  void on_open(Handle h) {
    websocketpp::lib::error_code ec;
    auto con = server.get_con_from_hdl(h, ec);
    if (ec) return;
    {
      std::lock_guard<std::mutex> lock(mutex);
      Client c;
      c.hdl = h;
      c.stats_index = stats.size();
      stats.push_back({con->get_remote_endpoint(), 0, 0, 0});
      clients.emplace(h, std::move(c));
    }
    server.send(h, server_info(), websocketpp::frame::opcode::text, ec);
    server.send(h, advertise(), websocketpp::frame::opcode::text, ec);
  }

  void on_close(Handle h) {
    std::lock_guard<std::mutex> lock(mutex);
    clients.erase(h);
  }

  // Only the foxglove subprotocol is spoken; a plain WebSocket without it is refused.
  bool on_validate(Handle h) {
    auto con = server.get_con_from_hdl(h);
    for (const std::string& p : con->get_requested_subprotocols()) {
      if (p == kSubprotocol) {
        con->select_subprotocol(kSubprotocol);
        return true;
      }
    }
    con->set_status(websocketpp::http::status_code::bad_request);
    return false;
  }

  void on_http(Handle h) {
    auto con = server.get_con_from_hdl(h);
    std::string path = con->get_resource();
    path = path.substr(0, path.find('?'));
    const auto page = options.pages.find(path == "/index.html" ? "/" : path);
    if (con->get_request().get_method() != "GET" || page == options.pages.end()) {
      con->set_status(websocketpp::http::status_code::not_found);
      con->set_body("not found\n");
      con->append_header("Content-Type", "text/plain");
      return;
    }
    con->set_status(websocketpp::http::status_code::ok);
    con->append_header("Content-Type", "text/html; charset=utf-8");
    con->append_header("Cache-Control", "no-store");
    con->set_body(page->second);
  }

  // On the server's thread: hands queued frames to each socket while its backlog is small.
  void pump() {
    pump_posted = false;
    std::lock_guard<std::mutex> lock(mutex);
    for (auto& [h, c] : clients) {
      websocketpp::lib::error_code ec;
      auto con = server.get_con_from_hdl(h, ec);
      if (ec || con->get_state() != websocketpp::session::state::open) continue;
      while (!c.queue.empty() && con->get_buffered_amount() < kSocketBacklogBytes) {
        con->send(c.queue.front(), websocketpp::frame::opcode::binary);
        c.queue.pop_front();
        ++stats[c.stats_index].sent;
      }
    }
  }

  void arm_timer() {  // a socket that was full drains without a new publish()
    timer->expires_after(std::chrono::milliseconds(10));
    timer->async_wait([this](const websocketpp::lib::asio::error_code& ec) {
      if (ec) return;
      pump();
      arm_timer();
    });
  }

  // Caller holds `mutex`.
  void enqueue(Client& c, std::string frame) {
    c.queue.push_back(std::move(frame));
    if (c.queue.size() > options.queue_limit) {
      c.queue.pop_front();
      ++stats[c.stats_index].dropped;
    }
  }

  void kick() {
    if (!pump_posted.exchange(true)) asio::post(server.get_io_service(), [this] { pump(); });
  }
};

FoxgloveServer::FoxgloveServer(ServerOptions options, std::vector<ChannelSpec> channels)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.options = std::move(options);
  m.channels = std::move(channels);
  m.server.clear_access_channels(websocketpp::log::alevel::all);
  m.server.clear_error_channels(websocketpp::log::elevel::all);
  m.server.init_asio();
  m.server.set_reuse_addr(true);
  m.server.set_validate_handler([&m](Handle h) { return m.on_validate(h); });
  m.server.set_open_handler([&m](Handle h) { m.on_open(h); });
  m.server.set_close_handler([&m](Handle h) { m.on_close(h); });
  m.server.set_fail_handler([&m](Handle h) { m.on_close(h); });
  m.server.set_message_handler([&m](Handle h, Server::message_ptr msg) { m.on_message(h, msg); });
  m.server.set_http_handler([&m](Handle h) { m.on_http(h); });
  asio::error_code ec;
  const auto address = asio::ip::make_address(m.options.address, ec);
  if (ec) throw std::runtime_error("bridge: '" + m.options.address + "' is no IP address");
  websocketpp::lib::error_code wec;
  m.server.listen(asio::ip::tcp::endpoint(address, m.options.port), wec);
  if (wec) {
    throw std::runtime_error("bridge: cannot listen on " + m.options.address + ":" +
                             std::to_string(m.options.port) + ": " + wec.message());
  }
  m.server.start_accept(wec);
  if (wec) throw std::runtime_error("bridge: cannot accept: " + wec.message());
  m.port = m.server.get_local_endpoint(ec).port();
  m.timer = std::make_unique<asio::steady_timer>(m.server.get_io_service());
  m.arm_timer();
  m.io = std::thread([&m] { m.server.run(); });
}

FoxgloveServer::~FoxgloveServer() {
  Impl& m = *impl_;
  asio::post(m.server.get_io_service(), [&m] {
    m.timer->cancel();
    websocketpp::lib::error_code ec;
    m.server.stop_listening(ec);
    std::lock_guard<std::mutex> lock(m.mutex);
    for (auto& [h, c] : m.clients)
      m.server.close(h, websocketpp::close::status::going_away, "", ec);
  });
  // Closing handshakes get a moment; then the loop stops whatever is left.
  std::thread stopper([&m] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    m.server.stop();
  });
  m.io.join();
  stopper.join();
}

std::uint16_t FoxgloveServer::port() const {
  return impl_->port;
}

bool FoxgloveServer::subscribed(std::uint32_t channel) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  for (const auto& [h, c] : impl_->clients) {
    for (const auto& [sub, ch] : c.subscriptions) {
      if (ch == channel) return true;
    }
  }
  return false;
}

void FoxgloveServer::publish(std::uint32_t channel, std::uint64_t time_ns,
                             const std::uint8_t* payload, std::size_t size) {
  Impl& m = *impl_;
  bool any = false;
  {
    std::lock_guard<std::mutex> lock(m.mutex);
    for (auto& [h, c] : m.clients) {
      for (const auto& [sub, ch] : c.subscriptions) {
        if (ch != channel) continue;
        std::string frame;
        frame.reserve(13 + size);
        frame.push_back(0x01);
        put_le(frame, sub, 4);
        put_le(frame, time_ns, 8);
        frame.append(reinterpret_cast<const char*>(payload), size);
        m.enqueue(c, std::move(frame));
        any = true;
      }
    }
  }
  if (any) m.kick();
}

void FoxgloveServer::broadcast_time(std::uint64_t time_ns) {
  Impl& m = *impl_;
  {
    std::lock_guard<std::mutex> lock(m.mutex);
    if (m.clients.empty()) return;
    std::string frame(1, 0x02);
    put_le(frame, time_ns, 8);
    for (auto& [h, c] : m.clients) m.enqueue(c, frame);
  }
  m.kick();
}

std::size_t FoxgloveServer::client_count() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->clients.size();
}

std::size_t FoxgloveServer::subscribed_clients() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  std::size_t n = 0;
  for (const auto& [h, c] : impl_->clients) n += c.subscriptions.empty() ? 0 : 1;
  return n;
}

std::vector<ClientStats> FoxgloveServer::stats() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->stats;
}

}  // namespace blf::bridge
