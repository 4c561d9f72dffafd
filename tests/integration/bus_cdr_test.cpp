// Raw CDR endpoints (recording and replay; part of bus_tests), for every (writer vendor, reader
// vendor) pair: typed writer -> raw reader gives the wire payload (checked against an independent
// XCDR1 encoding) and the struct; replayed bytes reach a typed reader as the identical struct and
// a raw reader as the identical bytes; a keyed topic keeps its instances; malformed payloads are
// refused. Domain 42 and shared participants as in bus_test.cpp; samples keyed with our own ids.
//
// Padding: XCDR1 aligns members to their size (VehicleState: bytes 8..11, after the key) and pads
// a payload to a multiple of 4 (RotorCommand: 77 -> 80 bytes). Cyclone writes padding as zeros
// and the trailing pad count into the options (00 01 00 03); Fast CDR skips padding unwritten, so
// Fast DDS sends whatever its pooled, reused payload buffer held there (seen: bytes of an earlier
// replayed sample), options 00 00. So payloads are compared except padding; padding is reported.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <ostream>
#include <set>
#include <string>
#include <thread>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "bus/bus.hpp"
#include "bus/qos.hpp"

namespace blf::bus {
void PrintTo(Vendor v, std::ostream* os);  // readable parameter names; defined in bus_test.cpp
}  // namespace blf::bus

namespace {

using namespace std::chrono_literals;
using blf::bus::TopicId;
using blf::bus::Vendor;
using Clock = std::chrono::steady_clock;
using Bytes = std::vector<std::uint8_t>;
namespace bus = blf::bus;
namespace msg = blf::msg;

constexpr int kDomain = 42;
constexpr auto kMatchTimeout = 5s;  // cross-vendor late joiners take about 1 s (docs/dds.md)

// A key no other process or test uses.
std::uint32_t unique_id() {
  static std::atomic<std::uint32_t> n{0};
  return (static_cast<std::uint32_t>(getpid()) << 8) ^ (0x40u | ++n);
}

std::int64_t realtime_ns() {  // CLOCK_REALTIME
  return std::chrono::system_clock::now().time_since_epoch() / 1ns;
}

// Writer-side and reader-side participants per vendor ([vendor][reader]), created on first use,
// with the incompatible-QoS and type-mismatch reports each one got, as "topic: detail".
class Participants : public ::testing::Environment {
 public:
  static bus::Participant& get(Vendor v, bool reader) {
    Side& s = side(v, reader);
    if (!s.p)
      s.p = bus::make_participant(v, {kDomain, reader ? "cdr_r" : "cdr_w", {}}, s.handler());
    return *s.p;
  }
  // The reports on `topic` since the last call.
  static std::string reports(Vendor v, bool reader, const std::string& topic) {
    Side& s = side(v, reader);
    std::lock_guard lock(s.mu);
    std::string out;
    for (const auto& r : std::exchange(s.reports, {}))
      if (r.rfind(topic + ":", 0) == 0) out += "\n  " + r;
    return out;
  }
  void TearDown() override {  // before main returns, while the vendors' singletons still live
    for (auto& vendor : sides_)
      for (auto& side : vendor) side.p.reset();
  }

 private:
  struct Side {
    std::mutex mu;
    std::vector<std::string> reports;
    std::unique_ptr<bus::Participant> p;  // last: its handler uses the others
    bus::EventHandler handler() {
      return [this](const bus::Event& e) {
        if (e.kind != bus::EventKind::kIncompatibleQos && e.kind != bus::EventKind::kTypeMismatch)
          return;
        std::lock_guard lock(mu);
        reports.push_back(e.topic + ": " + e.detail);
      };
    }
  };
  static Side& side(Vendor v, bool reader) { return sides_[static_cast<int>(v)][reader ? 1 : 0]; }
  static inline Side sides_[2][2];
};
[[maybe_unused]] auto* const kParticipants = ::testing::AddGlobalTestEnvironment(new Participants);

// An independent XCDR1 little-endian encoder (the reference for the wire bytes) that also notes
// which bytes are alignment padding.
class Cdr1 {
 public:
  template <class T>
  Cdr1& put(const T& v) {
    if constexpr (requires { v.size(); }) {  // an array: its elements in order
      for (const auto& x : v) put(x);
    } else {
      while ((b_.size() - 4) % sizeof(T) != 0) b_.push_back(0), pad_.push_back(true);
      const auto* raw = reinterpret_cast<const std::uint8_t*>(&v);
      b_.insert(b_.end(), raw, raw + sizeof(T));
      pad_.insert(pad_.end(), sizeof(T), false);
    }
    return *this;
  }
  Cdr1& put(const msg::Provenance& p) {
    return put(p.sim_step).put(p.sim_time_s).put(p.state_wall_time_ns).put(p.writer_seq);
  }
  const Bytes& bytes() const { return b_; }
  bool padding(std::size_t i) const { return i >= pad_.size() || pad_[i]; }  // trailing included

