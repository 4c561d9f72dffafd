#pragma once
// Euler-angle kinematics of eq. (3). Angles are ordered [phi, theta, psi] = [roll, pitch, yaw]
// (docs/fixes.md, corrections: the paper's printed Phi = [theta, phi, psi] mixes two orders; R is
// Rz*Ry*Rx).
#include "model/types.hpp"

namespace blf {

// cos and sin of [phi, theta, psi], for the plant's dynamics, which need them in both (3a) and
// (2c): computed once, the same numbers as each function's own.
struct EulerTrig {
  explicit EulerTrig(const Vec3& euler_rad);
  double cf, sf, ct, st, cp, sp;
};

// Body-to-world rotation R, eq. (3a).
Mat3 rotation_from_euler(const Vec3& euler_rad);
Mat3 rotation_from_euler(const EulerTrig& trig);

// The inverse of (3a): [phi, theta, psi] of R, with theta in [-90, 90] deg and psi the one
// nearest `yaw_near_rad` (psi is unwrapped as the plant integrates it).
Vec3 euler_from_rotation(const Mat3& r, double yaw_near_rad = 0.0);

// exp([w]x): the rotation by |w| [rad] about w (Rodrigues).
Mat3 rotation_exp(const Vec3& w);

// vee((M - M^T) / 2): the axis-angle vector of a rotation near I, or of a skew matrix.
Vec3 skew_vee(const Mat3& m);

// Body-rate matrix R_q, eq. (3b): omega_body = R_q * d/dt[phi, theta, psi].
Mat3 body_rate_matrix(const Vec3& euler_rad);

// d/dt[phi, theta, psi] = R_q^{-1} omega, eq. (2c). Singular at |theta| = 90 deg.
Vec3 euler_rates_from_body_rates(const Vec3& euler_rad, const Vec3& body_rate_rad_s);
Vec3 euler_rates_from_body_rates(const EulerTrig& trig, double tan_theta,
                                 const Vec3& body_rate_rad_s);

// Angle between the body z axis and world z [rad]: acos(tilt_cosine), which decreases in it.
double tilt_angle(const Vec3& euler_rad);
// cos(phi) cos(theta), clamped to [-1, 1].
double tilt_cosine(const Vec3& euler_rad);

// Wraps an angle to [-pi, pi).
double wrap_pi(double angle_rad);

}  // namespace blf
