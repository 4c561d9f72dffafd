// Plant model: rotation (3a)-(3b), signals, rotor model (1), dynamics (2) and RK4.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "model/quadrotor.hpp"
#include "model/rotation.hpp"
#include "model/signal.hpp"

namespace blf {
namespace {

constexpr double kPi = std::numbers::pi;

Vec3 random_euler(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> any(-kPi, kPi);
  std::uniform_real_distribution<double> pitch(-80.0 * kPi / 180.0, 80.0 * kPi / 180.0);
  return {any(rng), pitch(rng), any(rng)};
}

Mat3 skew(const Vec3& w) {
  Mat3 s;
  s << 0, -w[2], w[1], w[2], 0, -w[0], -w[1], w[0], 0;
  return s;
}

TEST(Rotation, OrthonormalAndEqualsZyxComposition) {
  std::mt19937_64 rng(1);
  for (int i = 0; i < 200; ++i) {
    const Vec3 e = random_euler(rng);
    const Mat3 r = rotation_from_euler(e);
    EXPECT_LT((r.transpose() * r - Mat3::Identity()).norm(), 1e-13);
    EXPECT_NEAR(r.determinant(), 1.0, 1e-13);
    const Mat3 ref =
        (Eigen::AngleAxisd(e[2], Vec3::UnitZ()) * Eigen::AngleAxisd(e[1], Vec3::UnitY()) *
         Eigen::AngleAxisd(e[0], Vec3::UnitX()))
            .toRotationMatrix();
    EXPECT_LT((r - ref).norm(), 1e-13) << e.transpose();
  }
}

TEST(Rotation, EulerRatesInvertBodyRateMatrix) {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int i = 0; i < 200; ++i) {
    const Vec3 e = random_euler(rng);
    const Vec3 euler_rate(u(rng), u(rng), u(rng));
    const Vec3 w = body_rate_matrix(e) * euler_rate;
    const Vec3 back = euler_rates_from_body_rates(e, w);
    EXPECT_LT((back - euler_rate).norm(), 1e-9 * (1.0 + euler_rate.norm())) << e.transpose();
  }
}

TEST(Rotation, BodyRateMatrixMatchesRotationKinematics) {
  // R^T dR/dt = skew(omega) with omega = R_q * d/dt Phi (independent check of (3b) vs (3a)).
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  const double h = 1e-6;
  for (int i = 0; i < 50; ++i) {
    const Vec3 e = random_euler(rng);
    const Vec3 rate(u(rng), u(rng), u(rng));
    const Mat3 rdot =
        (rotation_from_euler(e + h * rate) - rotation_from_euler(e - h * rate)) / (2.0 * h);
    const Mat3 w_hat = rotation_from_euler(e).transpose() * rdot;
    const Vec3 w(w_hat(2, 1), w_hat(0, 2), w_hat(1, 0));
    EXPECT_LT((w - body_rate_matrix(e) * rate).norm(), 1e-7);
  }
}

TEST(Rotation, TiltAngle) {
  EXPECT_NEAR(tilt_angle({0.0, 0.0, 1.3}), 0.0, 1e-12);
  EXPECT_NEAR(tilt_angle({0.3, 0.0, -2.0}), 0.3, 1e-12);
  EXPECT_NEAR(tilt_angle({0.0, -0.4, 0.5}), 0.4, 1e-12);
  EXPECT_NEAR(tilt_angle({kPi, 0.0, 0.0}), kPi, 1e-12);
  std::mt19937_64 rng(4);
  for (int i = 0; i < 100; ++i) {
    const Vec3 e = random_euler(rng);
    const Vec3 z = rotation_from_euler(e) * Vec3::UnitZ();
    EXPECT_NEAR(tilt_angle(e), std::acos(std::clamp(z.z(), -1.0, 1.0)), 1e-9);
  }
}

TEST(Rotation, WrapPi) {
  EXPECT_NEAR(wrap_pi(0.0), 0.0, 1e-15);
  EXPECT_NEAR(wrap_pi(3.0 * kPi / 2.0), -kPi / 2.0, 1e-12);
  EXPECT_NEAR(wrap_pi(-3.0 * kPi / 2.0), kPi / 2.0, 1e-12);
  EXPECT_NEAR(wrap_pi(7.0), 7.0 - 2.0 * kPi, 1e-12);
  EXPECT_NEAR(wrap_pi(-20.0), -20.0 + 6.0 * kPi, 1e-12);
  EXPECT_NEAR(wrap_pi(kPi), -kPi, 1e-12);  // [-pi, pi)
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-50.0, 50.0);
  for (int i = 0; i < 1000; ++i) {
    const double a = u(rng), w = wrap_pi(a);
    EXPECT_GE(w, -kPi);
    EXPECT_LT(w, kPi);
    const double turns = (a - w) / (2.0 * kPi);
    EXPECT_NEAR(turns, std::round(turns), 1e-12);
  }
}

