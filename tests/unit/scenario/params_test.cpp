// Declared parameters (scenario/params.hpp): the loader enforces every declared range, naming
// the key, and the docs' table of each section lists every declared key.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "scenario/params.hpp"
#include "scenario/scenario.hpp"

namespace blf {
namespace {

const std::filesystem::path kS1 = std::filesystem::path(BLF_SCENARIO_DIR) / "s1_stationary.yaml";

// The dotted path of a key of `section` in S1 ("obstacles[]" is the first obstacle).
std::string path_of(std::string_view section, std::string_view key) {
  std::string s(section);
  if (s == "(top level)") return std::string(key);
  for (std::size_t at; (at = s.find("[]")) != std::string::npos;) s.replace(at, 2, "[0]");
  return s + "." + std::string(key);
}

struct OutOfRange {
  std::string key;    // dotted, as an override
  std::string value;  // YAML
};

// For each number, integer and vec3 of a set: values just outside each finite bound.
template <class T>
void collect(const ParamSet<T>& set, std::vector<OutOfRange>& out) {
  for (const Param<T>& p : set.params) {
    const bool is_number =
        std::holds_alternative<double T::*>(p.field) || std::holds_alternative<int T::*>(p.field);
    const bool is_vec3 = std::holds_alternative<Vec3 T::*>(p.field);
    if (!is_number && !is_vec3) continue;
    const auto value = [&](double x) {
      const std::string n = scenario_detail::format_number(x);
      return is_vec3 ? "[" + n + ", " + n + ", " + n + "]" : n;
    };
    const std::string key = path_of(set.section, p.key);
    if (std::isfinite(p.range.lo)) {
      out.push_back({key, value(p.range.lo_open ? p.range.lo : p.range.lo - 1)});
    }
    if (std::isfinite(p.range.hi)) {
      out.push_back({key, value(p.range.hi_open ? p.range.hi : p.range.hi + 1)});
    }
  }
}

std::vector<OutOfRange> every_bound() {
  std::vector<OutOfRange> out;
  collect(top_level_params(), out);
  collect(rate_params(), out);
  collect(vehicle_params(), out);
  collect(rotor_params(), out);
  collect(initial_state_params(), out);
  collect(goal_params(), out);
  collect(obstacle_params(), out);
  collect(radius_variation_params(), out);
  collect(blf_gain_params(), out);
  collect(obstacle_default_params(), out);
  collect(safety_filter_params(), out);
  collect(disturbance_observer_params(), out);
  collect(amfc_params(), out);
  for (const ParamSet<FixesConfig>* f : fix_params()) collect(*f, out);
  collect(chance_params(), out);
  collect(perception_params(), out);
  collect(link_fault_params(), out);
  collect(burst_loss_params(), out);
  collect(failsafe_attitude_params(), out);
  collect(failsafe_mixer_params(), out);
  collect(failsafe_position_params(), out);
  collect(output_params(), out);
  return out;
}

TEST(DeclaredParams, EveryDeclaredBoundIsEnforcedAndNamesTheKey) {
  const std::vector<OutOfRange> cases = every_bound();
  ASSERT_GT(cases.size(), 50u);  // the sets above declare about 60 bounded keys
  for (const OutOfRange& c : cases) {
    std::vector<std::string> overrides;
    if (c.key.rfind("faults.links", 0) == 0) {  // S1 has no fault links: give it one
      overrides.push_back(
          "faults.links=[{topic: VehicleState, burst: {p_good_to_bad: 0, p_bad_to_good: 1}}]");
    }
    overrides.push_back(c.key + "=" + c.value);
    try {
      load_scenario(kS1, overrides);
      ADD_FAILURE() << c.key << "=" << c.value << " was accepted";
    } catch (const ScenarioError& e) {
      // A vec3's error names its entry ("key[0]").
      EXPECT_EQ(e.key().rfind(c.key, 0), 0u) << c.key << "=" << c.value << ": " << e.what();
      EXPECT_NE(std::string(e.what()).find(": must be "), std::string::npos) << e.what();
    }
  }
}

TEST(DeclaredParams, InRangeValuesOfEveryBoundAreAccepted) {
  // The bound itself, where closed, is allowed: S1 with tilt_limit_deg at 90 is refused (open),
  // at 89.9 accepted; decimation 1 (closed) accepted.
  EXPECT_NO_THROW(load_scenario(kS1, {"fixes.thrust_floor.tilt_limit_deg=89.9"}));
  EXPECT_NO_THROW(load_scenario(kS1, {"output.trajectory_decimation=1"}));
  EXPECT_NO_THROW(
      load_scenario(kS1, {"position_control.safety_filter.thrust_reserve_fraction=0.9"}));
  EXPECT_THROW(load_scenario(kS1, {"fixes.thrust_floor.tilt_limit_deg=90"}), ScenarioError);
}

TEST(DeclaredParams, TheEstimatorChecksItsFixRateAndRefusesFaultsOnTheStateItReplaces) {
  const std::string key = [] {
    try {
      load_scenario(kS1, {"estimator.enabled=true", "rates.plant_hz=250", "rates.attitude_hz=250",
                          "rates.position_hz=50", "rates.perception_hz=50"});
    } catch (const ScenarioError& e) {
      return e.key();
    }
    return std::string("(accepted)");
  }();
  EXPECT_EQ(key, "sensors.fix_hz");  // the default 100 Hz does not divide 250 Hz
  try {
    load_scenario(kS1, {"estimator.enabled=true",
                        "faults.links=[{topic: VehicleState, reader: position_control}]"});
    ADD_FAILURE() << "a fault on VehicleState was accepted with the estimator";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.key(), "faults.links[0].topic");
  }
  EXPECT_NO_THROW(load_scenario(
      kS1, {"estimator.enabled=true", "faults.links=[{topic: StateEstimate, latency_ms: 5}]"}));
}

TEST(DeclaredParams, DegreesAreStoredInRadians) {
  const Scenario s =
      load_scenario(kS1, {"fixes.thrust_floor.tilt_limit_deg=45", "goal.yaw_deg=30"});
  EXPECT_DOUBLE_EQ(s.fixes.tilt_limit_rad, 45 * kDegrees);
  EXPECT_DOUBLE_EQ(s.goal.yaw_rad, 30 * kDegrees);
}

TEST(DeclaredParams, KeysStoredOutsideTheirSectionsStructReachTheirFields) {
  const Scenario s = load_scenario(
      kS1, {"position_control.latency_compensation=true", "position_control.velocity_mode=unknown",
            "attitude_control.thrust_projection=false", "position_control.z2_0_m_s=[1, 2, 3]",
            "obstacles[1].safety_radius_m=1.25", "vehicle.rotors.actuator=ideal"});
  EXPECT_TRUE(s.position_options.latency_compensation);
  EXPECT_EQ(s.velocity_mode, ObstacleVelocityMode::kUnknown);
  ASSERT_TRUE(s.thrust_projection.has_value());
  EXPECT_FALSE(*s.thrust_projection);
  EXPECT_EQ(s.blf.z2_0, Vec3(1, 2, 3));
  EXPECT_EQ(s.obstacles[1].bound.radius_m, 1.25);
  EXPECT_EQ(s.vehicle.rotors.actuator, ActuatorModel::kIdeal);
}

TEST(DeclaredParams, EverySectionsTableListsEveryKeyAndRequiredOnesSaySo) {
  const auto check = [](const auto& set) {
    const std::string table = params_markdown(set.section);
    for (const auto& p : set.params) {
      const std::string row = "| `" + std::string(p.key) + "` |";
      const std::size_t at = table.find(row);
      ASSERT_NE(at, std::string::npos) << set.section << "." << p.key;
      const std::string line = table.substr(at, table.find('\n', at) - at);
      EXPECT_EQ(line.find("**required**") != std::string::npos, p.required) << line;
    }
  };
  check(top_level_params());
  check(vehicle_params());
  check(obstacle_params());
  check(goal_params());
  check(position_option_params());  // shares position_control's table with the gains
  check(blf_gain_params());
  check(attitude_option_params());
  EXPECT_THROW(params_markdown("no_such_section"), std::invalid_argument);
}

}  // namespace
}  // namespace blf
