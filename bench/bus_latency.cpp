// blf_bus_latency: one-hop latency of the bus seam (common/bus/bus.hpp), ping/pong in two
// processes, in the manner of Cyclone's ddsperf.
//
//   blf_bus_latency pong --vendor cyclonedds --domain 120 &
//   blf_bus_latency ping --vendor cyclonedds --domain 120 --rate-hz 1000 --count 5000
//
// ping publishes msg::VehicleState (168 bytes of XCDR1 payload) with its send time in
// stamp.state_wall_time_ns, pong takes each one (blocking in Reader::wait, like ddsperf's waitset
// mode) and echoes the stamp in a msg::RotorCommand, and ping measures the round trip when the
// echo arrives. One-hop latency = RTT / 2, the same definition ddsperf prints. --rate-hz 0 sends
// the next ping as soon as the echo of the previous one is in (closed loop, like lockstep and
// like ddsperf's `ping` without a rate).
//
// Both ends wait until their own writer and reader are matched, then ping probes until an echo
// comes back (matching is asymmetric, and across vendors it can take about 1 s), then the first
// --warmup samples are discarded. Everything is bounded: --count samples, --timeout seconds.
// ping prints one JSON object on stdout; progress goes to stderr. Exit codes: 0 measured,
// 1 never matched / no echo / timed out, 2 bad arguments, 3 middleware error.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "bus/bus.hpp"
#include "bus/qos.hpp"
#include "runtime/clock.hpp"
#include "runtime/signals.hpp"

namespace {

using namespace blf;
using std::int64_t;
using std::uint64_t;

// Markers in stamp.sim_step; measured samples carry their sequence number there.
constexpr uint64_t kProbe = std::numeric_limits<uint64_t>::max();
constexpr uint64_t kStop = kProbe - 1;

struct Options {
  std::string role;
  bus::Vendor vendor = bus::Vendor::kFastDds;
  int domain = 0;
  double rate_hz = 1000.0;
  long count = 5000;
  long warmup = 500;
  double timeout_s = 30.0;
  double match_timeout_s = 10.0;
  bus::TimingMode qos = bus::TimingMode::kLockstep;
};

[[noreturn]] void usage(const std::string& error, int code = 2) {
  if (!error.empty()) std::fprintf(stderr, "blf_bus_latency: %s\n", error.c_str());
  std::fprintf(code == 0 ? stdout : stderr,
               "usage: blf_bus_latency ping|pong [--vendor fastdds|cyclonedds] [--domain N]\n"
               "       [--rate-hz HZ (1000; 0 = next ping on each echo)] [--count N (5000)]\n"
               "       [--warmup N (500)] [--timeout S (30, whole run)]\n"
               "       [--match-timeout S (10)] [--qos lockstep|realtime]\n"
               "QoS: that of VehicleState and RotorCommand in the given timing mode\n"
               "(lockstep: reliable, keep-last 64; realtime: best effort, keep-last 1).\n");
  std::exit(code);
}

Options parse(int argc, char** argv) {
  Options o;
  if (argc < 2) usage("missing role");
  o.role = argv[1];
  if (o.role == "-h" || o.role == "--help") usage("", 0);
  if (o.role != "ping" && o.role != "pong") usage("role must be ping or pong, not " + o.role);
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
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
      } else if (a == "--warmup") {
        o.warmup = std::stol(v);
      } else if (a == "--match-timeout") {
        o.match_timeout_s = std::stod(v);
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
  if (o.rate_hz < 0 || o.rate_hz > 100000) usage("--rate-hz out of 0..100000");
  if (o.count < 1 || o.warmup < 0 || o.timeout_s <= 0 || o.match_timeout_s <= 0) {
    usage("--count must be >= 1, --warmup >= 0, the timeouts > 0");
  }
  return o;
}

int64_t seconds_ns(double s) {
  return static_cast<int64_t>(s * 1e9);
}

// Quantiles (nearest rank) of samples in ns, reported in µs.
nlohmann::json summary_us(std::vector<int64_t> v) {
  if (v.empty()) return {{"count", 0}};
  std::sort(v.begin(), v.end());
  const auto q = [&](double p) {
    const auto i = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5);
    return static_cast<double>(v[i]) * 1e-3;
  };
  double sum = 0;
  for (const int64_t x : v) sum += static_cast<double>(x);
  return {{"count", v.size()},
          {"min", q(0.0)},
          {"median", q(0.5)},
          {"p90", q(0.9)},
          {"p99", q(0.99)},
          {"max", q(1.0)},
          {"mean", sum / static_cast<double>(v.size()) * 1e-3}};
}

// Polls until both local endpoints are matched; false on timeout or stop.
template <class W, class R>
bool wait_matched(const W& w, const R& r, int64_t deadline_ns) {
  while (!runtime::stop_requested() && runtime::monotonic_ns() < deadline_ns) {
    if (w.matched_readers() > 0 && r.matched_writers() > 0) return true;
    runtime::sleep_until_ns(runtime::monotonic_ns() + 2'000'000);
  }
  return false;
}

