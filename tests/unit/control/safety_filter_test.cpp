// The safety filter (common/control/safety_filter.hpp): the barrier's derivative against finite
// differences, the braking capacity by direction, and the filter's command: unchanged when free,
// the nearest admissible one when constrained, maximum braking when nothing is admissible.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "control/safety_filter.hpp"

namespace blf {
namespace {

constexpr double kMass = 2.0, kG = 9.81;

SafetyFilterParams params() {
  SafetyFilterParams p;
  p.mass_kg = kMass;
  p.gravity_m_s2 = kG;
  p.linear_drag_kg_s = 0.01;
  p.thrust = {0.2 * kMass * kG, 60.0 * M_PI / 180.0, 0.9 * 4e-5 * 1213.0 * 1213.0};
  return p;
}

// Point-mass model of (2b) with the thrust vector u held.
Vec3 accel(const SafetyFilterParams& p, const Vec3& u, const Vec3& v) {
  return u / p.mass_kg - p.gravity_m_s2 * Vec3::UnitZ() - p.linear_drag_kg_s / p.mass_kg * v;
}

// With no disturbance, no obstacle acceleration and a command on the constraint's boundary,
// the barrier obeys hdot = -gamma h exactly; finite differences must agree.
TEST(SafetyFilter, BarrierDerivativeMatchesFiniteDifferences) {
  SafetyFilterParams p = params();
  p.force_disturbance_bound_N = 0.0;
  p.obstacle_accel_bound_m_s2 = 0.0;
  p.velocity_sigmas = 0.0;
  const double tau = 0.08, dt = 1e-6;
  struct Case {
    Vec3 p, v, po, vo;
  };
  for (const Case& c : {Case{{0, 0, 0}, {3, 0.5, 0}, {5, 0, 0}, {0, 0, 0}},        // sideways
                        Case{{0, 0, 0}, {0, 0, 3}, {0.2, 0, 4.5}, {0, 0, -0.5}},   // from below
                        Case{{0, 0, 0}, {1, 0, -2}, {0, 0.3, -3.3}, {0.5, 0, 0}},  // from above
                        Case{{0, 0, 0}, {2, 0, 0}, {1.5, 0, 0}, {0, 0, 0}}}) {     // in standoff
    FilterObstacle o;
    o.position_m = c.po;
    o.velocity_m_s = c.vo;
    o.radius_m = 1.0;
    const BarrierRow row = barrier_row(p, c.p, c.v, o, tau);
    // The command on the boundary: the projection of hover onto the constraint plane.
    const Vec3 hover(0, 0, kMass * kG);
    const Vec3 u = hover + (row.constraint.b - row.constraint.a.dot(hover)) * row.constraint.a;
    const Vec3 a = accel(p, u, c.v);
    FilterObstacle o2 = o;
    o2.position_m = c.po + c.vo * dt;
    const BarrierRow next =
        barrier_row(p, c.p + c.v * dt + 0.5 * a * dt * dt, c.v + a * dt, o2, tau);
    const double hdot = (next.h_m_s - row.h_m_s) / dt;
    EXPECT_NEAR(hdot, -p.barrier_rate_1_s * row.h_m_s, 1e-4 * (1.0 + std::abs(hdot)))
        << c.po.transpose();
  }
}

TEST(SafetyFilter, BrakingCapacityIsSmallestWhenPushingDown) {
  const SafetyFilterParams p = params();
  FilterObstacle o;
  o.radius_m = 1.0;
  auto braking_from = [&](const Vec3& obstacle) {
    o.position_m = obstacle;
    return barrier_row(p, Vec3::Zero(), Vec3::Zero(), o, 0.08).braking_m_s2;
  };
  const double below = braking_from(Vec3(0, 0, -5));  // push up, away from it
  const double side = braking_from(Vec3(5, 0, 0));
  const double above = braking_from(Vec3(0, 0, 5));  // push down: the floor limits it
  EXPECT_GT(side, below);
  EXPECT_GT(below, above);
  // Down: g - floor/M - f_d/M - obstacle bound, times the braking fraction.
  EXPECT_NEAR(above, 0.8 * (0.8 * kG - 0.5 - 2.0), 1e-9);
}

TEST(SafetyFilter, LeavesAFreeCommandUnchanged) {
  SafetyFilter f(params());
  const Vec3 u(3, -2, 25);
  FilterObstacle far;
  far.position_m = Vec3(30, 0, 0);
  const std::vector<FilterObstacle> obs{far};
  const SafetyFilterResult r = f.filter(u, Vec3::Zero(), Vec3(1, 0, 0), obs, 0.08);
  EXPECT_FALSE(r.constrained);
  EXPECT_EQ(r.u_N, u);
  EXPECT_GT(r.min_barrier_m_s, 0.0);
  EXPECT_EQ(f.filter(u, Vec3::Zero(), Vec3::Zero(), {}, 0.08).u_N, u);
}

// Closing at 3 m/s on a sphere 0.7 m beyond the standoff: the command must brake, and nothing
// nearer to the realised BLF command satisfies the constraint (the bias is off to compare with the
// solver).
TEST(SafetyFilter, ConstrainedCommandIsTheNearestAdmissible) {
  SafetyFilterParams p = params();
  p.tangential_bias_m_s2 = 0.0;
  SafetyFilter f(p);
  FilterObstacle o;
  o.position_m = Vec3(1.8, 0.2, 0);
  o.radius_m = 1.0;
  const std::vector<FilterObstacle> obs{o};
  const Vec3 u_blf(8, 0, kMass * kG);
  const SafetyFilterResult r = f.filter(u_blf, Vec3::Zero(), Vec3(3, 0, 0), obs, 0.08);
  ASSERT_TRUE(r.constrained);
  EXPECT_FALSE(r.fallback);
  const BarrierRow row = barrier_row(p, Vec3::Zero(), Vec3(3, 0, 0), o, 0.08);
  EXPECT_GE(row.constraint.a.dot(r.u_N), row.constraint.b - 1e-6);
  EXPECT_LT(r.u_N.x(), -5.0);  // braking
  const std::vector<HalfSpace> h{row.constraint};
  const SetProjection ref = project_intersection(p.thrust, h, realised_thrust(p.thrust, u_blf));
  EXPECT_NEAR((ref.u - r.u_N).norm(), 0.0, 1e-9);
  EXPECT_NEAR(r.change_N, (r.u_N - u_blf).norm(), 1e-9);
}

// Exactly head on, with no disturbance to break the symmetry: the bias adds a sideways part.
TEST(SafetyFilter, BreaksAHeadOnDeadlock) {
  SafetyFilter f(params());
  FilterObstacle o;
  o.position_m = Vec3(1.1, 0, 0);  // at the standoff, at rest
  o.radius_m = 1.0;
  const std::vector<FilterObstacle> obs{o};
  const SafetyFilterResult r =
      f.filter(Vec3(5, 0, kMass * kG), Vec3::Zero(), Vec3::Zero(), obs, 0.08);
  ASSERT_TRUE(r.constrained);
  EXPECT_GT(std::hypot(r.u_N.y(), r.u_N.z() - kMass * kG), 0.5 * kMass * 1.0);
}

// Two spheres closing in from both sides faster than the rotors can help: no admissible
// command, so the filter brakes as hard as it can away from the worse one.
TEST(SafetyFilter, FallsBackToMaximumBrakingWhenInfeasible) {
  SafetyFilter f(params());
  FilterObstacle left, right;
  left.position_m = Vec3(-1.15, 0, 0);
  left.velocity_m_s = Vec3(6, 0, 0);
  right.position_m = Vec3(1.1, 0, 0);
  right.velocity_m_s = Vec3(-6, 0, 0);
  left.radius_m = right.radius_m = 1.0;
  const std::vector<FilterObstacle> obs{left, right};
  const SafetyFilterResult r =
      f.filter(Vec3(0, 0, kMass * kG), Vec3::Zero(), Vec3::Zero(), obs, 0.08);
  EXPECT_TRUE(r.fallback);
  EXPECT_TRUE(contains(params().thrust, r.u_N, 1e-9));
  EXPECT_LT(r.u_N.x(), -10.0);  // away from the nearer sphere, on the right
}

// No admissible command: the rows with the most slack go first. Here (start_inside_093 of the
// generated suite at t = 0) the exit row needs the whole capacity outwards, which the rate limit
// of two far spheres beyond it forbids; a violation-weighted blend of the normals pointed the
// thrust back into the sphere the vehicle had to leave.
TEST(SafetyFilter, RelaxesTheSlackestRowsFirstWhenInfeasible) {
  SafetyFilterParams prm = params();
  prm.barrier_rate_1_s = 1.8;  // docs/real_vehicle.md
  SafetyFilter f(prm);
  const Vec3 p(2.85, -8.876, 1.39);
  FilterObstacle exiting, crossing, far;
  exiting.position_m = Vec3(2.874, -10.934, 0.604);
  exiting.velocity_m_s = Vec3(-0.2133, -0.7842, -0.4092);
  exiting.radius_m = 2.662;
  exiting.exiting = true;
  exiting.exit_time_s = 0.5;
  crossing.position_m = Vec3(4.746, -7.594, 2.716);
  crossing.velocity_m_s = Vec3(-0.8953, 1.0819, 0.0);
  crossing.radius_m = 0.614;
  far.position_m = Vec3(1.906, -4.389, 5.557);
  far.radius_m = 2.054;
  const std::vector<FilterObstacle> obs{exiting, crossing, far};
  const Vec3 n = (p - exiting.position_m).normalized();
  const SafetyFilterResult r = f.filter(Vec3(1.65, 9.89, 23.4), p, Vec3::Zero(), obs, 0.175);
  EXPECT_TRUE(r.fallback);
  EXPECT_GE(r.relaxed_rows, 1);
  EXPECT_TRUE(contains(params().thrust, r.u_N, 1e-9));
  // The exit row holds (the old blend gave n.u < 0), and the row that was kept next too.
  const BarrierRow exit_row = barrier_row(prm, p, Vec3::Zero(), exiting, 0.175);
  ASSERT_TRUE(exit_row.exit);
  EXPECT_GT(exit_row.constraint.b, 0.5 * support(prm.thrust, n).value_N);  // a real demand
  EXPECT_GE(n.dot(r.u_N), exit_row.constraint.b - 1e-6);
  const BarrierRow kept = barrier_row(prm, p, Vec3::Zero(), crossing, 0.175);
  EXPECT_GE(kept.constraint.a.dot(r.u_N), kept.constraint.b - 1e-6);
}

// A start inside a sphere: the exit constraint asks for outward acceleration, bounded by the
// rotors, and none once the schedule is already met.
TEST(SafetyFilter, ExitConstraintIsBoundedAndVanishesWhenMet) {
  const SafetyFilterParams p = params();
  FilterObstacle o;
  o.position_m = Vec3(-1.7, 0, 0);
  o.radius_m = 2.0;
  o.exiting = true;
  o.time_s = 0.0;
  o.exit_time_s = 0.5;
  const BarrierRow inside = barrier_row(p, Vec3::Zero(), Vec3::Zero(), o, 0.065);
  EXPECT_TRUE(inside.exit);
  const double need = -inside.h_m_s;
  EXPECT_GT(need, 0.0);
  EXPECT_LE(need, support(p.thrust, Vec3::UnitX()).value_N / kMass);
  const BarrierRow out = barrier_row(p, Vec3(1.0, 0, 0), Vec3(3, 0, 0), o, 0.065);
  EXPECT_LT(-out.h_m_s, 0.0);
}

}  // namespace
}  // namespace blf

