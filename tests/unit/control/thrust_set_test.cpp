// The reachable thrust set (common/control/thrust_set.hpp): braking capacities by direction,
// and projection and support checked against their optimality conditions and dense sampling.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "control/thrust_set.hpp"

namespace blf {
namespace {

constexpr double kMass = 2.0, kG = 9.81, kLift = 1e-5;

ThrustSet vehicle_set(double omega_max) {
  return {0.2 * kMass * kG, 60.0 * M_PI / 180.0, 4.0 * kLift * omega_max * omega_max};
}

// Acceleration available along unit n after gravity and a 0.5 m/s^2 allowance for f_d.
double capacity(const ThrustSet& s, const Vec3& n) {
  return support(s, n).value_N / kMass - kG * n.z() - 0.5;
}

// docs/safety_filter.md, "Braking capacity": up, sideways and down at T/W 2, 3 and 4.
TEST(ThrustSet, BrakingCapacityDependsOnDirection) {
  struct Row {
    double omega, up, side, down;
  };
  for (const Row& r :
       {Row{990, 9.3, 16.5, 7.35}, Row{1213, 19.1, 25.0, 7.35}, Row{1401, 28.9, 33.5, 7.35}}) {
    const ThrustSet s = vehicle_set(r.omega);
    EXPECT_NEAR(capacity(s, Vec3::UnitZ()), r.up, 0.06) << r.omega;
    EXPECT_NEAR(capacity(s, Vec3::UnitX()), r.side, 0.06) << r.omega;
    EXPECT_NEAR(capacity(s, -Vec3::UnitZ()), r.down, 0.01) << r.omega;
  }
}

std::vector<Vec3> samples_inside(const ThrustSet& s, int n, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-s.thrust_max_N(), s.thrust_max_N());
  std::vector<Vec3> out;
  while (static_cast<int>(out.size()) < n) {
    const Vec3 p(u(rng), u(rng), std::abs(u(rng)));
    if (contains(s, p, 0.0)) out.push_back(p);
  }
  return out;
}

TEST(ThrustSet, ProjectionSatisfiesTheVariationalInequality) {
  std::mt19937_64 rng(7);
  const ThrustSet s = vehicle_set(1213);
  const std::vector<Vec3> inside = samples_inside(s, 4000, rng);
  std::normal_distribution<double> n(0.0, 40.0);
  for (int k = 0; k < 300; ++k) {
    const Vec3 y(n(rng), n(rng), n(rng));
    const Vec3 p = project(s, y);
    ASSERT_TRUE(contains(s, p, 1e-9)) << y.transpose();
    if (contains(s, y, 0.0)) {
      EXPECT_EQ(p, y);
    }
    // (y - p).(q - p) <= 0 for every q of the set: p is the nearest point.
    for (const Vec3& q : inside) ASSERT_LE((y - p).dot(q - p), 1e-7) << y.transpose();
  }
}

TEST(ThrustSet, ProjectionIsNoFartherThanAnySample) {
  std::mt19937_64 rng(11);
  const ThrustSet s = vehicle_set(990);
  const std::vector<Vec3> inside = samples_inside(s, 20000, rng);
  for (const Vec3& y : {Vec3(0, 0, -30), Vec3(80, 0, 0), Vec3(10, 10, 200), Vec3(-40, 5, 1),
                        Vec3(3, -2, 2), Vec3(0, 0, 500)}) {
    const double best = (y - project(s, y)).norm();
    for (const Vec3& q : inside) ASSERT_GE((y - q).norm(), best - 1e-9) << y.transpose();
  }
}

TEST(ThrustSet, SupportIsTheMaximumOverTheSet) {
  std::mt19937_64 rng(3);
  const ThrustSet s = vehicle_set(1401);
  const std::vector<Vec3> inside = samples_inside(s, 4000, rng);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int k = 0; k < 300; ++k) {
    const Vec3 d = Vec3(n(rng), n(rng), n(rng)).normalized();
    const SupportPoint sp = support(s, d);
    ASSERT_TRUE(contains(s, sp.u_N, 1e-9));
    EXPECT_NEAR(sp.value_N, d.dot(sp.u_N), 1e-9);
    for (const Vec3& q : inside) ASSERT_GE(sp.value_N, d.dot(q) - 1e-9);
  }
}

// A rotor limit so low that the cone meets the ball below the floor's corner: the usable tilt
// shrinks to where floor and ball meet.
TEST(ThrustSet, TiltShrinksWhenTheRotorLimitIsLow) {
  const ThrustSet s{10.0, 80.0 * M_PI / 180.0, 20.0};
  EXPECT_NEAR(s.effective_tilt_rad(), std::acos(0.5), 1e-12);
  const Vec3 p = project(s, Vec3(100, 0, 0));
  EXPECT_NEAR(p.norm(), 20.0, 1e-9);
  EXPECT_NEAR(p.z(), 10.0, 1e-9);
}

}  // namespace
}  // namespace blf
