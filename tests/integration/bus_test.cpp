// Integration tests of the bus seam over real DDS on loopback, for every (writer vendor, reader
// vendor) pair. The Fast DDS guard has its own file (bus_guard_test.cpp), same executable.
// Run through ctest (tests/CMakeLists.txt sets the loopback configurations in the environment).
// Domain 42. Other processes may share the domain, so every test keys its samples with an id of
// its own, filters on it, and waits for matching with >= 1; waits always have a deadline.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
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
constexpr auto kMatchTimeout = 5s;  // cross-vendor late joiners take about 1 s (docs/dds.md)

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
  std::string dump() const {  // for failure messages
    std::lock_guard lock(mu_);
    std::string out;
    for (const auto& e : events_)
      out += std::string("\n  ") + bus::event_name(e.kind) + " " + e.topic + ": " + e.detail;
    return out;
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
    return bus::make_participant(v, {kDomain, name, {}}, rec.handler());
  } catch (const bus::BusError& e) {
    if (std::string(e.what()) == "not built") return nullptr;
    throw;
  }
}

// One writer-side and one reader-side participant per vendor for the whole run; each test makes
// its own endpoints. Fast DDS 2.9 never reuses a participant id (hence its ports) within a
// process, and two participants whose ids are both beyond maxInitialPeersRange (16) never find
// each other, so a fresh pair per test stops matching after eight Fast DDS pairs.
struct Side {
  Recorder rec;
  std::unique_ptr<bus::Participant> p;
  bool tried = false;
  std::string error;  // why creating `p` failed, reported by every test that needs it
};

