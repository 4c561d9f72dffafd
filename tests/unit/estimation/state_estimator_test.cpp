// The state estimator (estimation/state_estimator.hpp) on a simulated flight of the plant (2):
// exact with perfect sensors, a gyro bias learned, and MEMS-typical noise filtered.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "control/cascaded_attitude.hpp"
#include "estimation/state_estimator.hpp"
#include "model/quadrotor.hpp"
#include "model/rotation.hpp"
#include "model/sensors.hpp"

namespace blf {
namespace {

struct Errors {
  double position_rms_m = 0.0, velocity_rms_m_s = 0.0, attitude_rms_rad = 0.0;
  double rate_rms_rad_s = 0.0;
  Vec3 final_bias = Vec3::Zero();
};

// A plant flight (1 kHz; fixes at 100 Hz): the cascaded law on the true state tracks a +-10 deg
// roll and pitch and a slow yaw sweep at hover thrust, so the vehicle tilts, turns and drifts.
// The estimator follows the sensors. Errors are RMS over the second half.
Errors fly(const SensorConfig& sc, const EstimatorConfig& ec, double seconds) {
  QuadrotorParams q;
  q.rotors.actuator = ActuatorModel::kIdeal;
  const double dt = 1e-3;
  SensorModel sensors(sc, 11);
  StateEstimator est(ec, q.gravity_m_s2);
  CascadedAttitudeController law({});
  const Mat4 to_wrench = allocation_matrix(q.rotors);
  QuadState x;
  x.position_m = {1, 2, 3};
  Errors e;
  int counted = 0;
  const int steps = static_cast<int>(seconds / dt);
  for (int k = 0; k < steps; ++k) {
    const double t = k * dt;
    const Vec3 sp(0.17 * std::sin(1.1 * t), 0.17 * std::sin(0.7 * t), 0.5 * std::sin(0.2 * t));
    const Vec3 tau = law.update(dt, sp, x.euler_rad, x.body_rate_rad_s);
    const double thrust = q.mass_kg * q.gravity_m_s2 /
                          std::max(0.5, std::cos(x.euler_rad.x()) * std::cos(x.euler_rad.y()));
    Vec4 ft;
    ft << thrust, tau;
    const Vec4 sq = to_wrench.inverse() * ft;  // signed squares: the ideal actuator
    const Vec4 w = sq.cwiseSign().cwiseProduct(sq.cwiseAbs().cwiseSqrt());
    const Wrench wr = wrench_from_rotor_speeds(q.rotors, w);
    const Vec3 accel = dynamics(q, x, wr, Vec3::Zero(), Vec3::Zero()).velocity_m_s;
    est.update(sensors.sample(x, accel, q.gravity_m_s2, k % 10 == 0), dt);
    if (k > steps / 2) {
      const QuadState& h = est.estimate();
      ++counted;
      const Mat3 r_err =
          rotation_from_euler(h.euler_rad).transpose() * rotation_from_euler(x.euler_rad);
      const double angle = std::acos(std::clamp((r_err.trace() - 1.0) / 2.0, -1.0, 1.0));
      e.attitude_rms_rad += angle * angle;
      e.position_rms_m += (h.position_m - x.position_m).squaredNorm() / 3.0;
      e.velocity_rms_m_s += (h.velocity_m_s - x.velocity_m_s).squaredNorm() / 3.0;
      e.rate_rms_rad_s += (h.body_rate_rad_s - x.body_rate_rad_s).squaredNorm() / 3.0;
    }
    x = rk4_step(q, {}, x, w, t, dt);
  }
  e.position_rms_m = std::sqrt(e.position_rms_m / counted);
  e.velocity_rms_m_s = std::sqrt(e.velocity_rms_m_s / counted);
  e.attitude_rms_rad = std::sqrt(e.attitude_rms_rad / counted);
  e.rate_rms_rad_s = std::sqrt(e.rate_rms_rad_s / counted);
  e.final_bias = est.gyro_bias();
  return e;
}

TEST(StateEstimator, StartsAtTheFirstFix) {
  StateEstimator est({}, 9.81);
  SensorSample s;
  est.update(s, 1e-3);
  EXPECT_FALSE(est.initialized());
  s.has_fix = true;
  s.position_m = {1, 2, 3};
  s.euler_rad = {0.1, 0.2, 0.3};
  est.update(s, 1e-3);
  ASSERT_TRUE(est.initialized());
  EXPECT_EQ(est.estimate().position_m, Vec3(1, 2, 3));
  EXPECT_LT((est.estimate().euler_rad - Vec3(0.1, 0.2, 0.3)).norm(), 1e-12);
}

TEST(StateEstimator, PerfectSensorsTrackTheTruth) {
  const Errors e = fly({}, {}, 10.0);
  EXPECT_LT(e.position_rms_m, 1e-3);
  EXPECT_LT(e.velocity_rms_m_s, 1e-2);
  EXPECT_LT(e.attitude_rms_rad, 1e-3);
}

TEST(StateEstimator, LearnsAConstantGyroBias) {
  SensorConfig sc;
  sc.gyro_bias_rad_s = {0.02, -0.015, 0.01};
  const Errors e = fly(sc, {}, 60.0);
  EXPECT_LT((e.final_bias - sc.gyro_bias_rad_s).norm(), 0.1 * sc.gyro_bias_rad_s.norm());
  EXPECT_LT(e.attitude_rms_rad, 2e-3);
}

// The MEMS-typical set of docs/estimation.md: a BMI088-class IMU sampled at 1 kHz, motion
// capture fixes at 100 Hz.
SensorConfig mems() {
  SensorConfig sc;
  sc.gyro_noise_rad_s = 0.005;
  sc.gyro_bias_rad_s = {0.01, -0.01, 0.005};
  sc.accel_noise_m_s2 = 0.04;
  sc.accel_bias_m_s2 = {0.02, -0.02, 0.03};
  sc.position_noise_m = 0.005;
  sc.velocity_noise_m_s = 0.05;
  sc.attitude_noise_rad = 0.01;
  return sc;
}

TEST(StateEstimator, FiltersMemsNoiseBelowTheFixNoise) {
  const SensorConfig sc = mems();
  const Errors e = fly(sc, {}, 30.0);
  EXPECT_LT(e.position_rms_m, sc.position_noise_m);
  EXPECT_LT(e.velocity_rms_m_s, sc.velocity_noise_m_s);
  EXPECT_LT(e.attitude_rms_rad, sc.attitude_noise_rad);
  // The body rate is the gyro less the learnt bias: its noise stays, its bias mostly goes.
  EXPECT_LT(e.rate_rms_rad_s, 1.5 * sc.gyro_noise_rad_s);
}

}  // namespace
}  // namespace blf
