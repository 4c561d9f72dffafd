// The fault model of one link (common/fault): counts against their distributions, exact timing
// in simulated time, determinism, and the scenario's `faults` block.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "fault/faulty_input.hpp"
#include "scenario/scenario.hpp"

namespace blf::fault {
namespace {

// 1 kHz plant steps in integer nanoseconds, as the runners compute them.
double sec(int k) {
  return k / 1000.0;
}
std::int64_t step_ns(int k) {
  return to_ns(sec(k));
}
std::uint64_t seq(int k) {
  return static_cast<std::uint64_t>(k);
}

// Binomial bounds at 5 sigma: a correct model fails this about once in 3.5 million runs.
void expect_binomial(double hits, double n, double p) {
  const double mean = n * p, sd = std::sqrt(n * p * (1 - p));
  EXPECT_NEAR(hits, mean, 5 * sd) << "n = " << n << ", p = " << p;
}

TEST(FaultyInput, WithoutASpecDeliversEverythingAtOnceInOrder) {
  FaultyInput<int> in(nullptr, 1);
  std::vector<int> got;
  for (int k = 0; k < 100; ++k) {
    in.push(k, step_ns(k), sec(k), 0, seq(k));
    in.deliver(step_ns(k), [&](int v) { got.push_back(v); });
    ASSERT_EQ(got.back(), k);
  }
  EXPECT_EQ(got.size(), 100u);
  EXPECT_FALSE(in.faulty());
}

TEST(FaultyInput, FixedLatencyLandsExactlyOnTheStepItNames) {
  LinkFaultSpec spec;
  spec.latency.kind = LatencySpec::Kind::kFixed;
  spec.latency.fixed_s = 0.002;
  FaultyInput<int> in(&spec, 1);
  for (int k = 0; k < 10000; ++k) {
    in.push(k, step_ns(k), sec(k), 0, seq(k));
    int newest = -1;
    in.deliver(step_ns(k), [&](int v) { newest = v; });
    ASSERT_EQ(newest, k >= 2 ? k - 2 : -1) << "at step " << k;
  }
  EXPECT_EQ(in.channel()->counters().delayed, 10000);
  EXPECT_DOUBLE_EQ(in.channel()->counters().max_latency_s, 0.002);
}

TEST(FaultChannel, BernoulliDropoutFallsWithinBinomialBounds) {
  LinkFaultSpec spec;
  spec.drop_probability = 0.3;
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    FaultChannel c(spec, seed);
    for (int k = 0; k < 10000; ++k) c.decide(sec(k), 0, seq(k));
    EXPECT_EQ(c.counters().messages, 10000);
    expect_binomial(double(c.counters().dropped_random), 10000, 0.3);
  }
}

TEST(FaultChannel, SameSeedSameFatesWhateverTheOrderOfKeys) {
  LinkFaultSpec spec;
  spec.drop_probability = 0.5;
  spec.latency.kind = LatencySpec::Kind::kUniform;
  spec.latency.min_s = 0.001;
  spec.latency.max_s = 0.009;
  FaultChannel a(spec, 7), b(spec, 7), other(spec, 8);
  std::vector<Fate> fa, fb(2000);
  for (std::uint64_t k = 0; k < 1000; ++k) {
    for (std::uint32_t key = 0; key < 2; ++key) fa.push_back(a.decide(0.0, key, k));
  }
  for (std::uint32_t key = 2; key-- > 0;) {  // keys the other way round
    for (std::uint64_t k = 0; k < 1000; ++k) fb[2 * k + key] = b.decide(0.0, key, k);
  }
  int differ = 0;
  for (std::size_t i = 0; i < fa.size(); ++i) {
    ASSERT_EQ(fa[i].lost, fb[i].lost);
    ASSERT_EQ(fa[i].latency_s, fb[i].latency_s);
    differ +=
        fa[i].lost != other.decide(0.0, static_cast<std::uint32_t>(i % 2), i / 2).lost ? 1 : 0;
  }
  expect_binomial(differ, 2000, 0.5);  // another seed: independent fates
}

TEST(FaultChannel, ASpecForEveryReaderDrawsApartForEachLink) {
  LinkFaultSpec spec;  // no reader: both readers of the topic
  spec.topic = "VehicleState";
  spec.drop_probability = 0.5;
  FaultChannel a(spec, 1, "VehicleState>position_control");
  FaultChannel b(spec, 1, "VehicleState>attitude_control");
  int differ = 0;
  for (int k = 0; k < 2000; ++k)
    differ += a.decide(0.0, 0, seq(k)).lost != b.decide(0.0, 0, seq(k)).lost;
  expect_binomial(differ, 2000, 0.5);
}

TEST(FaultChannel, GilbertElliottLossRateAndBurstLength) {
  LinkFaultSpec spec;
  spec.burst = BurstLossSpec{0.05, 0.25, 0.0, 1.0};
  FaultChannel c(spec, 3);
  int bursts = 0, lost = 0;
  bool prev = false;
  const int n = 200000;
  for (int k = 0; k < n; ++k) {
    const bool l = c.decide(0.0, 0, seq(k)).lost;
    lost += l;
    bursts += l && !prev;
    prev = l;
  }
  // Stationary loss p_gb / (p_gb + p_bg) = 1/6; mean burst length 1 / p_bg = 4.
  EXPECT_NEAR(double(lost) / n, 1.0 / 6.0, 0.01);
  EXPECT_NEAR(double(lost) / bursts, 4.0, 0.2);
  EXPECT_EQ(c.counters().dropped_burst, lost);
}

TEST(FaultChannel, OutageWindowDropsExactlyItsMessages) {
  LinkFaultSpec spec;
  spec.outages = {{2.0, 0.5}};
  FaultChannel c(spec, 1);
  int lost = 0;
  for (int k = 0; k < 5000; ++k) lost += c.decide(sec(k), 0, seq(k)).lost;
  EXPECT_EQ(lost, 500);  // t in [2.0, 2.5) at 1 kHz
  EXPECT_EQ(c.counters().dropped_outage, 500);
}

TEST(FaultChannel, NormalLatencyRespectsItsFloor) {
  LinkFaultSpec spec;
  spec.latency = {LatencySpec::Kind::kNormal, 0, 0, 0, 0.005, 0.004, 0.002};
  FaultChannel c(spec, 1);
  double sum = 0, lo = 1;
  for (int k = 0; k < 20000; ++k) {
    const double l = c.decide(0.0, 0, seq(k)).latency_s;
    sum += l;
    lo = std::min(lo, l);
  }
  EXPECT_GE(lo, 0.002);
  EXPECT_DOUBLE_EQ(lo, 0.002);               // the floor is hit (P(N(5, 4) < 2) = 23 %)
  EXPECT_NEAR(sum / 20000, 0.0055, 0.0003);  // the floor lifts the mean a little above 5 ms
}

TEST(FaultyInput, DuplicatesAndReorderingAreDeliveredAndCounted) {
  LinkFaultSpec spec;
  spec.duplicate_probability = 0.2;
  spec.reorder_probability = 0.1;
  spec.reorder_delay_s = 0.003;
  FaultyInput<int> in(&spec, 5);
  std::vector<int> got;
  for (int k = 0; k < 10000; ++k) {
    in.push(k, step_ns(k), sec(k), 0, seq(k));
    in.deliver(step_ns(k), [&](int v) { got.push_back(v); });
  }
  in.deliver(step_ns(20000), [&](int v) { got.push_back(v); });
  const FaultCounters& c = in.channel()->counters();
  expect_binomial(double(c.duplicated), 10000, 0.2);
  expect_binomial(double(c.reordered), 10000, 0.1);
  EXPECT_EQ(static_cast<long>(got.size()), 10000 + c.duplicated);
  EXPECT_EQ(c.delivered, 10000 + c.duplicated);
  long out_of_order = 0;  // count of i with got[i] < got[i - 1]
  for (std::size_t i = 1; i < got.size(); ++i) out_of_order += got[i] < got[i - 1];
  EXPECT_GT(out_of_order, c.reordered / 2);  // a held-back message comes after later ones
}

const char* kMinimal = R"(name: t
duration_s: 1
vehicle: {mass_kg: 2, inertia_kg_m2: [1, 1, 1]}
initial_state: {position_m: [0, 0, 0]}
goal: {waypoints_m: [[0, 0, 0]]}
obstacles: []
)";

