#pragma once
// A multi-vehicle flight (vehicles:, docs/multi_vehicle.md) as one scenario per vehicle: its own
// start, goal and seed, and every other vehicle appended to its obstacles, to be tracked from
// that vehicle's VehicleState and kept at r_i + r_j (inflated by Prop. 1 when chance_constraint
// is on: a = r_j, R_r = r_i).
#include <cstddef>
#include <optional>

#include "scenario/scenario.hpp"

namespace blf {

// The scenario vehicle `index` (order of vehicles:) flies. Its seed and faults.seed are the
// file's plus `index`, so that each vehicle's noise is its own and the flight still repeats.
// Without vehicles: a copy of `s`. Throws std::out_of_range for a bad index.
Scenario vehicle_scenario(const Scenario& s, std::size_t index);

// How many of `s`'s obstacles are other vehicles.
std::size_t other_vehicle_count(const Scenario& s);

// The scenario index of the obstacle that is vehicle `vehicle_id`, if `s` has it.
std::optional<std::size_t> vehicle_obstacle_index(const Scenario& s, std::uint32_t vehicle_id);

}  // namespace blf
