// Integration tests of the bus seam over real DDS on loopback, for every (writer vendor, reader
// vendor) pair, plus the Fast DDS guard against a profile that did not take effect.
// Run through ctest (tests/CMakeLists.txt sets the loopback configurations in the environment).
// Domain 42. Other processes may share the domain, so every test keys its samples with an id of
// its own, filters on it, and waits for matching with >= 1; waits always have a deadline.
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <ostream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "bus/bus.hpp"
#include "bus/qos.hpp"

extern char** environ;

namespace blf::bus {
// Readable parameter names in test listings.
void PrintTo(Vendor v, std::ostream* os) {
  *os << vendor_name(v);
}
}  // namespace blf::bus

namespace {

using namespace std::chrono_literals;
using blf::bus::Event;
using blf::bus::EventKind;
using blf::bus::QosProfile;
using blf::bus::Vendor;
using Clock = std::chrono::steady_clock;
namespace msg = blf::msg;
namespace bus = blf::bus;

constexpr int kDomain = 42;
constexpr auto kMatchTimeout = 5s;  // cross-vendor late joiners take about 1 s (NOTES §3)

// A key no other process or test uses.
std::uint32_t unique_id() {
  static std::atomic<std::uint32_t> n{0};
  return (static_cast<std::uint32_t>(getpid()) << 8) ^ ++n;
}

template <class F>
bool eventually(F&& done, Clock::duration timeout) {
  const auto end = Clock::now() + timeout;
  while (!done()) {
    if (Clock::now() > end) return false;
    std::this_thread::sleep_for(2ms);  // polling interval, not a guess at delivery time
  }
  return true;
}

class Recorder {
 public:
  bus::EventHandler handler() {
    return [this](const Event& e) {
      std::lock_guard lock(mu_);
      events_.push_back(e);
    };
  }
  void clear() {
    std::lock_guard lock(mu_);
    events_.clear();
  }
  std::optional<Event> find(EventKind k, const std::string& topic) const {
    std::lock_guard lock(mu_);
    for (const auto& e : events_)
      if (e.kind == k && e.topic == topic) return e;
    return std::nullopt;
  }

 private:
  mutable std::mutex mu_;
  std::vector<Event> events_;
};

// Creates a participant; nullptr if that backend is a stub that was not built.
std::unique_ptr<bus::Participant> participant(Vendor v, const char* name, Recorder& rec) {
  try {
    return bus::make_participant(v, {kDomain, name}, rec.handler());
  } catch (const bus::BusError& e) {
    if (std::string(e.what()) == "not built") return nullptr;
    throw;
  }
}

// One writer-side and one reader-side participant per vendor for the whole run; each test makes
// its own endpoints. Fast DDS 2.9 never reuses a participant id within a process, and a
// participant whose id is beyond maxInitialPeersRange (16) is never found through the initial
// peers, so a fresh pair per test would stop matching after eight Fast DDS pairs.
class Participants : public ::testing::Environment {
 public:
  struct Side {
    Recorder rec;
    std::unique_ptr<bus::Participant> p;
    bool tried = false;
  };
  static Side& get(Vendor v, bool reader) {
    Side& s = sides_[static_cast<int>(v)][reader ? 1 : 0];
    if (!s.tried) {
      s.tried = true;
      s.p = participant(v, reader ? "bus_test_reader" : "bus_test_writer", s.rec);
    }
    s.rec.clear();
    return s;
  }
  void TearDown() override {  // before main returns, while the vendors' singletons still live
    for (auto& vendor : sides_)
      for (auto& side : vendor) side.p.reset();
  }

