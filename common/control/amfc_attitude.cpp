#include "control/amfc_attitude.hpp"

#include <algorithm>
#include <cmath>

#include "model/rotation.hpp"

namespace blf {
namespace {
constexpr double kMinP = 1e-9;  // P must stay positive definite (Remark 7)
}

AmfcAttitudeController::AmfcAttitudeController(AmfcParams params) : params_(std::move(params)) {
  reset();
}

void AmfcAttitudeController::reset() {
  zeta_.setZero();
  g_hat_.setZero();
  v_hat_.setZero();
  prev_rate_setpoint_.setZero();
  has_prev_ = false;
  for (int k = 0; k < 3; ++k) {
    // Equilibrium of P_dot = 2 A_hat P - P^2 + 2Q at A_hat = 0 is sqrt(2Q).
    const double p0 = params_.p0_diag[k];
    p_[k] = p0 > 0.0 ? p0 : std::sqrt(2.0 * params_.q_diag[k]);
  }
}

Vec3 AmfcAttitudeController::update(double dt, const Vec3& euler_sp, const Vec3& euler,
                                    const Vec3& body_rate) {
  const AmfcParams& a = params_;
  const Vec3 euler_rate = euler_rates_from_body_rates(euler, body_rate);  // R_q^-1 omega
  Vec3 angle_error = euler_sp - euler;
  for (int k = 0; k < 3; ++k) angle_error[k] = wrap_pi(angle_error[k]);
  const Vec3 rate_sp = a.euler_p_gain * angle_error;  // proportional Euler loop
  Vec3 accel_ff = Vec3::Zero();                       // fix 3: Phi_ddot_d = 0
  if (a.euler_accel_feedforward && has_prev_) accel_ff = (rate_sp - prev_rate_setpoint_) / dt;
  prev_rate_setpoint_ = rate_sp;
  has_prev_ = true;

  const Vec3 e = rate_sp - euler_rate;
  const Vec3 sigma = e + zeta_;
  // (33): tau = Phi_ddot_d - A_hat Phi_dot - G_hat - zeta + (I + 2 P^-1 Q + A_hat) sigma - P
  // sigma/4
  const Vec3 gain = Vec3::Ones() + 2.0 * a.q_diag.cwiseQuotient(p_) + v_hat_;
  const Vec3 tau = accel_ff - v_hat_.cwiseProduct(euler_rate) - g_hat_ - zeta_ +
                   gain.cwiseProduct(sigma) - 0.25 * p_.cwiseProduct(sigma);

  diag_ = {e, sigma, p_, g_hat_, v_hat_};

  // State updates over dt. The leaky laws for G_hat and v_hat are linear in the state and are
  // integrated exactly with their drive held; gamma_1 beta_1 = 1e3/s is as fast as the loop.
  zeta_ += e * dt;  // zeta = int e dt
  const Vec3 p_dot = 2.0 * v_hat_.cwiseProduct(p_) - p_.cwiseProduct(p_) + 2.0 * a.q_diag;
  p_ = (p_ + p_dot * dt).cwiseMax(kMinP);  // Riccati equation of (33)
  for (int k = 0; k < 3; ++k) {
    const double g_decay = std::exp(-a.beta1 * a.gamma1_diag[k] * dt);
    g_hat_[k] = g_hat_[k] * g_decay - diag_.p_diag[k] * sigma[k] / a.beta1 * (1.0 - g_decay);
    const double v_decay = std::exp(-a.beta2 * a.gamma2_diag[k] * dt);
    const double v_drive = -diag_.p_diag[k] * sigma[k] * (euler_rate[k] - sigma[k]) / a.beta2;
    v_hat_[k] = v_hat_[k] * v_decay + v_drive * (1.0 - v_decay);
    if (a.v_hat_limit > 0.0) v_hat_[k] = std::clamp(v_hat_[k], -a.v_hat_limit, a.v_hat_limit);
  }
  return tau;
}

}  // namespace blf
