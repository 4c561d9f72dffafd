// blf_rogue: a hostile writer for fault tests (docs/faults.md, "Validated inputs"). It joins a
// domain as any process on the machine could and writes bad samples of one topic: NaN values,
// values out of range, stamps far in the future, a NavigationGoal with an impossible count, or
// (--kind bitflip) plausible samples with random bits of their CDR payload flipped, sent raw; a
// payload that no longer decodes never leaves it and is counted as undecodable.
// Bounded: it writes --count samples at --rate-hz after --start-after-s, then exits. Loopback
// only, as every participant of the project (deploy/dds/). With $BLF_SECURITY_ENCLAVE set it
// presents that enclave's identity (docs/security.md): a writer its permissions do not allow is
// refused, and it says so on stdout and exits 3.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <thread>

#include "bus/bus.hpp"
#include "cdr_codec.hpp"
#include "runtime/clock.hpp"
#include "runtime/signals.hpp"

using namespace blf;

namespace {

enum class Kind { kNaN, kOutOfRange, kFuture, kBitFlip };

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The bad sample of topic T, numbered i.
template <class T>
T bad_sample(Kind kind, std::uint64_t i) {
  T m{};
  if constexpr (requires { m.stamp; }) {
    m.stamp = {i, 0.0, runtime::monotonic_ns(), i};
    if (kind == Kind::kFuture) m.stamp = {1'000'000'000 + i, 1e6, runtime::monotonic_ns(), i};
  }
  if constexpr (requires { m.rotor_speed_rad_s; }) {
    m.rotor_speed_rad_s.fill(kind == Kind::kNaN ? kNaN : (kind == Kind::kOutOfRange ? 1e7 : 700.0));
  }
  if constexpr (requires { m.thrust_N; }) {
    m.thrust_N = kind == Kind::kNaN ? kNaN : (kind == Kind::kOutOfRange ? -50.0 : 19.62);
  }
  if constexpr (requires { m.position_m; }) {
    if (kind == Kind::kBitFlip) m.position_m = {1.0, 2.0, 3.0};
  }
  if constexpr (requires { m.position_m; }) {
    if (kind == Kind::kNaN) m.position_m = {kNaN, kNaN, kNaN};
  }
  if constexpr (requires { m.euler_rad; }) {
    if (kind == Kind::kOutOfRange) m.euler_rad = {4.0, 0.0, 0.0};
  }
  if constexpr (requires { m.obstacle_id; }) m.obstacle_id = 1;  // the scenarios' first id
  if constexpr (requires { m.waypoint_count; }) {
    m.waypoint_count = kind == Kind::kOutOfRange ? 100000 : 1;
    m.waypoint_tolerance_m = 0.5;
    if (kind == Kind::kNaN) m.waypoints_m[0] = kNaN;
  }
  return m;
}

// Writes plausible samples of T with 1 to 3 random bits of their payload (after the
// encapsulation header) flipped, raw; {written, undecodable}.
template <class T>
std::pair<long, long> run_bitflips(bus::Participant& p, bus::TimingMode mode, long count,
                                   std::chrono::nanoseconds period, std::uint64_t seed) {
  auto w = p.make_cdr_writer(bus::TopicOf<T>::id, bus::qos_for(bus::TopicOf<T>::id, mode, {}));
  std::mt19937_64 rng(seed);
  long written = 0, undecodable = 0;
  for (long i = 0; i < count && !runtime::stop_requested(); ++i) {
    msg::CdrWriter enc;
    msg::encode(enc, bad_sample<T>(Kind::kBitFlip, static_cast<std::uint64_t>(i)));
    std::vector<std::uint8_t> b = enc.bytes();
    const int flips = 1 + static_cast<int>(rng() % 3);
    for (int f = 0; f < flips; ++f) {
      const std::size_t bit = 32 + rng() % (8 * (b.size() - 4));
      b[bit / 8] = static_cast<std::uint8_t>(b[bit / 8] ^ (1u << (bit % 8)));
    }
    try {
      w->write(b);
      ++written;
    } catch (const bus::BusError&) {
      ++undecodable;  // e.g. a boolean that is neither 0 nor 1
    }
    std::this_thread::sleep_for(period);
  }
  return {written, undecodable};
}

template <class T>
int run(bus::Participant& p, bus::TimingMode mode, Kind kind, long count, double rate_hz,
        double start_after_s, std::uint64_t seed) {
  // The writer exists (and matches) from the start; it writes after --start-after-s.
  std::unique_ptr<bus::Writer<T>> typed;
  if (kind != Kind::kBitFlip)
    typed = std::make_unique<bus::Writer<T>>(p, bus::qos_for(bus::TopicOf<T>::id, mode, {}));
  const std::int64_t start = runtime::monotonic_ns();
  while (!runtime::stop_requested() &&
         runtime::monotonic_ns() - start < static_cast<std::int64_t>(start_after_s * 1e9)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const auto period = std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / rate_hz));
  if (kind == Kind::kBitFlip) {
    const auto [written, undecodable] = run_bitflips<T>(p, mode, count, period, seed);
    std::printf("{\"rogue\": \"%s\", \"written\": %ld, \"undecodable\": %ld}\n",
                bus::TopicOf<T>::name, written, undecodable);
    std::fflush(stdout);  // out before the middleware's teardown, whatever happens there
    return 0;
  }
  bus::Writer<T>& w = *typed;
  long written = 0;
  int matched_max = 0;  // the most readers it ever reached: 0 means none took a sample
  for (; written < count && !runtime::stop_requested(); ++written) {
    w.write(bad_sample<T>(kind, static_cast<std::uint64_t>(written)));
    matched_max = std::max(matched_max, w.matched_readers());
    std::this_thread::sleep_for(period);
  }
  std::printf(
      "{\"rogue\": \"%s\", \"written\": %ld, \"matched_readers\": %d, "
      "\"matched_readers_max\": %d}\n",
      bus::TopicOf<T>::name, written, w.matched_readers(), matched_max);
  std::fflush(stdout);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"A hostile writer of bad samples on one topic (fault tests)"};
  std::string vendor_name = "fastdds", topic, kind_name = "nan", mode_name = "realtime";
  int domain = 0;
  long count = 100;
  double rate_hz = 100.0, start_after_s = 0.0;
  app.add_option("--vendor", vendor_name, "fastdds or cyclonedds")->capture_default_str();
  app.add_option("--domain", domain, "DDS domain id")->capture_default_str();
  app.add_option("--mode", mode_name, "the flight's timing mode, for the topic's QoS")
      ->check(CLI::IsMember({"lockstep", "realtime"}))
      ->capture_default_str();
  app.add_option("--topic", topic, "the topic to write, e.g. RotorCommand")->required();
  app.add_option("--kind", kind_name, "nan, out_of_range, future (stamps) or bitflip")
      ->capture_default_str();
  std::uint64_t seed = 1;
  app.add_option("--seed", seed, "the bit flips' seed")->capture_default_str();
  app.add_option("--count", count, "samples to write")->check(CLI::Range(1L, 1'000'000L));
  app.add_option("--rate-hz", rate_hz, "write rate [Hz]")->check(CLI::Range(1.0, 10000.0));
  app.add_option("--start-after-s", start_after_s, "wait this long first [s]")
      ->check(CLI::Range(0.0, 600.0));
  CLI11_PARSE(app, argc, argv);
  const std::map<std::string, Kind> kinds = {{"nan", Kind::kNaN},
                                             {"out_of_range", Kind::kOutOfRange},
                                             {"future", Kind::kFuture},
                                             {"bitflip", Kind::kBitFlip}};
  const auto vendor = bus::parse_vendor(vendor_name);
  if (!vendor || !kinds.contains(kind_name)) {
    std::fprintf(stderr,
                 "blf_rogue: --vendor is fastdds or cyclonedds, --kind one of nan, "
                 "out_of_range, future, bitflip\n");
    return 2;
  }
  std::unique_ptr<bus::Participant> p;  // outlives the catch: the refusal is said first
  try {
    runtime::install_stop_handlers();
    p = bus::make_participant(*vendor, {domain, "blf_rogue", {}}, [](const bus::Event&) {});
    int rc = -1;
    for (std::size_t t = 0; t < bus::kTopicCount; ++t) {
      const auto id = static_cast<bus::TopicId>(t);
      if (topic != bus::topic_name(id)) continue;
      bus::with_topic_type(id, [&](const auto* type) {
        using T = std::remove_cv_t<std::remove_pointer_t<decltype(type)>>;
        rc = run<T>(
            *p, mode_name == "lockstep" ? bus::TimingMode::kLockstep : bus::TimingMode::kRealTime,
            kinds.at(kind_name), count, rate_hz, start_after_s, seed);
      });
    }
    if (rc < 0) {
      std::fprintf(stderr, "blf_rogue: --topic: '%s' is no topic of idl/blf_msgs.idl\n",
                   topic.c_str());
      return 2;
    }
    return rc;
  } catch (const bus::BusError& e) {
    std::printf("{\"rogue\": \"%s\", \"refused\": \"%s\"}\n", topic.c_str(), e.what());
    std::fflush(stdout);
    std::fprintf(stderr, "blf_rogue: %s\n", e.what());
    return 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "blf_rogue: %s\n", e.what());
    return 1;
  }
}
