#pragma once
// A Foxglove WebSocket server (subprotocol foxglove.websocket.v1; docs/bridge.md): it advertises
// channels, takes subscribe and unsubscribe from its clients, and streams message frames
// (0x01 | u32 subscription | u64 time [ns] | payload) and time frames (0x02 | u64 [ns]). Plain
// HTTP GETs on the same port get the pages given at construction.
// Every client has its own bounded queue: when it is full, the oldest frame is dropped and
// counted, so a slow client never holds up publish(), whatever its socket does. publish() may be
// called from any one thread; the sockets live on the server's own thread.
// Built as C++17 (websocketpp 0.8 does not compile as C++20); this header names no websocketpp.
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace blf::bridge {

struct ChannelSpec {
  std::uint32_t id = 0;
  std::string topic;
  std::string encoding;  // "cdr" or "json"
  std::string schema_name;
  std::string schema_encoding;  // "omgidl", "jsonschema"
  std::string schema;
};

struct ServerOptions {
  std::string address = "127.0.0.1";  // loopback only (the project's rule; docs/bridge.md)
  std::uint16_t port = 8765;          // 0: any free port (port() tells)
  std::size_t queue_limit = 4096;     // frames per client before the oldest is dropped
  bool time_capability = false;       // the server sends time frames (lockstep: simulated time)
  std::string name = "blf_bridge";
  std::map<std::string, std::string> metadata;  // serverInfo.metadata
  std::map<std::string, std::string> pages;     // HTTP path -> HTML ("/" included)
};

struct ClientStats {
  std::string remote;         // address:port
  std::uint64_t sent = 0;     // frames handed to the socket
  std::uint64_t dropped = 0;  // frames dropped from the full queue (oldest first)
  std::size_t subscriptions = 0;
};

class FoxgloveServer {
 public:
  // Listens at once; throws std::runtime_error naming the address when it cannot (port in use).
  FoxgloveServer(ServerOptions options, std::vector<ChannelSpec> channels);
  ~FoxgloveServer();  // closes every connection and joins the server's thread
  FoxgloveServer(const FoxgloveServer&) = delete;
  FoxgloveServer& operator=(const FoxgloveServer&) = delete;

  std::uint16_t port() const;
  // Whether any client subscribes to `channel` (to skip work nobody sees).
  bool subscribed(std::uint32_t channel) const;
  // Queues one message frame for every subscriber of `channel`.
  void publish(std::uint32_t channel, std::uint64_t time_ns, const std::uint8_t* payload,
               std::size_t size);
  // Queues one time frame for every client.
  void broadcast_time(std::uint64_t time_ns);
  std::size_t client_count() const;
  // Clients with at least one subscription.
  std::size_t subscribed_clients() const;
  // Every client seen so far, the closed ones included, in order of connection.
  std::vector<ClientStats> stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace blf::bridge
