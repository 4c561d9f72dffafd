#pragma once
// Rotor speeds from (f, tau): the inverse of eq. (1), with saturation when limits apply.
#include "model/quadrotor.hpp"

namespace blf {

struct MixerOutput {
  Vec4 rotor_speed_rad_s = Vec4::Zero();
  Wrench achieved;         // what the rotors produce, through (1)
  bool saturated = false;  // some demand had to be reduced
};

// Ideal actuator: signed speeds, exact inverse. Rotor actuator: a demand the rotors can produce
// (omega_k^2 in [0, omega_max^2]) is met exactly; otherwise the priority is thrust first, then
// roll/pitch torque, then yaw torque, each reduced by the largest common factor in [0, 1] that
// keeps every rotor feasible.
MixerOutput mix(const RotorGeometry& g, const Wrench& desired);

}  // namespace blf