 private:
  Bytes b_{0x00, 0x01, 0x00, 0x00};  // CDR_LE, no options
  std::vector<bool> pad_ = std::vector<bool>(4, false);
};

Cdr1 encode(const msg::VehicleState& s) {
  Cdr1 c;
  c.put(s.vehicle_id).put(s.stamp).put(s.position_m).put(s.velocity_m_s).put(s.euler_rad);
  c.put(s.body_rate_rad_s).put(s.rotor_speed_rad_s);
  return c;
}
Cdr1 encode(const msg::RotorCommand& c) {
  return std::move(Cdr1().put(c.vehicle_id).put(c.stamp).put(c.rotor_speed_rad_s).put(c.saturated));
}
Cdr1 encode(const msg::ObstacleTrack& t) {
  Cdr1 c;
  c.put(t.vehicle_id).put(t.obstacle_id).put(t.stamp).put(t.position_m).put(t.velocity_m_s);
  c.put(t.position_cov_m2).put(t.velocity_cov_m2_s2).put(t.vehicle_position_cov_m2);
  return c;
}

// Bitwise equality, member by member through the reference encoding (NaN payloads, -0).
template <class T>
bool same_bits(const T& a, const T& b) {
  return encode(a).bytes() == encode(b).bytes();
}

// "" if payload `got` is `want` (padded to 4 at most, options aside) in every byte that is not
// padding, else what differs; with `skip_key`, bytes [4, 8) (the key) are not compared.
std::string diff(const Bytes& got, const Cdr1& want, bool skip_key = false) {
  const std::size_t n = want.bytes().size();
  if (got.size() < n || got.size() > (n + 3) / 4 * 4) return "size " + std::to_string(got.size());
  std::string out;
  for (std::size_t i = 0; i < n; ++i) {
    const bool skip = i == 3 || want.padding(i) || (skip_key && i >= 4 && i < 8);
    if (!skip && got[i] != want.bytes()[i]) out += " @" + std::to_string(i);
  }
  if (got[3] != 0 && got[3] != (4 - n % 4) % 4) out += " options " + std::to_string(got[3]);
  return out;
}

std::string padding_of(const Bytes& b, const Cdr1& layout) {
  std::string out;
  char hex[4];
  for (std::size_t i = 4; i < b.size(); ++i)
    if (layout.padding(i)) std::snprintf(hex, sizeof hex, "%02x", b[i]), out += hex;
  return out;
}

// Distinct values, including the awkward ones (-0, denormal, max, a NaN with a payload).
template <std::size_t N>
void fill(std::array<double, N>& a, int& n) {
  static const double odd[] = {-0.0, std::numeric_limits<double>::denorm_min(),
                               std::numeric_limits<double>::max(),
                               std::bit_cast<double>(std::uint64_t{0x7ff8'0000'dead'beefULL})};
  for (auto& x : a) {
    const double sign = n % 2 ? -1.0 : 1.0;
    x = n % 5 == 1 && n / 5 < 4 ? odd[n / 5] : sign * std::ldexp(1.0 + n / 97.0, n % 13 - 6);
    ++n;
  }
}
const msg::Provenance kStamp{0x0123'4567'89ab'cdefULL, 12.345678901234567, -1'234'567'890'123LL,
                             0xfedc'ba98'7654'3210ULL};

template <class T>  // VehicleState or RotorCommand
T sample(std::uint32_t id) {
  T m{id, kStamp};
  int n = 0;
  if constexpr (std::is_same_v<T, msg::VehicleState>) {
    fill(m.position_m, n), fill(m.velocity_m_s, n), fill(m.euler_rad, n);
    fill(m.body_rate_rad_s, n), fill(m.rotor_speed_rad_s, n);
  } else {
    fill(m.rotor_speed_rad_s, n), m.saturated = true;
  }
  return m;
}

// Takes from `r` (a RawCdrReader or a Reader<T>) until a sample with vehicle_id `id` lands in
// `m` (and, if raw, in `s`), waiting up to `timeout` in all.
template <class R, class T>
bool take_id(R& r, std::uint32_t id, bus::CdrSample& s, T& m, Clock::duration timeout) {
  auto take = [&] {
    if constexpr (std::is_same_v<R, bus::RawCdrReader>)
      return r.take(s, &m);
    else
      return r.take(m);
  };
  for (const auto end = Clock::now() + timeout;;) {
    while (take())
      if (m.vehicle_id == id) return true;
    const auto left = end - Clock::now();
    if (left <= Clock::duration::zero()) return false;
    r.wait(std::min<Clock::duration>(left, 100ms));
  }
}

// Calls `write` every 20 ms until `taken(20ms)` says the sample arrived (matched counts alone are
// not enough across vendors, see deliver() in bus_test.cpp), for at most 5 s.
template <class W, class T>
bool deliver(W&& write, T&& taken) {
  for (const auto end = Clock::now() + 5s; Clock::now() < end;) {
    write();
    if (taken(20ms)) return true;
  }
  return false;
}

bool eventually(const std::function<bool()>& done) {
  for (const auto end = Clock::now() + kMatchTimeout; !done();) {
    if (Clock::now() > end) return false;
    std::this_thread::sleep_for(2ms);  // polling interval, not a guess at delivery time
  }
  return true;
}

bus::QosProfile lockstep(TopicId t) {
  return bus::qos_for(t, bus::TimingMode::kLockstep, bus::TopicRates{});
}

using Combo = std::tuple<Vendor, Vendor>;  // (writer, reader)

class BusCdrTest : public ::testing::TestWithParam<Combo> {
 protected:
  void SetUp() override {
    wp_ = &Participants::get(std::get<0>(GetParam()), false);
    rp_ = &Participants::get(std::get<1>(GetParam()), true);
  }

  // A typed writer's sample `s` on the writer side, taken by a raw reader on the reader side:
  // the payload is the XCDR1 encoding and the decoded struct is `s`.
  template <class T>
  void record(const T& s, bus::CdrSample& got) {
    const auto q = lockstep(bus::TopicOf<T>::id);
    bus::Writer<T> w(*wp_, q);
    auto r = rp_->make_cdr_reader(bus::TopicOf<T>::id, q);
    ASSERT_TRUE(eventually([&] { return w.matched_readers() >= 1 && r->matched_writers() >= 1; }));
    const std::int64_t before = realtime_ns();
    T decoded;
    ASSERT_TRUE(deliver([&] { w.write(s); },
                        [&](auto t) { return take_id(*r, s.vehicle_id, got, decoded, t); }));
    // CDR_LE; Cyclone's options hold the trailing pad count (file comment), Fast DDS's are 0.
    const auto pad = static_cast<std::uint8_t>((4 - encode(s).bytes().size() % 4) % 4);
    const bool cyclone = std::get<0>(GetParam()) == Vendor::kCycloneDds;
    ASSERT_GE(got.bytes.size(), 4u);
    EXPECT_EQ(Bytes(got.bytes.begin(), got.bytes.begin() + 4),
              (Bytes{0x00, 0x01, 0x00, cyclone ? pad : std::uint8_t{0}}));
    EXPECT_EQ(diff(got.bytes, encode(s)), "") << "payload differs from XCDR1";
    EXPECT_TRUE(same_bits(decoded, s)) << "decoded struct differs";
    // Both are this host's CLOCK_REALTIME.
    EXPECT_GE(got.source_time_ns, before - 1'000'000);
    EXPECT_LE(got.source_time_ns, got.reception_time_ns + 1'000'000);
    EXPECT_GE(got.reception_time_ns, before);
    EXPECT_LE(got.reception_time_ns, realtime_ns());
  }

  // Record (typed writer on A -> raw reader on B), then replay the bytes with a raw writer on B:
  // a typed reader on A gets the identical struct, a raw reader on A the identical bytes. The
  // original writer is gone before those readers exist, so what they get with this id is the
  // replay.
  template <class T>
  void replay() {
    const T s = sample<T>(unique_id());
    bus::CdrSample recorded, again;
    T decoded, got;
    ASSERT_NO_FATAL_FAILURE(record(s, recorded));
    const std::string topic = bus::TopicOf<T>::name;
    Participants::reports(std::get<0>(GetParam()), false, topic);
    const auto q = lockstep(bus::TopicOf<T>::id);
    auto w = rp_->make_cdr_writer(bus::TopicOf<T>::id, q);
    bus::Reader<T> typed(*wp_, q);
    auto raw = wp_->make_cdr_reader(bus::TopicOf<T>::id, q);
    ASSERT_TRUE(eventually([&] {
      return w->matched_readers() >= 1 && typed.matched_writers() >= 1 &&
             raw->matched_writers() >= 1;
    }));
    // Until both have it: the writer may match one reader before the other.
    bool typed_got = false, raw_got = false;
    ASSERT_TRUE(deliver([&] { w->write(recorded.bytes); },
                        [&](auto t) {
                          typed_got = typed_got || take_id(typed, s.vehicle_id, again, got, t / 2);
                          raw_got = raw_got || take_id(*raw, s.vehicle_id, again, decoded, t / 2);
                          return typed_got && raw_got;
                        }))
        << "typed " << typed_got << ", raw " << raw_got;
    EXPECT_TRUE(same_bits(got, s)) << "replayed struct differs";
    EXPECT_TRUE(same_bits(decoded, s)) << "replayed struct, decoded by the raw reader";
    EXPECT_EQ(again.bytes, recorded.bytes) << "replay changed the payload";
    // Nothing about the replay writer (a Cyclone one runs a sertype probe, announced before its
    // first write) is refused at the readers' participant.
    EXPECT_EQ(Participants::reports(std::get<0>(GetParam()), false, topic), "");
  }

  bus::Participant *wp_ = nullptr, *rp_ = nullptr;
};

TEST_P(BusCdrTest, TypedWriterToRawReaderGivesWireBytesAndStruct) {
  bus::CdrSample got;
  ASSERT_NO_FATAL_FAILURE(record(sample<msg::VehicleState>(unique_id()), got));
  record(sample<msg::RotorCommand>(unique_id()), got);  // trailing padding
}

TEST_P(BusCdrTest, RecordedBytesReplayToIdenticalStructAndBytes) {
  ASSERT_NO_FATAL_FAILURE(replay<msg::VehicleState>());
  replay<msg::RotorCommand>();
}

// Two instances of the keyed ObstacleTrack, from bytes of the reference encoder, through a raw
// writer and a raw reader. Transient-local, depth 1 per instance, all written before the reader
// exists: the late joiner gets exactly the last sample of each instance, which holds only if
// both backends keep the instances apart (a lost key would leave one sample in the history).
TEST_P(BusCdrTest, KeyedObstacleTrackKeepsInstancesThroughRawEndpoints) {
  bus::QosProfile q;
  q.transient_local = true;
  const std::uint32_t vehicle = unique_id();
  auto track = [&](std::uint32_t obstacle, double x) {
    msg::ObstacleTrack t{vehicle, obstacle};
    t.stamp.writer_seq = static_cast<std::uint64_t>(x);
    t.position_m = {x, 2 * x, 3 * x};
    t.position_cov_m2[8] = 0.01 * x;
    t.vehicle_position_cov_m2[0] = -x;
    return t;
  };
  const msg::ObstacleTrack tracks[] = {track(7, 1), track(9, 2), track(7, 3)};
  auto w = wp_->make_cdr_writer(TopicId::kObstacleTrack, q);
  for (const auto& t : tracks) w->write(encode(t).bytes());

  auto r = rp_->make_cdr_reader(TopicId::kObstacleTrack, q);
  std::set<std::uint64_t> seen;  // writer_seq of the samples taken
  bus::CdrSample s;
  msg::ObstacleTrack m;
  for (const auto end = Clock::now() + kMatchTimeout; seen.size() < 2 && Clock::now() < end;) {
    if (!take_id(*r, vehicle, s, m, 100ms)) continue;
    ASSERT_TRUE(m.stamp.writer_seq >= 1 && m.stamp.writer_seq <= 3) << m.stamp.writer_seq;
    seen.insert(m.stamp.writer_seq);
    const auto& want = tracks[m.stamp.writer_seq - 1];
    EXPECT_TRUE(same_bits(m, want)) << "sample " << m.stamp.writer_seq;
    EXPECT_EQ(s.bytes, encode(want).bytes()) << "sample " << m.stamp.writer_seq;
  }
  EXPECT_EQ(seen, (std::set<std::uint64_t>{2, 3})) << "instance 9 and the last of instance 7";
}

std::string name(const ::testing::TestParamInfo<Combo>& i) {
  return std::string(bus::vendor_name(std::get<0>(i.param))) + "_to_" +
         bus::vendor_name(std::get<1>(i.param));
}
INSTANTIATE_TEST_SUITE_P(
    Vendors, BusCdrTest,
    ::testing::Combine(::testing::Values(Vendor::kFastDds, Vendor::kCycloneDds),
                       ::testing::Values(Vendor::kFastDds, Vendor::kCycloneDds)),
    name);

class BusCdrVendorTest : public ::testing::TestWithParam<Vendor> {};

// The same VehicleState written by a Fast DDS and a Cyclone typed writer, taken by one raw reader
// (the parameter's): the payloads are identical but for the key (each writer has its own, to tell
// the samples apart) and the padding (see the file comment: reported, not compared).
TEST_P(BusCdrVendorTest, FastDdsAndCycloneWriteTheSamePayload) {
  const auto q = lockstep(TopicId::kVehicleState);
  auto r = Participants::get(GetParam(), true).make_cdr_reader(TopicId::kVehicleState, q);
  bus::Writer<msg::VehicleState> wf(Participants::get(Vendor::kFastDds, false), q);
  bus::Writer<msg::VehicleState> wc(Participants::get(Vendor::kCycloneDds, false), q);
  ASSERT_TRUE(eventually([&] {
    return wf.matched_readers() >= 1 && wc.matched_readers() >= 1 && r->matched_writers() >= 2;
  }));
  const auto sf = sample<msg::VehicleState>(unique_id());
  const auto sc = sample<msg::VehicleState>(unique_id());
  bus::CdrSample f_got, c_got;
  msg::VehicleState m;
  ASSERT_TRUE(deliver([&] { wf.write(sf); },
                      [&](auto t) { return take_id(*r, sf.vehicle_id, f_got, m, t); }));
  ASSERT_TRUE(deliver([&] { wc.write(sc); },
                      [&](auto t) { return take_id(*r, sc.vehicle_id, c_got, m, t); }));
  const Bytes &bf = f_got.bytes, &bc = c_got.bytes;
  const Cdr1 f = encode(sf), c = encode(sc);
  EXPECT_EQ(diff(bf, c, true), "") << "Fast DDS and Cyclone payloads differ beyond the key";
  EXPECT_EQ(diff(bc, c), "") << "Cyclone payload";
  EXPECT_EQ(Bytes(bf.begin(), bf.begin() + 4), Bytes(bc.begin(), bc.begin() + 4)) << "headers";
  const std::string pf = padding_of(bf, f), pc = padding_of(bc, c);
  std::printf("[padding] VehicleState bytes 8..11 taken by %s: Fast DDS %s, Cyclone %s\n",
              bus::vendor_name(GetParam()), pf.c_str(), pc.c_str());
  EXPECT_EQ(pc, "00000000") << "Cyclone zeroes padding";
}

// Malformed payloads are refused with BusError (by the parameter's writer), and the writer still
// works afterwards.
TEST_P(BusCdrVendorTest, MalformedPayloadIsRefused) {
  bus::Participant& p = Participants::get(GetParam(), false);
  auto w = p.make_cdr_writer(TopicId::kVehicleState, lockstep(TopicId::kVehicleState));
  const Bytes good = encode(sample<msg::VehicleState>(unique_id())).bytes();
  auto with = [](Bytes b, std::size_t i, std::uint8_t v) { return b[i] = v, b; };
  Bytes trailing = good;
  trailing.insert(trailing.end(), {0, 0, 0, 0});
  const std::pair<const char*, Bytes> bad[] = {
      {"empty", {}},
      {"3 bytes", {0x00, 0x01, 0x00}},
      {"header only", {0x00, 0x01, 0x00, 0x00}},
      {"truncated", Bytes(good.begin(), good.begin() + 100)},
      {"one byte short", Bytes(good.begin(), good.end() - 1)},
      {"XCDR2 header", with(good, 1, 0x07)},
      {"parameter-list header", with(good, 1, 0x03)},
      {"bad first header byte", with(good, 0, 0x01)},
      {"trailing bytes", trailing},
  };
  for (const auto& [what, b] : bad) EXPECT_THROW(w->write(b), bus::BusError) << what;
  EXPECT_NO_THROW(w->write(good));

  // RotorCommand ends with a boolean (byte 76 of 77; its 80-byte padded form is replayed above);
  // one other than 0 or 1 is not CDR.
  auto rc = p.make_cdr_writer(TopicId::kRotorCommand, lockstep(TopicId::kRotorCommand));
  const Bytes rc_good = encode(sample<msg::RotorCommand>(unique_id())).bytes();
  ASSERT_EQ(rc_good.size(), 77u);
  EXPECT_NO_THROW(rc->write(rc_good));
  EXPECT_THROW(rc->write(with(rc_good, 76, 2)), bus::BusError) << "boolean 2";
}

INSTANTIATE_TEST_SUITE_P(Vendors, BusCdrVendorTest,
                         ::testing::Values(Vendor::kFastDds, Vendor::kCycloneDds),
                         [](const auto& i) { return std::string(bus::vendor_name(i.param)); });

}  // namespace
