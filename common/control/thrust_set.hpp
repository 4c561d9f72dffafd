#pragma once
// The set of thrust vectors u = R F (eq. 4b) the vehicle can produce, world frame [N]:
//   u_3 >= u3_min                  (the thrust floor of fix 1, docs/fixes.md)
//   |(u_1, u_2)| <= u_3 tan(tilt)  (the tilt limit of fix 1)
//   |u| <= thrust_max              (rotor limit, eq. (1): 4 k_l omega_max^2 less a torque reserve)
// It is convex and symmetric about the world z axis, so projections and support points reduce
// to the vertical half-plane through the query point (docs/safety_filter.md).
#include "model/types.hpp"

namespace blf {

class ThrustSet {
 public:
  ThrustSet() : ThrustSet(0.0, 1.0471975511965976, 1e6) {}
  // u3_min_N >= 0; tilt in (0, pi/2); thrust_max_N > u3_min_N, finite ("unlimited" is large).
  ThrustSet(double u3_min_N, double tilt_max_rad, double thrust_max_N);
  double u3_min_N() const { return u3_min_; }
  double tilt_max_rad() const { return tilt_max_; }
  double thrust_max_N() const { return thrust_max_; }
  // Largest usable tilt: the cone's, or less where the floor meets the ball inside the cone.
  double effective_tilt_rad() const { return tilt_eff_; }
  double tan_tilt() const { return tan_tilt_max_; }
  double tan_effective_tilt() const { return tan_eff_; }
  double sin_effective_tilt() const { return sin_eff_; }
  double cos_effective_tilt() const { return cos_eff_; }

 private:
  double u3_min_, tilt_max_, thrust_max_;
  double tilt_eff_, tan_tilt_max_, tan_eff_, sin_eff_, cos_eff_;  // computed once
};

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
