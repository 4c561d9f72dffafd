#include "control/mixer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace blf {
namespace {

// omega^2 = B^-1 [f, tau]: closed-form inverse of the matrix of (1).
Vec4 inverse_allocation(const RotorGeometry& g, double f, const Vec3& tau) {
  const double kl = g.lift_coeff, kd = g.drag_torque_coeff, l = g.arm_length_m;
  const double a = f / (4.0 * kl), b = tau[0] / (2.0 * kl * l), c = tau[1] / (2.0 * kl * l);
  const double y = tau[2] / (4.0 * kd);
  return {a - b + y, a - c - y, a + b + y, a + c - y};
}

// Largest s in [0, 1] with lo <= base + s * dir <= hi for every rotor.
double feasible_scale(const Vec4& base, const Vec4& dir, double hi) {
  double s = 1.0;
  for (int k = 0; k < 4; ++k) {
    if (dir[k] > 0.0) s = std::min(s, (hi - base[k]) / dir[k]);
    if (dir[k] < 0.0) s = std::min(s, -base[k] / dir[k]);
  }
  return std::clamp(s, 0.0, 1.0);
}

}  // namespace

MixerOutput mix(const RotorGeometry& g, const Wrench& desired) {
  MixerOutput out;
  if (g.actuator == ActuatorModel::kIdeal) {
    const Vec4 sq = inverse_allocation(g, desired.thrust_N, desired.torque_N_m);
    for (int k = 0; k < 4; ++k)
      out.rotor_speed_rad_s[k] = std::copysign(std::sqrt(std::abs(sq[k])), sq[k]);
    out.achieved = desired;
    return out;
  }
  const double sq_max = g.max_speed_rad_s > 0.0 ? g.max_speed_rad_s * g.max_speed_rad_s
                                                : std::numeric_limits<double>::infinity();
  const double f_max = 4.0 * g.lift_coeff * sq_max;
  const Vec4 exact = inverse_allocation(g, desired.thrust_N, desired.torque_N_m);
  if (exact.minCoeff() >= 0.0 && exact.maxCoeff() <= sq_max) {  // feasible: the exact inverse
    out.rotor_speed_rad_s = exact.cwiseSqrt();
    out.achieved = desired;
    return out;
  }
  const double f = std::clamp(desired.thrust_N, 0.0, f_max);  // 1. thrust first
  const Vec3& tau = desired.torque_N_m;
  const Vec4 base = inverse_allocation(g, f, Vec3::Zero());
  const Vec4 roll_pitch = inverse_allocation(g, 0.0, {tau[0], tau[1], 0.0});
  const double s_rp = feasible_scale(base, roll_pitch, sq_max);  // 2. roll and pitch
  const Vec4 with_rp = base + s_rp * roll_pitch;
  const Vec4 yaw = inverse_allocation(g, 0.0, {0.0, 0.0, tau[2]});
  const double s_yaw = feasible_scale(with_rp, yaw, sq_max);  // 3. yaw last
  const Vec4 sq = (with_rp + s_yaw * yaw).cwiseMax(0.0).cwiseMin(sq_max);
  out.rotor_speed_rad_s = sq.cwiseSqrt();
  out.saturated = f != desired.thrust_N || s_rp < 1.0 || s_yaw < 1.0;
  const Vec4 ft = allocation_matrix(g) * sq;
  out.achieved = {ft[0], ft.tail<3>()};
  return out;
}

}  // namespace blf
