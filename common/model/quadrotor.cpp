#include "model/quadrotor.hpp"

#include <algorithm>
#include <cmath>

#include "model/rotation.hpp"

namespace blf {

Mat4 allocation_matrix(const RotorGeometry& g) {
  const double kl = g.lift_coeff, kd = g.drag_torque_coeff, l = g.arm_length_m;
  Mat4 b;
  b << kl, kl, kl, kl,        //
      -kl * l, 0, kl * l, 0,  //
      0, -kl * l, 0, kl * l,  //
      kd, -kd, kd, -kd;
  return b;
}

double rotor_thrust_limit_N(const RotorGeometry& g) {
  if (g.max_speed_rad_s <= 0.0 || g.actuator != ActuatorModel::kRotors) return 0.0;
  return 4.0 * g.lift_coeff * g.max_speed_rad_s * g.max_speed_rad_s;
}

Wrench wrench_from_rotor_speeds(const RotorGeometry& g, const Vec4& speed) {
  Vec4 sq;
  for (int k = 0; k < 4; ++k) {
    if (g.actuator == ActuatorModel::kIdeal) {
      sq[k] = speed[k] * std::abs(speed[k]);
    } else {
      double w = std::max(0.0, speed[k]);
      if (g.max_speed_rad_s > 0.0) w = std::min(w, g.max_speed_rad_s);
      sq[k] = w * w;
    }
  }
  const Vec4 ft = allocation_matrix(g) * sq;
  return {ft[0], ft.tail<3>()};
}

namespace {
// (2) with J's factorization and the disturbance given: RK4 factors J once per step, not at each
// of its four stages, and evaluates f_d, tau_d once per distinct node time (the same numbers, so
// the same solution to the last bit).
QuadState dynamics_with(const QuadrotorParams& q, const Eigen::LDLT<Mat3>& j_ldlt,
                        const QuadState& s, const Wrench& w, const Vec3& fd, const Vec3& taud) {
  const EulerTrig trig(s.euler_rad);  // shared by (3a) and (2c)
  const Mat3 r = rotation_from_euler(trig);
  const Vec3 thrust_body(0.0, 0.0, w.thrust_N);
  const Vec3 gravity(0.0, 0.0, q.gravity_m_s2);
  const Mat3& j = q.inertia_kg_m2;
  const Vec3& om = s.body_rate_rad_s;
  QuadState d;
  d.position_m = s.velocity_m_s;                                             // (2a)
  d.velocity_m_s = (r * thrust_body - q.linear_drag_kg_s * s.velocity_m_s -  // (2b)
                    q.mass_kg * gravity + fd) /
                   q.mass_kg;
  d.euler_rad = euler_rates_from_body_rates(trig, std::tan(s.euler_rad[1]), om);  // (2c)
  d.body_rate_rad_s =                                                             // (2d)
      j_ldlt.solve(w.torque_N_m - q.angular_drag_kg_m2_s * om - om.cross(j * om) + taud);
  return d;
}
}  // namespace

QuadState dynamics(const QuadrotorParams& q, const QuadState& s, const Wrench& w, const Vec3& fd,
                   const Vec3& taud) {
  return dynamics_with(q, q.inertia_kg_m2.ldlt(), s, w, fd, taud);
}

namespace {
QuadState axpy(const QuadState& s, double h, const QuadState& d) {
  return {s.position_m + h * d.position_m, s.velocity_m_s + h * d.velocity_m_s,
          s.euler_rad + h * d.euler_rad, s.body_rate_rad_s + h * d.body_rate_rad_s};
}

// RK4 over [t, t + h] with the wrench at its three distinct nodes (t, t + h/2, t + h).
QuadState rk4_with_wrenches(const QuadrotorParams& q, const Disturbance& dist, const QuadState& s,
                            const Wrench& w0, const Wrench& wm, const Wrench& w1, double t,
                            double h) {
  const Eigen::LDLT<Mat3> j_ldlt = q.inertia_kg_m2.ldlt();
  const double tm = t + 0.5 * h;
  const Vec3 fd0 = dist.force_N.value(t), fdm = dist.force_N.value(tm),
             fd1 = dist.force_N.value(t + h);
  const Vec3 td0 = dist.torque_N_m.value(t), tdm = dist.torque_N_m.value(tm),
             td1 = dist.torque_N_m.value(t + h);
  const QuadState k1 = dynamics_with(q, j_ldlt, s, w0, fd0, td0);
  const QuadState k2 = dynamics_with(q, j_ldlt, axpy(s, 0.5 * h, k1), wm, fdm, tdm);
  const QuadState k3 = dynamics_with(q, j_ldlt, axpy(s, 0.5 * h, k2), wm, fdm, tdm);
  const QuadState k4 = dynamics_with(q, j_ldlt, axpy(s, h, k3), w1, fd1, td1);
  QuadState out = s;
  out = axpy(out, h / 6.0, k1);
  out = axpy(out, h / 3.0, k2);
  out = axpy(out, h / 3.0, k3);
  out = axpy(out, h / 6.0, k4);
  return out;
}
}  // namespace

QuadState rk4_step(const QuadrotorParams& q, const Disturbance& dist, const QuadState& s,
                   const Vec4& rotor_speed_rad_s, double t, double h) {
  const Wrench w = wrench_from_rotor_speeds(q.rotors, rotor_speed_rad_s);
  return rk4_with_wrenches(q, dist, s, w, w, w, t, h);
}

Vec4 reachable_rotor_speeds(const RotorGeometry& g, const Vec4& command) {
  if (g.actuator == ActuatorModel::kIdeal) return command;
  Vec4 out;
  for (int k = 0; k < 4; ++k) {
    double w = std::max(0.0, command[k]);
    if (w > 0.0) w = std::max(w, g.min_speed_rad_s);
    if (g.max_speed_rad_s > 0.0) w = std::min(w, g.max_speed_rad_s);
    out[k] = w;
  }
  return out;
}

Vec4 motor_speeds_after(const RotorGeometry& g, const Vec4& speed, const Vec4& command, double dt) {
  const Vec4 c = reachable_rotor_speeds(g, command);
  if (g.time_constant_s <= 0.0) return c;
  return c + (speed - c) * std::exp(-dt / g.time_constant_s);
}

QuadState rk4_step_with_motors(const QuadrotorParams& q, const Disturbance& dist,
                               const QuadState& s, const Vec4& speed, const Vec4& command, double t,
                               double h) {
  // The wrench at the three distinct RK4 nodes (t, t + h/2, t + h).
  const Wrench w0 = wrench_from_rotor_speeds(q.rotors, speed);
  const Wrench wm =
      wrench_from_rotor_speeds(q.rotors, motor_speeds_after(q.rotors, speed, command, 0.5 * h));
  const Wrench w1 =
      wrench_from_rotor_speeds(q.rotors, motor_speeds_after(q.rotors, speed, command, h));
  return rk4_with_wrenches(q, dist, s, w0, wm, w1, t, h);
}

double hover_rotor_speed(const QuadrotorParams& q) {
  return std::sqrt(q.mass_kg * q.gravity_m_s2 / (4.0 * q.rotors.lift_coeff));
}

bool is_finite(const QuadState& s) {
  return s.position_m.allFinite() && s.velocity_m_s.allFinite() && s.euler_rad.allFinite() &&
         s.body_rate_rad_s.allFinite();
}

}  // namespace blf
