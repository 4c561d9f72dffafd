// The paper scenarios under injected faults, in lockstep (in-process, simulated time): what the
// fault matrix (deploy/fault_matrix.py, docs/faults.md) shows the stack tolerates, what happens
// beyond it, and that the fault counters match their configuration.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "control/chance_radius.hpp"
#include "node/closed_loop.hpp"
#include "scenario/scenario.hpp"

namespace blf {
namespace {

const std::string kDir = BLF_SCENARIO_DIR;

struct Flight {
  RunMetrics metrics;
  std::vector<LinkReport> faults;
  FailsafeLog position, attitude, mixer;
};

Flight fly(const std::string& file, const std::vector<std::string>& overrides) {
  const Scenario s = load_scenario(kDir + "/" + file, overrides);
  ClosedLoopSimulation sim(s);
  sim.run();
  return {sim.metrics(), sim.fault_report(), sim.position_failsafe(), sim.attitude_failsafe(),
          sim.mixer_failsafe()};
}

std::string link(const std::string& topic, const std::string& reader, double latency_ms,
                 double drop) {
  return "faults.links=[{topic: " + topic + ", reader: " + reader +
         ", latency_ms: " + std::to_string(latency_ms) +
         ", drop_probability: " + std::to_string(drop) + "}]";
}

// What each link tolerates on all three scenarios, from the matrix (docs/faults.md): 10 %
// Bernoulli loss on every link; latency up to the largest grid value with no barrier crossing
// and no divergence on S1-S3: 0 ms on the 1 kHz inner links (one extra step, 1 ms, already
// crosses S2's barrier on RotorCommand), 1 ms on VehicleState into position_control (2 ms crosses
// S2's), and 50 ms on the perception links (the tracks are predicted forward with their velocity).
struct Tolerated {
  const char* topic;
  const char* reader;
  double latency_ms;
};
const Tolerated kTolerated[] = {
    {"VehicleState", "position_control", 1.0},
    {"VehicleState", "attitude_control", 0.0},
    {"ObstacleTruth", "perception", 50.0},
    {"ObstacleTrack", "position_control", 50.0},
    {"AttitudeSetpoint", "attitude_control", 0.0},
    {"ThrustTorque", "mixer", 0.0},
    {"RotorCommand", "plant_sim", 0.0},
};

class SmallFaults : public ::testing::TestWithParam<std::string> {};

TEST_P(SmallFaults, EachLinkAtItsToleratedLatencyWithTenPercentLossStaysSafe) {
  for (const Tolerated& t : kTolerated) {
    const Flight f = fly(GetParam(), {link(t.topic, t.reader, t.latency_ms, 0.1)});
    const std::string what = std::string(t.topic) + " -> " + t.reader;
    EXPECT_FALSE(f.metrics.diverged) << what << ": " << f.metrics.diverged_reason;
    EXPECT_EQ(f.metrics.safety_violations, 0) << what;
    ASSERT_EQ(f.faults.size(), 1u) << what;
    EXPECT_GT(f.faults[0].counters.dropped_random, 0) << what;
  }
}

INSTANTIATE_TEST_SUITE_P(Paper, SmallFaults,
                         ::testing::Values("s1_stationary.yaml", "s2_moving.yaml",
                                           "s3_start_inside.yaml"),
                         [](const auto& param_info) { return param_info.param.substr(0, 2); });

TEST(BeyondTheBound, SetpointOutageEngagesLevelHoverThenDescent) {
  // Position control's setpoints stop reaching attitude control for 3 s from t = 20 s (S1 is at
  // its goal by then): level hover after 50 ms, descent after 1 s, and back when they return.
  const Flight f =
      fly("s1_stationary.yaml", {"faults.links=[{topic: AttitudeSetpoint, outages: [{start_s: 20, "
                                 "duration_s: 3}]}]"});
  EXPECT_FALSE(f.metrics.diverged) << f.metrics.diverged_reason;
  EXPECT_EQ(f.attitude.activations(), 1);
  const auto& tr = f.attitude.transitions();
  ASSERT_GE(tr.size(), 3u);
  EXPECT_EQ(tr[0].to, FailsafeState::kLevelHover);
  EXPECT_NEAR(tr[0].t_s, 20.05, 0.006);  // the timeout after the last setpoint before 20 s
  EXPECT_EQ(tr[1].to, FailsafeState::kDescend);
  EXPECT_NEAR(tr[1].t_s, 21.0, 0.006);
  EXPECT_EQ(tr[2].to, FailsafeState::kNone);
  EXPECT_NEAR(tr[2].t_s, 23.0, 0.006);
  EXPECT_EQ(f.metrics.safety_violations, 0);
}

TEST(BeyondTheBound, LatencyPastTheTimeoutIsAFailsafeNotAHang) {
  // 50 ms on the inner loop's input is beyond any bound: the run ends (it does not hang), the
  // mixer's failsafe engages, and metrics report it.
  const Flight f = fly("s2_moving.yaml", {link("ThrustTorque", "mixer", 50.0, 0.0)});
  EXPECT_EQ(f.mixer.activations(), 1);  // from the end of its 20 ms timeout, never left
  ASSERT_EQ(f.mixer.transitions().size(), 1u);
  EXPECT_EQ(f.mixer.state(), FailsafeState::kMixerHover);
  EXPECT_GT(f.metrics.sim_steps, 0);
}

TEST(PerceptionOutage, LongerThanTheTrackLimitHoldsPositionAndStaysSafe) {
  // S2: obstacle 4 moves across the straight line to the goal. Tracks stop for 3 s from t = 1 s,
  // past the 0.5 s limit: the controller holds and grows the stale obstacles' radii.
  const Flight f =
      fly("s2_moving.yaml", {"faults.links=[{topic: ObstacleTrack, outages: [{start_s: 1, "
                             "duration_s: 3}]}]"});
  EXPECT_FALSE(f.metrics.diverged) << f.metrics.diverged_reason;
  EXPECT_EQ(f.metrics.safety_violations, 0);
  EXPECT_EQ(f.position.activations(), 1);
  const auto& tr = f.position.transitions();
  ASSERT_GE(tr.size(), 2u);
  EXPECT_EQ(tr[0].to, FailsafeState::kTrackHold);
  EXPECT_NEAR(tr[0].t_s, 1.485, 1e-9);  // the last track (0.98 s) + 0.5 s, next position step
  EXPECT_EQ(tr[1].to, FailsafeState::kNone);
  EXPECT_NEAR(tr[1].t_s, 4.0, 0.021);  // the first track after the outage (50 Hz)
  EXPECT_TRUE(f.metrics.time_to_goal_s.has_value());
}

TEST(StaleTracks, Prop1RadiusGrowsWithTheTrackAgeThenTheHoldAddsItsWorstCase) {
  const Scenario s = load_scenario(
      kDir + "/s2_moving.yaml",
      {"chance_constraint={enabled: true, delta: 0.05, vehicle_radius_m: 0.2, "
       "vehicle_position_cov_m2: [0.01, 0.01, 0.01]}",
       "obstacles[0].semi_axes_m=[1.0, 1.0, 1.2]", "obstacles[1].semi_axes_m=[3.0, 3.0, 3.5]",
       "obstacles[2].semi_axes_m=[2.0, 2.5, 2.0]", "obstacles[3].semi_axes_m=[3.5, 3.0, 3.0]",
       "obstacles[3].position_cov_m2=[0.05, 0.05, 0.05]"});
  PositionStage pc(s);
  std::vector<TrackEstimate> tracks = prior_tracks(s);
  for (auto& tr : tracks) tr.stamp_s = 1.0;  // the last measurement, at 1 s
  const Mat3 vcov = s.chance.vehicle_position_cov_m2;
  const double q = s.perception.accel_noise_m_s2;
  auto expected = [&](double age) {  // Prop. 1 on the covariance predicted over `age` (CV model)
    const ObstacleConfig& o = s.obstacles[3];
    const Mat3 cov = o.position_cov_m2 + (q * q * age * age * age / 3.0) * Mat3::Identity();
    return chance_constrained_radius(*o.semi_axes_m, 0.2, vcov, cov, 0.05);
  };
  pc.update(1.0, s.initial_state, 1.0, tracks, vcov);
  const double r0 = pc.radii()[3];
  EXPECT_DOUBLE_EQ(r0, expected(0.0));
  pc.update(1.4, s.initial_state, 1.4, tracks, vcov);
  EXPECT_DOUBLE_EQ(pc.radii()[3], expected(0.4));
  EXPECT_GT(pc.radii()[3], r0);
  EXPECT_EQ(pc.failsafe().state(), FailsafeState::kNone);
  // Past the 0.5 s limit: hold, and the worst-case growth (0.1 m/s) on top.
  pc.update(1.7, s.initial_state, 1.7, tracks, vcov);
  EXPECT_EQ(pc.failsafe().state(), FailsafeState::kTrackHold);
  EXPECT_NEAR(pc.radii()[3], expected(0.7) + 0.1 * 0.2, 1e-12);
}

TEST(PerceptionStage, AMeasurementOlderThanTheTrackIsIgnored) {
  // A reordering link can deliver an older measurement after a newer one.
  const Scenario s = load_scenario(kDir + "/s2_moving.yaml");
  PerceptionStage p(s);
  p.measure(0, 1.0, {Vec3(1, 2, 3), Vec3::Zero()});
  p.measure(0, 0.5, {Vec3(9, 9, 9), Vec3::Zero()});
  EXPECT_EQ(p.tracks()[0].stamp_s, 1.0);
  EXPECT_EQ(p.tracks()[0].position_m, Vec3(1, 2, 3));
}

TEST(FaultCounters, ThirtyPercentDropoutOverTenThousandStatesIsBinomial) {
  // 10 s of VehicleState into attitude_control at 1 kHz: 10,000 messages.
  const Flight f = fly("s1_stationary.yaml",
                       {"duration_s=10", link("VehicleState", "attitude_control", 0.0, 0.3)});
  ASSERT_EQ(f.faults.size(), 1u);
  const fault::FaultCounters& c = f.faults[0].counters;
  EXPECT_EQ(c.messages, 10000);
  const double sd = std::sqrt(10000 * 0.3 * 0.7);
  EXPECT_NEAR(static_cast<double>(c.dropped_random), 3000.0, 5 * sd);
  EXPECT_EQ(c.delivered, c.messages - c.dropped());
}

}  // namespace
}  // namespace blf
