// blf_bridge: the flight, live, for Foxglove and a browser (docs/bridge.md). A tool outside the
// control loop, as the recorder: it subscribes to every topic (raw CDR, either vendor) and serves
// a Foxglove WebSocket (foxglove.websocket.v1) on 127.0.0.1:
//  - every DDS topic as a channel: its omgidl schema (the IDL text) and the payloads as received
//    (encoding "cdr"), stamped like the recording's log time: simulated time in lockstep, with
//    time frames so Foxglove's timeline follows the flight; reception time in real time;
//  - /blf/scene (foxglove.SceneUpdate, JSON): vehicle, path, each safety sphere of R_i coloured
//    by margin, and the goal, for Foxglove's 3D panel;
//  - /blf/live (blf.LiveView, JSON): what the page at http://127.0.0.1:PORT/ draws.
// Each client has a bounded drop-oldest queue: a slow client loses frames, never the flight.
// Nobody watching costs the flight nothing: a topic's DDS reader is made only once a client
// subscribes to its channel (or to the scene, for the topics the scene is made of; with
// --linger-s, the scene's from the start).
#include <cmath>
#include <ctime>
#include <fstream>
#include <thread>

#include "bridge_page.hpp"
#include "common/service.hpp"
#include "foxglove_server.hpp"
#include "idl_text.hpp"
#include "scene.hpp"

using namespace blf;

namespace {

constexpr int kBridgeDepth = 4096;  // as the recorder's: no loss while a frame is built

// One DDS topic as a Foxglove channel.
struct Topic {
  std::uint32_t channel = 0;
  std::string name;
  bool in_scene = false;                      // the scene and the live view are made of it
  std::unique_ptr<bus::RawCdrReader> reader;  // null until someone watches
  std::function<void(Topic&)> open;           // makes `reader` (and `take`)
  std::uint64_t received = 0;
  // Takes one sample, feeds the scene, and returns its simulated time (or -1 without one).
  std::function<bool(bus::CdrSample&, bridge::SceneModel&, double& sim_time_s)> take;
};

template <class T>
std::function<bool(bus::CdrSample&, bridge::SceneModel&, double&)> take_into_scene(
    bus::RawCdrReader* r) {
  return [r](bus::CdrSample& s, bridge::SceneModel& scene, double& sim_time_s) {
    T m;
    if (!r->take(s, &m)) return false;
    if constexpr (requires { m.stamp.sim_time_s; }) sim_time_s = m.stamp.sim_time_s;
    if constexpr (std::is_same_v<T, msg::VehicleState>) scene.on_state(m);
    if constexpr (std::is_same_v<T, msg::ObstacleTruth>) scene.on_truth(m);
    if constexpr (std::is_same_v<T, msg::ControllerDiagnostics>) scene.on_diagnostics(m);
    if constexpr (std::is_same_v<T, msg::NavigationGoal>) scene.on_goal(m);
    if constexpr (std::is_same_v<T, msg::ServiceStatus>) {
      scene.on_status(Topology::standard().name_of(m.service), m);
    }
    return true;
  };
}

template <class T>
void bind(Topic& t, bus::Participant& p, const bus::QosProfile& q) {
  t.in_scene = std::is_same_v<T, msg::VehicleState> || std::is_same_v<T, msg::ObstacleTruth> ||
               std::is_same_v<T, msg::ControllerDiagnostics> ||
               std::is_same_v<T, msg::NavigationGoal> || std::is_same_v<T, msg::ServiceStatus>;
  t.open = [&p, q](Topic& self) {
    self.reader = p.make_cdr_reader(bus::TopicOf<T>::id, q);
    self.take = take_into_scene<T>(self.reader.get());
  };
}

std::int64_t realtime_ns() {
  timespec now{};
  clock_gettime(CLOCK_REALTIME, &now);
  return static_cast<std::int64_t>(now.tv_sec) * 1'000'000'000 + now.tv_nsec;
}

// The JSON channels' schemas: enough for a tool to see the fields (Foxglove picks its 3D panel
// by the schema name foxglove.SceneUpdate).
constexpr const char* kSceneSchema =
    R"({"title":"foxglove.SceneUpdate","type":"object","properties":{"deletions":{"type":"array"},"entities":{"type":"array"}}})";
constexpr const char* kLiveSchema =
    R"({"title":"blf.LiveView","type":"object","properties":{"sim_time_s":{"type":"number"},"position_m":{"type":"array"},"velocity_m_s":{"type":"array"},"euler_rad":{"type":"array"},"rotor_speed_rad_s":{"type":"array"},"rotor_limit_rad_s":{"type":"number"},"obstacles":{"type":"array"},"waypoints_m":{"type":"array"},"services":{"type":"object"}}})";

}  // namespace

