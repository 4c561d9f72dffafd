// Type-mismatch reports (part of bus_tests): for every (vendor A, vendor B) pair, A writes
// msg::ObstacleTruth under the topic name "VehicleState" (the seam's test hook), B reads
// VehicleState as usual. Both participants must report kTypeMismatch naming the topic and both
// type names, and no sample may cross. A same-type pair (the keyed ServiceStatus) must not.
//
// Domain 42, like bus_test.cpp. One "foreign" and one "local" participant per vendor for the
// whole run (Fast DDS 2.9 never reuses a participant id within a process, see bus_test.cpp);
// the foreign one holds "VehicleState" with type ObstacleTruth for its whole life (Fast DDS
// allows one type per topic name and participant). Waits are bounded polls.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <ostream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "bus/bus.hpp"
#include "bus/qos.hpp"

namespace blf::bus {
void PrintTo(Vendor v, std::ostream* os);  // readable parameter names; defined in bus_test.cpp
}  // namespace blf::bus

namespace {

using namespace std::chrono_literals;
using blf::bus::Event;
using blf::bus::EventKind;
using blf::bus::TopicId;
using blf::bus::Vendor;
using Clock = std::chrono::steady_clock;
namespace bus = blf::bus;
namespace msg = blf::msg;

constexpr int kDomain = 42;
constexpr auto kReportTimeout = 5s;  // cross-vendor late joiners take about 1 s (docs/dds.md)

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
  int count(EventKind k, const std::string& topic, const std::string& detail) const {
    std::lock_guard lock(mu_);
    int n = 0;
    for (const auto& e : events_) n += e.kind == k && e.topic == topic && e.detail == detail;
    return n;
  }
  bool has(EventKind k, const std::string& topic, const std::string& detail) const {
    return count(k, topic, detail) > 0;
  }
  int count(EventKind k, const std::string& topic) const {
    std::lock_guard lock(mu_);
    int n = 0;
    for (const auto& e : events_) n += e.kind == k && e.topic == topic ? 1 : 0;
    return n;
  }
  std::string dump() const {  // for failure messages
    std::lock_guard lock(mu_);
    std::string out;
    for (const auto& e : events_)
      out += std::string("\n  ") + bus::event_name(e.kind) + " " + e.topic + ": " + e.detail;
    return out;
  }

 private:
  mutable std::mutex mu_;
  std::vector<Event> events_;
};

struct Side {
  Recorder rec;
  std::unique_ptr<bus::Participant> p;
  std::string error;
  bool tried = false;
};

