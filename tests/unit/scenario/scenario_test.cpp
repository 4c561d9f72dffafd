// Scenario loader: the shipped paper scenarios, the error messages (file + dotted key + problem)
// and the command-line overrides.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "scenario/scenario.hpp"

namespace blf {
namespace {

const std::filesystem::path kDir = BLF_SCENARIO_DIR;
const std::filesystem::path kS1 = kDir / "s1_stationary.yaml";
const std::filesystem::path kS2 = kDir / "s2_moving.yaml";
const std::filesystem::path kS3 = kDir / "s3_start_inside.yaml";
constexpr double kDeg = std::numbers::pi / 180.0;

// The smallest valid scenario: only the required keys.
const std::string kMinimal = R"(
name: minimal
duration_s: 10
vehicle: {mass_kg: 2, inertia_kg_m2: [1.24e-3, 1.24e-3, 2.48e-3]}
initial_state: {position_m: [10, 10, 10]}
goal: {waypoints_m: [[0, 0, 0]]}
obstacles:
  - {id: 1, initial_position_m: [-5, -2, 0], safety_radius_m: 1.5}
  - {id: 2, initial_position_m: [1, 1, 1], safety_radius_m: 2}
)";

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "(no ScenarioError thrown)";
}

// what() of parsing `text` (origin "test.yaml") with overrides.
std::string text_error(const std::string& text, const std::vector<std::string>& overrides = {}) {
  return error_of([&] { parse_scenario(text, "test.yaml", overrides); });
}

// what() of the minimal scenario with overrides.
std::string min_error(const std::vector<std::string>& overrides) {
  return text_error(kMinimal, overrides);
}

// what() of loading S1 with overrides, with the "<file>: " prefix checked and removed.
std::string s1_error(const std::vector<std::string>& overrides) {
  const std::string msg = error_of([&] { load_scenario(kS1, overrides); });
  const std::string prefix = kS1.string() + ": ";
  if (msg.rfind(prefix, 0) != 0) return "(missing file prefix) " + msg;
  return msg.substr(prefix.size());
}

bool contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

void expect_vec(const Vec3& got, const Vec3& want, double tol = 1e-12) {
  EXPECT_TRUE(got.isApprox(want, tol) || (got - want).norm() < tol)
      << "got [" << got.transpose() << "], want [" << want.transpose() << "]";
}

// ---------------------------------------------------------------------------------------------
// The shipped scenarios

