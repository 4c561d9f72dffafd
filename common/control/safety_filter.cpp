#include "control/safety_filter.hpp"

#include <algorithm>
#include <cmath>

#include "control/scaling.hpp"

namespace blf {

namespace {

constexpr int kExitSamples = 8;
constexpr double kMinBraking_m_s2 = 0.5;  // keeps f(s) defined when a direction has no authority

// A unit vector normal to n for the deadlock bias: sideways in the horizontal plane when n has
// a horizontal part, else along world x. Deterministic, so runs stay bitwise reproducible.
Vec3 normal_to(const Vec3& n) {
  Vec3 t = n.cross(Vec3::UnitZ());
  if (t.norm() < 0.1) t = n.cross(Vec3::UnitX());
  return t.normalized();
}

}  // namespace

Vec3 realised_thrust(const ThrustSet& s, const Vec3& u_in) {
  Vec3 u = u_in;
  u.z() = std::max(u.z(), s.u3_min_N());
  const double r = std::hypot(u.x(), u.y());
  const double r_max = u.z() * s.tan_tilt();
  if (r > r_max && r > 0.0) u.head<2>() *= r_max / r;
  const double f = u.norm();
  if (f > s.thrust_max_N()) u *= s.thrust_max_N() / f;
  return u;
}

BarrierRow barrier_row(const SafetyFilterParams& prm, const Vec3& p, const Vec3& v,
                       const FilterObstacle& o, double tau, const Vec3& accel_now) {
  const double M = prm.mass_kg, g = prm.gravity_m_s2;
  const Vec3 r = p - o.position_m;
  const double d = std::max(r.norm(), 1e-9);
  const Vec3 n = r.norm() > 1e-9 ? Vec3(r / d) : Vec3::UnitZ();
  const Vec3 vr = v - o.velocity_m_s;
  const double closing = n.dot(vr);
  const double sigma_v = std::sqrt(std::max(0.0, n.dot(o.velocity_cov_m2_s2 * n)));
  // Speed of the distance to the sphere's surface, worst case over the track's velocity error.
  const double ddot = closing - prm.velocity_sigmas * sigma_v - o.radius_rate_m_s;
  BarrierRow row;
  row.tangential_velocity_m_s = vr - closing * n;
  const double vt2 = row.tangential_velocity_m_s.squaredNorm();
  // n.(u/M) >= demand + base keeps d_ddot >= demand: base collects gravity, drag (2b), the
  // centripetal gain of a passing approach and the worst f_d and obstacle acceleration.
  const double worst = prm.force_disturbance_bound_N / M + prm.obstacle_accel_bound_m_s2;
  const double base = g * n.z() + prm.linear_drag_kg_s * n.dot(v) / M + worst - vt2 / d;
  const SupportPoint best = support(prm.thrust, n);
  const double capacity = best.value_N / M - g * n.z() - worst;
  row.braking_m_s2 = std::max(prm.braking_fraction * capacity, kMinBraking_m_s2);
  row.constraint.a = n;

  const double horizon = o.exit_time_s + tau - o.time_s;
  if (o.exiting && horizon > tau) {
    // Constant outward acceleration a from t + tau on keeps d above eta R + delta_0 at each
    // sample of [t + tau, T_s + tau]: d + ddot dt + a (dt - tau)^2 / 2 >= rho(t + dt).
    double need = -1e300;
    for (int j = 1; j <= kExitSamples; ++j) {
      const double dt = tau + (horizon - tau) * j / kExitSamples;
      const double rho = scaling(o.time_s + dt, o.exit_time_s) * o.radius_m + prm.standoff_m;
      const double lead = dt - tau;
      need = std::max(need, 2.0 * (rho - d - ddot * dt) / (lead * lead));
    }
    need = std::min(need, std::max(capacity, 0.0));  // bounded: at most what the rotors give
    row.exit = true;
    row.h_m_s = -need;
    row.constraint.b = M * (need + base);
    return row;
  }
  const double a = row.braking_m_s2;
  // Accelerating towards the sphere at a_c < 0 over tau: the speed after tau is ddot + a_c tau,
  // reached while covering ddot tau + a_c tau^2 / 2, so the braking-distance form below holds
  // with that speed and s - a_c tau^2 / 2 (zero a_c: coasting, the form as it was).
  const double a_c = std::min(0.0, n.dot(accel_now));
  const double s = d - o.radius_m - prm.standoff_m - 0.5 * a_c * tau * tau;
  const double ddot_lag = ddot + a_c * tau;
  double f = 0.0, df = 0.0, f_turn = 0.0;
  if (s >= 0.0) {
    const double q = std::sqrt(a * a * tau * tau + 2.0 * a * s);
    f = q - a * tau;
    df = a / q;
    // The capacity changes as the normal turns: d(capacity)/dt = (u*/M - g e_z).n_dot with u*
    // the support point (its gradient) and n_dot = v_t / d.
    if (prm.braking_fraction * capacity > kMinBraking_m_s2) {
      const Vec3 n_dot = row.tangential_velocity_m_s / d;
      const double a_dot = prm.braking_fraction * (best.u_N / M - g * Vec3::UnitZ()).dot(n_dot);
      f_turn = ((a * tau * tau + s) / q - tau) * a_dot;
    }
  } else {  // inside the standoff: the C^1 continuation, an outward speed of |s| / tau
    f = s / tau;
    df = 1.0 / tau;
  }
  row.h_m_s = ddot_lag + f;
  // hdot = d_ddot + f'(s) ddot + (df/da) a_dot >= -gamma h
  row.constraint.b = M * (-prm.barrier_rate_1_s * row.h_m_s - df * ddot - f_turn + base);
  return row;
}

double thrust_while_turning(std::span<const HalfSpace> rows, const Vec3& b3, double floor_N,
                            double f_cmd) {
  // g(f) = max_i (b_i - f c_i), c_i = a_i.b3, is convex and piecewise linear: the rows that
  // more thrust helps (c_i > 0) give a decreasing envelope D, the others a non-decreasing one I.
  // The minimum over [floor, f_cmd] is where D meets I, or an end.
  const auto envelopes = [&](double f, double& dec, double& inc) {
    dec = inc = -1e300;
    for (const HalfSpace& r : rows) {
      const double c = r.a.dot(b3), v = r.b - f * c;
      if (c > 0.0) {
        dec = std::max(dec, v);
      } else {
        inc = std::max(inc, v);
      }
    }
  };
  double dec = 0.0, inc = 0.0;
  envelopes(f_cmd, dec, inc);
  const double at_cmd = std::max(dec, inc);
  if (at_cmd <= 0.0 || !(f_cmd > floor_N) || dec >= inc) return f_cmd;  // D rules: more is better
  double lo = floor_N, hi = f_cmd;
  envelopes(lo, dec, inc);
  if (dec <= inc) return std::max(dec, inc) < at_cmd - 1e-9 ? lo : f_cmd;  // I rules throughout
  for (int k = 0; k < 48; ++k) {  // bisection on D - I, decreasing: 2^-48 of the interval
    const double mid = 0.5 * (lo + hi);
    envelopes(mid, dec, inc);
    (dec > inc ? lo : hi) = mid;
  }
  envelopes(hi, dec, inc);
  return std::max(dec, inc) < at_cmd - 1e-9 ? hi : f_cmd;
}

Vec3 SafetyFilter::relax_least_urgent(const Vec3& target, SafetyFilterResult& out) {
  // Most urgent first: the smallest barrier value (an exit row's is minus the outward
  // acceleration it needs). Ties keep the obstacle order, so runs stay reproducible.
  order_.resize(rows_.size());
  for (std::size_t i = 0; i < order_.size(); ++i) order_[i] = static_cast<int>(i);
  std::stable_sort(order_.begin(), order_.end(),
                   [&](int i, int j) { return info_[i].h_m_s < info_[j].h_m_s; });
  kept_.clear();
  for (const int i : order_) kept_.push_back(rows_[i]);
  while (kept_.size() > 1) {
    kept_.pop_back();
    ++out.relaxed_rows;
    const SetProjection sol = project_intersection(p_.thrust, kept_, target);
    out.solver_iterations += sol.iterations;
    if (sol.feasible) return sol.u;
  }
  // Not even the most urgent row alone: brake along its normal as hard as the rotors can.
  return support(p_.thrust, kept_.front().a).u_N;
}

SafetyFilterResult SafetyFilter::filter(const Vec3& u_blf, const Vec3& p, const Vec3& v,
                                        std::span<const FilterObstacle> obstacles, double tau,
                                        const Vec3& body_z, const Vec3& accel_now) {
  SafetyFilterResult out;
  out.u_N = u_blf;
  rows_.clear();
  info_.clear();
  const Vec3 u_real = realised_thrust(p_.thrust, u_blf);
  int worst = -1;
  double worst_violation = 0.0;
  for (const FilterObstacle& o : obstacles) {
    const BarrierRow row = barrier_row(p_, p, v, o, tau, accel_now);
    if (!row.exit) out.min_barrier_m_s = std::min(out.min_barrier_m_s, row.h_m_s);
    // A row that every producible thrust satisfies cannot bind: leave it out.
    if (row.constraint.b <= -support(p_.thrust, -row.constraint.a).value_N) continue;
    const double violation = row.constraint.b - row.constraint.a.dot(u_real);
    if (violation > 0.0) {
      ++out.active;
      if (violation > worst_violation) {
        worst_violation = violation;
        worst = static_cast<int>(rows_.size());
      }
    }
    rows_.push_back(row.constraint);
    info_.push_back(row);
  }
  if (out.active == 0) return out;  // no constraint binds: the BLF command unchanged

  // Deadlock bias: a command that pushes straight at the most violated sphere gets a sideways
  // part, along the tangential relative motion if there is one.
  Vec3 target = u_real;
  if (p_.tangential_bias_m_s2 > 0.0 && !info_[worst].exit) {
    const Vec3 n = rows_[worst].a;
    const Vec3 a0 = u_real / p_.mass_kg - p_.gravity_m_s2 * Vec3::UnitZ();
    const Vec3 at = a0 - n.dot(a0) * n;
    if (at.norm() < p_.tangential_bias_m_s2) {
      const Vec3& vt = info_[worst].tangential_velocity_m_s;
      const Vec3 dir = vt.norm() > 0.1    ? Vec3(vt.normalized())
                       : at.norm() > 1e-3 ? Vec3(at.normalized())
                                          : normal_to(n);
      target += p_.mass_kg * (p_.tangential_bias_m_s2 - at.norm()) * dir;
    }
  }
  const SetProjection sol = project_intersection(p_.thrust, rows_, target);
  out.solver_iterations = sol.iterations;
  out.constrained = true;
  if (sol.feasible) {
    out.u_N = sol.u;
  } else {
    out.u_N = relax_least_urgent(target, out);
    out.fallback = true;
  }
  out.change_N = (out.u_N - u_real).norm();
  const double f_cmd = realised_thrust(p_.thrust, out.u_N).norm();
  const double f = thrust_while_turning(rows_, body_z.normalized(), p_.thrust.u3_min_N(), f_cmd);
  if (f < f_cmd) out.thrust_N = f;
  return out;
}

}  // namespace blf
