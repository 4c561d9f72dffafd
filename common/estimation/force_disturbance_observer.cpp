#include "estimation/force_disturbance_observer.hpp"

#include <cmath>

namespace blf {

void ForceDisturbanceObserver::update(double t, const Vec3& v, const Vec3& body_z,
                                      double thrust_N) {
  if (!initialised_) {
    initialised_ = true;
    t_ = t;
    v_hat_ = v;
    return;
  }
  const double dt = t - t_;
  if (!(dt > 0.0)) return;  // the same or an older measurement: no news
  t_ = t;
  const double M = p_.mass_kg, w = p_.bandwidth_rad_s;
  // Substeps keep the explicit update stable for any measurement interval (w h <= 0.1).
  const int n = std::max(1, static_cast<int>(std::ceil(dt * w / 0.1)));
  const double h = dt / n;
  const Vec3 known =
      thrust_N * body_z - p_.linear_drag_kg_s * v - M * p_.gravity_m_s2 * Vec3::UnitZ();
  for (int i = 0; i < n; ++i) {
    const Vec3 innovation = v - v_hat_;
    v_hat_ += h * ((known + f_hat_) / M + 2.0 * w * innovation);
    f_hat_ += h * M * w * w * innovation;
    const double norm = f_hat_.norm();
    if (norm > p_.max_force_N) f_hat_ *= p_.max_force_N / norm;
  }
}

}  // namespace blf
