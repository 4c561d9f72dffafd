// The bridge's view of a flight (services/bridge/scene.hpp): what the page and Foxglove's 3D
// panel are shown.
#include "scene.hpp"

#include <gtest/gtest.h>

namespace blf::bridge {
namespace {

const std::string kDir = BLF_SCENARIO_DIR;

msg::VehicleState state(double t, double x, double y, double z) {
  msg::VehicleState m{};
  m.stamp.sim_time_s = t;
  m.position_m = {x, y, z};
  return m;
}

TEST(SceneModel, ClearanceIsDistanceLessTheControllersRadius) {
  const Scenario s = load_scenario(kDir + "/s1_stationary.yaml");
  SceneModel scene(s);
  const ObstacleConfig& o = s.obstacles.front();
  const Vec3 c = o.initial_position_m;
  scene.on_state(state(1.0, c.x() + 3.0, c.y(), c.z()));
  // Before any diagnostics: the scenario's nominal R_i.
  EXPECT_DOUBLE_EQ(scene.clearances_m()[0], 3.0 - o.bound.radius_m);
  msg::ControllerDiagnostics d{};
  d.obstacle_count = static_cast<std::uint32_t>(s.obstacles.size());
  for (std::size_t i = 0; i < s.obstacles.size(); ++i) d.safety_radius_m[i] = 2.5;
  scene.on_diagnostics(d);
  EXPECT_DOUBLE_EQ(scene.clearances_m()[0], 0.5);
  // The obstacle moves: its true centre counts.
  msg::ObstacleTruth t{};
  t.obstacle_id = static_cast<std::uint32_t>(o.id);
  t.position_m = {c.x() + 2.0, c.y(), c.z()};
  scene.on_truth(t);
  EXPECT_DOUBLE_EQ(scene.clearances_m()[0], -1.5);  // inside the sphere
  const nlohmann::json live = scene.live();
  EXPECT_DOUBLE_EQ(live["obstacles"][0]["clearance_m"].get<double>(), -1.5);
  EXPECT_DOUBLE_EQ(live["obstacles"][0]["radius_m"].get<double>(), 2.5);
}

TEST(SceneModel, AnOlderStateDoesNotReplaceTheNewest) {
  SceneModel scene(load_scenario(kDir + "/s1_stationary.yaml"));
  scene.on_state(state(2.0, 1.0, 0.0, 0.0));
  scene.on_state(state(1.0, 9.0, 0.0, 0.0));
  EXPECT_DOUBLE_EQ(scene.sim_time_s(), 2.0);
  EXPECT_DOUBLE_EQ(scene.live()["position_m"][0].get<double>(), 1.0);
}

TEST(SceneModel, SceneUpdateHasEveryEntityAndRedInsideASphere) {
  const Scenario s = load_scenario(kDir + "/s1_stationary.yaml");
  SceneModel scene(s);
  const Vec3 c = s.obstacles.front().initial_position_m;
  scene.on_state(state(0.5, c.x(), c.y(), c.z()));  // at the centre: deep inside
  const nlohmann::json u = scene.scene_update();
  std::vector<std::string> ids;
  for (const auto& e : u["entities"]) ids.push_back(e["id"]);
  for (const char* id : {"vehicle", "path", "goal"}) {
    EXPECT_NE(std::find(ids.begin(), ids.end(), id), ids.end()) << id;
  }
  const auto& sphere = u["entities"][0]["spheres"][0];
  EXPECT_DOUBLE_EQ(sphere["size"]["x"].get<double>(), 2.0 * s.obstacles.front().bound.radius_m);
  EXPECT_DOUBLE_EQ(sphere["color"]["r"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(sphere["color"]["g"].get<double>(), 0.0);
  EXPECT_EQ(u["entities"][0]["timestamp"]["sec"].get<int>(), 0);
  EXPECT_EQ(u["entities"][0]["timestamp"]["nsec"].get<int>(), 500000000);
}

TEST(SceneModel, ThePathStaysBoundedOverALongFlight) {
  SceneModel scene(load_scenario(kDir + "/s1_stationary.yaml"));
  for (int k = 0; k < 20000; ++k) scene.on_state(state(k * 1e-3, k * 0.1, 0.0, 0.0));
  const auto& points = scene.scene_update()["entities"];
  for (const auto& e : points) {
    if (e["id"] == "path") {
      EXPECT_LE(e["lines"][0]["points"].size(), 1000u);
      EXPECT_GT(e["lines"][0]["points"].size(), 500u);
      EXPECT_DOUBLE_EQ(e["lines"][0]["points"].back()["x"].get<double>(), 19999 * 0.1);
    }
  }
}

}  // namespace
}  // namespace blf::bridge