TEST(ScenarioFiles, AllThreeShareThePaperParameters) {
  for (const auto& file : {kS1, kS2, kS3}) {
    SCOPED_TRACE(file.string());
    const Scenario s = load_scenario(file);
    EXPECT_EQ(s.source_file, file);
    EXPECT_DOUBLE_EQ(s.duration_s, 60.0);
    EXPECT_DOUBLE_EQ(s.rates.plant_hz, 1000.0);
    EXPECT_DOUBLE_EQ(s.rates.attitude_hz, 1000.0);
    EXPECT_DOUBLE_EQ(s.rates.position_hz, 200.0);
    EXPECT_DOUBLE_EQ(s.rates.perception_hz, 50.0);
    // Vehicle (2)
    EXPECT_DOUBLE_EQ(s.vehicle.mass_kg, 2.0);
    Mat3 j = Mat3::Zero();
    j.diagonal() << 1.24e-3, 1.24e-3, 2.48e-3;
    EXPECT_TRUE(s.vehicle.inertia_kg_m2.isApprox(j, 1e-12));
    EXPECT_DOUBLE_EQ(s.vehicle.inertia_kg_m2(0, 1), 0.0);
    EXPECT_DOUBLE_EQ(s.vehicle.linear_drag_kg_s, 0.01);
    EXPECT_DOUBLE_EQ(s.vehicle.angular_drag_kg_m2_s, 0.01);
    EXPECT_DOUBLE_EQ(s.vehicle.gravity_m_s2, 9.81);
    EXPECT_DOUBLE_EQ(s.vehicle.rotors.arm_length_m, 0.1);
    EXPECT_DOUBLE_EQ(s.vehicle.rotors.lift_coeff, 1e-5);
    EXPECT_DOUBLE_EQ(s.vehicle.rotors.drag_torque_coeff, 1e-7);
    EXPECT_DOUBLE_EQ(s.vehicle.rotors.max_speed_rad_s, 0.0);
    EXPECT_EQ(s.vehicle.rotors.actuator, ActuatorModel::kRotors);
    // Disturbances as printed: f_d = sin(t)[0,0,1] N, tau_d = sin(t)[1,1,1] N m.
    for (const double t : {0.3, 1.0, 2.5}) {
      expect_vec(s.disturbance.force_N.value(t), std::sin(t) * Vec3(0, 0, 1));
      expect_vec(s.disturbance.torque_N_m.value(t), std::sin(t) * Vec3(1, 1, 1));
    }
    // Initial conditions and goal
    expect_vec(s.initial_state.position_m, Vec3(10, 10, 10));
    expect_vec(s.initial_state.euler_rad, Vec3::Zero());
    expect_vec(s.initial_state.body_rate_rad_s, Vec3::Zero());
    ASSERT_EQ(s.goal.waypoints_m.size(), 1U);
    expect_vec(s.goal.waypoints_m.back(), Vec3::Zero());
    // Position control (12)-(14)
    EXPECT_EQ(s.velocity_mode, ObstacleVelocityMode::kKnown);
    EXPECT_DOUBLE_EQ(s.blf.k1, 0.1);
    EXPECT_DOUBLE_EQ(s.blf.k2, 0.001);
    EXPECT_DOUBLE_EQ(s.blf.adapt_leak, 5.0);
    EXPECT_DOUBLE_EQ(s.blf.c1, 1.0);
    EXPECT_DOUBLE_EQ(s.blf.c2, 5.0);
    EXPECT_DOUBLE_EQ(s.blf.alpha_d, 0.1);
    EXPECT_DOUBLE_EQ(s.blf.tau2, 0.5);
    EXPECT_DOUBLE_EQ(s.blf.fq_hat0, 0.1);
    expect_vec(s.blf.z2_0, Vec3::Constant(0.1));
    ASSERT_EQ(s.obstacles.size(), 4U);
    for (std::size_t i = 0; i < 4; ++i) {
      EXPECT_EQ(s.obstacles[i].id, static_cast<int>(i) + 1);
      EXPECT_DOUBLE_EQ(s.obstacles[i].k2, 0.001);
      EXPECT_DOUBLE_EQ(s.obstacles[i].c, 3.0);
      EXPECT_DOUBLE_EQ(s.obstacles[i].exit_time_s, 0.5);
      EXPECT_FALSE(s.obstacles[i].semi_axes_m.has_value());
    }
    // Attitude control (33)
    expect_vec(s.amfc.q_diag, Vec3::Constant(0.01));
    expect_vec(s.amfc.gamma1_diag, Vec3::Constant(1e3));
    expect_vec(s.amfc.gamma2_diag, Vec3::Constant(1.0));
    EXPECT_DOUBLE_EQ(s.amfc.beta1, 1.0);
    EXPECT_DOUBLE_EQ(s.amfc.beta2, 1.0);
    EXPECT_FALSE(s.amfc.euler_accel_feedforward);
    // All four fixes on
    EXPECT_TRUE(s.fixes.thrust_floor);
    EXPECT_DOUBLE_EQ(s.fixes.u3_min_fraction_of_weight, 0.2);
    EXPECT_NEAR(s.fixes.tilt_limit_rad, 60 * kDeg, 1e-15);
    EXPECT_TRUE(s.fixes.scale_torque_disturbance);
    EXPECT_DOUBLE_EQ(s.fixes.torque_disturbance_scale, 1e-3);
    EXPECT_TRUE(s.fixes.zero_euler_accel_feedforward);
    EXPECT_TRUE(s.fixes.attractive_speed_limit);
    EXPECT_DOUBLE_EQ(s.fixes.attractive_speed_limit_m_s, 2.0);
    EXPECT_TRUE(s.fixes.adaptive_gain_projection);
    EXPECT_DOUBLE_EQ(s.fixes.v_hat_limit, 1.0);
    EXPECT_FALSE(s.chance.enabled);
    EXPECT_EQ(s.output.trajectory_decimation, 10);
  }
}

TEST(ScenarioFiles, S1StationaryObstacles) {
  const Scenario s = load_scenario(kS1);
  EXPECT_EQ(s.name, "s1_stationary");
  expect_vec(s.initial_state.velocity_m_s, Vec3(-3, 0, 1));
  const std::vector<Vec3> pos = {{-5, -2, 0}, {-1, -1, -7}, {-1, 4, 0}, {5, 5, 5}};
  const std::vector<double> radius = {1.5, 4, 1, 4};
  for (std::size_t i = 0; i < 4; ++i) {
    expect_vec(s.obstacles[i].initial_position_m, pos[i]);
    EXPECT_DOUBLE_EQ(s.obstacles[i].bound.radius_m, radius[i]);
    EXPECT_TRUE(s.obstacles[i].velocity_m_s.is_zero());
  }
}

