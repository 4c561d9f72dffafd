// Scaling function (5)-(6), Lemma 3, erf^-1 and the chance-constrained radius (Prop. 1 with
// the unit correction of docs/fixes.md), and the waypoint sequence of Remark 1.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <vector>

#include "control/chance_radius.hpp"
#include "control/scaling.hpp"
#include "control/waypoints.hpp"

namespace blf {
namespace {

TEST(Scaling, HandValuesAndContinuity) {
  const double ts = 0.5;
  EXPECT_EQ(scaling(0.0, ts), 0.0);
  EXPECT_NEAR(scaling(0.25, ts), 1.0 - 0.125, 1e-15);      // 1 - (1 - 0.5)^3
  EXPECT_NEAR(scaling_rate(0.25, ts), 6.0 * 0.25, 1e-14);  // 3/T_s (1 - 0.5)^2
  EXPECT_NEAR(scaling_rate(0.0, ts), 3.0 / ts, 1e-14);
  EXPECT_EQ(scaling(ts, ts), 1.0);
  EXPECT_EQ(scaling(3.0, ts), 1.0);
  EXPECT_EQ(scaling_rate(ts, ts), 0.0);
  EXPECT_NEAR(scaling(ts - 1e-9, ts), 1.0, 1e-12);       // continuous at T_s ...
  EXPECT_NEAR(scaling_rate(ts - 1e-9, ts), 0.0, 1e-12);  // ... and so is its rate
  EXPECT_EQ(scaling(0.1, 0.0), 1.0);                     // T_s <= 0: already scaled
  EXPECT_EQ(scaling_rate(0.1, 0.0), 0.0);
}

TEST(Scaling, RangeMonotoneAndRateMatchesFiniteDifferences) {
  for (double ts : {0.1, 0.5, 2.0}) {
    double prev = -1.0;
    for (int k = -10; k <= 300; ++k) {
      const double t = k * ts / 200.0;
      const double v = scaling(t, ts);
      EXPECT_GE(v, 0.0);
      EXPECT_LE(v, 1.0);
      if (k >= 0 && t < ts) {
        EXPECT_GT(v, prev) << "t=" << t;
        prev = v;
      }
      if (k > 0 && t < ts - 1e-6) {
        const double h = 1e-7 * ts;
        const double fd = (scaling(t + h, ts) - scaling(t - h, ts)) / (2.0 * h);
        EXPECT_NEAR(scaling_rate(t, ts), fd, 1e-6 / ts) << "t=" << t;
      }
    }
  }
}

TEST(Lemma3, BoundAndMaximiser) {
  const double c_bar = std::sqrt(0.5 * (5.0 * std::sqrt(5.0) - 11.0));
  EXPECT_NEAR(c_bar, 0.300283106000777607887, 1e-15);
  auto gap = [](double chi, double kappa) {
    return std::abs(chi) - chi * chi / std::sqrt(chi * chi + kappa * kappa);
  };
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> log_k(-3.0, 3.0), ratio(-20.0, 20.0);
  for (int i = 0; i < 20000; ++i) {
    const double kappa = std::pow(10.0, log_k(rng)), chi = ratio(rng) * kappa;
    const double g = gap(chi, kappa);
    EXPECT_GE(g, 0.0);
    EXPECT_LT(g, c_bar * kappa * (1.0 + 1e-12));
  }
  for (double kappa : {1e-3, 0.7, 5.0}) {
    const double chi_star = kappa * std::sqrt((std::sqrt(5.0) - 1.0) / 2.0);
    EXPECT_NEAR(gap(chi_star, kappa) / kappa, c_bar, 1e-6 * c_bar);
    EXPECT_NEAR(gap(-chi_star, kappa) / kappa, c_bar, 1e-6 * c_bar);
    for (double f : {0.9, 0.99, 1.01, 1.1})
      EXPECT_LT(gap(f * chi_star, kappa), gap(chi_star, kappa));
  }
}

TEST(Erfinv, KnownValuesAndRoundTrip) {
  // Reference values from mpmath (30 digits).
  EXPECT_NEAR(erfinv(0.5), 0.4769362762044699, 1e-15);
  EXPECT_NEAR(erfinv(0.9), 1.1630871536766741, 1e-14);
  EXPECT_NEAR(erfinv(0.999), 2.3267537655135247, 1e-12);
  EXPECT_NEAR(erfinv(0.999999), 3.4589107372795000, 1e-9);
  EXPECT_NEAR(erfinv(0.98), 1.6449763571331871, 1e-13);
  EXPECT_NEAR(erfinv(1e-6), 8.8622692545299003e-7, 1e-20);
  EXPECT_EQ(erfinv(0.0), 0.0);
  EXPECT_NEAR(erfinv(-0.9), -erfinv(0.9), 1e-15);
  for (int k = -2000; k <= 2000; ++k) {
    const double y = 0.999999 * k / 2000.0;
    EXPECT_NEAR(std::erf(erfinv(y)), y, 4e-16) << y;
  }
  EXPECT_THROW(erfinv(1.0), std::domain_error);
  EXPECT_THROW(erfinv(-1.0), std::domain_error);
  EXPECT_THROW(erfinv(std::nan("")), std::domain_error);
}

TEST(ChanceRadius, HandValues) {
  const Mat3 om = inflated_ellipsoid_shape({2.0, 1.0, 0.5}, 0.25);
  EXPECT_LT(
      (om - Vec3(1.0 / 5.0625, 1.0 / 1.5625, 1.0 / 0.5625).asDiagonal().toDenseMatrix()).norm(),
      1e-15);
  // Sphere a = 1, R_r = 0.5, Sigma + Sigma_io = 0.09 I: Sigma_tilde = 0.09/1.5^2 I, so
  // R = 1.5 (1 + sqrt(2) 0.2 erfinv(0.9)) = 1.5 + 0.3 * 1.6448536269514722 (z_0.95).
  const double r = chance_constrained_radius(Vec3::Ones(), 0.5, 0.04 * Mat3::Identity(),
                                             0.05 * Mat3::Identity(), 0.05);
  EXPECT_NEAR(r, 1.5 + 0.3 * 1.6448536269514722, 1e-12);
  // Ellipsoid (2, 1, 0.5) + 0.25, Sigma + Sigma_io = diag(0.1, 0.02, 0.05): Sigma_tilde =
  // diag(0.1/5.0625, 0.02/1.5625, 0.05/0.5625), lambda_max = 0.05/0.5625 (z axis);
  // delta = 0.01: erfinv(0.98) = 1.6449763571331871.
  const double r2 =
      chance_constrained_radius({2.0, 1.0, 0.5}, 0.25, Vec3(0.06, 0.01, 0.02).asDiagonal(),
                                Vec3(0.04, 0.01, 0.03).asDiagonal(), 0.01);
  EXPECT_NEAR(r2, 2.25 * (1.0 + std::sqrt(2.0 * 0.05 / 0.5625) * 1.6449763571331871), 1e-12);
  // Full covariance on a sphere: lambda_max(Sigma_tilde) = lambda_max(Sigma) / A^2.
  const Mat3 rot = Eigen::AngleAxisd(0.7, Vec3(1.0, 2.0, -1.0).normalized()).toRotationMatrix();
  const Mat3 full = rot * Vec3(0.16, 0.01, 0.04).asDiagonal() * rot.transpose();
  const double r3 = chance_constrained_radius(Vec3::Ones(), 1.0, full, Mat3::Zero(), 0.05);
  EXPECT_NEAR(r3, 2.0 + 0.4 * 1.6448536269514722, 1e-12);
  EXPECT_NEAR(chance_constrained_radius(Vec3::Ones(), 1.0, Mat3::Zero(), Mat3::Zero(), 0.2), 2.0,
              1e-15);
  EXPECT_THROW(chance_constrained_radius(Vec3::Ones(), 1.0, full, full, 0.5), std::domain_error);
  EXPECT_THROW(chance_constrained_radius(Vec3::Ones(), 1.0, full, full, 0.0), std::domain_error);
}

// Pr{x1 in C}: x1 ~ N(mean_offset, sigma), x_o ~ N(0, sigma_o), C = (x1-xo)^T Omega (x1-xo) <= 1.
double collision_probability(const Vec3& semi_axes, double rr, const Mat3& sigma,
                             const Mat3& sigma_o, const Vec3& mean_offset, int n,
                             std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> z(0.0, 1.0);
  const Mat3 l1 = sigma.llt().matrixL(), lo = sigma_o.llt().matrixL();
  const Vec3 inflated = semi_axes.array() + rr;  // Omega by hand
  const Vec3 w = inflated.array().square().inverse();
  int inside = 0;
  for (int i = 0; i < n; ++i) {
    const Vec3 z1(z(rng), z(rng), z(rng)), zo(z(rng), z(rng), z(rng));
    const Vec3 d = mean_offset + l1 * z1 - lo * zo;
    if (d.cwiseAbs2().dot(w) <= 1.0) ++inside;
  }
  return static_cast<double>(inside) / n;
}

struct McCase {
  Vec3 semi_axes;
  double rr;
  Mat3 sigma, sigma_o;
  double delta;
};

TEST(ChanceRadius, MonteCarloCollisionProbabilityAtRadius) {
  const int n = 200000;
  const Mat3 rot = Eigen::AngleAxisd(0.5, Vec3(0.3, -1.0, 0.4).normalized()).toRotationMatrix();
  const McCase cases[] = {
      {Vec3::Ones(), 0.5, 0.04 * Mat3::Identity(), 0.05 * Mat3::Identity(), 0.05},
      {Vec3::Ones(), 0.5, 0.04 * Mat3::Identity(), 0.05 * Mat3::Identity(), 0.2},
      {{2.0, 1.0, 0.5},
       0.25,
       Vec3(0.3, 0.02, 0.01).asDiagonal(),
       Vec3(0.2, 0.01, 0.02).asDiagonal(),
       0.05},
      {{2.0, 1.0, 0.5},
       0.25,
       rot * Vec3(0.2, 0.05, 0.02).asDiagonal() * rot.transpose(),
       Vec3(0.05, 0.1, 0.03).asDiagonal(),
       0.1},
      {{3.0, 0.5, 0.5}, 0.2, Vec3(0.5, 0.01, 0.01).asDiagonal(), Mat3::Zero(), 0.02},
  };
  const Vec3 dirs[] = {Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ(),
                       Vec3(1.0, 1.0, 1.0).normalized(), Vec3(-0.3, 0.8, -0.5).normalized()};
  std::uint64_t seed = 100;
  for (const McCase& c : cases) {
    const double r = chance_constrained_radius(c.semi_axes, c.rr, c.sigma, c.sigma_o, c.delta);
    const double bound = c.delta + 3.0 * std::sqrt(c.delta * (1.0 - c.delta) / n);
    for (const Vec3& dir : dirs) {  // UnitX is the largest semi-axis in every case
      const double p = collision_probability(c.semi_axes, c.rr, c.sigma, c.sigma_o, r * dir,
                                             dir == Vec3::UnitX() ? n : n / 4, ++seed);
      EXPECT_LE(p, bound) << "delta " << c.delta << " R " << r << " dir " << dir.transpose();
    }
  }
}

TEST(ChanceRadius, MonteCarloHasTeeth) {
  // Isotropic case at the inflated surface (no uncertainty term): about half the samples
  // collide. At the radius printed in the paper (||Omega^0.5|| (...), 1/m) the mean is inside C.
  const Mat3 s = 0.04 * Mat3::Identity(), so = 0.05 * Mat3::Identity();
  const int n = 50000;
  EXPECT_GT(collision_probability(Vec3::Ones(), 0.5, s, so, {1.5, 0.0, 0.0}, n, 7), 0.2);
  const double printed = (1.0 / 1.5) * (1.0 + std::sqrt(2.0 * 0.09 / 2.25) * erfinv(0.9));
  EXPECT_LT(printed, 1.5);
  EXPECT_GT(collision_probability(Vec3::Ones(), 0.5, s, so, {printed, 0.0, 0.0}, n, 8), 0.9);
}

TEST(Waypoints, AdvancesWithinToleranceAndHoldsLast) {
  const std::vector<Vec3> wps = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {1, 1, 1}};
  WaypointSequence seq(wps, 0.1);
  EXPECT_EQ(seq.index(), 0u);
  EXPECT_EQ(seq.update({5.0, 5.0, 5.0}), wps[0]);   // far: hold the first
  EXPECT_EQ(seq.update({0.11, 0.0, 0.0}), wps[0]);  // just outside the tolerance
  EXPECT_EQ(seq.update({0.05, 0.05, 0.0}), wps[1]);
  EXPECT_EQ(seq.index(), 1u);
  EXPECT_EQ(seq.target(), wps[1]);
  EXPECT_FALSE(seq.at_last());
  EXPECT_EQ(seq.update({0.0, 0.0, 0.0}), wps[1]);  // never goes back
  EXPECT_EQ(seq.update({1.0, 0.02, 0.0}), wps[2]);
  EXPECT_EQ(seq.update({1.0, 1.0, 0.05}), wps[3]);
  EXPECT_TRUE(seq.at_last());
  EXPECT_EQ(seq.update(wps[3]), wps[3]);  // the last one is held, reached or not
  EXPECT_EQ(seq.update({9.0, 9.0, 9.0}), wps[3]);
  EXPECT_EQ(seq.index(), 3u);
}

TEST(Waypoints, SkipsSeveralAtOnceAndThrowsOnEmpty) {
  const std::vector<Vec3> wps = {{0, 0, 0}, {0.02, 0, 0}, {0, 0.03, 0}, {5, 0, 0}, {6, 0, 0}};
  WaypointSequence seq(wps, 0.1);
  EXPECT_EQ(seq.update(Vec3::Zero()), wps[3]);  // 0, 1 and 2 are all reached
  EXPECT_EQ(seq.index(), 3u);
  WaypointSequence close({{0, 0, 0}, {0.01, 0, 0}, {0, 0.01, 0}}, 0.5);
  EXPECT_EQ(close.update(Vec3::Zero()), Vec3(0, 0.01, 0));  // stops at the last
  EXPECT_TRUE(close.at_last());
  WaypointSequence single({{1, 2, 3}}, 0.1);
  EXPECT_TRUE(single.at_last());
  EXPECT_EQ(single.update(Vec3::Zero()), Vec3(1, 2, 3));
  EXPECT_THROW(WaypointSequence(std::vector<Vec3>{}, 0.1), std::invalid_argument);
}

}  // namespace
}  // namespace blf
