// vehicles: (docs/multi_vehicle.md): the file's errors name the key, and vehicle_scenario() gives
// each vehicle its start, goal, seed and the others as obstacles of radius r_i + r_j.
#include "scenario/vehicles.hpp"

#include <gtest/gtest.h>

#include <string>

namespace blf {
namespace {

const std::string kThree = R"(
name: three
duration_s: 10
seed: 7
vehicle: {mass_kg: 2, inertia_kg_m2: [1.24e-3, 1.24e-3, 2.48e-3]}
vehicles:
  - {id: 4, radius_m: 0.3, initial_state: {position_m: [5, 0, 5]}, goal: {waypoints_m: [[-5, 0, 5]]}}
  - {id: 9, radius_m: 0.5, initial_state: {position_m: [-5, 0, 5], velocity_m_s: [1, 0, 0]},
     goal: {waypoints_m: [[5, 0, 5]]}}
  - {id: 2, initial_state: {position_m: [0, 5, 5]}, goal: {waypoints_m: [[0, -5, 5]]}}
obstacles:
  - {id: 1, initial_position_m: [0, 0, 5], safety_radius_m: 1, semi_axes_m: [0.4, 0.4, 0.4]}
position_control: {obstacle_defaults: {k2: 0.002, c: 4, exit_time_s: 0.5}}
perception: {measurement_cov_m2: [0.01, 0.01, 0.04]}
)";

std::string error_of(const std::string& text, const std::vector<std::string>& overrides = {}) {
  try {
    parse_scenario(text, "v.yaml", overrides);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

TEST(Vehicles, ParsedInOrderWithTheirOwnStartAndGoal) {
  const Scenario s = parse_scenario(kThree, "v.yaml");
  ASSERT_EQ(s.vehicles.size(), 3u);
  EXPECT_EQ(s.vehicles[1].id, 9);
  EXPECT_DOUBLE_EQ(s.vehicles[1].radius_m, 0.5);
  EXPECT_DOUBLE_EQ(s.vehicles[2].radius_m, 0.3);  // the default
  EXPECT_EQ(s.vehicles[1].initial_state.velocity_m_s, Vec3(1, 0, 0));
  EXPECT_EQ(s.vehicles[2].goal.waypoints_m.back(), Vec3(0, -5, 5));
  EXPECT_EQ(s.initial_state.position_m, Vec3(5, 0, 5));  // unused: the first vehicle's
}

TEST(Vehicles, EachSeesTheOthersAsObstaclesOfTheSumOfRadii) {
  const Scenario s = parse_scenario(kThree, "v.yaml");
  const Scenario v = vehicle_scenario(s, 1);
  EXPECT_EQ(v.vehicle_id, 9u);
  EXPECT_EQ(v.initial_state.position_m, Vec3(-5, 0, 5));
  EXPECT_EQ(v.goal.waypoints_m.back(), Vec3(5, 0, 5));
  EXPECT_EQ(v.seed, 8u);  // the file's + its index: its own noise, the same each run
  EXPECT_EQ(v.faults.seed, s.faults.seed + 1);
  EXPECT_DOUBLE_EQ(v.chance.vehicle_radius_m, 0.5);  // R_r of Prop. 1
  ASSERT_EQ(v.obstacles.size(), 3u);                 // the shared one, then vehicles 4 and 2
  EXPECT_EQ(v.obstacles[0].id, 1);
  EXPECT_FALSE(v.obstacles[0].vehicle_id.has_value());
  const ObstacleConfig& o4 = v.obstacles[1];
  EXPECT_EQ(o4.id, kVehicleObstacleIdBase + 4);
  EXPECT_EQ(o4.vehicle_id, 4u);
  EXPECT_DOUBLE_EQ(o4.bound.radius_m, 0.8);  // 0.5 + 0.3
  EXPECT_EQ(*o4.semi_axes_m, Vec3::Constant(0.3));
  EXPECT_EQ(o4.initial_position_m, Vec3(5, 0, 5));
  EXPECT_DOUBLE_EQ(o4.k2, 0.002);  // obstacle_defaults
  EXPECT_DOUBLE_EQ(o4.c, 4.0);
  EXPECT_DOUBLE_EQ(o4.position_cov_m2(2, 2), 0.04);  // one measurement's, for the prior
  EXPECT_DOUBLE_EQ(v.obstacles[2].bound.radius_m, 0.8);
  EXPECT_EQ(vehicle_obstacle_index(v, 2), 2u);
  EXPECT_FALSE(vehicle_obstacle_index(v, 9).has_value());  // not itself
  EXPECT_THROW(vehicle_scenario(s, 3), std::out_of_range);
}

TEST(Vehicles, OneVehicleFlightIsUnchanged) {
  Scenario s = parse_scenario(kThree, "v.yaml");
  s.vehicles.clear();
  const Scenario v = vehicle_scenario(s, 0);
  EXPECT_EQ(v.obstacles.size(), 1u);
  EXPECT_EQ(v.vehicle_id, 0u);
  EXPECT_EQ(v.seed, 7u);
}

TEST(Vehicles, ErrorsNameTheKey) {
  {
    const std::string one =
        "name: one\nduration_s: 1\nvehicle: {mass_kg: 2, inertia_kg_m2: [1, 1, 1]}\n"
        "obstacles: []\nvehicles:\n  - {id: 1, initial_state: {position_m: [0, 0, 0]}, goal: "
        "{waypoints_m: [[1, 1, 1]]}}\n";
    EXPECT_NE(error_of(one).find("vehicles: 1 vehicles; a multi-vehicle flight has 2 to 16"),
              std::string::npos)
        << error_of(one);
  }
  EXPECT_NE(error_of(kThree, {"vehicles[2].id=4"}).find("vehicles[2].id: duplicate id 4"),
            std::string::npos);
  EXPECT_NE(error_of(kThree, {"vehicles[1].radius_m=0"}).find("vehicles[1].radius_m"),
            std::string::npos);
  EXPECT_NE(error_of(kThree, {"obstacles[0].id=1000"})
                .find("obstacles[0].id: must be < 1000 with vehicles:"),
            std::string::npos);
  std::string no_goal = kThree;
  no_goal.replace(no_goal.find(", goal: {waypoints_m: [[0, -5, 5]]}"),
                  std::string(", goal: {waypoints_m: [[0, -5, 5]]}").size(), "");
  EXPECT_NE(error_of(no_goal).find("vehicles[2].goal: required key missing"), std::string::npos)
      << error_of(no_goal);
  // 31 shared obstacles and 2 others seen by each vehicle: 33 > 32.
  std::string many = kThree;
  std::string list;
  for (int i = 1; i <= 31; ++i)
    list += "  - {id: " + std::to_string(i) + ", initial_position_m: [" + std::to_string(10 * i) +
            ", 0, 0], safety_radius_m: 1}\n";
  const auto a = many.find("obstacles:\n") + std::string("obstacles:\n").size();
  const auto b = many.find("position_control:");
  many.replace(a, b - a, list);
  EXPECT_NE(error_of(many).find("31 obstacles and 2 other vehicles; at most 32"), std::string::npos)
      << error_of(many);
}

TEST(Vehicles, TopLevelStartAndGoalAreUnusedWithAWarning) {
  const Scenario s = parse_scenario(
      kThree + "initial_state: {position_m: [1, 2, 3]}\ngoal: {waypoints_m: [[0, 0, 0]]}\n",
      "v.yaml");
  ASSERT_FALSE(s.warnings.empty());
  EXPECT_NE(s.warnings.back().find("unused with vehicles:"), std::string::npos);
}

}  // namespace
}  // namespace blf
