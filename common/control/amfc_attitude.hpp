#pragma once
// Adaptive model-free attitude control, eq. (33), fed by a proportional Euler-angle loop that
// gives the desired Euler rates (Section 3, before (31)). It never uses the inertia J.
#include "model/types.hpp"

namespace blf {

struct AmfcParams {
  Vec3 q_diag = Vec3::Constant(0.01);      // Q
  Vec3 gamma1_diag = Vec3::Constant(1e3);  // gamma_bar_1 (learning rate of G_hat)
  Vec3 gamma2_diag = Vec3::Constant(1.0);  // gamma_bar_2 (learning rate of v_hat)
  double beta1 = 1.0;                      // leakage of G_hat
  double beta2 = 1.0;                      // leakage of v_hat
  double euler_p_gain = 20.0;              // Phi_dot_d = K_p (Phi_d - Phi) [1/s]
  // docs/fixes.md, fix 3: false uses Phi_ddot_d = 0. True differentiates Phi_dot_d numerically
  // (paper as printed); with the true input gain J^-1 ~ 800 this diverges in ~0.2 s.
  bool euler_accel_feedforward = false;
  Vec3 p0_diag = Vec3::Zero();  // P(0); zero entries start at the Riccati equilibrium
  // docs/fixes.md, fix 5: projection of v_hat onto [-limit, limit]; 0 disables.
  // When the mixer saturates (yaw first), sigma grows and the v_hat law, quadratic in sigma,
  // raises the loop gain until the 1 kHz loop with input gain J^-1 ~ 800 goes unstable.
  double v_hat_limit = 0.0;
};

struct AmfcDiagnostics {
  Vec3 rate_error;  // e = Phi_dot_d - Phi_dot
  Vec3 sigma;       // sigma = e + zeta
  Vec3 p_diag;      // P
  Vec3 g_hat;       // G_hat
  Vec3 v_hat;       // diag of A_hat
};

class AmfcAttitudeController {
 public:
  explicit AmfcAttitudeController(AmfcParams params);

  // One step of period dt [s]. Returns the torque tau [N m], body frame.
  Vec3 update(double dt, const Vec3& euler_setpoint_rad, const Vec3& euler_rad,
              const Vec3& body_rate_rad_s);

  const AmfcDiagnostics& diagnostics() const { return diag_; }
  void reset();

 private:
  AmfcParams params_;
  Vec3 zeta_, p_, g_hat_, v_hat_, prev_rate_setpoint_;
  bool has_prev_ = false;
  AmfcDiagnostics diag_;
};

}  // namespace blf