TEST(Signal, HandValues) {
  Signal3 s;  // 0.6 sin(0.1 t) on x, 1 + 2 cos(3 t) on z
  s.constant = {0.0, 0.5, 1.0};
  s.terms.push_back({0.1, {0.6, 0.0, 0.0}, Vec3::Zero()});
  s.terms.push_back({3.0, Vec3::Zero(), {0.0, 0.0, 2.0}});
  const double t = 2.5;
  EXPECT_NEAR(s.value(t).x(), 0.6 * std::sin(0.25), 1e-15);
  EXPECT_NEAR(s.value(t).y(), 0.5, 1e-15);
  EXPECT_NEAR(s.value(t).z(), 1.0 + 2.0 * std::cos(7.5), 1e-15);
  EXPECT_NEAR(s.derivative(t).x(), 0.06 * std::cos(0.25), 1e-15);
  EXPECT_NEAR(s.derivative(t).y(), 0.0, 1e-15);
  EXPECT_NEAR(s.derivative(t).z(), -6.0 * std::sin(7.5), 1e-14);
  EXPECT_NEAR(s.integral(t).x(), 6.0 * (1.0 - std::cos(0.25)), 1e-14);
  EXPECT_NEAR(s.integral(t).y(), 0.5 * t, 1e-14);
  EXPECT_NEAR(s.integral(t).z(), t + 2.0 / 3.0 * std::sin(7.5), 1e-14);
  EXPECT_TRUE(s.integral(0.0).isZero(0.0));
  EXPECT_FALSE(s.is_zero());
  EXPECT_TRUE(Signal3{}.is_zero());
  EXPECT_TRUE(s.scaled(0.0).is_zero());
  EXPECT_LT((s.scaled(-2.0).value(t) + 2.0 * s.value(t)).norm(), 1e-14);
}

TEST(Signal, DerivativeAndIntegralMatchNumerics) {
  Signal3 s;
  s.constant = {0.2, -0.1, 0.3};
  s.terms.push_back({1.0, {1.0, 0.5, -0.2}, {0.3, -0.7, 0.4}});
  s.terms.push_back({2.7, {-0.4, 0.1, 0.9}, {0.2, 0.0, -0.5}});
  const double h = 1e-5;
  for (double t : {0.0, 0.37, 1.9, 6.0}) {
    const Vec3 fd = (s.value(t + h) - s.value(t - h)) / (2.0 * h);
    EXPECT_LT((fd - s.derivative(t)).norm(), 1e-8) << t;
  }
  const double t_end = 4.2;  // composite Simpson, 2000 intervals
  const int n = 2000;
  const double dt = t_end / n;
  Vec3 q = s.value(0.0) + s.value(t_end);
  for (int k = 1; k < n; ++k) q += (k % 2 ? 4.0 : 2.0) * s.value(k * dt);
  q *= dt / 3.0;
  EXPECT_LT((q - s.integral(t_end)).norm(), 1e-10);
}