 private:
  static inline Side sides_[2][2];
};
[[maybe_unused]] auto* const kParticipants = ::testing::AddGlobalTestEnvironment(new Participants);

template <class W, class R>
bool matched(const W& w, const R& r) {
  return eventually([&] { return w.matched_readers() >= 1 && r.matched_writers() >= 1; },
                    kMatchTimeout);
}

// Takes samples until one satisfies `pred`, waiting up to `timeout` in all.
template <class T, class P>
bool take_where(bus::Reader<T>& r, P&& pred, T& out, Clock::duration timeout = 5s) {
  const auto end = Clock::now() + timeout;
  for (;;) {
    while (r.take(out))
      if (pred(out)) return true;
    const auto left = end - Clock::now();
    if (left <= Clock::duration::zero()) return false;
    r.wait(std::min<Clock::duration>(left, 100ms));
  }
}

// Distinct values, including the awkward ones, so a swapped or truncated field shows up.
class Filler {
 public:
  double next() {
    const int k = n_++;
    switch (k) {
      case 1:
        return -0.0;
      case 4:
        return std::numeric_limits<double>::denorm_min();
      case 7:
        return std::numeric_limits<double>::max();
      case 9:
        return std::bit_cast<double>(std::uint64_t{0x7ff8'0000'dead'beefULL});  // NaN
      default:
        return std::ldexp(1.0 + k / 97.0, k % 13 - 6) * (k % 2 ? -1.0 : 1.0);
    }
  }
  template <std::size_t N>
  void fill(std::array<double, N>& a) {
    for (auto& x : a) x = next();
  }

 private:
  int n_ = 0;
};

template <std::size_t N>
void expect_bits(const std::array<double, N>& a, const std::array<double, N>& b, const char* f) {
  for (std::size_t i = 0; i < N; ++i)
    EXPECT_EQ(std::bit_cast<std::uint64_t>(a[i]), std::bit_cast<std::uint64_t>(b[i]))
        << f << "[" << i << "]";
}

using Combo = std::tuple<Vendor, Vendor>;  // (writer, reader)

class BusPairTest : public ::testing::TestWithParam<Combo> {
 protected:
  void SetUp() override {
    auto& w = Participants::get(writer_vendor(), false);
    auto& r = Participants::get(reader_vendor(), true);
    if (!w.p || !r.p) GTEST_SKIP() << "a backend of this pair is not built";
    wp_ = w.p.get(), rp_ = r.p.get();
    wrec_ = &w.rec, rrec_ = &r.rec;
  }
  Vendor writer_vendor() const { return std::get<0>(GetParam()); }
  Vendor reader_vendor() const { return std::get<1>(GetParam()); }

  bus::Participant *wp_ = nullptr, *rp_ = nullptr;
  Recorder *wrec_ = nullptr, *rrec_ = nullptr;
};

QosProfile lockstep(bus::TopicId t) {
  return bus::qos_for(t, bus::TimingMode::kLockstep, bus::TopicRates{});
}

TEST_P(BusPairTest, VehicleStateRoundTripIsBitExact) {
  const auto q = lockstep(bus::TopicId::kVehicleState);
  bus::Writer<msg::VehicleState> w(*wp_, q);
  bus::Reader<msg::VehicleState> r(*rp_, q);
  ASSERT_TRUE(matched(w, r));

  msg::VehicleState s;
  s.vehicle_id = unique_id();
  s.stamp = {0x0123'4567'89ab'cdefULL, 12.345678901234567, -1'234'567'890'123LL,
             0xfedc'ba98'7654'3210ULL};
  Filler f;
  f.fill(s.position_m), f.fill(s.velocity_m_s), f.fill(s.euler_rad), f.fill(s.body_rate_rad_s);
  f.fill(s.rotor_speed_rad_s);
  w.write(s);

  msg::VehicleState got;
  ASSERT_TRUE(take_where(
      r, [&](const auto& m) { return m.vehicle_id == s.vehicle_id; }, got));
  EXPECT_EQ(got.stamp.sim_step, s.stamp.sim_step);
  EXPECT_EQ(std::bit_cast<std::uint64_t>(got.stamp.sim_time_s),
            std::bit_cast<std::uint64_t>(s.stamp.sim_time_s));
  EXPECT_EQ(got.stamp.state_wall_time_ns, s.stamp.state_wall_time_ns);
  EXPECT_EQ(got.stamp.writer_seq, s.stamp.writer_seq);
  expect_bits(got.position_m, s.position_m, "position_m");
  expect_bits(got.velocity_m_s, s.velocity_m_s, "velocity_m_s");
  expect_bits(got.euler_rad, s.euler_rad, "euler_rad");
  expect_bits(got.body_rate_rad_s, s.body_rate_rad_s, "body_rate_rad_s");
  expect_bits(got.rotor_speed_rad_s, s.rotor_speed_rad_s, "rotor_speed_rad_s");
}

TEST_P(BusPairTest, KeyedObstacleTracksArriveAsTwoInstances) {
  const auto q = lockstep(bus::TopicId::kObstacleTrack);
  bus::Writer<msg::ObstacleTrack> w(*wp_, q);
  bus::Reader<msg::ObstacleTrack> r(*rp_, q);
  ASSERT_TRUE(matched(w, r));

  const std::uint32_t vehicle = unique_id();
  for (std::uint32_t id : {7u, 9u}) {
    msg::ObstacleTrack t;
    t.vehicle_id = vehicle;
    t.obstacle_id = id;
    t.position_m = {1.0 * id, 2.0 * id, 3.0 * id};
    t.position_cov_m2[8] = 0.01 * id;
    w.write(t);
  }
  std::map<std::uint32_t, msg::ObstacleTrack> seen;
  msg::ObstacleTrack got;
  while (seen.size() < 2 && take_where(
                                r, [&](const auto& m) { return m.vehicle_id == vehicle; }, got))
    seen[got.obstacle_id] = got;
  ASSERT_EQ(seen.size(), 2u);
  for (std::uint32_t id : {7u, 9u}) {
    ASSERT_TRUE(seen.count(id)) << "obstacle " << id;
    EXPECT_EQ(seen[id].position_m[2], 3.0 * id);
    EXPECT_EQ(seen[id].position_cov_m2[8], 0.01 * id);
  }
}

TEST_P(BusPairTest, TransientLocalLateJoinerGetsNavigationGoal) {
  const auto q = lockstep(bus::TopicId::kNavigationGoal);
  ASSERT_TRUE(q.transient_local && q.reliable);
  bus::Writer<msg::NavigationGoal> w(*wp_, q);
  msg::NavigationGoal g;
  g.vehicle_id = unique_id();
  g.waypoint_count = 2;
  g.waypoints_m[3] = 4.5;
  g.yaw_rad = 0.25;
  w.write(g);  // before any reader exists

  bus::Reader<msg::NavigationGoal> r(*rp_, q);
  ASSERT_TRUE(matched(w, r));
  msg::NavigationGoal got;
  ASSERT_TRUE(take_where(
      r, [&](const auto& m) { return m.vehicle_id == g.vehicle_id; }, got));
  EXPECT_EQ(got.waypoint_count, 2u);
  EXPECT_EQ(got.waypoints_m[3], 4.5);
  EXPECT_EQ(got.yaw_rad, 0.25);
}

TEST_P(BusPairTest, IncompatibleReliabilityIsReported) {
  QosProfile best_effort, reliable;
  best_effort.reliable = false;
  reliable.reliable = true;
  const std::string topic = bus::topic_name(bus::TopicId::kControllerDiagnostics);
  bus::Writer<msg::ControllerDiagnostics> w(*wp_, best_effort);
  bus::Reader<msg::ControllerDiagnostics> r(*rp_, reliable);
  const bool fast_w = writer_vendor() == Vendor::kFastDds;
  const bool fast_r = reader_vendor() == Vendor::kFastDds;
  // On the Fast DDS side(s); between two Cyclone participants, on either side.
  auto reported = [&] {
    const auto ew = wrec_->find(EventKind::kIncompatibleQos, topic);
    const auto er = rrec_->find(EventKind::kIncompatibleQos, topic);
    if (fast_w || fast_r) return (!fast_w || ew) && (!fast_r || er);
    return ew || er;
  };
  ASSERT_TRUE(eventually(reported, kMatchTimeout));
  for (const Recorder* rec : {fast_w ? wrec_ : nullptr, fast_r ? rrec_ : nullptr}) {
    if (rec == nullptr) continue;
    const auto e = rec->find(EventKind::kIncompatibleQos, topic);
    EXPECT_NE(e->detail.find("RELIABILITY"), std::string::npos) << e->detail;
    EXPECT_GE(e->total, 1);
  }
  EXPECT_EQ(r.matched_writers(), 0);
}

// Informational: one-hop latency of VehicleState with the lockstep QoS, one sample in flight.
TEST_P(BusPairTest, OneHopLatency) {
  const auto q = lockstep(bus::TopicId::kVehicleState);
  bus::Writer<msg::VehicleState> w(*wp_, q);
  bus::Reader<msg::VehicleState> r(*rp_, q);
  ASSERT_TRUE(matched(w, r));
  msg::VehicleState s, got;
  s.vehicle_id = unique_id();
  std::vector<double> us;
  auto next = Clock::now();
  for (std::uint64_t i = 0; i < 300; ++i) {
    std::this_thread::sleep_until(next += 1ms);  // pacing at 1 kHz
    s.stamp.writer_seq = i;
    const auto t0 = Clock::now();
    w.write(s);
    auto same = [&](const auto& m) {
      return m.vehicle_id == s.vehicle_id && m.stamp.writer_seq == i;
    };
    ASSERT_TRUE(take_where(r, same, got, 1s)) << "sample " << i;
    us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
  }
  std::sort(us.begin(), us.end());
  const double median = us[us.size() / 2], p99 = us[us.size() * 99 / 100];
  std::printf("[latency] %s -> %s: median %.0f us, p99 %.0f us\n",
              bus::vendor_name(writer_vendor()), bus::vendor_name(reader_vendor()), median, p99);
  RecordProperty("median_us", static_cast<int>(median));
  RecordProperty("p99_us", static_cast<int>(p99));
  EXPECT_LT(median, 20'000.0);  // sanity only; numbers go in the report
}

std::string combo_name(const ::testing::TestParamInfo<Combo>& i) {
  return std::string(bus::vendor_name(std::get<0>(i.param))) + "_to_" +
         bus::vendor_name(std::get<1>(i.param));
}

INSTANTIATE_TEST_SUITE_P(
    Vendors, BusPairTest,
    ::testing::Combine(::testing::Values(Vendor::kFastDds, Vendor::kCycloneDds),
                       ::testing::Values(Vendor::kFastDds, Vendor::kCycloneDds)),
    combo_name);

class BusReaderTest : public ::testing::TestWithParam<Vendor> {};

TEST_P(BusReaderTest, WaitTimesOutWithoutData) {
  auto& side = Participants::get(GetParam(), true);
  if (!side.p) GTEST_SKIP() << "backend not built";
  bus::Reader<msg::ObstacleTruth> r(*side.p, lockstep(bus::TopicId::kObstacleTruth));
  const auto t0 = Clock::now();
  EXPECT_FALSE(r.wait(50ms));
  const auto dt = Clock::now() - t0;
  EXPECT_GE(dt, 45ms);
  EXPECT_LT(dt, 500ms);
  msg::ObstacleTruth m;
  EXPECT_FALSE(r.take(m));
}

INSTANTIATE_TEST_SUITE_P(Vendors, BusReaderTest,
                         ::testing::Values(Vendor::kFastDds, Vendor::kCycloneDds),
                         [](const auto& i) { return std::string(bus::vendor_name(i.param)); });

// ---- The Fast DDS guard, each case in a fresh bus_guard_probe process. ----

struct ProbeResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

// Runs the probe with the current environment, minus FASTRTPS_DEFAULT_PROFILES_FILE, plus
// `profiles` as that variable if given.
ProbeResult run_probe(std::optional<std::string> profiles, bool isolate) {
  std::vector<std::string> env;
  for (char** e = environ; *e != nullptr; ++e)
    if (std::string_view(*e).rfind("FASTRTPS_DEFAULT_PROFILES_FILE=", 0) != 0) env.emplace_back(*e);
  if (profiles) env.push_back("FASTRTPS_DEFAULT_PROFILES_FILE=" + *profiles);
  std::vector<char*> envp, argv;
  for (auto& s : env) envp.push_back(s.data());
  envp.push_back(nullptr);
  std::string bin = BLF_GUARD_PROBE_BIN, flag = "--isolate";
  argv.push_back(bin.data());
  if (isolate) argv.push_back(flag.data());
  argv.push_back(nullptr);

  int fds[2];
  if (pipe(fds) != 0) return {};
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, fds[1], 1);
  posix_spawn_file_actions_adddup2(&fa, fds[1], 2);
  posix_spawn_file_actions_addclose(&fa, fds[0]);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, bin.c_str(), &fa, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&fa);
  close(fds[1]);
  ProbeResult res;
  if (rc != 0) {
    close(fds[0]);
    res.output = "posix_spawn failed";
    return res;
  }
  const auto end = Clock::now() + 20s;
  char buf[4096];
  for (;;) {
    pollfd p{fds[0], POLLIN, 0};
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now());
    if (left.count() <= 0) {
      kill(pid, SIGKILL);  // our own child, by PID
      res.output += "\n[probe timed out]";
      break;
    }
    if (poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
    const ssize_t n = read(fds[0], buf, sizeof buf);
    if (n <= 0) break;
    res.output.append(buf, static_cast<std::size_t>(n));
  }
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  res.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return res;
}

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name + "_" + std::to_string(getpid()) + ".xml";
  std::ofstream(path) << text;
  return path;
}

constexpr const char* kRefused = "BusError: Fast DDS";

TEST(FastDdsGuard, StartsWithTheLoopbackProfile) {
  const auto r = run_probe(BLF_FASTDDS_PROFILE, /*isolate=*/false);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("started"), std::string::npos) << r.output;
}

TEST(FastDdsGuard, RefusesWhenTheVariableIsUnset) {
  const auto r = run_probe(std::nullopt, true);
  ASSERT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find(kRefused), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("FASTRTPS_DEFAULT_PROFILES_FILE is not set"), std::string::npos)
      << r.output;
}

