#include "scenario/vehicles.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace blf {

Scenario vehicle_scenario(const Scenario& s, std::size_t index) {
  if (s.vehicles.empty()) {
    if (index != 0)
      throw std::out_of_range("vehicle_scenario: one vehicle, index " + std::to_string(index));
    return s;
  }
  const VehicleEntry& me = s.vehicles.at(index);
  Scenario v = s;
  v.vehicle_id = static_cast<std::uint32_t>(me.id);
  v.initial_state = me.initial_state;
  v.goal = me.goal;
  v.seed = s.seed + index;
  v.faults.seed = s.faults.seed + index;
  v.chance.vehicle_radius_m = me.radius_m;  // R_r of Prop. 1, against every obstacle
  for (const VehicleEntry& other : s.vehicles) {
    if (other.id == me.id) continue;
    ObstacleConfig o = s.obstacle_defaults;
    o.id = kVehicleObstacleIdBase + other.id;
    o.vehicle_id = static_cast<std::uint32_t>(other.id);
    o.initial_position_m = other.initial_state.position_m;
    o.velocity_m_s = {};  // unused: the truth is the other's VehicleState
    o.bound = {me.radius_m + other.radius_m, 0.0, 0.0};
    o.semi_axes_m = Vec3::Constant(other.radius_m);
    o.position_cov_m2 = s.perception.measurement_cov_m2;  // the prior: one measurement's
    v.obstacles.push_back(o);
  }
  return v;
}

std::size_t other_vehicle_count(const Scenario& s) {
  return static_cast<std::size_t>(
      std::count_if(s.obstacles.begin(), s.obstacles.end(),
                    [](const ObstacleConfig& o) { return o.vehicle_id.has_value(); }));
}

std::optional<std::size_t> vehicle_obstacle_index(const Scenario& s, std::uint32_t vehicle_id) {
  for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
    if (s.obstacles[i].vehicle_id == vehicle_id) return i;
  }
  return std::nullopt;
}

}  // namespace blf