TEST(RotorModel, AllocationMatrixIsEquationOne) {
  RotorGeometry g;
  g.arm_length_m = 0.2;
  g.lift_coeff = 3e-5;
  g.drag_torque_coeff = 7e-7;
  const Vec4 sq(1e4, 2e4, 3e4, 5e4);
  const Vec4 ft = allocation_matrix(g) * sq;
  EXPECT_NEAR(ft[0], 3e-5 * 11e4, 1e-12);                     // f = k_l sum
  EXPECT_NEAR(ft[1], 3e-5 * 0.2 * (3e4 - 1e4), 1e-12);        // tau_1 = k_l L (w3^2 - w1^2)
  EXPECT_NEAR(ft[2], 3e-5 * 0.2 * (5e4 - 2e4), 1e-12);        // tau_2 = k_l L (w4^2 - w2^2)
  EXPECT_NEAR(ft[3], 7e-7 * (1e4 - 2e4 + 3e4 - 5e4), 1e-14);  // tau_3 = k_d (w1-w2+w3-w4)
}

TEST(RotorModel, ActuatorModels) {
  RotorGeometry g;
  g.max_speed_rad_s = 800.0;
  const Vec4 speed(-300.0, 900.0, 500.0, 0.0);
  const Wrench clamped = wrench_from_rotor_speeds(g, speed);
  const Vec4 sq_clamped(0.0, 800.0 * 800.0, 500.0 * 500.0, 0.0);
  const Vec4 ref_c = allocation_matrix(g) * sq_clamped;
  EXPECT_NEAR(clamped.thrust_N, ref_c[0], 1e-12);
  EXPECT_LT((clamped.torque_N_m - ref_c.tail<3>()).norm(), 1e-14);

  g.actuator = ActuatorModel::kIdeal;  // signed squares, no clamp
  const Wrench ideal = wrench_from_rotor_speeds(g, speed);
  const Vec4 sq_ideal(-300.0 * 300.0, 900.0 * 900.0, 500.0 * 500.0, 0.0);
  const Vec4 ref_i = allocation_matrix(g) * sq_ideal;
  EXPECT_NEAR(ideal.thrust_N, ref_i[0], 1e-12);
  EXPECT_LT((ideal.torque_N_m - ref_i.tail<3>()).norm(), 1e-14);
}

QuadrotorParams no_drag_params() {
  QuadrotorParams q;
  q.linear_drag_kg_s = 0.0;
  q.angular_drag_kg_m2_s = 0.0;
  return q;
}

TEST(Dynamics, HoverEquilibrium) {
  const QuadrotorParams q = no_drag_params();
  const double w = std::sqrt(q.mass_kg * q.gravity_m_s2 / (4.0 * q.rotors.lift_coeff));
  const Wrench wr = wrench_from_rotor_speeds(q.rotors, Vec4::Constant(w));
  QuadState s;
  s.position_m = {1.0, -2.0, 3.0};
  s.euler_rad = {0.0, 0.0, 0.7};  // yaw does not matter
  const QuadState d = dynamics(q, s, wr, Vec3::Zero(), Vec3::Zero());
  EXPECT_LT(d.position_m.norm(), 1e-15);
  EXPECT_LT(d.velocity_m_s.norm(), 1e-12);
  EXPECT_LT(d.euler_rad.norm(), 1e-15);
  EXPECT_LT(d.body_rate_rad_s.norm(), 1e-12);
}

TEST(Rk4, ConstantThrustMatchesClosedForm) {
  const QuadrotorParams q = no_drag_params();
  const double w = 800.0;
  const double acc = 4.0 * q.rotors.lift_coeff * w * w / q.mass_kg - q.gravity_m_s2;
  QuadState s;
  s.position_m = {1.0, 2.0, 3.0};
  s.velocity_m_s = {0.5, -0.25, 1.0};
  const QuadState s0 = s;
  const Disturbance none;
  const double h = 1e-3;
  const int n = 2000;
  for (int k = 0; k < n; ++k) s = rk4_step(q, none, s, Vec4::Constant(w), k * h, h);
  const double t = n * h;
  Vec3 p = s0.position_m + s0.velocity_m_s * t;
  p.z() += 0.5 * acc * t * t;
  Vec3 v = s0.velocity_m_s;
  v.z() += acc * t;
  EXPECT_LT((s.position_m - p).norm(), 1e-9);
  EXPECT_LT((s.velocity_m_s - v).norm(), 1e-9);
  EXPECT_LT(s.euler_rad.norm(), 1e-12);
  EXPECT_LT(s.body_rate_rad_s.norm(), 1e-12);
}

