// Attitude setpoint extraction (29)-(30) and the AMFC attitude law (33).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "control/amfc_attitude.hpp"
#include "control/attitude_extraction.hpp"
#include "model/rotation.hpp"

namespace blf {
namespace {

constexpr double kPi = std::numbers::pi;

// f R(phi_d, theta_d, psi_d) e3 through (3a): the force the setpoint would produce.
Vec3 force_of(const AttitudeSetpoint& sp) {
  return sp.thrust_N * rotation_from_euler(sp.euler_rad).col(2);
}

TEST(ExtractAttitude, ReproducesControlForceWithoutLimits) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> h(-30.0, 30.0), v(0.1, 40.0), yaw(-kPi, kPi);
  for (int i = 0; i < 500; ++i) {
    const Vec3 u(h(rng), h(rng), v(rng));
    const double psi = yaw(rng);
    const AttitudeSetpoint sp = extract_attitude({}, u, psi);
    EXPECT_NEAR(sp.thrust_N, u.norm(), 1e-12 * u.norm());  // (29)
    EXPECT_LT((force_of(sp) - u).norm(), 1e-10 * u.norm()) << u.transpose() << " psi " << psi;
    EXPECT_EQ(sp.euler_rad[2], psi);
    EXPECT_FALSE(sp.u3_floor_active);
    EXPECT_FALSE(sp.tilt_limit_active);
  }
}

TEST(ExtractAttitude, HandValues) {
  // u = f [sin(theta), 0, cos(theta)] at yaw 0 is a pure pitch; at yaw 90 deg a pure roll.
  const AttitudeSetpoint pitch = extract_attitude({}, {3.0, 0.0, 4.0}, 0.0);
  EXPECT_NEAR(pitch.thrust_N, 5.0, 1e-14);
  EXPECT_NEAR(pitch.euler_rad[0], 0.0, 1e-14);
  EXPECT_NEAR(pitch.euler_rad[1], std::atan2(3.0, 4.0), 1e-14);
  const AttitudeSetpoint roll = extract_attitude({}, {3.0, 0.0, 4.0}, kPi / 2.0);
  EXPECT_NEAR(roll.euler_rad[0], std::asin(0.6), 1e-14);  // (30a): S_psi u1 / f
  EXPECT_NEAR(roll.euler_rad[1], 0.0, 1e-14);
  const AttitudeSetpoint level = extract_attitude({}, {0.0, 0.0, 19.62}, 0.4);
  EXPECT_NEAR(level.thrust_N, 19.62, 1e-14);
  EXPECT_NEAR(level.euler_rad.head<2>().norm(), 0.0, 1e-14);
}

TEST(ExtractAttitude, PrintedFormulaFlipsPitchWhenU3Negative) {
  // docs/fixes.md, fix 1: with u3 < 0, tan^-1 in (30b) (not atan2) returns theta_d of the wrong
  // sign; the resulting thrust points up and its horizontal part is reversed.
  const Vec3 u(3.0, 0.0, -4.0);
  const AttitudeSetpoint sp = extract_attitude({}, u, 0.0);  // no limits: paper as printed
  EXPECT_NEAR(sp.thrust_N, 5.0, 1e-14);
  EXPECT_NEAR(sp.euler_rad[1], std::atan(3.0 / -4.0), 1e-14);
  EXPECT_LT(sp.euler_rad[1], 0.0);  // u1 > 0 asks for positive pitch
  EXPECT_LT((force_of(sp) - Vec3(-3.0, 0.0, 4.0)).norm(), 1e-12);
  EXPECT_GT((force_of(sp) - u).norm(), 1.0);
}

TEST(ExtractAttitude, U3FloorAndTiltLimit) {
  const double mg = 2.0 * 9.81;
  ExtractionParams p;
  p.u3_min_N = 0.2 * mg;
  p.tilt_limit_rad = 60.0 * kPi / 180.0;

  const AttitudeSetpoint floor = extract_attitude(p, {1.0, -2.0, -5.0}, 0.3);
  EXPECT_TRUE(floor.u3_floor_active);
  EXPECT_FALSE(floor.tilt_limit_active);  // |(1,-2)| = 2.24 < 3.924 tan 60 = 6.80
  EXPECT_LT((force_of(floor) - Vec3(1.0, -2.0, 0.2 * mg)).norm(), 1e-12);

  const AttitudeSetpoint tilt = extract_attitude(p, {10.0, 5.0, 5.0}, -0.7);
  EXPECT_FALSE(tilt.u3_floor_active);
  EXPECT_TRUE(tilt.tilt_limit_active);
  EXPECT_NEAR(tilt_angle(tilt.euler_rad), p.tilt_limit_rad, 1e-12);
  const double hor = 5.0 * std::tan(p.tilt_limit_rad) / std::hypot(10.0, 5.0);  // 8.66 / 11.18
  EXPECT_LT((force_of(tilt) - Vec3(10.0 * hor, 5.0 * hor, 5.0)).norm(), 1e-12);

  const AttitudeSetpoint both = extract_attitude(p, {20.0, 0.0, -1.0}, 0.0);
  EXPECT_TRUE(both.u3_floor_active);
  EXPECT_TRUE(both.tilt_limit_active);
  EXPECT_NEAR(force_of(both).z(), 0.2 * mg, 1e-12);
  EXPECT_NEAR(both.euler_rad[1], p.tilt_limit_rad, 1e-12);  // positive pitch: not flipped

  const AttitudeSetpoint none = extract_attitude(p, {1.0, 1.0, mg}, 0.0);
  EXPECT_FALSE(none.u3_floor_active);
  EXPECT_FALSE(none.tilt_limit_active);

  std::mt19937_64 rng(22);
  std::uniform_real_distribution<double> u(-40.0, 40.0), yaw(-kPi, kPi);
  for (int i = 0; i < 500; ++i) {
    const Vec3 uu(u(rng), u(rng), u(rng));
    const AttitudeSetpoint sp = extract_attitude(p, uu, yaw(rng));
    EXPECT_LE(tilt_angle(sp.euler_rad), p.tilt_limit_rad + 1e-12);
    EXPECT_GE(force_of(sp).z(), p.u3_min_N - 1e-9);
    EXPECT_EQ(sp.u3_floor_active, uu.z() < p.u3_min_N);
    // The horizontal direction of u is kept (the limit only scales it).
    EXPECT_NEAR(force_of(sp).x() * uu.y(), force_of(sp).y() * uu.x(), 1e-9 * uu.squaredNorm());
    EXPECT_GE(force_of(sp).head<2>().dot(uu.head<2>()), 0.0);
  }
}

// Phi_dot = R_q^{-1} omega with R_q of (3b) typed in by hand, solved by LU.
Vec3 euler_rate_by_hand(const Vec3& e, const Vec3& w) {
  Mat3 rq;
  rq << 1.0, 0.0, -std::sin(e[1]), 0.0, std::cos(e[0]), std::cos(e[1]) * std::sin(e[0]), 0.0,
      -std::sin(e[0]), std::cos(e[1]) * std::cos(e[0]);
  return rq.partialPivLu().solve(w);
}

class AmfcHand : public ::testing::Test {
 protected:
  AmfcParams params;  // Q = 0.01 I, gamma1 = 1e3, gamma2 = 1, beta = 1, K_p = 20
  const double dt = 1e-3;
  const Vec3 sp{0.1, -0.2, 0.3}, euler{0.05, 0.1, -0.2}, rate{0.3, -0.2, 0.1};
  const double q = 0.01, p0 = std::sqrt(2.0 * 0.01);
};

TEST_F(AmfcHand, FirstTwoTorquesFromPrintedFormula) {
  AmfcAttitudeController c(params);
  const Vec3 phi_dot = euler_rate_by_hand(euler, rate);
  const Vec3 e = 20.0 * (sp - euler) - phi_dot;
  // Step 1: zeta = 0, G_hat = 0, v_hat = 0, P = sqrt(2Q), Phi_ddot_d = 0:
  // tau = (I + 2 P^-1 Q) sigma - P sigma / 4 with sigma = e.
  const Vec3 tau1 = c.update(dt, sp, euler, rate);
  EXPECT_LT((tau1 - (1.0 + 2.0 * q / p0 - p0 / 4.0) * e).norm(), 1e-12);
  EXPECT_LT((c.diagnostics().rate_error - e).norm(), 1e-12);
  EXPECT_LT((c.diagnostics().p_diag - Vec3::Constant(p0)).norm(), 1e-15);

  // Step 2, same inputs. Over dt: zeta = e dt; P stays at its equilibrium; the leaky laws of (33)
  // with the drive held have the exact solution x = x_inf (1 - exp(-beta gamma dt)).
  const Vec3 zeta = e * dt;
  const Vec3 g_hat = -p0 * e * (1.0 - std::exp(-1e3 * dt));
  const Vec3 v_hat = (-p0 * e.cwiseProduct(phi_dot - e)) * (1.0 - std::exp(-dt));
  const Vec3 sigma = e + zeta;
  const Vec3 gain = Vec3::Constant(1.0 + 2.0 * q / p0) + v_hat;
  const Vec3 tau2_hand =
      -v_hat.cwiseProduct(phi_dot) - g_hat - zeta + gain.cwiseProduct(sigma) - 0.25 * p0 * sigma;
  const Vec3 tau2 = c.update(dt, sp, euler, rate);
  EXPECT_LT((c.diagnostics().g_hat - g_hat).norm(), 1e-12);
  EXPECT_LT((c.diagnostics().v_hat - v_hat).norm(), 1e-12);
  EXPECT_LT((c.diagnostics().sigma - sigma).norm(), 1e-12);
  EXPECT_LT((tau2 - tau2_hand).norm(), 1e-10);
}

TEST_F(AmfcHand, AngleErrorIsWrapped) {
  AmfcAttitudeController c(params);
  // Yaw setpoint pi - 0.05 seen from -pi + 0.05: the short way is -0.1 rad.
  const Vec3 tau = c.update(dt, {0.0, 0.0, kPi - 0.05}, {0.0, 0.0, -kPi + 0.05}, Vec3::Zero());
  EXPECT_NEAR(tau[2], (1.0 + 2.0 * q / p0 - p0 / 4.0) * 20.0 * -0.1, 1e-12);
}

TEST_F(AmfcHand, NoFeedforwardIgnoresPreviousSetpoint) {
  ASSERT_FALSE(params.euler_accel_feedforward);
  const Vec3 tau_fresh = AmfcAttitudeController(params).update(dt, sp, euler, rate);
  // A first call with zero error (setpoint = attitude, no rate) leaves the adaptive states as
  // they are, whatever that setpoint was.
  for (const Vec3& prev : {Vec3(0.5, -0.4, 2.0), Vec3(-0.3, 0.2, -1.0)}) {
    AmfcAttitudeController c(params);
    c.update(dt, prev, prev, Vec3::Zero());
    EXPECT_LT((c.update(dt, sp, euler, rate) - tau_fresh).norm(), 1e-12);
  }
}

TEST_F(AmfcHand, FeedforwardAddsRateStepOverDt) {
  AmfcParams ff = params;
  ff.euler_accel_feedforward = true;
  // Setpoint step of 0.1 rad in roll between two calls at rest: delta Phi_dot_d = 20 * 0.1.
  AmfcAttitudeController with(ff), without(params);
  EXPECT_LT(with.update(dt, Vec3::Zero(), Vec3::Zero(), Vec3::Zero()).norm(), 1e-15);
  without.update(dt, Vec3::Zero(), Vec3::Zero(), Vec3::Zero());
  const Vec3 step(0.1, 0.0, 0.0);
  const Vec3 t_with = with.update(dt, step, Vec3::Zero(), Vec3::Zero());
  const Vec3 t_without = without.update(dt, step, Vec3::Zero(), Vec3::Zero());
  EXPECT_NEAR(t_without[0], (1.0 + 2.0 * q / p0 - p0 / 4.0) * 2.0, 1e-9);
  EXPECT_NEAR(t_with[0] - t_without[0], 2.0 / dt, 1e-9);
  EXPECT_NEAR(t_with[1], 0.0, 1e-12);

  // General case, both controllers fed the same sequence: the states do not depend on the
  // feed-forward, so the torques differ by exactly (Phi_dot_d(k) - Phi_dot_d(k-1)) / dt.
  AmfcAttitudeController a(ff), b(params);
  const Vec3 e1(0.02, 0.01, -0.03), r1(0.1, 0.0, -0.1);
  EXPECT_LT((a.update(dt, sp, e1, r1) - b.update(dt, sp, e1, r1)).norm(), 1e-15);
  const Vec3 sp2 = sp + Vec3(0.01, -0.02, 0.005), e2(0.03, 0.0, -0.02);
  const Vec3 diff = a.update(dt, sp2, e2, r1) - b.update(dt, sp2, e2, r1);
  EXPECT_LT((diff - 20.0 * ((sp2 - e2) - (sp - e1)) / dt).norm(), 1e-8);
}

// The model AMFC assumes: Phi_ddot = tau per axis (unit input gain, A = 0, G = 0), from a
// 0.2 rad error. Returns the largest angle error over [t_from, t_to] s.
double double_integrator_error(const AmfcParams& params, double t_from, double t_to) {
  AmfcAttitudeController c(params);
  const Vec3 target(0.2, -0.2, 0.2);
  Vec3 phi = Vec3::Zero(), phi_dot = Vec3::Zero();
  const double dt = 1e-3;
  double worst = 0.0;
  for (int k = 1; k * dt <= t_to + 1e-9; ++k) {
    const Vec3 tau = c.update(dt, target, phi, body_rate_matrix(phi) * phi_dot);
    phi += phi_dot * dt + 0.5 * tau * dt * dt;  // exact for tau held over dt
    phi_dot += tau * dt;
    if (!phi.allFinite()) return 1e9;
    if (k * dt >= t_from) worst = std::max(worst, (target - phi).cwiseAbs().maxCoeff());
  }
  return worst;
}

TEST(Amfc, RegulatesUnitGainDoubleIntegrator) {
  // With Q = I the rate loop gain is ~3.5 (1 + 2Q/P + 3P/4 once G_hat has settled to -P sigma):
  // the error is below 1e-2 and stays there from 2 s to 3 s.
  AmfcParams p;
  p.q_diag = Vec3::Ones();
  EXPECT_LT(double_integrator_error(p, 2.0, 3.0), 1e-2);
}

TEST(Amfc, PaperGainsOnUnitGainDoubleIntegratorAreLightlyDamped) {
  // Q = 0.01 I, K_p = 20 (Section 4): linearised, the rate loop gain is ~1.25, so the Euler loop
  // has omega_n ~ 5 rad/s and damping ~0.125 (envelope ~0.2 exp(-0.6 t)). It converges, but
  // reaches 1e-2 only after ~4.5 s: the 3 s target needs the stiffer Q above.
  const AmfcParams p;
  EXPECT_LT(double_integrator_error(p, 2.5, 3.0), 0.05);
  EXPECT_LT(double_integrator_error(p, 5.0, 6.0), 1e-2);
}

}  // namespace
}  // namespace blf
