#include "control/chance_radius.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace blf {

double erfinv(double y) {
  if (!(y > -1.0 && y < 1.0)) throw std::domain_error("erfinv: argument must be in (-1, 1)");
  if (y == 0.0) return 0.0;
  // Winitzki's closed-form approximation as the start, then Newton on erf(x) = y.
  constexpr double a = 0.147;
  const double ln = std::log(1.0 - y * y);
  const double t = 2.0 / (std::numbers::pi * a) + 0.5 * ln;
  double x = std::copysign(std::sqrt(std::sqrt(t * t - ln / a) - t), y);
  for (int i = 0; i < 4; ++i) {
    const double slope = 2.0 / std::sqrt(std::numbers::pi) * std::exp(-x * x);
    x -= (std::erf(x) - y) / slope;
  }
  return x;
}

Mat3 inflated_ellipsoid_shape(const Vec3& semi_axes_m, double vehicle_radius_m) {
  const Vec3 inflated = semi_axes_m.array() + vehicle_radius_m;
  return inflated.array().square().inverse().matrix().asDiagonal();
}

double chance_constrained_radius(const Vec3& semi_axes_m, double vehicle_radius_m,
                                 const Mat3& vehicle_cov, const Mat3& obstacle_cov, double delta) {
  if (!(delta > 0.0 && delta < 0.5)) throw std::domain_error("chance radius: delta in (0, 0.5)");
  const Mat3 omega = inflated_ellipsoid_shape(semi_axes_m, vehicle_radius_m);
  const Mat3 omega_half = omega.cwiseSqrt();                                        // diagonal
  const Mat3 sigma_tilde = omega_half * (vehicle_cov + obstacle_cov) * omega_half;  // Prop. 1
  const double lambda_max =
      Eigen::SelfAdjointEigenSolver<Mat3>(sigma_tilde).eigenvalues().maxCoeff();
  // ||Omega^-0.5|| = largest inflated semi-axis: the unit-consistent radius of docs/fixes.md.
  const double outer = semi_axes_m.maxCoeff() + vehicle_radius_m;
  return outer * (1.0 + std::sqrt(2.0 * std::max(lambda_max, 0.0)) * erfinv(1.0 - 2.0 * delta));
}

}  // namespace blf
