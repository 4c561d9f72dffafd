#pragma once
// Constant-velocity Kalman filter for one obstacle track: state [position, velocity] (world),
// position-only measurements with Gaussian noise, white-acceleration process noise.
#include <Eigen/Dense>

#include "model/types.hpp"

namespace blf {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

class CvKalmanTrack {
 public:
  // accel_noise_m_s2: std of the white acceleration driving the model [m/s^2 / sqrt(Hz)].
  // initial_velocity_var: variance of the velocity before the second measurement [m^2/s^2].
  CvKalmanTrack(const Mat3& measurement_cov_m2, double accel_noise_m_s2,
                double initial_velocity_var_m2_s2 = 100.0);

  // Propagates the estimate to time t_s (no-op before the first measurement).
  void predict(double t_s);
  // Fuses a position measurement taken at t_s.
  void update(double t_s, const Vec3& measured_position_m);

  bool initialised() const { return initialised_; }
  Vec3 position() const { return x_.head<3>(); }
  Vec3 velocity() const { return x_.tail<3>(); }
  Mat3 position_cov() const { return p_.topLeftCorner<3, 3>(); }
  Mat3 velocity_cov() const { return p_.bottomRightCorner<3, 3>(); }
  double time() const { return t_; }

  // Covariance of a constant-velocity prediction over dt from covariance p (process noise q^2).
  static Mat6 predicted_cov(const Mat6& p, double dt, double accel_noise_m_s2);

 private:
  Mat3 r_;
  double q_;
  double v0_var_;
  bool initialised_ = false;
  double t_ = 0.0;
  Vec6 x_ = Vec6::Zero();
  Mat6 p_ = Mat6::Zero();
};

}  // namespace blf