TEST(ScenarioFiles, S2MovingObstacles) {
  const Scenario s = load_scenario(kS2);
  EXPECT_EQ(s.name, "s2_moving");
  expect_vec(s.initial_state.velocity_m_s, Vec3::Zero());
  // x_dot_o1 = [0.6 sin(0.1 t), 0.6 cos(0.1 t), 0]
  expect_vec(s.obstacles[0].velocity_m_s.value(0.0), Vec3(0, 0.6, 0));
  expect_vec(s.obstacles[0].velocity_m_s.value(5 * std::numbers::pi), Vec3(0.6, 0, 0), 1e-12);
  expect_vec(s.obstacles[1].velocity_m_s.value(7.0), Vec3(0.1, -0.1, 0.1));
  expect_vec(s.obstacles[2].velocity_m_s.value(7.0), Vec3(0.4, -0.4, 0.2));
  EXPECT_TRUE(s.obstacles[3].velocity_m_s.is_zero());
  const std::vector<double> radius = {1.5, 4, 3, 4};
  for (std::size_t i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(s.obstacles[i].bound.radius_m, radius[i]);
  // Obstacle 4 lies on the segment p(0) -> x_d (the local-minimum case).
  expect_vec(s.obstacles[3].initial_position_m.normalized(),
             s.initial_state.position_m.normalized());
}

TEST(ScenarioFiles, S3StartsInsideObstacle3) {
  const Scenario s = load_scenario(kS3);
  EXPECT_EQ(s.name, "s3_start_inside");
  expect_vec(s.initial_state.velocity_m_s, Vec3(-3, 0, 1));
  const std::vector<double> radius = {1.5, 2.95, 2, 2.5};
  for (std::size_t i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(s.obstacles[i].bound.radius_m, radius[i]);
  const double d3 = (s.initial_state.position_m - s.obstacles[2].initial_position_m).norm();
  EXPECT_NEAR(d3, 1.7321, 1e-4);
  EXPECT_LT(d3, s.obstacles[2].bound.radius_m);
  for (std::size_t i : {0U, 1U, 3U}) {
    EXPECT_GT((s.initial_state.position_m - s.obstacles[i].initial_position_m).norm(),
              s.obstacles[i].bound.radius_m);
  }
  const double t = 1.3;
  expect_vec(s.obstacles[0].velocity_m_s.value(t),
             Vec3(2 * std::sin(0.5 * t), 2 * std::cos(0.5 * t), 0));
  expect_vec(s.obstacles[1].velocity_m_s.value(t), Vec3(-0.9, -0.9, 0.9));
  expect_vec(s.obstacles[2].velocity_m_s.value(t),
             Vec3(-std::sin(0.5 * t), -std::cos(0.5 * t), -std::sin(0.5 * t)));
  expect_vec(s.obstacles[3].velocity_m_s.value(t),
             Vec3(-std::cos(0.5 * t), std::cos(0.5 * t), std::sin(0.5 * t)));
}

// The full example in docs/scenario_schema.md (between the full-example markers) must load.
TEST(ScenarioFiles, SchemaDocFullExampleLoads) {
  std::ifstream in(kDir / ".." / ".." / "docs" / "scenario_schema.md");
  ASSERT_TRUE(in) << "docs/scenario_schema.md not found";
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string doc = ss.str();
  const auto begin = doc.find("```yaml", doc.find("<!-- full-example -->"));
  ASSERT_NE(begin, std::string::npos);
  const auto body = doc.find('\n', begin) + 1;
  const std::string yaml = doc.substr(body, doc.find("```", body) - body);
  const Scenario s = parse_scenario(yaml, "scenario_schema.md");
  EXPECT_EQ(s.name, "example");
  ASSERT_EQ(s.obstacles.size(), 2U);
  ASSERT_TRUE(s.obstacles[0].semi_axes_m.has_value());
  EXPECT_DOUBLE_EQ(s.obstacles[0].bound.amplitude_m, 0.2);
  EXPECT_TRUE(s.chance.enabled);
}

// ---------------------------------------------------------------------------------------------
// Defaults, conversions and alternative forms

TEST(ScenarioParse, MinimalFileTakesTheDefaults) {
  const Scenario s = parse_scenario(kMinimal, "test.yaml");
  EXPECT_TRUE(s.source_file.empty());
  EXPECT_EQ(s.seed, 1U);
  EXPECT_DOUBLE_EQ(s.rates.position_hz, LoopRates{}.position_hz);
  EXPECT_DOUBLE_EQ(s.blf.k1, BlfGains{}.k1);
  EXPECT_DOUBLE_EQ(s.obstacles[1].c, ObstacleConfig{}.c);
  EXPECT_TRUE(s.disturbance.force_N.is_zero());
  EXPECT_TRUE(s.fixes.thrust_floor && s.fixes.scale_torque_disturbance &&
              s.fixes.zero_euler_accel_feedforward && s.fixes.attractive_speed_limit &&
              s.fixes.adaptive_gain_projection);
  EXPECT_DOUBLE_EQ(s.goal.waypoint_tolerance_m, GoalConfig{}.waypoint_tolerance_m);
  EXPECT_EQ(s.output.trajectory_decimation, 10);
}

TEST(ScenarioParse, DegreesBecomeRadians) {
  const Scenario s = parse_scenario(kMinimal, "test.yaml",
                                    {"initial_state.euler_deg=[10, -20, 170]", "goal.yaw_deg=90",
                                     "fixes.thrust_floor.tilt_limit_deg=45"});
  expect_vec(s.initial_state.euler_rad, Vec3(10, -20, 170) * kDeg, 1e-15);
  EXPECT_NEAR(s.goal.yaw_rad, std::numbers::pi / 2, 1e-15);
  EXPECT_NEAR(s.fixes.tilt_limit_rad, std::numbers::pi / 4, 1e-15);
}

TEST(ScenarioParse, FullMatricesEnumsAndObstacleOverrides) {
  const Scenario s = parse_scenario(
      kMinimal, "test.yaml",
      {"vehicle.inertia_kg_m2=[[2, 0.5, 0], [0.5, 2, 0], [0, 0, 3]]",
       "obstacles.1.position_cov_m2=[[0.01, 0, 0], [0, 0.02, 0], [0, 0, 0]]",
       "vehicle.rotors.actuator=ideal", "position_control.velocity_mode=unknown",
       "position_control.obstacle_defaults={k2: 0.01, c: 2, exit_time_s: 1}", "obstacles[1].k2=0.5",
       "obstacles[1].radius_variation={amplitude_m: 0.5, omega_rad_s: 2}"});
  EXPECT_DOUBLE_EQ(s.vehicle.inertia_kg_m2(0, 1), 0.5);
  EXPECT_DOUBLE_EQ(s.vehicle.inertia_kg_m2(2, 2), 3.0);
  EXPECT_DOUBLE_EQ(s.obstacles[1].position_cov_m2(1, 1), 0.02);
  EXPECT_EQ(s.vehicle.rotors.actuator, ActuatorModel::kIdeal);
  EXPECT_EQ(s.velocity_mode, ObstacleVelocityMode::kUnknown);
  EXPECT_DOUBLE_EQ(s.obstacles[0].k2, 0.01);  // from obstacle_defaults
  EXPECT_DOUBLE_EQ(s.obstacles[0].c, 2.0);
  EXPECT_DOUBLE_EQ(s.obstacles[0].exit_time_s, 1.0);
  EXPECT_DOUBLE_EQ(s.obstacles[1].k2, 0.5);  // the obstacle's own value wins
  EXPECT_DOUBLE_EQ(s.obstacles[1].c, 2.0);
  EXPECT_DOUBLE_EQ(s.obstacles[1].bound.amplitude_m, 0.5);
  EXPECT_DOUBLE_EQ(s.obstacles[1].bound.omega_rad_s, 2.0);
}

// ---------------------------------------------------------------------------------------------
// Errors: every message is "<file>: <dotted.key>: <problem>"

TEST(ScenarioErrors, UnknownKeyAtTopLevel) {
  EXPECT_EQ(
      text_error(kMinimal + "colour: red\n"),
      "test.yaml: colour: unknown key (allowed here: name, description, duration_s, seed, "
      "rates, vehicle, initial_state, disturbance, goal, obstacles, vehicles, position_control, "
      "attitude_control, fixes, chance_constraint, perception, sensors, estimator, faults, "
      "failsafe, output)");
  EXPECT_EQ(s1_error({"durration_s=5"}), "durration_s: unknown key (did you mean 'duration_s'?)");
}

TEST(ScenarioErrors, UnknownKeyNested) {
  EXPECT_EQ(s1_error({"vehicle.rotors.arm_lenght_m=0.1"}),
            "vehicle.rotors.arm_lenght_m: unknown key (did you mean 'arm_length_m'?)");
  EXPECT_EQ(s1_error({"fixes.thrust_floor.enable=false"}),
            "fixes.thrust_floor.enable: unknown key (did you mean 'enabled'?)");
}

TEST(ScenarioErrors, UnknownKeyInsideListItems) {
  const std::string text = R"(
name: t
duration_s: 1
vehicle: {mass_kg: 2, inertia_kg_m2: [1, 1, 1]}
initial_state: {position_m: [0, 0, 1]}
goal: {waypoints_m: [[0, 0, 0]]}
obstacles:
  - {id: 1, initial_position_m: [5, 0, 0], safety_radius_m: 1}
  - id: 2
    initial_position_m: [-5, 0, 0]
    safety_radius: 1
)";
  EXPECT_EQ(text_error(text),
            "test.yaml: obstacles[1].safety_radius: unknown key (did you mean 'safety_radius_m'?)");
  EXPECT_EQ(s1_error({"obstacles[0].velocity_m_s={terms: [{omega: 1, sin: [1, 0, 0]}]}"}),
            "obstacles[0].velocity_m_s.terms[0].omega: unknown key (did you mean 'omega_rad_s'?)");
}

TEST(ScenarioErrors, DuplicateYamlKey) {
  EXPECT_EQ(text_error(kMinimal + "duration_s: 20\n"), "test.yaml: duration_s: duplicate key");
}

TEST(ScenarioErrors, MissingRequiredKey) {
  const std::string no_name = kMinimal.substr(kMinimal.find("duration_s"));
  EXPECT_EQ(text_error(no_name), "test.yaml: name: required key missing");
  EXPECT_EQ(text_error(R"(
name: t
duration_s: 1
vehicle: {inertia_kg_m2: [1, 1, 1]}
initial_state: {position_m: [0, 0, 1]}
goal: {waypoints_m: [[0, 0, 0]]}
obstacles: []
)"),
            "test.yaml: vehicle.mass_kg: required key missing");
  EXPECT_EQ(min_error({"obstacles[1]={id: 2, initial_position_m: [1, 1, 1]}"}),
            "test.yaml: obstacles[1].safety_radius_m: required key missing");
  EXPECT_EQ(text_error("name: t\nduration_s: 1\n"), "test.yaml: vehicle: required key missing");
  EXPECT_EQ(s1_error({"disturbance.force_N.terms=[{sin: [1, 0, 0]}]"}),
            "disturbance.force_N.terms[0].omega_rad_s: required key missing");
  // obstacles is required even when empty
  const std::string no_obstacles = kMinimal.substr(0, kMinimal.find("obstacles:"));
  EXPECT_EQ(text_error(no_obstacles), "test.yaml: obstacles: required key missing");
  EXPECT_NO_THROW(parse_scenario(no_obstacles + "obstacles: []\n", "test.yaml"));
}

TEST(ScenarioErrors, WrongType) {
  EXPECT_EQ(s1_error({"duration_s=abc"}), "duration_s: expected a number (got 'abc')");
  EXPECT_EQ(s1_error({"duration_s=\"60\""}), "duration_s: expected a number (got \"60\")");
  EXPECT_EQ(s1_error({"initial_state.position_m=[10, 10]"}),
            "initial_state.position_m: expected a list of 3 numbers (got a list of 2 elements)");
  EXPECT_EQ(s1_error({"obstacles[0].id=1.5"}), "obstacles[0].id: expected an integer (got 1.5)");
  EXPECT_EQ(s1_error({"obstacles[0].id=one"}), "obstacles[0].id: expected an integer (got 'one')");
  EXPECT_EQ(s1_error({"fixes.thrust_floor.enabled=yes"}),
            "fixes.thrust_floor.enabled: expected true or false (got 'yes')");
  EXPECT_EQ(s1_error({"goal.waypoints_m=[[0, 0, x]]"}),
            "goal.waypoints_m[0][2]: expected a number (got 'x')");
  EXPECT_EQ(s1_error({"vehicle={mass_kg: 2}"}), "vehicle.inertia_kg_m2: required key missing");
  EXPECT_EQ(s1_error({"vehicle=heavy"}), "vehicle: expected a map (got 'heavy')");
  EXPECT_EQ(s1_error({"obstacles={id: 1}"}), "obstacles: expected a list (got a map)");
  EXPECT_EQ(s1_error({"vehicle.mass_kg=[2]"}),
            "vehicle.mass_kg: expected a number (got a list of 1 element)");
  EXPECT_EQ(s1_error({"position_control.velocity_mode=fast"}),
            "position_control.velocity_mode: must be one of: known, unknown (got 'fast')");
  EXPECT_EQ(s1_error({"vehicle.inertia_kg_m2=[[1, 0, 0], 1, 1]"}),
            "vehicle.inertia_kg_m2: expected 3 diagonal entries or a 3x3 list of lists (got a mix "
            "of numbers and lists)");
  EXPECT_EQ(s1_error({"seed=-1"}), "seed: expected a non-negative integer (got -1)");
  EXPECT_EQ(s1_error({"duration_s=.inf"}), "duration_s: expected a number (got '.inf')");
  EXPECT_EQ(s1_error({"duration_s=1e400"}), "duration_s: number out of range (got 1e400)");
  EXPECT_EQ(s1_error({"seed=18446744073709551616"}),
            "seed: integer out of range (got 18446744073709551616)");
  EXPECT_EQ(s1_error({"obstacles[0].initial_position_m=[0, nan, 0]"}),
            "obstacles[0].initial_position_m[1]: expected a finite number (got nan)");
}

TEST(ScenarioErrors, OutOfRange) {
  EXPECT_EQ(s1_error({"obstacles[2].safety_radius_m=-1"}),
            "obstacles[2].safety_radius_m: must be > 0 (got -1)");
  EXPECT_EQ(s1_error({"duration_s=0"}), "duration_s: must be > 0 (got 0)");
  EXPECT_EQ(s1_error({"position_control.tau2_s=1"}),
            "position_control.tau2_s: must be in (0, 1) (got 1)");
  EXPECT_EQ(s1_error({"attitude_control.q_diag=[0.01, -0.01, 0.01]"}),
            "attitude_control.q_diag[1]: must be > 0 (got -0.01)");
  EXPECT_EQ(s1_error({"initial_state.euler_deg=[0, 90, 0]"}),
            "initial_state.euler_deg[1]: must be in (-90, 90) (got 90)");
  EXPECT_EQ(s1_error({"fixes.thrust_floor.tilt_limit_deg=90"}),
            "fixes.thrust_floor.tilt_limit_deg: must be in (0, 90) (got 90)");
  EXPECT_EQ(s1_error({"fixes.thrust_floor.u3_min_fraction_of_weight=1.5"}),
            "fixes.thrust_floor.u3_min_fraction_of_weight: must be in (0, 1] (got 1.5)");
  EXPECT_EQ(s1_error({"chance_constraint.delta=0.5"}),
            "chance_constraint.delta: must be in (0, 0.5) (got 0.5)");
  EXPECT_EQ(s1_error({"fixes.adaptive_gain_projection.v_hat_limit=0"}),
            "fixes.adaptive_gain_projection.v_hat_limit: must be > 0 (got 0)");
  EXPECT_EQ(s1_error({"output.trajectory_decimation=0"}),
            "output.trajectory_decimation: must be >= 1 (got 0)");
  EXPECT_EQ(s1_error({"obstacles[1].id=-3"}), "obstacles[1].id: must be >= 0 (got -3)");
  EXPECT_EQ(s1_error({"vehicle.rotors.max_speed_rad_s=-1"}),
            "vehicle.rotors.max_speed_rad_s: must be >= 0 (got -1)");
  EXPECT_EQ(s1_error({"disturbance.torque_N_m.terms[0].omega_rad_s=0"}),
            "disturbance.torque_N_m.terms[0].omega_rad_s: must be > 0 (got 0)");
  EXPECT_EQ(s1_error({"obstacles[0].radius_variation={amplitude_m: 1.5}"}),
            "obstacles[0].radius_variation.amplitude_m: must be < safety_radius_m (1.5) so that "
            "R_i(t) stays positive (got 1.5)");
  EXPECT_EQ(s1_error({"obstacles[3].semi_axes_m=[1, 0, 1]"}),
            "obstacles[3].semi_axes_m[1]: must be > 0 (got 0)");
  EXPECT_EQ(s1_error({"goal.waypoints_m=[]"}),
            "goal.waypoints_m: must contain at least one waypoint (the last is the goal)");
  EXPECT_EQ(s1_error({"name=my run"}),
            "name: may contain only letters, digits, '_', '-' and '.' (got 'my run')");
}

TEST(ScenarioErrors, MatricesMustBeSymmetricAndDefinite) {
  EXPECT_EQ(s1_error({"vehicle.inertia_kg_m2=[1, -1, 1]"}),
            "vehicle.inertia_kg_m2: must be positive definite (smallest eigenvalue -1)");
  EXPECT_EQ(s1_error({"vehicle.inertia_kg_m2=[[1, 0.1, 0], [0.2, 1, 0], [0, 0, 1]]"}),
            "vehicle.inertia_kg_m2: must be symmetric (entry [0][1] = 0.1 but [1][0] = 0.2)");
  EXPECT_EQ(s1_error({"obstacles[0].position_cov_m2=[0.1, -0.01, 0]"}),
            "obstacles[0].position_cov_m2: must be positive semi-definite (smallest eigenvalue "
            "-0.01)");
  EXPECT_NO_THROW(load_scenario(kS1, {"obstacles[0].position_cov_m2=[0, 0, 0]"}));
}

TEST(ScenarioErrors, DuplicateObstacleId) {
  EXPECT_EQ(s1_error({"obstacles[3].id=2"}),
            "obstacles[3].id: duplicate id 2 (already used by obstacles[1])");
}

TEST(ScenarioErrors, RateMustDividePlantRate) {
  EXPECT_EQ(s1_error({"rates.position_hz=300"}),
            "rates.position_hz: rates.plant_hz (1000) must be an integer multiple of this rate "
            "(got 300)");
  EXPECT_EQ(s1_error({"rates.attitude_hz=2000"}),
            "rates.attitude_hz: rates.plant_hz (1000) must be an integer multiple of this rate "
            "(got 2000)");
  // The default perception rate (50 Hz) does not divide 1010 Hz: named although not written.
  EXPECT_EQ(min_error({"rates={plant_hz: 1010, attitude_hz: 1010, position_hz: 101}"}),
            "test.yaml: rates.perception_hz: rates.plant_hz (1010) must be an integer multiple of "
            "this rate (got 50)");
  EXPECT_EQ(s1_error({"rates.plant_hz=0"}), "rates.plant_hz: must be in (0, 100000] (got 0)");
  EXPECT_NO_THROW(load_scenario(kS1, {"rates.plant_hz=2000", "rates.perception_hz=40"}));
}

// Valid, but a timeout at or below the latency injected upstream fires on inputs in time: the
// real-vehicle files' 50 ms mixer timeout once was the default 20 ms (docs/real_vehicle.md).
TEST(ScenarioWarnings, LatencyPastAFailsafeTimeoutIsNamed) {
  const std::string rv = std::string(BLF_SCENARIO_DIR) + "/s1_real_vehicle.yaml";
  EXPECT_TRUE(load_scenario(rv).warnings.empty());
  EXPECT_TRUE(load_scenario(kS1).warnings.empty());
  const Scenario low = load_scenario(rv, {"failsafe.mixer.input_timeout_s=0.02"});
  ASSERT_EQ(low.warnings.size(), 1u);
  EXPECT_EQ(low.warnings[0],
            "failsafe.mixer.input_timeout_s: 20 ms is not above the latency faults.links put on "
            "the chain to the mixer (21 ms): the mixer will hover on commands that are in time");
  const Scenario setpoint =
      load_scenario(kS1, {"faults.links=[{topic: AttitudeSetpoint, latency_ms: 48}]"});
  ASSERT_EQ(setpoint.warnings.size(), 1u);
  EXPECT_NE(setpoint.warnings[0].find("failsafe.attitude.setpoint_timeout_s: 50 ms"),
            std::string::npos)
      << setpoint.warnings[0];
}

TEST(ScenarioErrors, ChanceConstraintNeedsSemiAxes) {
  EXPECT_EQ(s1_error({"chance_constraint.enabled=true"}),
            "obstacles[0].semi_axes_m: required when chance_constraint.enabled is true");
  EXPECT_EQ(s1_error({"chance_constraint.enabled=true", "obstacles.0.semi_axes_m=[1, 1, 1]",
                      "obstacles.1.semi_axes_m=[1, 1, 1]", "obstacles.3.semi_axes_m=[1, 1, 1]"}),
            "obstacles[2].semi_axes_m: required when chance_constraint.enabled is true");
  std::vector<std::string> ov = {"chance_constraint={enabled: true, vehicle_radius_m: 0.2}"};
  for (int i = 0; i < 4; ++i)
    ov.push_back("obstacles." + std::to_string(i) + ".semi_axes_m=[1,1,2]");
  const Scenario s = load_scenario(kS1, ov);
  EXPECT_TRUE(s.chance.enabled);
  EXPECT_DOUBLE_EQ(s.chance.vehicle_radius_m, 0.2);
  expect_vec(*s.obstacles[3].semi_axes_m, Vec3(1, 1, 2));
}

TEST(ScenarioErrors, YamlSyntaxError) {
  const std::string msg = text_error("name: t\nduration_s: [1, 2\n");
  EXPECT_EQ(msg.rfind("test.yaml: YAML syntax error at line ", 0), 0U) << msg;
  EXPECT_EQ(text_error("a: 1\n---\nb: 2\n"), "test.yaml: contains 2 YAML documents; expected one");
}

TEST(ScenarioErrors, MissingFile) {
  const std::filesystem::path missing = kDir / "no_such_scenario.yaml";
  EXPECT_EQ(error_of([&] { load_scenario(missing); }),
            missing.string() + ": cannot open scenario file: No such file or directory");
  EXPECT_EQ(error_of([&] { load_scenario(kDir); }),
            kDir.string() + ": cannot open scenario file: it is a directory");
}

TEST(ScenarioErrors, DocumentMustBeAMap) {
  EXPECT_EQ(text_error(""), "test.yaml: <root>: expected a map (got null)");
  EXPECT_EQ(text_error("- 1\n- 2\n"),
            "test.yaml: <root>: expected a map (got a list of 2 elements)");
}

TEST(ScenarioErrors, KeyAccessorGivesTheDottedKey) {
  try {
    load_scenario(kS1, {"obstacles[2].safety_radius_m=-1"});
    FAIL() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.key(), "obstacles[2].safety_radius_m");
  }
}

