#pragma once
// A vector-valued time function: constant + sum of sinusoids, evaluated and integrated in
// closed form. Used for disturbances f_d(t), tau_d(t) and obstacle velocities (Section 4).
#include <vector>

#include "model/types.hpp"

namespace blf {

struct SinusoidTerm {
  double omega_rad_s = 0.0;  // angular frequency [rad/s], > 0
  Vec3 sin_amplitude = Vec3::Zero();  // coefficient of sin(omega t), per axis
  Vec3 cos_amplitude = Vec3::Zero();  // coefficient of cos(omega t), per axis
};

struct Signal3 {
  Vec3 constant = Vec3::Zero();
  std::vector<SinusoidTerm> terms;

  Vec3 value(double t) const;
  // d/dt value(t)
  Vec3 derivative(double t) const;
  // Integral of value over [0, t].
  Vec3 integral(double t) const;
  Signal3 scaled(double factor) const;
  bool is_zero() const;
};

}  // namespace blf