class Participants : public ::testing::Environment {
 public:
  static Side& get(Vendor v, bool reader) {
    Side& s = sides_[static_cast<int>(v)][reader ? 1 : 0];
    if (!s.tried) {
      s.tried = true;
      try {
        s.p = participant(v, reader ? "bus_test_reader" : "bus_test_writer", s.rec);
      } catch (const std::exception& e) {
        s.error = e.what();
      }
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

// Writes `m` every 20 ms until the reader takes a sample satisfying `pred`. matched() alone is not
// enough: Fast DDS 2.9 keeps deleted Cyclone endpoints matched (it ignores Cyclone's SEDP
// dispose), so the counts can be >= 1 before this pair has matched, and a volatile sample
// written before the match is never delivered.
template <class T, class P>
bool deliver(bus::Writer<T>& w, bus::Reader<T>& r, const T& m, P&& pred, T& got) {
  for (const auto end = Clock::now() + 5s; Clock::now() < end;) {
    w.write(m);
    if (take_where(r, pred, got, 20ms)) return true;
  }
  return false;
}

// Distinct values, including the awkward ones (-0, denormal, max, a NaN with a payload), so a
// swapped, truncated or converted field shows up.
class Filler {
 public:
  template <std::size_t N>
  void fill(std::array<double, N>& a) {
    static const double odd[] = {-0.0, std::numeric_limits<double>::denorm_min(),
                                 std::numeric_limits<double>::max(),
                                 std::bit_cast<double>(std::uint64_t{0x7ff8'0000'dead'beefULL})};
    for (auto& x : a) {
      const double sign = n_ % 2 ? -1.0 : 1.0;
      x = n_ % 5 == 1 && n_ / 5 < 4 ? odd[n_ / 5] : sign * std::ldexp(1.0 + n_ / 97.0, n_ % 13 - 6);
      ++n_;
    }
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
    if (!w.error.empty() || !r.error.empty()) FAIL() << w.error << r.error;
    if (!w.p || !r.p) GTEST_SKIP() << "a backend of this pair is not built";
    wp_ = w.p.get(), rp_ = r.p.get();
    wrec_ = &w.rec, rrec_ = &r.rec;
  }
  Vendor writer_vendor() const { return std::get<0>(GetParam()); }

  template <class T>
  void expect_incompatible(const QosProfile& offered, const QosProfile& requested,
                           const char* policy) {
    const std::string topic = bus::TopicOf<T>::name;
    bus::Writer<T> w(*wp_, offered);
    bus::Reader<T> r(*rp_, requested);
    auto reported = [&] {
      return wrec_->find(EventKind::kIncompatibleQos, topic) &&
             rrec_->find(EventKind::kIncompatibleQos, topic);
    };
    EXPECT_TRUE(eventually(reported, kMatchTimeout))
        << "writer:" << wrec_->dump() << "\nreader:" << rrec_->dump();
    for (const Recorder* rec : {wrec_, rrec_}) {
      const auto e = rec->find(EventKind::kIncompatibleQos, topic);
      ASSERT_TRUE(e) << topic << (rec == wrec_ ? " writer side" : " reader side");
      EXPECT_NE(e->detail.find(policy), std::string::npos) << e->detail;
      EXPECT_GE(e->total, 1);
    }
    EXPECT_EQ(r.matched_writers(), 0) << topic;
  }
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
  msg::VehicleState got;
  ASSERT_TRUE(deliver(
      w, r, s, [&](const auto& m) { return m.vehicle_id == s.vehicle_id; }, got));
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
  std::map<std::uint32_t, msg::ObstacleTrack> seen;
  msg::ObstacleTrack got;
  for (std::uint32_t id : {7u, 9u}) {
    msg::ObstacleTrack t;
    t.vehicle_id = vehicle;
    t.obstacle_id = id;
    t.position_m = {1.0 * id, 2.0 * id, 3.0 * id};
    t.position_cov_m2[8] = 0.01 * id;
    const bool ok = deliver(
        w, r, t, [&](const auto& m) { return m.vehicle_id == vehicle && m.obstacle_id == id; },
        got);
    if (ok) seen[id] = got;
  }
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

// Each side reports the refused match, the writer as offered, the reader as requested, with
// the policy; here a best-effort writer and a reliable reader, and so on.
TEST_P(BusPairTest, IncompatibleQosIsReported) {
  QosProfile best_effort, reliable, slow, fast, long_lease, short_lease;
  best_effort.reliable = false;
  slow.deadline = 100ms, fast.deadline = 50ms;
  long_lease.liveliness_lease = 2s, short_lease.liveliness_lease = 1s;
  expect_incompatible<msg::ControllerDiagnostics>(best_effort, reliable, "RELIABILITY");
  expect_incompatible<msg::AttitudeSetpoint>(slow, fast, "DEADLINE");
  expect_incompatible<msg::ServiceStatus>(long_lease, short_lease, "LIVELINESS");
}

// A writer that falls silent misses its offered deadline and its reader the requested one, on
// every side. Fast DDS to Fast DDS, the reader also reports the writer alive (AUTOMATIC, finite
// lease); a Fast DDS reader of a Cyclone writer was seen to miss that event about once in 25 full
// runs (with stale Cyclone endpoints around, see deliver()), so only that pair checks it.
TEST_P(BusPairTest, DeadlineMissAndLivelinessAreReported) {
  QosProfile q;
  q.deadline = 20ms;
  q.liveliness_lease = 1s;
  const std::string topic = bus::topic_name(bus::TopicId::kRotorCommand);
  bus::Writer<msg::RotorCommand> w(*wp_, q);
  bus::Reader<msg::RotorCommand> r(*rp_, q);
  ASSERT_TRUE(matched(w, r));
  msg::RotorCommand c, got;
  c.vehicle_id = unique_id();
  ASSERT_TRUE(deliver(
      w, r, c, [&](const auto& m) { return m.vehicle_id == c.vehicle_id; }, got));
  // ... then silence.
  const bool fast_pair = writer_vendor() == Vendor::kFastDds && reader_vendor() == Vendor::kFastDds;
  auto all_seen = [&] {
    return wrec_->find(EventKind::kOfferedDeadlineMissed, topic) &&
           rrec_->find(EventKind::kDeadlineMissed, topic) &&
           (!fast_pair || rrec_->find(EventKind::kLivelinessChanged, topic));
  };
  EXPECT_TRUE(eventually(all_seen, 2s))
      << "writer:" << wrec_->dump() << "\nreader:" << rrec_->dump();
  EXPECT_TRUE(wrec_->find(EventKind::kOfferedDeadlineMissed, topic)) << "writer side";
  EXPECT_TRUE(rrec_->find(EventKind::kDeadlineMissed, topic)) << "reader side";
  if (!fast_pair) return;
  const auto alive = rrec_->find(EventKind::kLivelinessChanged, topic);
  ASSERT_TRUE(alive) << "reader side";
  EXPECT_GE(alive->total, 1) << alive->detail;  // total: the alive count
}

// Informational: one-hop latency of VehicleState with the lockstep QoS, one sample in flight.
TEST_P(BusPairTest, OneHopLatency) {
  const auto q = lockstep(bus::TopicId::kVehicleState);
  bus::Writer<msg::VehicleState> w(*wp_, q);
  bus::Reader<msg::VehicleState> r(*rp_, q);
  ASSERT_TRUE(matched(w, r));
  msg::VehicleState s, got;
  s.vehicle_id = unique_id();
  s.stamp.writer_seq = ~0ULL;
  ASSERT_TRUE(deliver(
      w, r, s, [&](const auto& m) { return m.vehicle_id == s.vehicle_id; }, got));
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

// The key this test owns, on whichever key the topic has (T may be const).
template <class T>
decltype(auto) own_key(T& m) {
  if constexpr (requires { m.vehicle_id; }) {
    return (m.vehicle_id);
  } else {
    return (m.obstacle_id);
  }
}

// A step filter (stride 5, phase 2) passes exactly the samples of its steps, on the writer side
// or the reader's; a reader without one on the same topic gets every step. For every layout of
// keys before the stamp (the Fast DDS filter reads the step at a fixed offset).
template <class T>
void expect_step_filter(bus::Participant& wp, bus::Participant& rp) {
  const auto q = lockstep(bus::TopicOf<T>::id);
  bus::Writer<T> w(wp, q);
  bus::Reader<T> filtered(rp, q, bus::StepFilter{5, 2});
  bus::Reader<T> all(rp, q);
  ASSERT_TRUE(matched(w, filtered) && matched(w, all)) << bus::TopicOf<T>::name;
  T m{};
  own_key(m) = unique_id();
  const std::uint32_t key = own_key(m);
  const auto ours = [&](const T& s) { return own_key(s) == key; };
  // Matched both ways: a sample of a passing step (2), written until each reader has one (a
  // reader can match the writer before the writer matches it, and then misses what is written).
  m.stamp.sim_step = 2;
  T got{};
  bool to_filtered = false, to_all = false;
  for (const auto end = Clock::now() + 5s; !(to_filtered && to_all) && Clock::now() < end;) {
    w.write(m);
    to_filtered = to_filtered || take_where(filtered, ours, got, 10ms);
    to_all = to_all || take_where(all, ours, got, 10ms);
  }
  ASSERT_TRUE(to_filtered && to_all) << bus::TopicOf<T>::name << ": " << to_filtered << to_all;
  for (std::uint64_t k = 3; k <= 27; ++k) {
    m.stamp.sim_step = k;
    w.write(m);
  }
  std::vector<std::uint64_t> every, due;
  while (every.empty() || every.back() != 27) {
    ASSERT_TRUE(take_where(all, ours, got)) << bus::TopicOf<T>::name << " after " << every.size();
    if (got.stamp.sim_step >= 3) every.push_back(got.stamp.sim_step);
  }
  while (due.empty() || due.back() != 27) {
    ASSERT_TRUE(take_where(filtered, ours, got)) << bus::TopicOf<T>::name;
    if (got.stamp.sim_step >= 3) due.push_back(got.stamp.sim_step);
  }
  EXPECT_EQ(every.size(), 25u) << bus::TopicOf<T>::name;
  EXPECT_EQ(due, (std::vector<std::uint64_t>{7, 12, 17, 22, 27})) << bus::TopicOf<T>::name;
  // Nothing else comes after the last one.
  EXPECT_FALSE(take_where(filtered, ours, got, 200ms)) << got.stamp.sim_step;
}

TEST_P(BusPairTest, StepFilterPassesOnlyItsSteps) {
  expect_step_filter<msg::VehicleState>(*wp_, *rp_);      // one 4-byte key
  expect_step_filter<msg::ObstacleTrack>(*wp_, *rp_);     // two
  expect_step_filter<msg::BarrierClearance>(*wp_, *rp_);  // 4 + 1 bytes
  expect_step_filter<msg::ObstacleTruth>(*wp_, *rp_);     // obstacle_id only
  expect_step_filter<msg::StateEstimate>(*wp_, *rp_);     // filtered with the estimator on
}

TEST_P(BusPairTest, StepFilterOnATopicWithoutAStampIsRefused) {
  const auto q = lockstep(bus::TopicId::kNavigationGoal);
  EXPECT_THROW(bus::Reader<msg::NavigationGoal>(*rp_, q, bus::StepFilter{5, 0}), bus::BusError);
}

TEST_P(BusPairTest, StepFilterWithAPhaseNotBelowItsStrideIsRefused) {
  const auto q = lockstep(bus::TopicId::kVehicleState);
  EXPECT_THROW(bus::Reader<msg::VehicleState>(*rp_, q, bus::StepFilter{5, 5}), bus::BusError);
  EXPECT_THROW(bus::Reader<msg::VehicleState>(*rp_, q, bus::StepFilter{0, 0}), bus::BusError);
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
  if (!side.error.empty()) FAIL() << side.error;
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

}  // namespace
