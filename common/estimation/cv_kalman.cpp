#include "estimation/cv_kalman.hpp"

namespace blf {

CvKalmanTrack::CvKalmanTrack(const Mat3& r, double q, double v0_var)
    : r_(r), q_(q), v0_var_(v0_var) {}

Mat6 CvKalmanTrack::predicted_cov(const Mat6& p, double dt, double q) {
  Mat6 f = Mat6::Identity();
  f.topRightCorner<3, 3>() = dt * Mat3::Identity();
  Mat6 qm = Mat6::Zero();  // discretised white-acceleration noise
  const double q2 = q * q;
  qm.topLeftCorner<3, 3>() = q2 * dt * dt * dt / 3.0 * Mat3::Identity();
  qm.topRightCorner<3, 3>() = q2 * dt * dt / 2.0 * Mat3::Identity();
  qm.bottomLeftCorner<3, 3>() = q2 * dt * dt / 2.0 * Mat3::Identity();
  qm.bottomRightCorner<3, 3>() = q2 * dt * Mat3::Identity();
  return f * p * f.transpose() + qm;
}

void CvKalmanTrack::predict(double t) {
  if (!initialised_ || t <= t_) return;
  const double dt = t - t_;
  x_.head<3>() += dt * x_.tail<3>();
  p_ = predicted_cov(p_, dt, q_);
  t_ = t;
}

void CvKalmanTrack::update(double t, const Vec3& z) {
  if (!initialised_) {
    x_.head<3>() = z;
    x_.tail<3>().setZero();
    p_.setZero();
    p_.topLeftCorner<3, 3>() = r_;
    p_.bottomRightCorner<3, 3>() = v0_var_ * Mat3::Identity();
    t_ = t;
    initialised_ = true;
    return;
  }
  predict(t);
  const Mat3 s = p_.topLeftCorner<3, 3>() + r_;                          // innovation covariance
  const Eigen::Matrix<double, 6, 3> k = p_.leftCols<3>() * s.inverse();  // gain, H = [I 0]
  x_ += k * (z - x_.head<3>());
  const Mat6 i_kh =
      Mat6::Identity() -
      k * (Eigen::Matrix<double, 3, 6>() << Mat3::Identity(), Mat3::Zero()).finished();
  p_ = i_kh * p_ * i_kh.transpose() + k * r_ * k.transpose();  // Joseph form
}

}  // namespace blf