// ---------------------------------------------------------------------------------------------
// Overrides

TEST(ScenarioOverrides, SetScalarsVectorsAndMaps) {
  const Scenario s = load_scenario(
      kS1, {"fixes.thrust_floor.enabled=false", "duration_s=12.5", "seed = 42",
            "initial_state.velocity_m_s=[1, 2, 3]", "output={trajectory_decimation: 3}",
            "fixes.adaptive_gain_projection.enabled=false", "duration_s=20"});  // later wins
  EXPECT_FALSE(s.fixes.thrust_floor);
  EXPECT_FALSE(s.fixes.adaptive_gain_projection);
  EXPECT_TRUE(s.fixes.attractive_speed_limit);
  EXPECT_DOUBLE_EQ(s.duration_s, 20.0);
  EXPECT_EQ(s.seed, 42U);
  expect_vec(s.initial_state.velocity_m_s, Vec3(1, 2, 3));
  EXPECT_EQ(s.output.trajectory_decimation, 3);
}

TEST(ScenarioOverrides, ListIndicesInBothSyntaxes) {
  const Scenario s =
      load_scenario(kS1, {"obstacles.2.safety_radius_m=3",
                          "obstacles[3].initial_position_m=[1, 2, 3]", "goal.waypoints_m[0][2]=5"});
  EXPECT_DOUBLE_EQ(s.obstacles[2].bound.radius_m, 3.0);
  expect_vec(s.obstacles[3].initial_position_m, Vec3(1, 2, 3));
  expect_vec(s.goal.waypoints_m[0], Vec3(0, 0, 5));
}

