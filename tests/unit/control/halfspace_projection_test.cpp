// The exact solvers of the safety filter (common/control/halfspace_projection.hpp): the dual
// active set against enumeration, and the intersection with the thrust set against the KKT
// conditions and a brute-force grid.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "control/halfspace_projection.hpp"

namespace blf {
namespace {

std::vector<HalfSpace> random_feasible(std::mt19937_64& rng, int m, const Vec3& interior,
                                       double max_slack) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> slack(0.0, max_slack);
  std::vector<HalfSpace> h;
  for (int i = 0; i < m; ++i) {
    const Vec3 a = Vec3(n(rng), n(rng), n(rng)).normalized();
    h.push_back({a, a.dot(interior) - slack(rng)});
  }
  return h;
}

bool satisfies(const std::vector<HalfSpace>& h, const Vec3& u, double tol) {
  for (const HalfSpace& c : h) {
    if (c.b - c.a.dot(u) > tol) return false;
  }
  return true;
}

TEST(HalfSpaceProjection, ActiveSetAgreesWithEnumeration) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0.0, 10.0);
  for (int k = 0; k < 2000; ++k) {
    const int m = 1 + k % 16;
    const Vec3 interior(n(rng), n(rng), n(rng));
    const auto h = random_feasible(rng, m, interior, 5.0);
    const Vec3 y(n(rng), n(rng), n(rng));
    const PolyProjection fast = project_polyhedron(h, y);
    const PolyProjection ref = project_polyhedron_enumerated(h, y);
    ASSERT_TRUE(fast.feasible && ref.feasible) << k;
    ASSERT_TRUE(satisfies(h, fast.u, 1e-8)) << k;
    ASSERT_NEAR((fast.u - ref.u).norm(), 0.0, 1e-7) << k;
  }
}

TEST(HalfSpaceProjection, DetectsAnEmptyPolyhedron) {
  const std::vector<HalfSpace> h = {{Vec3::UnitX(), 1.0}, {-Vec3::UnitX(), 1.0}};
  EXPECT_FALSE(project_polyhedron(h, Vec3::Zero()).feasible);
  EXPECT_FALSE(project_polyhedron_enumerated(h, Vec3::Zero()).feasible);
}

TEST(HalfSpaceProjection, KeepsAPointThatSatisfiesEveryConstraint) {
  const std::vector<HalfSpace> h = {{Vec3::UnitX(), -1.0}, {Vec3::UnitZ(), 0.0}};
  const PolyProjection p = project_polyhedron(h, Vec3(0, 0, 1));
  EXPECT_TRUE(p.feasible);
  EXPECT_EQ(p.u, Vec3(0, 0, 1));
}

const ThrustSet kSet{3.924, 60.0 * M_PI / 180.0, 52.97};  // M = 2 kg at T/W 2.7

// min |u - y| over the intersection, by a grid of spacing `step` over the box c +- half.
double grid_distance(const ThrustSet& s, const std::vector<HalfSpace>& h, const Vec3& y,
                     const Vec3& c, double half, double step, bool& any) {
  double best = 1e300;
  any = false;
  for (double x = c.x() - half; x <= c.x() + half; x += step) {
    for (double yy = c.y() - half; yy <= c.y() + half; yy += step) {
      for (double z = c.z() - half; z <= c.z() + half; z += step) {
        const Vec3 q(x, yy, z);
        if (!contains(s, q, 0.0) || !satisfies(h, q, 0.0)) continue;
        any = true;
        best = std::min(best, (q - y).norm());
      }
    }
  }
  return best;
}

TEST(HalfSpaceProjection, IntersectionMatchesBruteForceGrid) {
  std::mt19937_64 rng(9);
  std::normal_distribution<double> n(0.0, 1.0);
  int checked = 0;
  for (int k = 0; k < 40; ++k) {
    const Vec3 interior(4.0 * n(rng), 4.0 * n(rng), 20.0 + 4.0 * n(rng));
    if (!contains(kSet, interior, 0.0)) continue;
    const auto h = random_feasible(rng, 1 + k % 4, interior, 3.0);
    const Vec3 y(30.0 * n(rng), 30.0 * n(rng), 30.0 * n(rng));
    const SetProjection p = project_intersection(kSet, h, y);
    ASSERT_TRUE(p.feasible) << k;
    ASSERT_TRUE(contains(kSet, p.u, 1e-9));
    ASSERT_TRUE(satisfies(h, p.u, 1e-6));
    // Neither a coarse grid over the whole set nor a fine one around the answer holds a nearer
    // admissible point. (The answer often sits on an edge or a corner of a thin wedge, where no
    // grid point need come within the grid's resolution; the variational test below covers it.)
    const double dist = (p.u - y).norm();
    bool any = false;
    const double coarse = grid_distance(kSet, h, y, Vec3(0, 0, 26.5), 53.0, 1.0, any);
    ASSERT_TRUE(any);
    EXPECT_LE(dist, coarse + 1e-6) << k;
    const double fine_step = 0.05;
    const double fine = grid_distance(kSet, h, y, p.u, 1.0, fine_step, any);
    ASSERT_TRUE(any);
    EXPECT_LE(dist, fine + 1e-6) << k;
    ++checked;
  }
  EXPECT_GE(checked, 20);
}

TEST(HalfSpaceProjection, IntersectionSatisfiesTheVariationalInequality) {
  std::mt19937_64 rng(13);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> radius(0.0, 8.0);
  for (int k = 0; k < 200; ++k) {
    const Vec3 interior(3.0 * n(rng), 3.0 * n(rng), 25.0 + 3.0 * n(rng));
    if (!contains(kSet, interior, 0.0)) continue;
    const auto h = random_feasible(rng, 1 + k % 16, interior, 4.0);
    const Vec3 y(40.0 * n(rng), 40.0 * n(rng), 40.0 * n(rng));
    const SetProjection p = project_intersection(kSet, h, y);
    ASSERT_TRUE(p.feasible) << k;
    // Admissible points around the interior point, and around the answer itself.
    int tried = 0;
    while (tried < 500) {
      const Vec3 c = tried % 2 == 0 ? interior : p.u;
      const Vec3 q = c + radius(rng) * Vec3(n(rng), n(rng), n(rng)).normalized();
      if (!contains(kSet, q, 0.0) || !satisfies(h, q, 0.0)) continue;
      ++tried;
      ASSERT_LE((y - p.u).dot(q - p.u), 1e-4 * (1.0 + (y - p.u).norm())) << k;
    }
  }
}

TEST(HalfSpaceProjection, ReportsAnEmptyIntersection) {
  // u_z <= 1 N is below the floor of 3.9 N.
  const std::vector<HalfSpace> h = {{-Vec3::UnitZ(), -1.0}};
  const SetProjection p = project_intersection(kSet, h, Vec3(0, 0, 20));
  EXPECT_FALSE(p.feasible);
  EXPECT_TRUE(contains(kSet, p.u, 1e-9));
  EXPECT_GT(p.max_violation, 2.0);
}

}  // namespace
}  // namespace blf
