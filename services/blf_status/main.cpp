// blf_status: follows ServiceStatus on a domain and prints one JSON line per sample, for the
// launcher (deploy/launch.py) and for people: which service is starting, ready, running,
// finished or failed, its failsafe state and the last plant step it handled. Ends on SIGINT or
// SIGTERM, or with --until-finished once the clock (plant_sim) has finished or failed.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "bus/bus.hpp"
#include "node/topology.hpp"
#include "runtime/clock.hpp"
#include "runtime/signals.hpp"
#include "sim/failsafe.hpp"

using namespace blf;

namespace {

const char* state_name(std::uint8_t s) {
  static const char* names[] = {"starting", "ready", "running", "finished", "failed"};
  return s < 5 ? names[s] : "unknown";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Follow ServiceStatus: one JSON line per sample"};
  std::string vendor_name = "fastdds";
  int domain = 0;
  bool until_finished = false;
  app.add_option("--vendor", vendor_name, "fastdds or cyclonedds")->capture_default_str();
  app.add_option("--domain", domain, "DDS domain id")->capture_default_str();
  app.add_flag("--until-finished", until_finished, "Exit once the clock has finished or failed");
  CLI11_PARSE(app, argc, argv);
  const auto vendor = bus::parse_vendor(vendor_name);
  if (!vendor) {
    std::fprintf(stderr, "blf_status: --vendor: '%s' is not fastdds or cyclonedds\n",
                 vendor_name.c_str());
    return 2;
  }
  try {
    runtime::install_stop_handlers();
    auto p = bus::make_participant(*vendor, {domain, "blf_status", {}}, [](const bus::Event&) {});
    // Every sample, not the last per service: a reader of depth 1 can miss a short-lived state
    // (ready -> running within one poll), and across vendors instances may not be told apart.
    bus::QosProfile q = bus::qos_for(bus::TopicId::kServiceStatus, bus::TimingMode::kLockstep, {});
    q.history_depth = 256;
    bus::Reader<msg::ServiceStatus> status(*p, q);
    const Topology& topo = Topology::standard();
    std::printf("{\"monitor\": \"started\"}\n");
    std::fflush(stdout);
    msg::ServiceStatus st;
    while (!runtime::stop_requested()) {
      if (!status.wait(std::chrono::milliseconds(100))) continue;
      while (status.take(st)) {
        const NodeDecl* n = topo.node(st.service);
        const nlohmann::json j = {
            {"service", topo.name_of(st.service)},
            {"vehicle_id", st.vehicle_id},
            {"state", state_name(st.state)},
            {"failsafe", failsafe_name(static_cast<FailsafeState>(st.failsafe))},
            {"vendor", bus::vendor_name(static_cast<bus::Vendor>(st.vendor))},
            {"heartbeat", st.heartbeat},
            {"last_sim_step", st.last_sim_step},
            {"last_sim_time_s", st.last_sim_time_s},
            {"run_duration_s", st.run_duration_s},
            {"scenario_digest", st.scenario_digest}};
        std::printf("%s\n", j.dump().c_str());
        std::fflush(stdout);
        if (until_finished && n != nullptr && n->role == topology::Role::kClock && st.state >= 3) {
          return 0;
        }
      }
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "blf_status: %s\n", e.what());
    return 1;
  }
}