TEST(ScenarioOverrides, CreatesMissingKeys) {
  const Scenario s =
      parse_scenario(kMinimal, "test.yaml",
                     {"chance_constraint.delta=0.1", "disturbance.force_N.constant=[0, 0, -1]"});
  EXPECT_DOUBLE_EQ(s.chance.delta, 0.1);
  expect_vec(s.disturbance.force_N.value(3.0), Vec3(0, 0, -1));
  // Even into an empty document.
  EXPECT_EQ(text_error("", {"duration_s=1"}), "test.yaml: name: required key missing");
}

TEST(ScenarioOverrides, CreatedUnknownKeyIsRejected) {
  EXPECT_EQ(s1_error({"vehicle.colour=red"}),
            "vehicle.colour: unknown key (allowed here: mass_kg, inertia_kg_m2, linear_drag_kg_s, "
            "angular_drag_kg_m2_s, gravity_m_s2, rotors)");
  EXPECT_EQ(s1_error({"fixes.thrust_flor.enabled=false"}),
            "fixes.thrust_flor: unknown key (did you mean 'thrust_floor'?)");
  EXPECT_EQ(s1_error({"obstacles.1.colour=red"}),
            "obstacles[1].colour: unknown key (allowed here: id, initial_position_m, velocity_m_s, "
            "safety_radius_m, semi_axes_m, position_cov_m2, k2, c, exit_time_s, radius_variation)");
}

