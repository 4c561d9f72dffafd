#pragma once
// What the vehicle senses (not in the paper, which assumes the states are available, Assumption
// 1): an IMU at the plant rate (gyro and accelerometer, with white noise and a constant bias) and
// pose fixes at a lower rate (position, velocity and attitude with white noise), as from motion
// capture (Remark 1) or GNSS plus a compass. All zero: perfect sensors. docs/estimation.md.
#include <cstdint>
#include <random>

#include "model/quadrotor.hpp"

namespace blf {

struct SensorConfig {
  double gyro_noise_rad_s = 0.0;        // white noise std per sample and axis
  Vec3 gyro_bias_rad_s = Vec3::Zero();  // constant, unknown to the estimator
  double accel_noise_m_s2 = 0.0;        // white noise std per sample and axis
  Vec3 accel_bias_m_s2 = Vec3::Zero();  // constant, body frame
  double position_noise_m = 0.0;        // fix noise std per axis, world
  double velocity_noise_m_s = 0.0;      // fix noise std per axis, world
  double attitude_noise_rad = 0.0;      // fix noise std per Euler angle
  double fix_hz = 100.0;                // rate of the fixes; divides the plant rate
};

struct SensorSample {
  Vec3 gyro_rad_s = Vec3::Zero();    // body rate + bias + noise, body frame
  Vec3 accel_m_s2 = Vec3::Zero();    // specific force R^T (v_dot + g e3) + bias + noise, body
  bool has_fix = false;              // the three below are set
  Vec3 position_m = Vec3::Zero();    // world
  Vec3 velocity_m_s = Vec3::Zero();  // world
  Vec3 euler_rad = Vec3::Zero();     // [phi, theta, psi]
};

// Seeded: the same seed and calls give the same samples.
class SensorModel {
 public:
  SensorModel(const SensorConfig& c, std::uint64_t seed);
  // The sample of true state `x` with true acceleration `accel_world_m_s2` (v_dot of (2b)).
  SensorSample sample(const QuadState& x, const Vec3& accel_world_m_s2, double gravity_m_s2,
                      bool fix);

 private:
  Vec3 noise(double stddev);
  SensorConfig c_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace blf
