#pragma once
// The vehicle's state from its sensors (model/sensors.hpp), not in the paper (Assumption 1 takes
// the states as given; Remark 1 points to on-board sensors "plus suitable estimators").
// - Attitude: the explicit complementary filter on SO(3) of Mahony, Hamel and Pflimlin (IEEE TAC
//   2008, eq. (32)): the gyro, less its estimated bias, integrated on SO(3) and pulled towards each
//   attitude fix with gain k_P; the bias learns from the same error with gain k_I.
// - Position and velocity: a Kalman filter per axis on [p, v], driven by the accelerometer
//   rotated to the world (R_hat a_m - g e3), corrected by each position and velocity fix.
// - Body rate: the gyro less the estimated bias.
// Pure: the caller gives the sample period.
#include "model/sensors.hpp"
#include "model/types.hpp"

namespace blf {

struct EstimatorConfig {
  bool enabled = false;              // the controllers fly on the estimate, not the truth
  double attitude_gain_1_s = 2.0;    // k_P of the complementary filter
  double gyro_bias_gain_1_s2 = 0.5;  // k_I
  double max_gyro_bias_rad_s = 0.2;  // the bias estimate is clamped to this per axis
  double accel_noise_m_s2 = 0.1;     // assumed accelerometer noise (process noise) [m/s^2]
  double position_noise_m = 0.005;   // assumed fix noise, per axis
  double velocity_noise_m_s = 0.05;  // assumed fix noise, per axis
};

class StateEstimator {
 public:
  StateEstimator(const EstimatorConfig& c, double gravity_m_s2);

  bool initialized() const { return initialized_; }
  // One IMU sample over dt [s], then the fix if it has one. The first sample with a fix
  // initialises the estimate (rates from the gyro); samples before it are ignored.
  void update(const SensorSample& s, double dt);

  // p, v [world], Euler [phi, theta, psi], body rate [body].
  const QuadState& estimate() const { return x_; }
  const Vec3& gyro_bias() const { return bias_; }
  // Standard deviation of the position estimate, per axis [m].
  double position_stddev_m() const;

 private:
  void predict(const Vec3& gyro, const Vec3& accel, double dt);
  void correct(const SensorSample& s, double dt);

  EstimatorConfig c_;
  double g_;
  bool initialized_ = false;
  Mat3 r_ = Mat3::Identity();  // R_hat, body to world
  Vec3 bias_ = Vec3::Zero();
  double since_fix_s_ = 0.0;  // since the last fix
  // Per axis [p, v] covariance (the same for the three axes: isotropic noise).
  Eigen::Matrix2d p_cov_ = Eigen::Matrix2d::Zero();
  QuadState x_;
};

}  // namespace blf
