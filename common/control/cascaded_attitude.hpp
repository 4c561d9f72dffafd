#pragma once
// A cascaded attitude law in the style of widely flown autopilots (not in the paper, which uses
// the AMFC (33)): the attitude error on SO(3) of Lee, Leok and McClamroch (CDC 2010, eq. (8)),
// e_R = vee(R_d^T R - R^T R_d) / 2, a proportional attitude loop giving the body-rate setpoint
// omega_d = -K_R e_R (saturated), and a PID on the body rate with the rigid body's own terms as
// feed-forward: tau = J_hat (K_w e_w + K_i int e_w - K_d d(omega)/dt) + omega x J_hat omega,
// e_w = omega_d - omega. J_hat is the known or identified inertia, never the plant's.
// docs/attitude_control.md gives how the default gains were chosen.
#include "model/types.hpp"

namespace blf {

struct CascadedAttitudeParams {
  Vec3 attitude_gain_1_s = Vec3(7.0, 7.0, 4.0);   // K_R, [roll, pitch, yaw]
  Vec3 rate_p_gain_1_s = Vec3(20.0, 20.0, 12.0);  // K_w
  Vec3 rate_i_gain_1_s2 = Vec3(8.0, 8.0, 2.0);    // K_i
  Vec3 rate_d_gain = Vec3(0.0, 0.0, 0.0);         // K_d, on the measured rate [-]
  Vec3 max_rate_rad_s = Vec3(4.0, 4.0, 2.0);      // |omega_d| per axis
  double rate_integral_limit_rad = 0.3;           // |int e_w| per axis (anti-windup)
  Mat3 inertia_kg_m2 = (Vec3(1.24e-3, 1.24e-3, 2.48e-3)).asDiagonal();  // J_hat
};

struct CascadedDiagnostics {
  Vec3 attitude_error = Vec3::Zero();  // e_R
  Vec3 rate_setpoint = Vec3::Zero();   // omega_d [rad/s]
  Vec3 rate_error = Vec3::Zero();      // e_w [rad/s]
  Vec3 rate_integral = Vec3::Zero();   // int e_w [rad]
};

class CascadedAttitudeController {
 public:
  explicit CascadedAttitudeController(CascadedAttitudeParams p) : p_(std::move(p)) {}
  // One step of period dt [s] towards the attitude R_d = R(euler_setpoint) of (3a). Returns the
  // torque tau [N m], body frame.
  Vec3 update(double dt, const Vec3& euler_setpoint_rad, const Vec3& euler_rad,
              const Vec3& body_rate_rad_s);
  const CascadedDiagnostics& diagnostics() const { return diag_; }

 private:
  CascadedAttitudeParams p_;
  Vec3 integral_ = Vec3::Zero();
  Vec3 prev_rate_ = Vec3::Zero();
  bool has_prev_ = false;
  CascadedDiagnostics diag_;
};

// Attitude error e_R of Lee et al. (2010) (8), body frame; |e_R| = sin(angle) for one axis.
Vec3 so3_attitude_error(const Mat3& r_desired, const Mat3& r);

}  // namespace blf
