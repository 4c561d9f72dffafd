// Mixer: inverse of eq. (1), with the saturation priority thrust > roll/pitch > yaw.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>

#include "control/mixer.hpp"

namespace blf {
namespace {

constexpr double kMaxSpeed = 1000.0;  // omega_max^2 = 1e6; f_max = 4 k_l 1e6 = 40 N
constexpr double kSqMax = kMaxSpeed * kMaxSpeed;

RotorGeometry limited() {
  RotorGeometry g;  // L = 0.1, k_l = 1e-5, k_d = 1e-7
  g.max_speed_rad_s = kMaxSpeed;
  return g;
}

// [f, tau] through eq. (1), from the squared speeds written by hand (not allocation_matrix).
Vec4 eq1(const RotorGeometry& g, const Vec4& sq) {
  const double kl = g.lift_coeff, l = g.arm_length_m, kd = g.drag_torque_coeff;
  return {kl * sq.sum(), kl * l * (sq[2] - sq[0]), kl * l * (sq[3] - sq[1]),
          kd * (sq[0] - sq[1] + sq[2] - sq[3])};
}

Vec4 signed_squares(const Vec4& w) {
  return w.cwiseProduct(w.cwiseAbs());
}

Vec4 as_vec(const Wrench& w) {
  return {w.thrust_N, w.torque_N_m[0], w.torque_N_m[1], w.torque_N_m[2]};
}

// Per-component tolerance: 1e-9 relative to the wrench scale.
void expect_wrench_near(const Vec4& got, const Vec4& want, const char* what) {
  const Vec4 scale(1.0, 1e-2, 1e-2, 1e-4);
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(got[k], want[k], 1e-9 * scale[k]) << what << " k=" << k;
}

void expect_speeds_in_range(const MixerOutput& out) {
  for (int k = 0; k < 4; ++k) {
    EXPECT_GE(out.rotor_speed_rad_s[k], 0.0);
    EXPECT_LE(out.rotor_speed_rad_s[k], kMaxSpeed * (1.0 + 1e-12));
  }
}

TEST(Mixer, IdealRoundTripAnyDemand) {
  RotorGeometry g;
  g.actuator = ActuatorModel::kIdeal;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> f(-10.0, 60.0), t(-2.0, 2.0), y(-0.5, 0.5);
  for (int i = 0; i < 500; ++i) {
    const Wrench want{f(rng), {t(rng), t(rng), y(rng)}};
    const MixerOutput out = mix(g, want);
    expect_wrench_near(eq1(g, signed_squares(out.rotor_speed_rad_s)), as_vec(want), "ideal");
    expect_wrench_near(as_vec(out.achieved), as_vec(want), "ideal achieved");
    EXPECT_FALSE(out.saturated);
  }
}

TEST(Mixer, IdealReproducesNegativeSquares) {
  RotorGeometry g;
  g.actuator = ActuatorModel::kIdeal;
  // Hand inverse of (1): w1^2 = f/4kl - tau1/2klL + tau3/4kd, ... With f = 0, tau1 = 0.5:
  // w1^2 = -0.5 / 2e-6 = -2.5e5, w3^2 = +2.5e5, w2^2 = w4^2 = 0.
  const MixerOutput out = mix(g, {0.0, {0.5, 0.0, 0.0}});
  const Vec4 sq = signed_squares(out.rotor_speed_rad_s);
  EXPECT_NEAR(sq[0], -2.5e5, 1e-6);
  EXPECT_NEAR(sq[1], 0.0, 1e-6);
  EXPECT_NEAR(sq[2], 2.5e5, 1e-6);
  EXPECT_NEAR(sq[3], 0.0, 1e-6);
  EXPECT_LT(out.rotor_speed_rad_s[0], 0.0);
  // The plant's ideal model (signed squares) then produces exactly the demand.
  const Wrench w = wrench_from_rotor_speeds(g, out.rotor_speed_rad_s);
  EXPECT_NEAR(w.thrust_N, 0.0, 1e-12);
  EXPECT_NEAR(w.torque_N_m[0], 0.5, 1e-12);
  EXPECT_NEAR(w.torque_N_m[1], 0.0, 1e-12);
  EXPECT_NEAR(w.torque_N_m[2], 0.0, 1e-14);
}

// Feasible demands are generated as (1) applied to squared speeds in [0, omega_max^2]: the
// rotors can produce them, so the mixer must return them unchanged and unsaturated.
void rotor_round_trip(const RotorGeometry& g, double sq_hi, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, sq_hi);
  int failures = 0;
  const int n = 500;
  for (int i = 0; i < n; ++i) {
    const Vec4 sq(u(rng), u(rng), u(rng), u(rng));
    const Vec4 want = eq1(g, sq);
    const MixerOutput out = mix(g, {want[0], want.tail<3>()});
    const Vec4 got = eq1(g, out.rotor_speed_rad_s.cwiseAbs2());
    const bool ok = (got - want).cwiseAbs().maxCoeff() < 1e-9 && !out.saturated;
    if (!ok && failures++ == 0) {
      ADD_FAILURE() << "feasible demand changed: want " << want.transpose() << " got "
                    << got.transpose() << " saturated=" << out.saturated
                    << " (omega^2 = " << sq.transpose() << ")";
    }
    expect_wrench_near(as_vec(out.achieved), got, "achieved field");
    if (g.max_speed_rad_s > 0.0) expect_speeds_in_range(out);
  }
  EXPECT_EQ(failures, 0) << "of " << n << " feasible demands";
}

TEST(Mixer, RotorRoundTripFeasibleDemandsLimited) {
  rotor_round_trip(limited(), kSqMax, 12);
}

TEST(Mixer, RotorRoundTripFeasibleDemandsUnlimited) {
  rotor_round_trip(RotorGeometry{}, 2e6, 13);
}

TEST(Mixer, FeasibleDemandThatNeedsYawIsNotReduced) {
  // omega^2 = [3e3, 2e3, 3.3e4, 2e3] is feasible: f = 0.4 N, tau1 = 0.03, tau2 = 0, tau3 = 3.2e-3.
  // Roll alone (without the yaw) would drive omega_1^2 to -5e3, but the full demand is feasible.
  // Fails against mixer.cpp as written: s_rp is computed before the yaw is added (line 45), so
  // roll is cut to 0.02 N m and the output flagged saturated.
  const RotorGeometry g = limited();
  const Vec4 want = eq1(g, {3e3, 2e3, 3.3e4, 2e3});
  const MixerOutput out = mix(g, {want[0], want.tail<3>()});
  expect_wrench_near(as_vec(out.achieved), want, "needs yaw");
  EXPECT_FALSE(out.saturated);
}

TEST(Mixer, OnlyYawInfeasibleKeepsThrustRollPitch) {
  const RotorGeometry g = limited();
  const double f = 19.62, t1 = 0.1, t2 = -0.05, t3 = 0.3;
  const MixerOutput out = mix(g, {f, {t1, t2, t3}});
  // By hand: a = f/4kl = 490500, b = t1/2klL = 5e4, c = t2/2klL = -2.5e4.
  const Vec4 rp(490500 - 5e4, 490500 + 2.5e4, 490500 + 5e4, 490500 - 2.5e4);
  // Yaw adds +y on rotors 1, 3 and -y on 2, 4: the largest feasible y.
  const double y = std::min(kSqMax - std::max(rp[0], rp[2]), std::min(rp[1], rp[3]));
  EXPECT_NEAR(y, 459500.0, 1e-6);
  EXPECT_LT(4.0 * g.drag_torque_coeff * y, t3);
  expect_wrench_near(as_vec(out.achieved), {f, t1, t2, 4.0 * g.drag_torque_coeff * y}, "yaw");
  expect_wrench_near(eq1(g, out.rotor_speed_rad_s.cwiseAbs2()), as_vec(out.achieved), "yaw");
  EXPECT_TRUE(out.saturated);
  expect_speeds_in_range(out);
  EXPECT_NEAR(out.rotor_speed_rad_s.maxCoeff(), kMaxSpeed, 1e-9);  // one rotor at the limit
}

TEST(Mixer, RollPitchInfeasibleKeepsThrustAndDropsYawFirst) {
  const RotorGeometry g = limited();
  const double f = 19.62;
  // b = 1e6, c = 5e5: rotor 1 (a - s b >= 0) limits the common factor to s = 0.4905.
  // Yaw < 0 would push rotor 1 (then at 0) negative, so it is dropped entirely.
  const MixerOutput out = mix(g, {f, {2.0, 1.0, -0.01}});
  const double s = 490500.0 / 1e6;
  expect_wrench_near(as_vec(out.achieved), {f, 2.0 * s, 1.0 * s, 0.0}, "roll/pitch");
  expect_wrench_near(eq1(g, out.rotor_speed_rad_s.cwiseAbs2()), as_vec(out.achieved), "rp");
  EXPECT_NEAR(out.rotor_speed_rad_s[0], 0.0, 1e-6);
  EXPECT_TRUE(out.saturated);
  expect_speeds_in_range(out);
}

TEST(Mixer, ThrustBeyondLimitsIsClamped) {
  const RotorGeometry g = limited();
  const MixerOutput high = mix(g, {55.0, {0.1, 0.1, 0.01}});
  expect_wrench_near(as_vec(high.achieved), {40.0, 0.0, 0.0, 0.0}, "f > f_max");
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(high.rotor_speed_rad_s[k], kMaxSpeed, 1e-9);
  EXPECT_TRUE(high.saturated);
  const MixerOutput low = mix(g, {-3.0, {0.0, 0.0, 0.0}});
  EXPECT_LT(low.rotor_speed_rad_s.norm(), 1e-12);
  EXPECT_TRUE(low.saturated);
  const MixerOutput hover = mix(g, {19.62, Vec3::Zero()});
  EXPECT_FALSE(hover.saturated);
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(hover.rotor_speed_rad_s[k], std::sqrt(490500.0), 1e-9);
}

TEST(Mixer, RandomInfeasibleDemandsRespectPriority) {
  const RotorGeometry g = limited();
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<double> f(0.0, 40.0), t(-3.0, 3.0), y(-0.5, 0.5);
  for (int i = 0; i < 500; ++i) {
    const Wrench want{f(rng), {t(rng), t(rng), y(rng)}};
    const MixerOutput out = mix(g, want);
    expect_speeds_in_range(out);
    const Vec4 got = eq1(g, out.rotor_speed_rad_s.cwiseAbs2());
    EXPECT_NEAR(got[0], want.thrust_N, 1e-9) << "thrust has priority";
    // Roll/pitch keep their direction (common factor), every axis is reduced, never flipped.
    EXPECT_NEAR(got[1] * want.torque_N_m[1], got[2] * want.torque_N_m[0], 1e-9);
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(got[k + 1] * want.torque_N_m[k], -1e-12);
      EXPECT_LE(std::abs(got[k + 1]), std::abs(want.torque_N_m[k]) + 1e-9);
    }
    const bool reduced = (got - as_vec(want)).cwiseAbs().maxCoeff() > 1e-9;
    EXPECT_EQ(out.saturated, reduced);
  }
}

}  // namespace
}  // namespace blf
