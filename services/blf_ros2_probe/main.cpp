// blf_ros2_probe: what a ROS 2 node on the domain would see of the mirror (docs/ros2.md), for
// its tests. It subscribes to rt/blf/odom, rt/blf/pose and rt/blf/obstacles as raw CDR under the
// ROS 2 type names, and prints one JSON object on stdout: the writers its discovery found (topic,
// type, keyed, reliability, durability, USER_DATA), every payload received (hex), and the message
// definitions and type hashes the project uses. Bounded: it stops --idle-s after the last sample,
// or at --seconds; loopback only, as every participant of the project (deploy/dds/).
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "bus/bus.hpp"
#include "common/ros2_types.hpp"
#include "runtime/clock.hpp"
#include "runtime/signals.hpp"

using namespace blf;

int main(int argc, char** argv) {
  CLI::App app{"What a ROS 2 node sees of ros2_mirror (tests)"};
  std::string vendor_name = "fastdds";
  int domain = 0, max_samples = 100000;
  double seconds = 60.0, idle_s = 2.0;
  app.add_option("--vendor", vendor_name, "fastdds or cyclonedds")->capture_default_str();
  app.add_option("--domain", domain, "DDS domain id")->capture_default_str();
  app.add_option("--seconds", seconds, "stop after this long at most [s]")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 600.0));
  app.add_option("--idle-s", idle_s, "stop this long after the last sample [s]")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 60.0));
  app.add_option("--max-samples", max_samples, "payloads kept per topic")
      ->capture_default_str()
      ->check(CLI::Range(1, 1'000'000));
  CLI11_PARSE(app, argc, argv);
  const auto vendor = bus::parse_vendor(vendor_name);
  if (!vendor) {
    std::fprintf(stderr, "blf_ros2_probe: --vendor is fastdds or cyclonedds\n");
    return 2;
  }
  try {
    runtime::install_stop_handlers();
    auto p =
        bus::make_participant(*vendor, {domain, "blf_ros2_probe", {}}, [](const bus::Event&) {});
    const std::map<std::string, std::pair<bus::ForeignType, const char*>> topics = {
        {"rt/blf/odom", {bus::ForeignType::kRos2Odometry, ros2::kOdometry}},
        {"rt/blf/pose", {bus::ForeignType::kRos2PoseStamped, ros2::kPoseStamped}},
        {"rt/blf/obstacles", {bus::ForeignType::kRos2MarkerArray, ros2::kMarkerArray}}};
    bus::QosProfile
        q;  // as a ROS 2 subscriber (reliable, volatile), deep enough for a lockstep burst
    q.history_depth = 1000;
    std::map<std::string, std::unique_ptr<bus::RawCdrReader>> readers;
    nlohmann::json samples = nlohmann::json::object(), definitions = nlohmann::json::object();
    for (const auto& [name, t] : topics) {
      readers[name] = p->make_foreign_reader(t.first, name, q);
      samples[name] = nlohmann::json::array();
      definitions[t.second] = {{"schema", ros2::definition(t.second)},
                               {"type_hash", ros2::type_hash(t.second)}};
    }
    std::printf("{\"probe\": \"ready\"}\n");  // the test starts the flight after this line
    std::fflush(stdout);
    const std::int64_t start = runtime::monotonic_ns();
    std::int64_t last = 0, next_look = 0;
    std::map<std::string, nlohmann::json> seen;  // discovered writers, by topic, type, USER_DATA
    bus::CdrSample sample;
    static const char* kHex = "0123456789abcdef";
    while (!runtime::stop_requested()) {
      const std::int64_t now = runtime::monotonic_ns();
      if (now - start > static_cast<std::int64_t>(seconds * 1e9)) break;
      if (last != 0 && now - last > static_cast<std::int64_t>(idle_s * 1e9)) break;
      bool any = false;
      for (auto& [name, r] : readers) {
        while (r->take(sample, nullptr)) {
          any = true;
          if (samples[name].size() >= static_cast<std::size_t>(max_samples)) continue;
          std::string hex;
          for (std::uint8_t b : sample.bytes) {
            hex.push_back(kHex[b >> 4]);
            hex.push_back(kHex[b & 15]);
          }
          samples[name].push_back(hex);
        }
      }
      if (any) last = now;
      // The mirror's writers leave with it: what discovery says is noted while they are there.
      if (now >= next_look) {
        for (const bus::RemoteWriter& w : p->remote_writers()) {
          if (!topics.contains(w.topic)) continue;
          seen[w.topic + "|" + w.type + "|" + w.user_data] = {
              {"topic", w.topic},
              {"type", w.type},
              {"keyed", w.keyed},
              {"reliable", w.reliable},
              {"transient_local", w.transient_local},
              {"user_data", w.user_data}};
        }
        next_look = now + 50'000'000;
      }
      if (!any) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    nlohmann::json writers = nlohmann::json::array();
    for (const auto& [k, w] : seen) writers.push_back(w);
    std::printf(
        "%s\n",
        nlohmann::json{{"writers", writers}, {"samples", samples}, {"definitions", definitions}}
            .dump()
            .c_str());
    std::fflush(stdout);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "blf_ros2_probe: %s\n", e.what());
    return 1;
  }
}
