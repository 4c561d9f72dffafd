// blf_rec_load: offered load for the recorder throughput benchmark
// (bench/recorder_throughput.py). Publishes msg::VehicleState through the bus seam at a set rate
// for a fixed count, then tells the recorder the run is over and waits for it to leave.
//
//   recorder --scenario S --topics VehicleState --out DIR --domain 150 &
//   blf_rec_load --domain 150 --rate-hz 20000 --count 40000 --ready-file DIR/ready/recorder
//                --scenario S
//
// The samples look like a hovering vehicle (smooth motion plus noise in every double), so zstd
// sees realistic entropy, not zeros; stamp.writer_seq counts from 0, which the recorder checks
// for gaps. Sequence: wait until the writer matched a reader and --ready-file exists (the
// recorder has matched us), publish --count samples paced at --rate-hz (a late publisher catches
// up without sleeping, resynchronising after 10 ms behind), publish ServiceStatus FINISHED as
// plant_sim (the recorder then drains until 300 ms without a sample and exits), wait until the
// reader is gone. Everything is bounded by --timeout. Prints one JSON object on stdout.
// Exit codes: 0 done, 1 not matched / timed out, 2 bad arguments, 3 middleware error.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <random>
#include <stdexcept>
#include <string>

#include "bus/bus.hpp"
#include "bus/qos.hpp"
#include "common/service.hpp"
#include "runtime/clock.hpp"
#include "runtime/signals.hpp"

namespace {

using namespace blf;
using std::int64_t;

struct Options {
  bus::Vendor vendor = bus::Vendor::kFastDds;
  int domain = 0;
  double rate_hz = 1000.0;
  long count = 2000;
  std::string ready_file;
  std::uint64_t scenario_digest = 0;  // of the recorder's --scenario: its FINISHED counts only then
  double timeout_s = 30.0;
  bus::TimingMode qos = bus::TimingMode::kLockstep;
};

[[noreturn]] void usage(const std::string& error, int code = 2) {
  if (!error.empty()) std::fprintf(stderr, "blf_rec_load: %s\n", error.c_str());
  std::fprintf(code == 0 ? stdout : stderr,
               "usage: blf_rec_load [--vendor fastdds|cyclonedds] [--domain N]\n"
               "       [--rate-hz HZ (1000)] [--count N (2000)] [--ready-file PATH]\n"
               "       [--timeout S (30, whole run)] [--qos lockstep|realtime]\n"
               "       [--scenario FILE (the recorder's: it ends on this flight's FINISHED)]\n"
               "QoS: that of VehicleState in the given timing mode (the recorder's --mode).\n");
  std::exit(code);
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help") usage("", 0);
    if (i + 1 >= argc) usage(a + " needs a value");
    const std::string v = argv[++i];
    try {
      if (a == "--vendor") {
        const auto p = bus::parse_vendor(v);
        if (!p) usage("unknown vendor " + v);
        o.vendor = *p;
      } else if (a == "--domain") {
        o.domain = std::stoi(v);
      } else if (a == "--rate-hz") {
        o.rate_hz = std::stod(v);
      } else if (a == "--count") {
        o.count = std::stol(v);
      } else if (a == "--ready-file") {
        o.ready_file = v;
      } else if (a == "--scenario") {
        std::ifstream in(v, std::ios::binary);
        if (!in) usage("cannot read --scenario " + v);
        const std::string text{std::istreambuf_iterator<char>(in),
                               std::istreambuf_iterator<char>()};
        o.scenario_digest = svc::scenario_digest(text, {});
      } else if (a == "--timeout") {
        o.timeout_s = std::stod(v);
      } else if (a == "--qos") {
        if (v != "lockstep" && v != "realtime") usage("--qos must be lockstep or realtime");
        o.qos = v == "lockstep" ? bus::TimingMode::kLockstep : bus::TimingMode::kRealTime;
      } else {
        usage("unknown option " + a);
      }
    } catch (const std::logic_error&) {
      usage("bad value for " + a + ": " + v);
    }
  }
  if (o.rate_hz <= 0 || o.rate_hz > 1e6) usage("--rate-hz out of (0, 1e6]");
  if (o.count < 1 || o.timeout_s <= 0) usage("--count must be >= 1, --timeout > 0");
  return o;
}

// Sample i of a hover at 1 kHz simulated: smooth motion plus noise, every field populated.
void fill(msg::VehicleState& s, long i, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  const double t = static_cast<double>(i) * 1e-3;  // [s]
  s.stamp.sim_step = static_cast<std::uint64_t>(i);
  s.stamp.sim_time_s = t;
  s.stamp.state_wall_time_ns = runtime::monotonic_ns();
  s.stamp.writer_seq = static_cast<std::uint64_t>(i);
  for (std::size_t k = 0; k < 3; ++k) {
    const double w = 0.5 + 0.3 * static_cast<double>(k);  // [rad/s]
    s.position_m[k] = (k == 2 ? 2.0 : 0.0) + 0.05 * std::sin(w * t) + 1e-4 * n(rng);
    s.velocity_m_s[k] = 0.05 * w * std::cos(w * t) + 1e-3 * n(rng);
    s.euler_rad[k] = 0.01 * std::sin(3.0 * w * t) + 1e-4 * n(rng);
    s.body_rate_rad_s[k] = 0.03 * w * std::cos(3.0 * w * t) + 1e-3 * n(rng);
  }
  for (std::size_t k = 0; k < 4; ++k) s.rotor_speed_rad_s[k] = 700.0 + 5.0 * n(rng);
}