int run_pong(const Options& o, bus::Participant& p, const bus::TopicRates& rates, int64_t t0) {
  bus::Reader<msg::VehicleState> in(p, bus::qos_for(bus::TopicId::kVehicleState, o.qos, rates));
  bus::Writer<msg::RotorCommand> out(p, bus::qos_for(bus::TopicId::kRotorCommand, o.qos, rates));
  const int64_t deadline = t0 + seconds_ns(o.timeout_s);
  const int64_t match_deadline = std::min(deadline, t0 + seconds_ns(o.match_timeout_s));
  if (!wait_matched(out, in, match_deadline)) {
    std::fprintf(stderr,
                 "blf_bus_latency pong: no ping matched within %.1f s on domain %d (%s); is ping "
                 "running with the same --domain, and the loopback DDS environment set?\n",
                 static_cast<double>(match_deadline - t0) * 1e-9, o.domain,
                 bus::vendor_name(o.vendor));
    return 1;
  }
  std::fprintf(stderr, "pong: matched after %.0f ms\n",
               static_cast<double>(runtime::monotonic_ns() - t0) * 1e-6);
  msg::VehicleState s;
  msg::RotorCommand c;
  long echoed = 0;
  while (!runtime::stop_requested() && runtime::monotonic_ns() < deadline) {
    if (!in.wait(std::chrono::milliseconds(100))) continue;
    while (in.take(s)) {
      if (s.stamp.sim_step == kStop) {
        std::fprintf(stderr, "pong: %ld samples echoed; ping said stop\n", echoed);
        return 0;
      }
      c.stamp = s.stamp;
      out.write(c);
      ++echoed;
    }
  }
  std::fprintf(stderr, "pong: %s after %ld samples echoed without a stop from ping\n",
               runtime::stop_requested() ? "stopped by signal" : "timed out", echoed);
  return 1;
}