std::string error_of(const std::string& extra) {
  try {
    parse_scenario(std::string(kMinimal) + extra, "f.yaml");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

TEST(FaultScenario, ParsesEveryKindOfFault) {
  const Scenario s = parse_scenario(std::string(kMinimal) + R"(seed: 9
faults:
  links:
    - {topic: VehicleState, reader: position_control, latency_ms: 5, drop_probability: 0.1}
    - {topic: ObstacleTrack, latency_ms: {normal: {mean: 3, stddev: 1, floor: 1}},
       burst: {p_good_to_bad: 0.1, p_bad_to_good: 0.5}, outages: [{start_s: 2, duration_s: 1}]}
    - {topic: ThrustTorque, writer: attitude_control, latency_ms: {uniform: [1, 2]},
       duplicate_probability: 0.01, reorder_probability: 0.02, reorder_delay_ms: 4}
failsafe: {attitude: {setpoint_timeout_s: 0.1}, position: {track_hold_after_s: 1}}
)",
                                    "f.yaml");
  ASSERT_EQ(s.faults.links.size(), 3u);
  EXPECT_EQ(s.faults.seed, 9u);  // the scenario's seed by default
  EXPECT_DOUBLE_EQ(s.faults.links[0].latency.fixed_s, 0.005);
  EXPECT_EQ(s.faults.links[1].latency.kind, LatencySpec::Kind::kNormal);
  EXPECT_DOUBLE_EQ(s.faults.links[1].outages[0].duration_s, 1.0);
  EXPECT_DOUBLE_EQ(s.faults.links[2].latency.max_s, 0.002);
  EXPECT_DOUBLE_EQ(s.faults.links[2].reorder_delay_s, 0.004);
  EXPECT_EQ(find_link(s.faults, "ObstacleTrack", "position_control"), &s.faults.links[1]);
  EXPECT_EQ(find_link(s.faults, "VehicleState", "attitude_control"), nullptr);
  EXPECT_DOUBLE_EQ(s.failsafe.attitude_setpoint_timeout_s, 0.1);
  EXPECT_DOUBLE_EQ(s.failsafe.track_hold_after_s, 1.0);
}

TEST(FaultScenario, BadFaultsNameTheKey) {
  EXPECT_EQ(error_of("faults: {links: [{topic: Nope}]}\n"),
            "f.yaml: faults.links[0].topic: no fault can act on 'Nope' (one of: VehicleState, "
            "SensorReadings, StateEstimate, ObstacleTruth, ObstacleTrack, AttitudeSetpoint, "
            "ThrustTorque, RotorCommand)");
  EXPECT_EQ(error_of("faults: {links: [{topic: ThrustTorque, reader: plant_sim}]}\n"),
            "f.yaml: faults.links[0].reader: 'plant_sim' does not read ThrustTorque");
  EXPECT_EQ(error_of("faults: {links: [{topic: ThrustTorque, writer: mixer}]}\n"),
            "f.yaml: faults.links[0].writer: ThrustTorque is written by attitude_control");
  EXPECT_EQ(error_of("faults: {links: [{topic: RotorCommand, drop_probability: 1.5}]}\n"),
            "f.yaml: faults.links[0].drop_probability: must be in [0, 1] (got 1.5)");
  EXPECT_EQ(error_of("faults: {links: [{topic: RotorCommand, latency_ms: -1}]}\n"),
            "f.yaml: faults.links[0].latency_ms: must be >= 0 (got -1)");
  EXPECT_EQ(error_of("failsafe: {attitude: {setpoint_timeout_s: 2, descend_after_s: 1}}\n"),
            "f.yaml: failsafe.attitude.descend_after_s: must be >= setpoint_timeout_s");
}

}  // namespace
}  // namespace blf::fault