namespace blf {
namespace {

// Row 0 wants outward acceleration along a normal pointing down and sideways while the body
// still points up: every newton of thrust now pushes inwards, so the floor is best.
TEST(ThrustWhileTurning, HoldsBackThrustThatPushesInwards) {
  const Vec3 n = Vec3(0.57, 0, -0.82).normalized();
  const std::vector<HalfSpace> rows{{n, 5.0}};
  EXPECT_DOUBLE_EQ(thrust_while_turning(rows, Vec3::UnitZ(), 3.9, 53.0), 3.9);
  // Pointing the other way, more thrust helps: keep the command.
  EXPECT_DOUBLE_EQ(thrust_while_turning(rows, n, 3.9, 53.0), 53.0);
  // Nothing violated at the command: unchanged.
  const std::vector<HalfSpace> slack{{n, -100.0}};
  EXPECT_DOUBLE_EQ(thrust_while_turning(slack, Vec3::UnitZ(), 3.9, 53.0), 53.0);
}

// Two rows pull opposite ways: the best magnitude is where their violations cross.
TEST(ThrustWhileTurning, BalancesOpposingRowsExactly) {
  const Vec3 b3 = Vec3::UnitZ();
  const std::vector<HalfSpace> rows{{Vec3::UnitZ(), 20.0}, {Vec3(0.6, 0, -0.8), -4.0}};
  const double f = thrust_while_turning(rows, b3, 3.9, 53.0);
  // 20 - f = -4 + 0.8 f  ->  f = 24 / 1.8
  EXPECT_NEAR(f, 24.0 / 1.8, 1e-9);
  for (double g : {f - 1.0, f + 1.0}) {
    const double worst_g = std::max(20.0 - g, -4.0 + 0.8 * g);
    EXPECT_GT(worst_g, std::max(20.0 - f, -4.0 + 0.8 * f));
  }
}

}  // namespace
}  // namespace blf
