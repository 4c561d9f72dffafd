// The constant-velocity Kalman track of perception.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "estimation/cv_kalman.hpp"

namespace blf {
namespace {

TEST(CvKalman, ConvergesToAConstantVelocityTrack) {
  const Mat3 r = Mat3::Identity() * 0.01;  // 10 cm std
  CvKalmanTrack kf(r, 0.1);
  std::mt19937_64 rng(1);
  std::normal_distribution<double> n(0.0, 0.1);
  const Vec3 p0(1, -2, 3), v(0.4, -0.4, 0.2);
  for (int k = 0; k <= 500; ++k) {  // 10 s at 50 Hz
    const double t = 0.02 * k;
    kf.update(t, p0 + v * t + Vec3(n(rng), n(rng), n(rng)));
  }
  // Consistent: every error within 3 sigma of the filter's own covariance; and converged.
  const Vec3 dv = kf.velocity() - v, dp = kf.position() - (p0 + v * 10.0);
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(std::abs(dv[i]), 3.0 * std::sqrt(kf.velocity_cov()(i, i))) << "axis " << i;
    EXPECT_LT(std::abs(dp[i]), 3.0 * std::sqrt(kf.position_cov()(i, i))) << "axis " << i;
    EXPECT_LT(std::sqrt(kf.velocity_cov()(i, i)), 0.1);
  }
  // The filter's own uncertainty is below the measurement noise once it has converged.
  EXPECT_LT(kf.position_cov().trace(), r.trace());
}

TEST(CvKalman, PredictionGrowsTheCovarianceAsTheModelSays) {
  CvKalmanTrack kf(Mat3::Identity() * 0.01, 0.5);
  kf.update(0.0, Vec3::Zero());
  kf.update(0.1, Vec3(0.1, 0, 0));
  const Mat3 before = kf.position_cov();
  kf.predict(1.1);
  // Over dt = 1 s: P_pp grows by 2 dt P_pv + dt^2 P_vv + q^2 dt^3 / 3 (here P_pv is symmetric).
  EXPECT_GT(kf.position_cov()(0, 0), before(0, 0) + 0.5 * 0.5 / 3.0 - 1e-12);
  EXPECT_DOUBLE_EQ(kf.time(), 1.1);
  const Vec3 p = kf.position();
  kf.predict(1.0);  // the past: no-op
  EXPECT_EQ(kf.position(), p);
}

TEST(CvKalman, FirstMeasurementInitialisesWithItsCovariance) {
  const Mat3 r = Vec3(0.01, 0.02, 0.03).asDiagonal();
  CvKalmanTrack kf(r, 1.0, 4.0);
  EXPECT_FALSE(kf.initialised());
  kf.update(2.0, Vec3(1, 2, 3));
  EXPECT_TRUE(kf.initialised());
  EXPECT_EQ(kf.position(), Vec3(1, 2, 3));
  EXPECT_EQ(kf.velocity(), Vec3::Zero());
  EXPECT_EQ(kf.position_cov(), r);
  EXPECT_EQ(kf.velocity_cov(), Mat3::Identity() * 4.0);
}

}  // namespace
}  // namespace blf
