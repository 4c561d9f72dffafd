// Not in the paper: first-order motors with idle and maximum speed, and the sensor model.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "model/quadrotor.hpp"
#include "model/rotation.hpp"
#include "model/sensors.hpp"

namespace blf {
namespace {

RotorGeometry lagged(double tau) {
  RotorGeometry g;
  g.time_constant_s = tau;
  g.min_speed_rad_s = 100.0;
  g.max_speed_rad_s = 1213.0;
  return g;
}

TEST(Motors, ReachableSpeedsClampToIdleAndMaximumAndZeroStops) {
  const Vec4 r = reachable_rotor_speeds(lagged(0.03), Vec4(0.0, 50.0, 700.0, 5000.0));
  EXPECT_EQ(r, Vec4(0.0, 100.0, 700.0, 1213.0));
  RotorGeometry ideal = lagged(0.03);
  ideal.actuator = ActuatorModel::kIdeal;
  EXPECT_EQ(reachable_rotor_speeds(ideal, Vec4(-5.0, 50.0, 700.0, 5000.0)),
            Vec4(-5.0, 50.0, 700.0, 5000.0));
}

TEST(Motors, FirstOrderStepReaches63PercentAfterOneTimeConstant) {
  const RotorGeometry g = lagged(0.03);
  const Vec4 from = Vec4::Constant(700.0), to = Vec4::Constant(1000.0);
  // 30 steps of 1 ms compose to the exact exponential over 30 ms.
  Vec4 w = from;
  for (int k = 0; k < 30; ++k) w = motor_speeds_after(g, w, to, 1e-3);
  const double expected = 1000.0 - 300.0 * std::exp(-1.0);
  EXPECT_NEAR(w[0], expected, 1e-9);
  EXPECT_NEAR((w[0] - 700.0) / 300.0, 0.632, 1e-3);
  EXPECT_EQ(motor_speeds_after(lagged(0.0), from, to, 1e-3), to);  // instantaneous
}

TEST(Motors, Rk4WithSteadyMotorsIsTheZeroOrderHoldStepExactly) {
  QuadrotorParams q;
  q.rotors = lagged(0.03);
  Disturbance d;
  d.force_N.constant = Vec3(0.1, -0.2, 0.3);
  QuadState s;
  s.velocity_m_s = {1.0, 2.0, -0.5};
  s.euler_rad = {0.1, -0.2, 0.3};
  s.body_rate_rad_s = {0.5, -0.1, 0.2};
  const Vec4 w(700.0, 710.0, 690.0, 705.0);
  const QuadState a = rk4_step(q, d, s, w, 0.0, 1e-3);
  const QuadState b = rk4_step_with_motors(q, d, s, w, w, 0.0, 1e-3);
  EXPECT_EQ(a.position_m, b.position_m);
  EXPECT_EQ(a.velocity_m_s, b.velocity_m_s);
  EXPECT_EQ(a.euler_rad, b.euler_rad);
  EXPECT_EQ(a.body_rate_rad_s, b.body_rate_rad_s);
}

TEST(Motors, LagDelaysTheClimbOfAThrustStep) {
  QuadrotorParams q;
  q.linear_drag_kg_s = 0.0;
  q.rotors = lagged(0.03);
  const Vec4 hover = Vec4::Constant(hover_rotor_speed(q));
  const Vec4 step = Vec4::Constant(1000.0);
  QuadState fast, slow;
  Vec4 w = hover;
  for (int k = 0; k < 100; ++k) {
    fast = rk4_step(q, {}, fast, step, k * 1e-3, 1e-3);
    slow = rk4_step_with_motors(q, {}, slow, w, step, k * 1e-3, 1e-3);
    w = motor_speeds_after(q.rotors, w, step, 1e-3);
  }
  // Over 0.1 s the lagged vehicle has lost about tau of the full acceleration.
  const double a_full = 4.0 * q.rotors.lift_coeff * 1e6 / q.mass_kg - q.gravity_m_s2;
  EXPECT_NEAR(fast.velocity_m_s.z(), a_full * 0.1, 1e-9);
  EXPECT_LT(slow.velocity_m_s.z(), fast.velocity_m_s.z() - 0.5 * a_full * 0.03);
  EXPECT_GT(slow.velocity_m_s.z(), fast.velocity_m_s.z() - 1.5 * a_full * 0.03);
}

TEST(Motors, ACommandOfZeroStopsALaggedMotorDespiteTheIdleSpeed) {
  QuadrotorParams q;
  q.rotors = lagged(0.03);  // idle 150 rad/s
  Vec4 w = Vec4::Constant(700.0);
  for (int k = 0; k < 1000; ++k) w = motor_speeds_after(q.rotors, w, Vec4::Zero(), 1e-3);
  EXPECT_LT(w.maxCoeff(), 700.0 * std::exp(-1.0 / 0.03) * 1.0001);  // e^-33 of 700: stopped
  EXPECT_LT(wrench_from_rotor_speeds(q.rotors, w).thrust_N, 1e-20);
  // A running motor's command below idle turns at idle.
  EXPECT_EQ(reachable_rotor_speeds(q.rotors, Vec4::Constant(40.0)), Vec4::Constant(100.0));
}

TEST(Sensors, PerfectSensorsGiveTheTruthAndTheSpecificForce) {
  SensorModel m({}, 7);
  QuadState x;
  x.position_m = {1, 2, 3};
  x.velocity_m_s = {0.1, 0.2, 0.3};
  x.euler_rad = {0.2, -0.1, 0.5};
  x.body_rate_rad_s = {0.3, 0.2, 0.1};
  const Vec3 accel(0.5, -0.5, 1.0);
  const SensorSample s = m.sample(x, accel, 9.81, true);
  EXPECT_EQ(s.gyro_rad_s, x.body_rate_rad_s);
  EXPECT_LT((rotation_from_euler(x.euler_rad) * s.accel_m_s2 - Vec3(0.5, -0.5, 10.81)).norm(),
            1e-12);
  EXPECT_TRUE(s.has_fix);
  EXPECT_EQ(s.position_m, x.position_m);
  EXPECT_EQ(s.euler_rad, x.euler_rad);
  EXPECT_FALSE(m.sample(x, accel, 9.81, false).has_fix);
}

TEST(Sensors, NoiseAndBiasHaveTheConfiguredStatisticsAndAreSeeded) {
  SensorConfig c;
  c.gyro_noise_rad_s = 0.005;
  c.gyro_bias_rad_s = {0.01, -0.02, 0.0};
  c.position_noise_m = 0.01;
  SensorModel a(c, 3), b(c, 3);
  const QuadState x;
  const int n = 20000;
  Vec3 sum = Vec3::Zero(), sq = Vec3::Zero();
  double pos_sq = 0.0;
  for (int i = 0; i < n; ++i) {
    const SensorSample s = a.sample(x, Vec3::Zero(), 9.81, true);
    const SensorSample t = b.sample(x, Vec3::Zero(), 9.81, true);
    ASSERT_EQ(s.gyro_rad_s, t.gyro_rad_s);  // same seed, same samples
    sum += s.gyro_rad_s;
    sq += (s.gyro_rad_s - c.gyro_bias_rad_s).cwiseAbs2();
    pos_sq += s.position_m.squaredNorm();
  }
  EXPECT_LT((sum / n - c.gyro_bias_rad_s).norm(), 3 * 0.005 / std::sqrt(n) * std::sqrt(3.0));
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(std::sqrt(sq[k] / n), 0.005, 0.005 * 0.03);
  EXPECT_NEAR(std::sqrt(pos_sq / (3.0 * n)), 0.01, 0.01 * 0.03);
}

}  // namespace
}  // namespace blf
