// The paper's claims, flown in-process on Scenarios 1-3 (Section 4), checked on the true state
// at every plant step.
#include <gtest/gtest.h>

#include <algorithm>
#include <complex>
#include <string>
#include <vector>

#include "node/closed_loop.hpp"
#include "scenario/scenario.hpp"

namespace blf {
namespace {

const std::string kDir = BLF_SCENARIO_DIR;

struct Flight {
  RunMetrics m;
  std::vector<double> t_s, error_m;  // |e_1| at every plant step
  // Largest |e_1| over [from_s, to_s].
  double max_error(double from_s, double to_s) const;
  double min_error(double from_s, double to_s) const;
};

double Flight::max_error(double from_s, double to_s) const {
  double v = 0.0;
  for (std::size_t k = 0; k < t_s.size(); ++k) {
    if (t_s[k] >= from_s && t_s[k] <= to_s) v = std::max(v, error_m[k]);
  }
  return v;
}

double Flight::min_error(double from_s, double to_s) const {
  double v = 1e300;
  for (std::size_t k = 0; k < t_s.size(); ++k) {
    if (t_s[k] >= from_s && t_s[k] <= to_s) v = std::min(v, error_m[k]);
  }
  return v;
}

Flight fly(const std::string& file, const std::vector<std::string>& overrides = {}) {
  const Scenario s = load_scenario(kDir + "/" + file, overrides);
  ClosedLoopSimulation sim(s);
  Flight f;
  const Vec3 goal = s.goal.waypoints_m.back();
  sim.run([&](const StepRecord& r) {
    f.t_s.push_back(r.t_s);
    f.error_m.push_back((r.state->position_m - goal).norm());
  });
  f.m = sim.metrics();
  return f;
}

void expect_safe(const RunMetrics& m) {
  EXPECT_FALSE(m.diverged) << m.diverged_reason;
  EXPECT_EQ(m.safety_violations, 0);
  for (const auto& o : m.obstacles) {
    EXPECT_EQ(o.violation_steps, 0) << "obstacle " << o.id;
    EXPECT_GT(o.min_margin_m, 0.0) << "obstacle " << o.id;
  }
}

// Bound on |e_1| under the paper's f_d = A sin(w t) e_z. Near the goal, with no obstacle nearby,
// the loop of (9), (12) along z is linear except for the robust term -f_q_hat e2/sqrt(.), which
// only dissipates V_2. Without it, the position response to an acceleration a sin(w t) is
// |H(jw)| a with H(s)^-1 = s^2 + k2 s + k/tau2 + c1/c2 - (1/tau2 - k2) k/(tau2 s + 1),
// k = k1 + c1/2. For the paper's gains and w = 1 rad/s, a = 0.5 m/s^2, that is 0.68 m.
double disturbed_error_bound(const Scenario& s) {
  const BlfGains& g = s.blf;
  const SinusoidTerm& term = s.disturbance.force_N.terms.at(0);
  const double accel = term.sin_amplitude.norm() / s.vehicle.mass_kg;
  const std::complex<double> jw(0.0, term.omega_rad_s);
  const double k = g.k1 + 0.5 * g.c1;
  const std::complex<double> inv = jw * jw + g.k2 * jw + k / g.tau2 + g.c1 / g.c2 -
                                   (1.0 / g.tau2 - g.k2) * k / (g.tau2 * jw + 1.0);
  return accel / std::abs(inv);
}

TEST(DisturbedBound, PaperGainsGiveAbout068m) {
  const Scenario s = load_scenario(kDir + "/s1_stationary.yaml");
  EXPECT_NEAR(disturbed_error_bound(s), 0.678, 0.005);
}

class PaperScenario : public ::testing::TestWithParam<std::string> {};

TEST_P(PaperScenario, SafeAndConvergesWithoutDisturbances) {
  const Flight f = fly(GetParam(), {"disturbance={}"});
  expect_safe(f.m);
  ASSERT_TRUE(f.m.time_to_goal_s.has_value());
  EXPECT_LT(f.m.final_position_error_m, 0.1);
}

// S1 and S2: once converged, the vehicle stays within 0.1 m (the last 20 s of 60 s).
TEST(PaperScenario12, StaysAtTheGoalWithoutDisturbances) {
  for (const char* file : {"s1_stationary.yaml", "s2_moving.yaml"}) {
    const Flight f = fly(file, {"disturbance={}"});
    EXPECT_LT(f.max_error(40.0, 60.0), 0.1) << file;
  }
}

// S3: obstacle 1 circles (0,-2,1) with radius 4 m every 4 pi s and passes 2.24 m from the goal.
// As the paper describes (Figs. 13, 16b), the vehicle is steered away at each pass and returns:
// in every orbit period of the last 36 s it comes back within 0.1 m.
TEST(PaperScenario3, ReturnsToTheGoalAfterEachObstaclePass) {
  const Flight f = fly("s3_start_inside.yaml", {"disturbance={}"});
  const double period = 4.0 * 3.14159265358979;
  for (double t0 = 60.0 - 3 * period; t0 + period <= 60.0 + 1e-9; t0 += period) {
    EXPECT_LT(f.min_error(t0, t0 + period), 0.1) << "period from " << t0 << " s";
    EXPECT_GT(f.max_error(t0, t0 + period), 0.1) << "the obstacle pushes the vehicle away";
  }
}

TEST_P(PaperScenario, SafeAndBoundedWithPaperDisturbances) {
  const Flight f = fly(GetParam());
  expect_safe(f.m);
  ASSERT_TRUE(f.m.time_to_goal_s.has_value());
  const double bound = disturbed_error_bound(load_scenario(kDir + "/" + GetParam()));
  EXPECT_LT(f.m.final_position_error_m, bound);
  if (GetParam() != "s3_start_inside.yaml") {
    EXPECT_LT(f.max_error(40.0, 60.0), bound);
  }
}

TEST_P(PaperScenario, PrintedDesignDivergesAndIsReported) {
  const RunMetrics m = fly(GetParam(), printed_design_overrides()).m;
  EXPECT_TRUE(m.diverged);
  EXPECT_FALSE(m.diverged_reason.empty());
  ASSERT_TRUE(m.diverged_time_s.has_value());
  EXPECT_LT(*m.diverged_time_s, 5.0);
}

INSTANTIATE_TEST_SUITE_P(Section4, PaperScenario,
                         ::testing::Values("s1_stationary.yaml", "s2_moving.yaml",
                                           "s3_start_inside.yaml"),
                         [](const auto& param_info) { return param_info.param.substr(0, 2); });

TEST(PaperScenario3, LeavesObstacle3BeforeTheExitTime) {
  const RunMetrics m = fly("s3_start_inside.yaml").m;
  const ObstacleMetrics& o3 = m.obstacles.at(2);
  ASSERT_EQ(o3.id, 3);
  EXPECT_TRUE(o3.started_inside);
  ASSERT_TRUE(o3.exit_time_s.has_value());
  EXPECT_LT(*o3.exit_time_s, 0.5);  // T_s = 0.5 s; the paper reports 0.27 s
  EXPECT_EQ(o3.violation_steps, 0);
}

// Each fix of docs/fixes.md is needed: with it alone disabled, some paper scenario diverges.
struct FixCase {
  const char* fix;
  const char* scenario;
};

class FixIsNeeded : public ::testing::TestWithParam<FixCase> {};

TEST_P(FixIsNeeded, DisablingItDivergesAScenario) {
  const FixCase c = GetParam();
  const RunMetrics m = fly(c.scenario, {std::string("fixes.") + c.fix + ".enabled=false"}).m;
  EXPECT_TRUE(m.diverged) << c.fix << " off in " << c.scenario;
  EXPECT_FALSE(m.diverged_reason.empty());
}

INSTANTIATE_TEST_SUITE_P(
    Fixes, FixIsNeeded,
    ::testing::Values(FixCase{"thrust_floor", "s2_moving.yaml"},
                      FixCase{"torque_disturbance_scale", "s1_stationary.yaml"},
                      FixCase{"zero_euler_accel_feedforward", "s2_moving.yaml"},
                      FixCase{"attractive_speed_limit", "s1_stationary.yaml"},
                      FixCase{"adaptive_gain_projection", "s3_start_inside.yaml"}),
    [](const auto& param_info) { return std::string(param_info.param.fix); });

}  // namespace
}  // namespace blf