TEST(Rk4, TimeVaryingDisturbanceMatchesClosedForm) {
  // f_d = A sin(w t) e3 with rotors off: checks that RK4 samples f_d at t, t + h/2 and t + h.
  const QuadrotorParams q = no_drag_params();
  const double amp = 30.0, om = 2.0;
  Disturbance d;
  d.force_N.terms.push_back({om, {0.0, 0.0, amp}, Vec3::Zero()});
  QuadState s;
  s.velocity_m_s = {0.0, 0.0, 2.0};
  const double h = 1e-3, t0 = 0.5;
  const int n = 1500;
  for (int k = 0; k < n; ++k) s = rk4_step(q, d, s, Vec4::Zero(), t0 + k * h, h);
  const double t1 = t0 + n * h, dt = n * h, c = amp / (om * q.mass_kg);
  const double v_z = 2.0 - q.gravity_m_s2 * dt + c * (std::cos(om * t0) - std::cos(om * t1));
  const double z = 2.0 * dt - 0.5 * q.gravity_m_s2 * dt * dt +
                   c * (std::cos(om * t0) * dt - (std::sin(om * t1) - std::sin(om * t0)) / om);
  EXPECT_NEAR(s.velocity_m_s.z(), v_z, 1e-9);
  EXPECT_NEAR(s.position_m.z(), z, 1e-9);
}

// Torque-free spin with isotropic J: omega is constant, R(t) = R0 exp(t [omega]x), and with
// constant thrust v(t) = v0 + R0 (int_0^t exp(s [omega]x) ds) e3 f/M - g t e3.
double spin_error(double h) {
  const QuadrotorParams q = no_drag_params();
  const double w_rotor = 700.0;
  const double f = 4.0 * q.rotors.lift_coeff * w_rotor * w_rotor;
  QuadState s;
  s.euler_rad = {0.2, -0.1, 0.3};
  s.body_rate_rad_s = {0.8, -0.6, 1.1};
  s.velocity_m_s = {0.1, 0.2, -0.3};
  const Mat3 r0 = rotation_from_euler(s.euler_rad);
  const Vec3 v0 = s.velocity_m_s;
  const Disturbance none;
  const double t_end = 1.0;
  const int n = static_cast<int>(std::lround(t_end / h));
  for (int k = 0; k < n; ++k) s = rk4_step(q, none, s, Vec4::Constant(w_rotor), k * h, h);
  const Vec3 om(0.8, -0.6, 1.1);
  const double wn = om.norm();
  const Mat3 kk = skew(om / wn);
  const double th = wn * t_end;
  const Mat3 r_exact = r0 * (Mat3::Identity() + std::sin(th) * kk + (1 - std::cos(th)) * kk * kk);
  const Mat3 int_exp = t_end * Mat3::Identity() + (1 - std::cos(th)) / wn * kk +
                       (t_end - std::sin(th) / wn) * kk * kk;
  const Vec3 v_exact =
      v0 + r0 * int_exp * Vec3::UnitZ() * f / q.mass_kg - q.gravity_m_s2 * t_end * Vec3::UnitZ();
  EXPECT_LT((s.body_rate_rad_s - om).norm(), 1e-12);
  return (rotation_from_euler(s.euler_rad) - r_exact).norm() + (s.velocity_m_s - v_exact).norm();
}

TEST(Rk4, FourthOrderOnRotatingCase) {
  const double e1 = spin_error(0.04), e2 = spin_error(0.02), e3 = spin_error(0.01);
  ASSERT_GT(e3, 1e-12);  // still above round-off
  EXPECT_NEAR(e1 / e2, 16.0, 3.0) << e1 << " " << e2;
  EXPECT_NEAR(e2 / e3, 16.0, 3.0) << e2 << " " << e3;
}

}  // namespace
}  // namespace blf