TEST(ScenarioOverrides, Malformed) {
  EXPECT_EQ(s1_error({"duration_s"}), "<override>: expected 'dotted.key=value' (got 'duration_s')");
  EXPECT_EQ(s1_error({"=3"}), "<override>: empty key in '=3'");
  EXPECT_EQ(s1_error({"duration_s="}), "duration_s: override has no value (write key=value)");
  EXPECT_EQ(s1_error({"fixes..enabled=true"}), "fixes..enabled: empty component in override key");
  EXPECT_EQ(s1_error({"obstacles[x].id=1"}),
            "obstacles[x].id: malformed list index in override key");
  EXPECT_EQ(s1_error({"obstacles.7.id=1"}),
            "obstacles.7.id: index 7 is out of range ('obstacles' has 4 elements)");
  EXPECT_EQ(s1_error({"obstacles.first.id=1"}),
            "obstacles.first.id: 'obstacles' is a list; 'first' is not an index");
  EXPECT_EQ(s1_error({"vehicle[0]=1"}), "vehicle[0]: 'vehicle' is a map, not a list");
  EXPECT_EQ(s1_error({"duration_s.x=1"}),
            "duration_s.x: 'duration_s' is a single value, not a map or list");
  EXPECT_PRED2(contains, s1_error({"duration_s=[1, 2"}),
               "duration_s: override value is not valid YAML");
}

