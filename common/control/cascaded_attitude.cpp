#include "control/cascaded_attitude.hpp"

#include "model/rotation.hpp"

namespace blf {

Vec3 so3_attitude_error(const Mat3& rd, const Mat3& r) {
  return skew_vee(rd.transpose() * r);  // vee(Rd^T R - R^T Rd) / 2
}

Vec3 CascadedAttitudeController::update(double dt, const Vec3& euler_sp, const Vec3& euler,
                                        const Vec3& rate) {
  const Mat3 rd = rotation_from_euler(euler_sp);
  const Mat3 r = rotation_from_euler(euler);
  const Vec3 e_r = so3_attitude_error(rd, r);
  const Vec3 rate_sp = (-p_.attitude_gain_1_s.cwiseProduct(e_r))
                           .cwiseMax(-p_.max_rate_rad_s)
                           .cwiseMin(p_.max_rate_rad_s);
  const Vec3 e_w = rate_sp - rate;
  const Vec3 lim = Vec3::Constant(p_.rate_integral_limit_rad);
  integral_ = (integral_ + e_w * dt).cwiseMax(-lim).cwiseMin(lim);
  const Vec3 rate_dot = has_prev_ ? Vec3((rate - prev_rate_) / dt) : Vec3::Zero();
  prev_rate_ = rate;
  has_prev_ = true;
  const Vec3 accel = p_.rate_p_gain_1_s.cwiseProduct(e_w) +
                     p_.rate_i_gain_1_s2.cwiseProduct(integral_) -
                     p_.rate_d_gain.cwiseProduct(rate_dot);
  const Mat3& j = p_.inertia_kg_m2;
  diag_ = {e_r, rate_sp, e_w, integral_};
  return j * accel + rate.cross(j * rate);
}

}  // namespace blf
