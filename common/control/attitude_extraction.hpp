#pragma once
// Thrust and attitude setpoint from the control force u = R F, eqs. (29)-(30).
#include "model/types.hpp"

namespace blf {

struct ExtractionParams {
  // docs/fixes.md, fix 1: floor on u_3 [N] and tilt limit [rad] applied before (29)-(30).
  // 0 disables each (paper as printed: tan^-1 in (30b) then flips theta_d when u_3 < 0).
  double u3_min_N = 0.0;
  double tilt_limit_rad = 0.0;
};

struct AttitudeSetpoint {
  double thrust_N = 0.0;          // f (29)
  Vec3 euler_rad = Vec3::Zero();  // Phi_d = [phi_d, theta_d, psi_d] (30)
  bool u3_floor_active = false;
  bool tilt_limit_active = false;
};

AttitudeSetpoint extract_attitude(const ExtractionParams& p, const Vec3& u_N, double yaw_rad);

}  // namespace blf
