#include "model/signal.hpp"

#include <cmath>

namespace blf {

Vec3 Signal3::value(double t) const {
  Vec3 v = constant;
  for (const auto& s : terms) {
    v += s.sin_amplitude * std::sin(s.omega_rad_s * t) + s.cos_amplitude * std::cos(s.omega_rad_s * t);
  }
  return v;
}

Vec3 Signal3::derivative(double t) const {
  Vec3 v = Vec3::Zero();
  for (const auto& s : terms) {
    const double w = s.omega_rad_s;
    v += w * (s.sin_amplitude * std::cos(w * t) - s.cos_amplitude * std::sin(w * t));
  }
  return v;
}

Vec3 Signal3::integral(double t) const {
  Vec3 v = constant * t;
  for (const auto& s : terms) {
    const double w = s.omega_rad_s;
    v += (s.sin_amplitude * (1.0 - std::cos(w * t)) + s.cos_amplitude * std::sin(w * t)) / w;
  }
  return v;
}

Signal3 Signal3::scaled(double factor) const {
  Signal3 out = *this;
  out.constant *= factor;
  for (auto& s : out.terms) {
    s.sin_amplitude *= factor;
    s.cos_amplitude *= factor;
  }
  return out;
}

bool Signal3::is_zero() const {
  if (!constant.isZero()) return false;
  for (const auto& s : terms) {
    if (!s.sin_amplitude.isZero() || !s.cos_amplitude.isZero()) return false;
  }
  return true;
}

}  // namespace blf