int run_ping(const Options& o, bus::Participant& p, const bus::TopicRates& rates, int64_t t0) {
  bus::Writer<msg::VehicleState> out(p, bus::qos_for(bus::TopicId::kVehicleState, o.qos, rates));
  bus::Reader<msg::RotorCommand> in(p, bus::qos_for(bus::TopicId::kRotorCommand, o.qos, rates));
  const int64_t deadline = t0 + seconds_ns(o.timeout_s);
  const int64_t match_deadline = std::min(deadline, t0 + seconds_ns(o.match_timeout_s));
  const auto fail = [&](const char* what) {
    std::fprintf(stderr,
                 "blf_bus_latency ping: %s within %.1f s on domain %d (%s); is pong running with "
                 "the same --domain, and the loopback DDS environment set?\n",
                 what, static_cast<double>(match_deadline - t0) * 1e-9, o.domain,
                 bus::vendor_name(o.vendor));
    return 1;
  };
  if (!wait_matched(out, in, match_deadline)) return fail("no pong matched");
  const int64_t matched_ns = runtime::monotonic_ns();

  // Probe every 20 ms until an echo proves both directions; the remote side may match later.
  msg::VehicleState s;
  msg::RotorCommand c;
  s.stamp.sim_step = kProbe;
  bool echoed = false;
  while (!echoed && !runtime::stop_requested() && runtime::monotonic_ns() < match_deadline) {
    s.stamp.state_wall_time_ns = runtime::monotonic_ns();
    out.write(s);
    if (in.wait(std::chrono::milliseconds(20))) {
      while (in.take(c)) echoed = echoed || c.stamp.sim_step == kProbe;
    }
  }
  if (!echoed) return fail("no echo from pong");
  const int64_t ready_ns = runtime::monotonic_ns();
  std::fprintf(stderr, "ping: matched after %.0f ms, first echo after %.0f ms; %ld + %ld warm-up\n",
               static_cast<double>(matched_ns - t0) * 1e-6,
               static_cast<double>(ready_ns - t0) * 1e-6, o.count, o.warmup);

  const long total = o.count + o.warmup;
  const int64_t period = o.rate_hz > 0 ? static_cast<int64_t>(1e9 / o.rate_hz) : 0;
  std::vector<int64_t> rtt, write_cost;
  rtt.reserve(static_cast<std::size_t>(o.count));
  write_cost.reserve(static_cast<std::size_t>(o.count));
  long sent = 0, received = 0, stale = 0;
  const auto on_echo = [&](const msg::RotorCommand& e, int64_t now) {
    if (e.stamp.sim_step >= kStop) return;  // a late probe echo
    const auto seq = static_cast<long>(e.stamp.sim_step);
    if (seq >= sent) {
      ++stale;
      return;
    }
    ++received;
    if (seq >= o.warmup) rtt.push_back(now - e.stamp.state_wall_time_ns);
  };
  // Takes every echo until `until_ns` (or, closed loop, until the echo of `seq` is in).
  const auto receive_until = [&](int64_t until_ns, long want_seq) {
    for (;;) {
      const int64_t left = until_ns - runtime::monotonic_ns();
      if (left <= 0 || runtime::stop_requested()) return false;
      if (!in.wait(std::chrono::nanoseconds(left))) return false;
      const int64_t now = runtime::monotonic_ns();
      bool got = false;
      while (in.take(c)) {
        on_echo(c, now);
        got = got || static_cast<long>(c.stamp.sim_step) == want_seq;
      }
      if (want_seq >= 0 && got) return true;
    }
  };

  int64_t next = runtime::monotonic_ns() + 1'000'000;
  int64_t last_progress = runtime::monotonic_ns();
  while (sent < total && !runtime::stop_requested() && runtime::monotonic_ns() < deadline) {
    if (period > 0) runtime::sleep_until_ns(next);
    s.stamp.sim_step = static_cast<uint64_t>(sent);
    s.stamp.writer_seq = static_cast<uint64_t>(sent);
    const int64_t before = runtime::monotonic_ns();
    s.stamp.state_wall_time_ns = before;
    out.write(s);
    if (sent >= o.warmup) write_cost.push_back(runtime::monotonic_ns() - before);
    ++sent;
    if (period > 0) {
      next += period;
      // Fell behind by more than a period (preempted): resynchronise instead of bursting.
      if (next < runtime::monotonic_ns() - period) next = runtime::monotonic_ns() + period;
      receive_until(next, -1);
    } else {
      receive_until(std::min(deadline, runtime::monotonic_ns() + 1'000'000'000), sent - 1);
    }
    if (runtime::monotonic_ns() - last_progress > 1'000'000'000) {
      last_progress = runtime::monotonic_ns();
      std::fprintf(stderr, "ping: %ld / %ld sent, %ld echoes\n", sent, total, received);
    }
  }
  const bool complete = sent == total;
  // Late echoes: up to 500 ms more.
  if (received < sent) {
    const int64_t drain = std::min(deadline, runtime::monotonic_ns() + 500'000'000);
    while (received < sent && receive_until(drain, sent - 1)) {
    }
  }
  const int64_t end_ns = runtime::monotonic_ns();
  s.stamp.sim_step = kStop;
  for (int i = 0; i < 3; ++i) out.write(s);  // best effort in realtime QoS: say it thrice
  // Give the stop marker time to leave before the participant is deleted.
  runtime::sleep_until_ns(runtime::monotonic_ns() + 100'000'000);

  std::vector<int64_t> one_hop(rtt.size());
  std::transform(rtt.begin(), rtt.end(), one_hop.begin(), [](int64_t x) { return x / 2; });
  nlohmann::json j = {
      {"tool", "blf_bus_latency"},
      {"vendor", bus::vendor_name(o.vendor)},
      {"domain", o.domain},
      {"qos", o.qos == bus::TimingMode::kLockstep ? "lockstep (reliable, keep-last 64)"
                                                  : "realtime (best effort, keep-last 1)"},
      {"rate_hz", o.rate_hz},
      {"payload", "VehicleState 168 B -> RotorCommand 73 B (XCDR1, without headers)"},
      {"warmup", o.warmup},
      {"sent", sent},
      {"received", received},
      {"lost", sent - received},
      {"stale_echoes", stale},
      {"complete", complete},
      {"match_ms", static_cast<double>(matched_ns - t0) * 1e-6},
      {"first_echo_ms", static_cast<double>(ready_ns - t0) * 1e-6},
      {"measure_s", static_cast<double>(end_ns - ready_ns) * 1e-9},
      {"one_hop_us", summary_us(one_hop)},
      {"rtt_us", summary_us(rtt)},
      {"write_call_us", summary_us(write_cost)},
  };
  std::cout << j.dump() << std::endl;
  if (!complete) {
    std::fprintf(stderr, "blf_bus_latency ping: %s after %ld of %ld samples\n",
                 runtime::stop_requested() ? "stopped by signal" : "timed out", sent, total);
    return 1;
  }
  if (rtt.empty()) {
    std::fprintf(stderr, "blf_bus_latency ping: no echo of a measured sample came back\n");
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  runtime::install_stop_handlers();
  const int64_t t0 = runtime::monotonic_ns();  // match times count from participant creation
  try {
    auto p = bus::make_participant(
        o.vendor, {o.domain, "blf_bus_latency_" + o.role, {}}, [](const bus::Event& e) {
          if (e.kind == bus::EventKind::kIncompatibleQos) {
            std::fprintf(stderr, "%s: incompatible QoS: %s\n", e.topic.c_str(), e.detail.c_str());
          }
        });
    const bus::TopicRates rates;
    return o.role == "ping" ? run_ping(o, *p, rates, t0) : run_pong(o, *p, rates, t0);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "blf_bus_latency %s: %s\n", o.role.c_str(), e.what());
    return 3;
  }
}
