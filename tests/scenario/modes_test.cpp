// The controller's modes on the paper scenarios: unknown obstacle velocities (Prop. 2),
// waypoint sequences (Remark 1), time-varying bounds (Remark 10) and chance-constrained radii
// (Prop. 1). Each is flown in-process and must keep every safety bound at every plant step.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "control/chance_radius.hpp"
#include "node/closed_loop.hpp"
#include "scenario/scenario.hpp"

namespace blf {
namespace {

const std::string kDir = BLF_SCENARIO_DIR;

RunMetrics fly(const std::string& file, const std::vector<std::string>& overrides) {
  const Scenario s = load_scenario(kDir + "/" + file, overrides);
  ClosedLoopSimulation sim(s);
  sim.run();
  return sim.metrics();
}

void expect_safe_and_arrived(const RunMetrics& m) {
  EXPECT_FALSE(m.diverged) << m.diverged_reason;
  EXPECT_EQ(m.safety_violations, 0);
  for (const auto& o : m.obstacles) EXPECT_GT(o.min_margin_m, 0.0) << "obstacle " << o.id;
  EXPECT_TRUE(m.time_to_goal_s.has_value());
}

class UnknownVelocities : public ::testing::TestWithParam<std::string> {};

TEST_P(UnknownVelocities, Prop2KeepsSafetyWithoutObstacleVelocities) {
  expect_safe_and_arrived(fly(GetParam(), {"position_control.velocity_mode=unknown"}));
}

INSTANTIATE_TEST_SUITE_P(Prop2, UnknownVelocities,
                         ::testing::Values("s1_stationary.yaml", "s2_moving.yaml",
                                           "s3_start_inside.yaml"),
                         [](const auto& param_info) { return param_info.param.substr(0, 2); });

TEST(Waypoints, Remark1SequenceIsFlownInOrderAndEndsAtTheGoal) {
  const Scenario s =
      load_scenario(kDir + "/s1_stationary.yaml", {"goal.waypoints_m=[[10,0,5],[0,-5,2],[0,0,0]]"});
  ClosedLoopSimulation sim(s);
  std::vector<double> first_visit(3, -1.0);
  sim.run([&](const StepRecord& r) {
    for (std::size_t i = 0; i < 3; ++i) {
      const double d = (r.state->position_m - s.goal.waypoints_m[i]).norm();
      if (first_visit[i] < 0 && d < s.goal.waypoint_tolerance_m) first_visit[i] = r.t_s;
    }
  });
  expect_safe_and_arrived(sim.metrics());
  ASSERT_GT(first_visit[0], 0.0);
  ASSERT_GT(first_visit[1], 0.0);
  EXPECT_LT(first_visit[0], first_visit[1]);
  EXPECT_LT(first_visit[1], first_visit[2]);
  EXPECT_LT(sim.metrics().final_position_error_m, 1.0);
}

TEST(TimeVaryingBound, Remark10BreathingSpheresAreKept) {
  // Obstacle 4 of S2 sits on the line to the goal; its sphere breathes 4 +- 1 m.
  expect_safe_and_arrived(fly(
      "s2_moving.yaml", {"obstacles[3].radius_variation={amplitude_m: 1.0, omega_rad_s: 0.5}",
                         "obstacles[2].radius_variation={amplitude_m: 0.5, omega_rad_s: 1.0}"}));
}

TEST(ChanceConstraint, Prop1RadiiAreUsedAndKept) {
  const std::vector<std::string> o = {
      "chance_constraint={enabled: true, delta: 0.05, vehicle_radius_m: 0.2, "
      "vehicle_position_cov_m2: [0.01, 0.01, 0.01]}",
      "obstacles[0].semi_axes_m=[1.0, 1.0, 1.2]",
      "obstacles[1].semi_axes_m=[3.0, 3.0, 3.5]",
      "obstacles[2].semi_axes_m=[2.0, 2.5, 2.0]",
      "obstacles[3].semi_axes_m=[3.5, 3.0, 3.0]",
      "obstacles[3].position_cov_m2=[0.05, 0.05, 0.05]"};
  const Scenario s = load_scenario(kDir + "/s2_moving.yaml", o);
  const RunMetrics m = fly("s2_moving.yaml", o);
  expect_safe_and_arrived(m);
  for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
    const ObstacleConfig& oc = s.obstacles[i];
    const double expected = chance_constrained_radius(
        *oc.semi_axes_m, 0.2, s.chance.vehicle_position_cov_m2, oc.position_cov_m2, 0.05);
    EXPECT_DOUBLE_EQ(m.obstacles[i].safety_radius_m, expected);
    EXPECT_GT(expected, oc.semi_axes_m->maxCoeff() + 0.2);  // the uncertainty inflates it
  }
}

// With the paper's gains, barrier contacts need many times the hover rotor speed (~700 rad/s).
// Under a rotor limit of 3x hover, safety is lost; the run must say so (the safety filter,
// docs/safety_filter.md, is what keeps it).
TEST(RotorLimit, SafetyIsLostAndReportedUnderARealisticLimit) {
  const RunMetrics m = fly("s1_stationary.yaml", {"vehicle.rotors.max_speed_rad_s=2100"});
  EXPECT_TRUE(m.diverged);
  EXPECT_NE(m.diverged_reason.find("barrier crossed"), std::string::npos) << m.diverged_reason;
  EXPECT_GT(m.safety_violations, 0);
  EXPECT_LE(m.max_rotor_speed_rad_s, 2100.0);
}

}  // namespace
}  // namespace blf
