#pragma once
// Chance-constrained safety radius of Prop. 1, with the unit correction of docs/fixes.md:
// R_i = (max semi-axis + R_r) * (1 + sqrt(2 lambda_max(Sigma_tilde)) erf^-1(1 - 2 delta)),
// Sigma_tilde = Omega^0.5 (Sigma + Sigma_io) Omega^0.5.
#include "model/types.hpp"

namespace blf {

// Inverse error function on (-1, 1).
double erfinv(double y);

// Omega_{i,o} of Prop. 1: diag(1/(a+R_r)^2, 1/(b+R_r)^2, 1/(c+R_r)^2).
Mat3 inflated_ellipsoid_shape(const Vec3& semi_axes_m, double vehicle_radius_m);

// delta in (0, 0.5): allowed probability of collision.
double chance_constrained_radius(const Vec3& semi_axes_m, double vehicle_radius_m,
                                 const Mat3& vehicle_position_cov_m2,
                                 const Mat3& obstacle_position_cov_m2, double delta);

}  // namespace blf