int main(int argc, char** argv) {
  int port = 8765, queue = 4096, wait_clients = 0;
  double scene_hz = 20.0, linger_s = 0.0;
  svc::Service s("bridge", argc, argv, [&](CLI::App& app) {
    app.add_option("--port", port, "TCP port on 127.0.0.1 (0: any free one)")
        ->capture_default_str()
        ->check(CLI::Range(0, 65535));
    app.add_option("--queue", queue, "Frames a client may have queued before the oldest drops")
        ->capture_default_str()
        ->check(CLI::Range(16, 1'000'000));
    app.add_option("--scene-hz", scene_hz, "/blf/scene and /blf/live rate, in flight time [Hz]")
        ->capture_default_str()
        ->check(CLI::Range(1.0, 100.0));
    app.add_option("--wait-clients", wait_clients,
                   "Be ready only once this many clients subscribe (a whole lockstep flight "
                   "live; within the input timeout)")
        ->capture_default_str()
        ->check(CLI::Range(0, 64));
    app.add_option("--linger-s", linger_s,
                   "After the flight, keep serving its last state this long [s]")
        ->capture_default_str()
        ->check(CLI::Range(0.0, 3600.0));
  });
  if (!s.ok()) return s.exit_code();
  try {
    std::vector<Topic> topics;
    std::vector<bridge::ChannelSpec> specs;
    const std::string idl = msg::kIdlText;
#define BLF_BRIDGE_TOPIC(Type, TypeName)                                  \
  {                                                                       \
    Topic t;                                                              \
    t.channel = static_cast<std::uint32_t>(topics.size() + 1);            \
    t.name = bus::TopicOf<msg::Type>::name;                               \
    bus::QosProfile q = s.qos(bus::TopicOf<msg::Type>::id);               \
    q.history_depth = std::max(q.history_depth, kBridgeDepth);            \
    bind<msg::Type>(t, s.participant(), q);                               \
    specs.push_back({t.channel, t.name, "cdr", TypeName, "omgidl", idl}); \
    topics.push_back(std::move(t));                                       \
  }
    BLF_FOR_EACH_TOPIC_TYPE_NAME(BLF_BRIDGE_TOPIC)
#undef BLF_BRIDGE_TOPIC
    const auto scene_channel = static_cast<std::uint32_t>(topics.size() + 1);
    const std::uint32_t live_channel = scene_channel + 1;
    specs.push_back(
        {scene_channel, "/blf/scene", "json", "foxglove.SceneUpdate", "jsonschema", kSceneSchema});
    specs.push_back({live_channel, "/blf/live", "json", "blf.LiveView", "jsonschema", kLiveSchema});

    bridge::ServerOptions so;
    so.port = static_cast<std::uint16_t>(port);
    so.queue_limit = static_cast<std::size_t>(queue);
    so.time_capability = s.lockstep();
    so.metadata = {{"scenario", s.scenario().name},
                   {"mode", s.lockstep() ? "lockstep" : "realtime"},
                   {"timestamps", s.lockstep() ? "simulated" : "reception"},
                   {"vendor", bus::vendor_name(s.vendor())}};
    so.pages = {{"/", bridge::kIndexHtml}};
    bridge::FoxgloveServer server(so, specs);
    bridge::SceneModel scene(s.scenario());
    // The launcher and tests find the port here (with --port 0 too).
    spdlog::info("serving ws://127.0.0.1:{0}/ (Foxglove) and http://127.0.0.1:{0}/ (live page)",
                 server.port());
    {
      std::ofstream f(s.out_dir() / "bridge.port");
      f << server.port() << "\n";
    }
    s.wait_for(
        [&] { return server.subscribed_clients() >= static_cast<std::size_t>(wait_clients); },
        std::to_string(wait_clients) + " subscribed bridge clients (--wait-clients)");
    // The readers of what is watched; returns how many it made.
    auto open_watched = [&] {
      // --linger-s asks to show the final state to a viewer who comes late: the scene is kept
      // from the start.
      const bool scene_watched =
          linger_s > 0.0 || server.subscribed(scene_channel) || server.subscribed(live_channel);
      int opened = 0;
      for (Topic& t : topics) {
        if (t.reader || !(server.subscribed(t.channel) || (t.in_scene && scene_watched))) continue;
        t.open(t);
        ++opened;
      }
      return opened;
    };
    open_watched();
    // With clients waited for, their readers match the flight's writers before it starts, so that
    // they see it from step 0 (as the recorder: docs/recording.md).
    const Topology& topo = Topology::standard();
    s.wait_for(
        [&] {
          for (const Topic& t : topics) {
            if (t.reader && topo.written_among(t.name, s.expected()) &&
                t.reader->matched_writers() == 0)
              return false;
          }
          return true;
        },
        "a writer on every watched topic");
    s.mark_ready();

    const bool sim_time = s.lockstep();
    const double scene_period_s = 1.0 / scene_hz;
    double newest_sim_s = 0.0, next_scene_s = 0.0, next_time_frame_s = 0.0;
    std::int64_t next_scene_wall = 0;
    std::uint64_t scene_sent = 0;
    bus::CdrSample sample;
    auto send_scene = [&](std::uint64_t stamp_ns) {
      if (!scene.has_state()) return;
      if (server.subscribed(scene_channel)) {
        const std::string j = scene.scene_update().dump();
        server.publish(scene_channel, stamp_ns, reinterpret_cast<const std::uint8_t*>(j.data()),
                       j.size());
      }
      if (server.subscribed(live_channel)) {
        const std::string j = scene.live().dump();
        server.publish(live_channel, stamp_ns, reinterpret_cast<const std::uint8_t*>(j.data()),
                       j.size());
      }
      ++scene_sent;
    };
    auto drain = [&] {
      bool any = false;
      for (Topic& t : topics) {
        if (!t.reader) continue;
        double sim_s = -1.0;
        while (t.take(sample, scene, sim_s)) {
          any = true;
          ++t.received;
          if (std::isfinite(sim_s) && sim_s >= 0.0 && sim_s < 1e9) {
            newest_sim_s = std::max(newest_sim_s, sim_s);
          } else {
            sim_s = newest_sim_s;  // no stamp (or a refused one): the newest seen
          }
          const auto stamp = static_cast<std::uint64_t>(
              sim_time ? std::llround(std::max(sim_s, 0.0) * 1e9) : sample.reception_time_ns);
          if (server.subscribed(t.channel)) {
            server.publish(t.channel, stamp, sample.bytes.data(), sample.bytes.size());
          }
          sim_s = -1.0;
        }
      }
      if (sim_time && newest_sim_s >= next_time_frame_s) {  // 100 Hz of flight time
        server.broadcast_time(static_cast<std::uint64_t>(std::llround(newest_sim_s * 1e9)));
        next_time_frame_s = newest_sim_s + 0.01;
      }
      if (sim_time ? newest_sim_s >= next_scene_s : runtime::monotonic_ns() >= next_scene_wall) {
        send_scene(sim_time ? static_cast<std::uint64_t>(std::llround(newest_sim_s * 1e9))
                            : static_cast<std::uint64_t>(realtime_ns()));
        next_scene_s = newest_sim_s + scene_period_s;
        next_scene_wall = runtime::monotonic_ns() + static_cast<std::int64_t>(scene_period_s * 1e9);
      }
      return any;
    };

    std::int64_t finished_at = 0, last_sample = runtime::monotonic_ns(), next_look = 0;
    bus::RawCdrReader* waiter = nullptr;  // the first reader made: waited on when idle
    while (!runtime::stop_requested()) {
      const bool any = drain();
      const std::int64_t now = runtime::monotonic_ns();
      if (now >= next_look) {  // a new subscription: its reader (10 times a second)
        open_watched();
        for (const Topic& t : topics) {
          if (waiter == nullptr && t.reader) waiter = t.reader.get();
        }
        next_look = now + 100'000'000;
      }
      if (any) last_sample = now;
      if (finished_at == 0 && s.plant_finished()) finished_at = now;
      if (finished_at != 0 && now - last_sample > 300'000'000) break;
      if (!any) {
        if (waiter != nullptr) {
          waiter->wait(std::chrono::microseconds(500));
        } else {
          std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
      }
      s.heartbeat(0);
    }
    drain();
    if (sim_time)
      server.broadcast_time(static_cast<std::uint64_t>(std::llround(newest_sim_s * 1e9)));
    send_scene(sim_time ? static_cast<std::uint64_t>(std::llround(newest_sim_s * 1e9))
                        : static_cast<std::uint64_t>(realtime_ns()));  // the final state
    const std::int64_t linger_until =
        runtime::monotonic_ns() + static_cast<std::int64_t>(linger_s * 1e9);
    // Lingering: the final state again at --scene-hz, for a viewer that comes late.
    while (!runtime::stop_requested() && runtime::monotonic_ns() < linger_until) {
      std::this_thread::sleep_for(
          std::chrono::nanoseconds(static_cast<std::int64_t>(scene_period_s * 1e9)));
      send_scene(sim_time ? static_cast<std::uint64_t>(std::llround(newest_sim_s * 1e9))
                          : static_cast<std::uint64_t>(realtime_ns()));
      s.heartbeat(0);
    }
    nlohmann::json per_topic = nlohmann::json::object(), clients = nlohmann::json::array();
    std::uint64_t total = 0;
    for (const Topic& t : topics) {
      per_topic[t.name] = t.received;
      total += t.received;
    }
    for (const bridge::ClientStats& c : server.stats()) {
      clients.push_back({{"remote", c.remote},
                         {"sent", c.sent},
                         {"dropped", c.dropped},
                         {"subscriptions", c.subscriptions}});
    }
    spdlog::info("bridged {} samples to {} clients", total, clients.size());
    s.set_state(svc::ServiceState::kFinished);
    nlohmann::json opened = nlohmann::json::array();  // the topics someone watched
    for (const Topic& t : topics) {
      if (t.reader) opened.push_back(t.name);
    }
    s.write_stats({{"port", server.port()},
                   {"readers", opened},
                   {"received", per_topic},
                   {"scene_updates", scene_sent},
                   {"queue_limit", queue},
                   {"clients", clients}});
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    s.set_state(svc::ServiceState::kFailed);
    return 1;
  }
}