class Participants : public ::testing::Environment {
 public:
  static Side& get(Vendor v, bool foreign) {
    Side& s = sides_[static_cast<int>(v)][foreign ? 1 : 0];
    if (!s.tried) {
      s.tried = true;
      try {
        s.p = bus::make_participant(
            v, {kDomain, foreign ? "bus_mismatch_foreign" : "bus_mismatch_local", {}},
            s.rec.handler());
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

// A key no other process or test uses.
std::uint32_t unique_id() {
  static std::atomic<std::uint32_t> n{0};
  return (static_cast<std::uint32_t>(getpid()) << 8) ^ (0x80u | ++n);
}

bus::QosProfile lockstep(TopicId t) {
  return bus::qos_for(t, bus::TimingMode::kLockstep, bus::TopicRates{});
}

using Combo = std::tuple<Vendor, Vendor>;  // (A: foreign writer, B: normal reader)

class BusTypeMismatchTest : public ::testing::TestWithParam<Combo> {
 protected:
  void SetUp() override {
    auto& a = Participants::get(std::get<0>(GetParam()), true);
    auto& b = Participants::get(std::get<1>(GetParam()), false);
    if (!a.error.empty() || !b.error.empty()) FAIL() << a.error << b.error;
    if (!a.p || !b.p) GTEST_SKIP() << "a backend of this pair is not built";
    a_ = a.p.get(), b_ = b.p.get();
    arec_ = &a.rec, brec_ = &b.rec;
  }
  std::string sides() const { return "\nA:" + arec_->dump() + "\nB:" + brec_->dump(); }

  bus::Participant *a_ = nullptr, *b_ = nullptr;
  Recorder *arec_ = nullptr, *brec_ = nullptr;
};

TEST_P(BusTypeMismatchTest, ForeignTypeOnOurTopicNameIsReported) {
  const std::string topic = bus::topic_name(TopicId::kVehicleState);
  auto w = a_->make_writer(TopicId::kObstacleTruth, lockstep(TopicId::kObstacleTruth), topic);
  bus::Reader<msg::VehicleState> r(*b_, lockstep(TopicId::kVehicleState));
  const std::string at_b =
      "remote writer type blf_msgs::ObstacleTruth, local type blf_msgs::VehicleState";
  const std::string at_a =
      "remote reader type blf_msgs::VehicleState, local type blf_msgs::ObstacleTruth";

  // A keeps writing, so a sample that wrongly crossed would be seen; B must never get one.
  int received = 0;
  msg::ObstacleTruth o;
  o.obstacle_id = 7;
  msg::VehicleState s;
  auto step = [&] {
    w->write(&o);
    while (r.take(s)) ++received;
    std::this_thread::sleep_for(20ms);  // polling interval, not a guess at delivery time
  };
  const auto end = Clock::now() + kReportTimeout;
  while (Clock::now() < end && !(brec_->has(EventKind::kTypeMismatch, topic, at_b) &&
                                 arec_->has(EventKind::kTypeMismatch, topic, at_a)))
    step();
  EXPECT_TRUE(brec_->has(EventKind::kTypeMismatch, topic, at_b)) << "reader side" << sides();
  EXPECT_TRUE(arec_->has(EventKind::kTypeMismatch, topic, at_a)) << "writer side" << sides();
  for (int i = 0; i < 10; ++i) step();  // 200 ms more of writing after discovery
  EXPECT_EQ(received, 0);
  EXPECT_EQ(r.matched_writers(), 0);
  EXPECT_EQ(w->matched_readers(), 0);
  // Once per remote endpoint, however long the writer keeps writing.
  EXPECT_EQ(brec_->count(EventKind::kTypeMismatch, topic, at_b), 1) << sides();
  EXPECT_EQ(arec_->count(EventKind::kTypeMismatch, topic, at_a), 1) << sides();
  // Fast DDS holds one type per topic name and participant: the hook refuses a second one.
  if (a_->vendor() == Vendor::kFastDds) {
    EXPECT_THROW(a_->make_reader(TopicId::kVehicleState, lockstep(TopicId::kVehicleState)),
                 bus::BusError);
  }
}

// The system's own endpoints never trigger it: a keyed type across the pair, delivered.
TEST_P(BusTypeMismatchTest, SameTypeIsNotReported) {
  const std::string topic = bus::topic_name(TopicId::kServiceStatus);
  const auto q = lockstep(TopicId::kServiceStatus);
  bus::Writer<msg::ServiceStatus> w(*a_, q);
  bus::Reader<msg::ServiceStatus> r(*b_, q);
  msg::ServiceStatus st, got;
  st.vehicle_id = unique_id();
  bool delivered = false;
  for (const auto end = Clock::now() + kReportTimeout; !delivered && Clock::now() < end;) {
    w.write(st);
    for (auto t = Clock::now() + 20ms; !delivered && Clock::now() < t;)
      delivered = (r.wait(5ms) && r.take(got) && got.vehicle_id == st.vehicle_id) || delivered;
  }
  ASSERT_TRUE(delivered) << sides();
  EXPECT_EQ(arec_->count(EventKind::kTypeMismatch, topic), 0) << sides();
  EXPECT_EQ(brec_->count(EventKind::kTypeMismatch, topic), 0) << sides();
}

std::string combo_name(const ::testing::TestParamInfo<Combo>& i) {
  return std::string(bus::vendor_name(std::get<0>(i.param))) + "_to_" +
         bus::vendor_name(std::get<1>(i.param));
}

INSTANTIATE_TEST_SUITE_P(
    Vendors, BusTypeMismatchTest,
    ::testing::Combine(::testing::Values(Vendor::kFastDds, Vendor::kCycloneDds),
                       ::testing::Values(Vendor::kFastDds, Vendor::kCycloneDds)),
    combo_name);

}  // namespace
