#include "model/rotation.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace blf {

EulerTrig::EulerTrig(const Vec3& e)
    : cf(std::cos(e[0])),
      sf(std::sin(e[0])),
      ct(std::cos(e[1])),
      st(std::sin(e[1])),
      cp(std::cos(e[2])),
      sp(std::sin(e[2])) {}

Mat3 rotation_from_euler(const Vec3& e) {
  return rotation_from_euler(EulerTrig(e));
}

Mat3 rotation_from_euler(const EulerTrig& g) {
  const double cf = g.cf, sf = g.sf, ct = g.ct, st = g.st, cp = g.cp, sp = g.sp;
  Mat3 r;
  r << cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf,  //
      sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf,   //
      -st, ct * sf, ct * cf;
  return r;
}

Mat3 body_rate_matrix(const Vec3& e) {
  const double cf = std::cos(e[0]), sf = std::sin(e[0]);
  const double ct = std::cos(e[1]), st = std::sin(e[1]);
  Mat3 rq;
  rq << 1.0, 0.0, -st,   //
      0.0, cf, ct * sf,  //
      0.0, -sf, ct * cf;
  return rq;
}

namespace {
// Closed-form inverse of (3b); avoids a general 3x3 solve on the 1 kHz path.
Vec3 rates_from(double cf, double sf, double ct, double tt, const Vec3& w) {
  const double psi_dot = (sf * w[1] + cf * w[2]) / ct;
  return {w[0] + tt * (sf * w[1] + cf * w[2]), cf * w[1] - sf * w[2], psi_dot};
}
}  // namespace

Vec3 euler_rates_from_body_rates(const Vec3& e, const Vec3& w) {
  return rates_from(std::cos(e[0]), std::sin(e[0]), std::cos(e[1]), std::tan(e[1]), w);
}

Vec3 euler_rates_from_body_rates(const EulerTrig& g, double tan_theta, const Vec3& w) {
  return rates_from(g.cf, g.sf, g.ct, tan_theta, w);
}

double tilt_cosine(const Vec3& e) {
  return std::clamp(std::cos(e[0]) * std::cos(e[1]), -1.0, 1.0);
}

double tilt_angle(const Vec3& e) {
  return std::acos(tilt_cosine(e));
}

double wrap_pi(double a) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  a = std::fmod(a + std::numbers::pi, kTwoPi);
  if (a < 0) a += kTwoPi;
  return a - std::numbers::pi;
}

Vec3 euler_from_rotation(const Mat3& r, double yaw_near) {
  const double theta = -std::asin(std::clamp(r(2, 0), -1.0, 1.0));
  const double phi = std::atan2(r(2, 1), r(2, 2));
  const double psi = std::atan2(r(1, 0), r(0, 0));
  return {phi, theta, yaw_near + wrap_pi(psi - yaw_near)};
}

Mat3 rotation_exp(const Vec3& w) {
  const double angle = w.norm();
  Mat3 k;
  k << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  if (angle < 1e-9) return Mat3::Identity() + k;
  return Mat3::Identity() + std::sin(angle) / angle * k +
         (1.0 - std::cos(angle)) / (angle * angle) * k * k;
}

Vec3 skew_vee(const Mat3& m) {
  return 0.5 * Vec3(m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1));
}

}  // namespace blf