int run(const Options& o, bus::Participant& p, int64_t t0) {
  const bus::TopicRates rates;
  bus::Writer<msg::VehicleState> out(p, bus::qos_for(bus::TopicId::kVehicleState, o.qos, rates));
  bus::Writer<msg::ServiceStatus> status(p,
                                         bus::qos_for(bus::TopicId::kServiceStatus, o.qos, rates));
  const int64_t deadline = t0 + static_cast<int64_t>(o.timeout_s * 1e9);
  const auto ready = [&] {
    return out.matched_readers() > 0 && status.matched_readers() > 0 &&
           (o.ready_file.empty() || std::filesystem::exists(o.ready_file));
  };
  while (!ready()) {
    if (runtime::stop_requested() || runtime::monotonic_ns() > deadline) {
      std::fprintf(stderr,
                   "blf_rec_load: no recorder matched and ready within %.1f s (domain %d)\n",
                   o.timeout_s, o.domain);
      return 1;
    }
    runtime::sleep_until_ns(runtime::monotonic_ns() + 2'000'000);
  }
  // The recorder's ready file appears after its reader matched our writer; let the remote side's
  // reliable handshake settle before the clock starts.
  runtime::sleep_until_ns(runtime::monotonic_ns() + 100'000'000);
  const int64_t matched_ns = runtime::monotonic_ns();

  std::mt19937_64 rng(42);
  msg::VehicleState s;
  const auto period = static_cast<int64_t>(1e9 / o.rate_hz);  // [ns]
  long sent = 0, resyncs = 0;
  int64_t next = runtime::monotonic_ns();
  const int64_t start = next;
  while (sent < o.count && !runtime::stop_requested() && runtime::monotonic_ns() < deadline) {
    // Sleep only when more than 50 µs early: shorter sleeps overshoot by the timer slack.
    if (next - runtime::monotonic_ns() > 50'000) runtime::sleep_until_ns(next);
    fill(s, sent, rng);
    out.write(s);
    ++sent;
    next += period;
    if (runtime::monotonic_ns() - next > 10'000'000) {  // more than 10 ms behind
      next = runtime::monotonic_ns();
      ++resyncs;
    }
  }
  const int64_t end = runtime::monotonic_ns();

  msg::ServiceStatus st;
  st.service = 0;  // plant_sim
  st.state = 3;    // finished
  st.timing_mode = o.qos == bus::TimingMode::kLockstep ? 0 : 1;
  st.vendor = static_cast<std::uint8_t>(o.vendor);
  st.wall_time_ns = end;
  st.scenario_digest = o.scenario_digest;
  status.write(st);
  // Stay (serving retransmissions) until the recorder has drained and left.
  while (out.matched_readers() > 0 && !runtime::stop_requested() &&
         runtime::monotonic_ns() < deadline) {
    runtime::sleep_until_ns(runtime::monotonic_ns() + 5'000'000);
  }
  const bool complete = sent == o.count;
  const double secs = static_cast<double>(end - start) * 1e-9;
  nlohmann::json j = {{"tool", "blf_rec_load"},
                      {"vendor", bus::vendor_name(o.vendor)},
                      {"domain", o.domain},
                      {"qos", o.qos == bus::TimingMode::kLockstep ? "lockstep" : "realtime"},
                      {"topic", "VehicleState"},
                      {"target_rate_hz", o.rate_hz},
                      {"sent", sent},
                      {"complete", complete},
                      {"publish_s", secs},
                      {"achieved_rate_hz", secs > 0 ? static_cast<double>(sent) / secs : 0.0},
                      {"resyncs", resyncs},
                      {"match_ms", static_cast<double>(matched_ns - t0) * 1e-6},
                      {"recorder_left", out.matched_readers() == 0}};
  std::cout << j.dump() << std::endl;
  if (!complete) {
    std::fprintf(stderr, "blf_rec_load: %s after %ld of %ld samples\n",
                 runtime::stop_requested() ? "stopped by signal" : "timed out", sent, o.count);
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  runtime::install_stop_handlers();
  const int64_t t0 = runtime::monotonic_ns();
  try {
    auto p =
        bus::make_participant(o.vendor, {o.domain, "blf_rec_load", {}}, [](const bus::Event& e) {
          if (e.kind == bus::EventKind::kIncompatibleQos) {
            std::fprintf(stderr, "%s: incompatible QoS: %s\n", e.topic.c_str(), e.detail.c_str());
          }
        });
    return run(o, *p, t0);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "blf_rec_load: %s\n", e.what());
    return 3;
  }
}