TEST(ScenarioOverrides, ErrorsInOverriddenValuesNameTheCanonicalKey) {
  EXPECT_EQ(s1_error({"obstacles.2.safety_radius_m=0"}),
            "obstacles[2].safety_radius_m: must be > 0 (got 0)");
}

// ---------------------------------------------------------------------------------------------
// position_control.safety_filter (docs/safety_filter.md)

TEST(ScenarioFiles, SafetyFilterFilesAreThePaperScenariosOnARealVehicle) {
  const std::filesystem::path dir = BLF_SCENARIO_DIR;
  for (const auto& [paper, filtered] : {std::pair{kS1, dir / "s1_safety_filter.yaml"},
                                        std::pair{kS2, dir / "s2_safety_filter.yaml"},
                                        std::pair{kS3, dir / "s3_safety_filter.yaml"}}) {
    SCOPED_TRACE(filtered.string());
    const Scenario p = load_scenario(paper);
    const Scenario f = load_scenario(filtered);
    EXPECT_FALSE(p.position_options.safety_filter.enabled);
    EXPECT_TRUE(f.position_options.safety_filter.enabled);
    EXPECT_DOUBLE_EQ(f.vehicle.rotors.max_speed_rad_s, 1213.0);  // thrust-to-weight 3
    // Everything else as the paper's file: the start, the obstacles, the gains, the fixes.
    expect_vec(f.initial_state.position_m, p.initial_state.position_m);
    expect_vec(f.initial_state.velocity_m_s, p.initial_state.velocity_m_s);
    ASSERT_EQ(f.obstacles.size(), p.obstacles.size());
    for (std::size_t i = 0; i < p.obstacles.size(); ++i) {
      expect_vec(f.obstacles[i].initial_position_m, p.obstacles[i].initial_position_m);
      EXPECT_DOUBLE_EQ(f.obstacles[i].bound.radius_m, p.obstacles[i].bound.radius_m);
      expect_vec(f.obstacles[i].velocity_m_s.value(3.0), p.obstacles[i].velocity_m_s.value(3.0));
    }
    EXPECT_DOUBLE_EQ(f.blf.k1, p.blf.k1);
    EXPECT_DOUBLE_EQ(f.blf.c2, p.blf.c2);
    EXPECT_EQ(f.fixes.thrust_floor, p.fixes.thrust_floor);
    EXPECT_DOUBLE_EQ(f.duration_s, p.duration_s);
  }
}

