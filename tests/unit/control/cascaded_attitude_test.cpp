// The cascaded attitude law (control/cascaded_attitude.hpp) on the rigid body (2c)-(2d).
#include <gtest/gtest.h>

#include <cmath>

#include "control/cascaded_attitude.hpp"
#include "model/quadrotor.hpp"
#include "model/rotation.hpp"

namespace blf {
namespace {

TEST(CascadedAttitude, So3ErrorOfOneAxisIsTheSineAboutIt) {
  const Mat3 r = Eigen::AngleAxisd(0.3, Vec3::UnitX()).toRotationMatrix();
  EXPECT_LT((so3_attitude_error(Mat3::Identity(), r) - Vec3(std::sin(0.3), 0, 0)).norm(), 1e-12);
  EXPECT_LT(so3_attitude_error(r, r).norm(), 1e-15);
}

TEST(CascadedAttitude, AtRestOnTheSetpointTheTorqueIsZero) {
  CascadedAttitudeController c({});
  EXPECT_LT(c.update(1e-3, Vec3(0.1, 0.2, 0.3), Vec3(0.1, 0.2, 0.3), Vec3::Zero()).norm(), 1e-15);
}

// Seconds the rigid body of inertia `j` needs to bring a 30 deg roll and 20 deg yaw error under
// `band_deg` for good, with the controller's J_hat = `j_hat` and the plant's angular drag (a
// 1 kHz loop); -1 if it does not within 3 s.
double settle_time(const Mat3& j, const Mat3& j_hat, double band_deg) {
  CascadedAttitudeParams p;
  p.inertia_kg_m2 = j_hat;
  CascadedAttitudeController c(p);
  QuadrotorParams q;
  q.inertia_kg_m2 = j;
  q.rotors.actuator = ActuatorModel::kIdeal;
  QuadState x;
  x.euler_rad = {0.5236, 0.0, 0.349};
  const Vec3 sp = Vec3::Zero();
  double settled = -1.0;
  for (int k = 0; k < 3000; ++k) {
    const Vec3 tau = c.update(1e-3, sp, x.euler_rad, x.body_rate_rad_s);
    const QuadState d =
        dynamics(q, x, {q.mass_kg * q.gravity_m_s2, tau}, Vec3::Zero(), Vec3::Zero());
    x.euler_rad += 1e-3 * d.euler_rad;
    x.body_rate_rad_s += 1e-3 * d.body_rate_rad_s;
    const double err = x.euler_rad.norm();
    const double band = band_deg * M_PI / 180;
    if (err < band && settled < 0) settled = k * 1e-3;
    if (err >= band) settled = -1.0;
  }
  return settled;
}

TEST(CascadedAttitude, SettlesWithTheKnownInertiaAndWithA30PercentError) {
  const Mat3 j = Vec3(1.24e-3, 1.24e-3, 2.48e-3).asDiagonal();
  // Measured with the default gains: 1.08 s to 0.5 deg; to 1 deg 0.81 / 0.88 / 0.79 s for
  // J_hat = J, 0.7 J, 1.3 J (an underestimated J_hat lowers the loop gain by its ratio).
  const double exact = settle_time(j, j, 0.5);
  EXPECT_GT(exact, 0.0);
  EXPECT_LT(exact, 1.5);
  for (double ratio : {0.7, 1.0, 1.3}) {
    const double t = settle_time(j, ratio * j, 1.0);
    EXPECT_GT(t, 0.0) << ratio;
    EXPECT_LT(t, 1.5) << ratio;
  }
}

TEST(CascadedAttitude, RateSetpointIsSaturatedAndIntegralBounded) {
  CascadedAttitudeParams p;
  CascadedAttitudeController c(p);
  for (int k = 0; k < 2000; ++k) c.update(1e-3, Vec3(1.5, 0, 0), Vec3::Zero(), Vec3::Zero());
  EXPECT_NEAR(c.diagnostics().rate_setpoint.x(), p.max_rate_rad_s.x(), 1e-12);
  EXPECT_NEAR(c.diagnostics().rate_integral.x(), p.rate_integral_limit_rad, 1e-12);
}

}  // namespace
}  // namespace blf
