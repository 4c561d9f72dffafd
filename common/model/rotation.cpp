#include "model/rotation.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace blf {

Mat3 rotation_from_euler(const Vec3& e) {
  const double cf = std::cos(e[0]), sf = std::sin(e[0]);
  const double ct = std::cos(e[1]), st = std::sin(e[1]);
  const double cp = std::cos(e[2]), sp = std::sin(e[2]);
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
  rq << 1.0, 0.0, -st,  //
      0.0, cf, ct * sf,  //
      0.0, -sf, ct * cf;
  return rq;
}

Vec3 euler_rates_from_body_rates(const Vec3& e, const Vec3& w) {
  // Closed-form inverse of (3b); avoids a general 3x3 solve on the 1 kHz path.
  const double cf = std::cos(e[0]), sf = std::sin(e[0]);
  const double ct = std::cos(e[1]), tt = std::tan(e[1]);
  const double psi_dot = (sf * w[1] + cf * w[2]) / ct;
  return {w[0] + tt * (sf * w[1] + cf * w[2]), cf * w[1] - sf * w[2], psi_dot};
}

double tilt_angle(const Vec3& e) {
  const double c = std::cos(e[0]) * std::cos(e[1]);
  return std::acos(std::clamp(c, -1.0, 1.0));
}

double wrap_pi(double a) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  a = std::fmod(a + std::numbers::pi, kTwoPi);
  if (a < 0) a += kTwoPi;
  return a - std::numbers::pi;
}

}  // namespace blf