// auto: the observer and the thrust projection follow the filter; explicit values win.
TEST(ScenarioParse, RealVehicleCompanionsFollowTheFilter) {
  const Scenario paper = load_scenario(kS1);
  EXPECT_FALSE(paper.position_options.disturbance_observer_on());
  EXPECT_FALSE(paper.thrust_projection_on());
  const Scenario filtered = load_scenario(kS1, {"position_control.safety_filter.enabled=true"});
  EXPECT_TRUE(filtered.position_options.disturbance_observer_on());
  EXPECT_TRUE(filtered.thrust_projection_on());
  const Scenario off = load_scenario(kS1, {"position_control.safety_filter.enabled=true",
                                           "position_control.disturbance_observer.enabled=false",
                                           "attitude_control.thrust_projection=false"});
  EXPECT_FALSE(off.position_options.disturbance_observer_on());
  EXPECT_FALSE(off.thrust_projection_on());
  const Scenario on = load_scenario(kS1, {"position_control.disturbance_observer.enabled=true"});
  EXPECT_TRUE(on.position_options.disturbance_observer_on());
  EXPECT_TRUE(contains(s1_error({"attitude_control.thrust_projection=maybe"}),
                       "attitude_control.thrust_projection"));
}

TEST(ScenarioErrors, SafetyFilterKeysAreChecked) {
  EXPECT_EQ(s1_error({"position_control.safety_filter.braking_fraction=1.5"}),
            "position_control.safety_filter.braking_fraction: must be in (0, 1] (got 1.5)");
  EXPECT_EQ(s1_error({"position_control.safety_filter.barrier_rate_1_s=0"}),
            "position_control.safety_filter.barrier_rate_1_s: must be > 0 (got 0)");
  EXPECT_TRUE(contains(s1_error({"position_control.safety_filter.standof_m=0.2"}), "standof_m"));
  // Rotors that cannot lift the vehicle with the torque reserve: named, with the numbers.
  const std::string low = s1_error(
      {"position_control.safety_filter.enabled=true", "vehicle.rotors.max_speed_rad_s=700"});
  EXPECT_TRUE(contains(low, "vehicle.rotors.max_speed_rad_s: the safety filter needs")) << low;
  // The same limit is fine with the filter off (the paper mode does not check it).
  EXPECT_NO_THROW(load_scenario(kS1, {"vehicle.rotors.max_speed_rad_s=700"}));
}

}  // namespace
}  // namespace blf
