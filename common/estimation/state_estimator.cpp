#include "estimation/state_estimator.hpp"

#include <algorithm>
#include <cmath>

#include "model/rotation.hpp"

namespace blf {

StateEstimator::StateEstimator(const EstimatorConfig& c, double g) : c_(c), g_(g) {}

double StateEstimator::position_stddev_m() const {
  return std::sqrt(p_cov_(0, 0));
}

void StateEstimator::predict(const Vec3& gyro, const Vec3& accel, double dt) {
  const Vec3 rate = gyro - bias_;
  // Velocity and position with the world acceleration of the sample's start attitude.
  const Vec3 a_world = r_ * accel - Vec3(0.0, 0.0, g_);
  x_.position_m += dt * x_.velocity_m_s + 0.5 * dt * dt * a_world;
  x_.velocity_m_s += dt * a_world;
  r_ = r_ * rotation_exp(rate * dt);
  x_.body_rate_rad_s = rate;
  Eigen::Matrix2d f;
  f << 1.0, dt, 0.0, 1.0;
  const Eigen::Vector2d gq(0.5 * dt * dt, dt);
  const double qa = c_.accel_noise_m_s2 * c_.accel_noise_m_s2;
  p_cov_ = f * p_cov_ * f.transpose() + qa * gq * gq.transpose();
  since_fix_s_ += dt;
}

void StateEstimator::correct(const SensorSample& s, double) {
  // Attitude (Mahony et al. 2008, (32)): omega_mes = vex(P_a(R_hat^T R_y)), applied over the
  // time since the last fix, as the continuous filter would between fixes.
  const Mat3 r_fix = rotation_from_euler(s.euler_rad);
  const Vec3 e = skew_vee(r_.transpose() * r_fix);
  const double h = since_fix_s_;
  r_ = r_ * rotation_exp(std::min(1.0, c_.attitude_gain_1_s * h) * e);
  bias_ -= c_.gyro_bias_gain_1_s2 * h * e;
  bias_ = bias_.cwiseMax(-c_.max_gyro_bias_rad_s).cwiseMin(c_.max_gyro_bias_rad_s);
  since_fix_s_ = 0.0;
  // Position then velocity, one scalar update each (the same gain on every axis).
  const auto update = [&](int row, double var, const Vec3& z) {
    const Eigen::Vector2d hrow = row == 0 ? Eigen::Vector2d(1, 0) : Eigen::Vector2d(0, 1);
    const double innovation_var = hrow.dot(p_cov_ * hrow) + var;
    const Eigen::Vector2d k = p_cov_ * hrow / innovation_var;
    const Vec3 residual = z - (row == 0 ? x_.position_m : x_.velocity_m_s);
    x_.position_m += k[0] * residual;
    x_.velocity_m_s += k[1] * residual;
    p_cov_ = (Eigen::Matrix2d::Identity() - k * hrow.transpose()) * p_cov_;
  };
  update(0, c_.position_noise_m * c_.position_noise_m, s.position_m);
  update(1, c_.velocity_noise_m_s * c_.velocity_noise_m_s, s.velocity_m_s);
}

void StateEstimator::update(const SensorSample& s, double dt) {
  if (!initialized_) {
    if (!s.has_fix) return;
    r_ = rotation_from_euler(s.euler_rad);
    x_.position_m = s.position_m;
    x_.velocity_m_s = s.velocity_m_s;
    x_.euler_rad = s.euler_rad;
    x_.body_rate_rad_s = s.gyro_rad_s;
    const double sp = c_.position_noise_m, sv = c_.velocity_noise_m_s;
    p_cov_ << sp * sp, 0.0, 0.0, sv * sv;
    initialized_ = true;
    return;
  }
  predict(s.gyro_rad_s, s.accel_m_s2, dt);
  if (s.has_fix) correct(s, dt);
  x_.euler_rad = euler_from_rotation(r_, x_.euler_rad.z());
}

}  // namespace blf
