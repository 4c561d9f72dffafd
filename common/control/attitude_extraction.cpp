#include "control/attitude_extraction.hpp"

#include <algorithm>
#include <cmath>

namespace blf {

AttitudeSetpoint extract_attitude(const ExtractionParams& p, const Vec3& u_in, double yaw) {
  Vec3 u = u_in;
  AttitudeSetpoint sp;
  if (p.u3_min_N > 0.0 && u[2] < p.u3_min_N) {  // fix 1: keep the thrust pointing up
    u[2] = p.u3_min_N;
    sp.u3_floor_active = true;
  }
  if (p.tilt_limit_rad > 0.0 && u[2] > 0.0) {  // fix 1: |(u1,u2)| <= u3 tan(tilt_max)
    const double horizontal = std::hypot(u[0], u[1]);
    const double max_horizontal = u[2] * std::tan(p.tilt_limit_rad);
    if (horizontal > max_horizontal) {
      u.head<2>() *= max_horizontal / horizontal;
      sp.tilt_limit_active = true;
    }
  }
  sp.thrust_N = u.norm();  // (29)
  const double cy = std::cos(yaw), sy = std::sin(yaw);
  const double roll_sin = sp.thrust_N > 0.0 ? (sy * u[0] - cy * u[1]) / sp.thrust_N : 0.0;
  const double pitch_num = cy * u[0] + sy * u[1];
  sp.euler_rad[0] = std::asin(std::clamp(roll_sin, -1.0, 1.0));  // (30a)
  // (30b) as printed: tan^-1, not atan2, so u_3 < 0 flips theta_d (docs/fixes.md, fix 1).
  sp.euler_rad[1] = (pitch_num == 0.0) ? 0.0 : std::atan(pitch_num / u[2]);
  sp.euler_rad[2] = yaw;
  return sp;
}

}  // namespace blf
