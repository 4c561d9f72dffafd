#pragma once
// The set of thrust vectors u = R F (eq. 4b) the vehicle can produce, world frame [N]:
//   u_3 >= u3_min                  (the thrust floor of fix 1, docs/fixes.md)
//   |(u_1, u_2)| <= u_3 tan(tilt)  (the tilt limit of fix 1)
//   |u| <= thrust_max              (rotor limit, eq. (1): 4 k_l omega_max^2 less a torque reserve)
// It is convex and symmetric about the world z axis, so projections and support points reduce
// to the vertical half-plane through the query point (docs/safety_filter.md).
#include "model/types.hpp"

namespace blf {

struct ThrustSet {
  double u3_min_N = 0.0;         // vertical component floor, >= 0
  double tilt_max_rad = 1.0472;  // in (0, pi/2)
  double thrust_max_N = 1e300;   // |u| bound; "unlimited" is a large number
};

// Largest usable tilt: where the cone meets both the floor and the ball (thrust_max_N > u3_min).
double effective_tilt_rad(const ThrustSet& s);

bool contains(const ThrustSet& s, const Vec3& u_N, double tol_N = 1e-9);

// Euclidean projection of u onto the set (exact: nearest of the boundary pieces).
Vec3 project(const ThrustSet& s, const Vec3& u_N);

// max_{u in set} n.u and a maximiser, for any direction n != 0.
struct SupportPoint {
  double value_N = 0.0;
  Vec3 u_N = Vec3::Zero();
};
SupportPoint support(const ThrustSet& s, const Vec3& n);

}  // namespace blf
