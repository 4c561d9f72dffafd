#pragma once
// Forward prediction of the translational state (2a)-(2b) over the age of the VehicleState a
// controller acts on, with the commands it actually sent (docs/safety_filter.md). The thrust
// magnitude follows the command at once; its direction turns towards the commanded one with the
// attitude loop's first-order lag. f_d is unknown and left out.
#include <span>

#include "model/types.hpp"

namespace blf {

struct PredictorParams {
  double mass_kg = 2.0;
  double gravity_m_s2 = 9.81;
  double linear_drag_kg_s = 0.01;
  double attitude_lag_s = 0.05;  // time constant of the thrust direction's response
  double step_s = 1e-3;          // integration step
};

struct CommandSample {
  double t_s = 0.0;         // time it was sent
  Vec3 u_N = Vec3::Zero();  // thrust vector commanded, world frame
};

struct TranslationalState {
  Vec3 position_m = Vec3::Zero();
  Vec3 velocity_m_s = Vec3::Zero();
  Vec3 body_z = Vec3::UnitZ();  // the thrust direction, world (predicted with the lag)
};

// The command in force at time t: the last one of `sent` (ascending) sent at or before t.
const CommandSample* command_in_force(std::span<const CommandSample> sent, double t_s);

// From (p, v) and the body z axis in world at t_from, to t_to >= t_from. `sent` is ascending in
// time; each command holds until the next. With no command sent before t_to the acceleration
// is taken as zero (p + v dt). `disturbance_N`: a known estimate of f_d, world.
TranslationalState predict_translation(const PredictorParams& prm, const TranslationalState& x,
                                       const Vec3& body_z_world, double t_from, double t_to,
                                       std::span<const CommandSample> sent,
                                       const Vec3& disturbance_N = Vec3::Zero());

}  // namespace blf