TEST(FastDdsGuard, RefusesWhenTheFileIsMissing) {
  const auto r = run_probe("/nonexistent/fastdds_loopback.xml", true);
  ASSERT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("does not name an existing file"), std::string::npos) << r.output;
}

// A profile that parses but leaves the builtin transports on. Its locators are pinned to
// 127.0.0.1 and the probe is isolated, so even a broken guard would keep to this machine.
TEST(FastDdsGuard, RefusesAProfileWithBuiltinTransports) {
  const std::string lo = "<locator><udpv4><address>127.0.0.1</address></udpv4></locator>";
  const auto path =
      write_temp("builtin_on",
                 "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
                 "<dds xmlns=\"http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles\"><profiles>"
                 "<participant profile_name=\"builtin_on\" is_default_profile=\"true\"><rtps>"
                 "<useBuiltinTransports>true</useBuiltinTransports><builtin>"
                 "<metatrafficUnicastLocatorList>" +
                     lo +
                     "</metatrafficUnicastLocatorList>"
                     "<initialPeersList>" +
                     lo +
                     "</initialPeersList></builtin>"
                     "<defaultUnicastLocatorList>" +
                     lo +
                     "</defaultUnicastLocatorList>"
                     "</rtps></participant></profiles></dds>\n");
  const auto r = run_probe(path, true);
  std::remove(path.c_str());
  ASSERT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("refuses to start"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("builtin transports"), std::string::npos) << r.output;
}

// A misspelled (unparsable) file: Fast DDS logs an error and keeps its defaults.
TEST(FastDdsGuard, RefusesAnUnparsableProfile) {
  const auto path = write_temp("broken", "<dds><profiles><participant is_default_profile=\"true\"");
  const auto r = run_probe(path, true);
  std::remove(path.c_str());
  ASSERT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("builtin transports"), std::string::npos) << r.output;
}

}  // namespace
