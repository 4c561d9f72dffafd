#include "control/thrust_set.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace blf {

namespace {

// A point of the vertical half-plane: r >= 0 horizontal distance from the axis, w vertical.
struct P2 {
  double r, w;
};

double dist2(P2 a, P2 b) {
  return (a.r - b.r) * (a.r - b.r) + (a.w - b.w) * (a.w - b.w);
}

P2 project_segment(P2 p, P2 a, P2 b) {
  const double dr = b.r - a.r, dw = b.w - a.w;
  const double len2 = dr * dr + dw * dw;
  const double t =
      len2 > 0.0 ? std::clamp(((p.r - a.r) * dr + (p.w - a.w) * dw) / len2, 0.0, 1.0) : 0.0;
  return {a.r + t * dr, a.w + t * dw};
}

// The corners of the half-plane section: B where the floor meets the cone, C where the cone
// meets the ball.
struct Section {
  double w0, F, tan_tilt, sin_tilt, cos_tilt;
  P2 B() const { return {w0 * tan_tilt, w0}; }
  P2 C() const { return {F * sin_tilt, F * cos_tilt}; }
};

Section section(const ThrustSet& s) {
  return {s.u3_min_N(), s.thrust_max_N(), s.tan_effective_tilt(), s.sin_effective_tilt(),
          s.cos_effective_tilt()};
}

// Horizontal unit direction of u, or x when u is on the axis.
Vec3 horizontal_direction(const Vec3& u) {
  const double r = std::hypot(u.x(), u.y());
  return r > 0.0 ? Vec3(u.x() / r, u.y() / r, 0.0) : Vec3::UnitX();
}

}  // namespace

ThrustSet::ThrustSet(double u3_min_N, double tilt_max_rad, double thrust_max_N)
    : u3_min_(u3_min_N), tilt_max_(tilt_max_rad), thrust_max_(thrust_max_N) {
  const double cap = thrust_max_N > u3_min_N ? std::acos(u3_min_N / thrust_max_N) : 0.0;
  tilt_eff_ = std::min(tilt_max_rad, cap);
  tan_tilt_max_ = std::tan(tilt_max_rad);
  tan_eff_ = std::tan(tilt_eff_);
  sin_eff_ = std::sin(tilt_eff_);
  cos_eff_ = std::cos(tilt_eff_);
}

bool contains(const ThrustSet& s, const Vec3& u, double tol) {
  const double r = std::hypot(u.x(), u.y());
  return u.z() >= s.u3_min_N() - tol && r <= u.z() * s.tan_effective_tilt() + tol &&
         u.norm() <= s.thrust_max_N() + tol;
}

Vec3 project(const ThrustSet& s, const Vec3& u) {
  if (contains(s, u, 0.0)) return u;
  const Section k = section(s);
  const P2 p{std::hypot(u.x(), u.y()), u.z()};
  const P2 B = k.B(), C = k.C();
  std::array<P2, 4> cand{P2{std::clamp(p.r, 0.0, B.r), k.w0},  // floor disc
                         project_segment(p, B, C),             // cone side
                         P2{0.0, k.F},                         // top of the ball
                         C};
  const double n = std::hypot(p.r, p.w);
  if (p.w > 0.0 && p.r <= p.w * k.tan_tilt && n > 0.0) {  // within the cone: radial to the ball
    cand[2] = {k.F * p.r / n, k.F * p.w / n};
  }
  P2 best = cand[0];
  for (const P2& c : cand) {
    if (dist2(c, p) < dist2(best, p)) best = c;
  }
  const Vec3 h = horizontal_direction(u);
  return Vec3(best.r * h.x(), best.r * h.y(), best.w);
}

SupportPoint support(const ThrustSet& s, const Vec3& n) {
  const Section k = section(s);
  const P2 dir{std::hypot(n.x(), n.y()), n.z()};
  const auto value = [&](P2 q) { return dir.r * q.r + dir.w * q.w; };
  P2 best = k.B();
  if (value(k.C()) > value(best)) best = k.C();
  const double len = n.norm();
  if (dir.w > 0.0 && dir.r <= dir.w * k.tan_tilt && len > 0.0) {  // n points into the cone
    best = {k.F * dir.r / len, k.F * dir.w / len};
  }
  const Vec3 h = horizontal_direction(n);
  const Vec3 u(best.r * h.x(), best.r * h.y(), best.w);
  return {n.dot(u), u};
}

}  // namespace blf
