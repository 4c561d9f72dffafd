#include "sim/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "control/scaling.hpp"
#include "model/rotation.hpp"

namespace blf {
namespace {
constexpr double kMaxTiltRad = 89.0 * std::numbers::pi / 180.0;
// Below this tilt cosine (80 deg) the divergence test takes the angle itself.
const double kSteepTiltCosine = std::cos(80.0 * std::numbers::pi / 180.0);
// Beyond these the vehicle has flown away; no scenario here comes within a factor of 10.
constexpr double kMaxSpeedMS = 300.0;
constexpr double kMaxGoalDistanceM = 1e4;
}  // namespace

MetricsAccumulator::MetricsAccumulator(std::vector<int> ids, std::vector<double> exit_times_s,
                                       Vec3 goal_m, double tol, double rotor_limit_rad_s)
    : exit_times_(std::move(exit_times_s)),
      goal_(std::move(goal_m)),
      goal_tolerance_(tol),
      rotor_limit_(rotor_limit_rad_s) {
  for (int id : ids) {
    ObstacleMetrics om;
    om.id = id;
    m_.obstacles.push_back(om);
  }
}

void MetricsAccumulator::diverge(double t, std::string reason) {
  if (m_.diverged) return;
  m_.diverged = true;
  m_.diverged_reason = std::move(reason);
  m_.diverged_time_s = t;
}

bool MetricsAccumulator::observe(double t, const QuadState& s, const Vec4& rotor,
                                 const std::vector<ObstacleTruth>& obstacles) {
  ++m_.sim_steps;
  m_.duration_s = t;
  if (!is_finite(s) || !rotor.allFinite()) {
    diverge(t, "non-finite state or rotor speed");
    return false;
  }
  // tilt_angle is acos(c), decreasing in c: the acos (a few % of a flight) is taken only where
  // c sets a new largest tilt or is steep; the numbers are the same.
  const double c = tilt_cosine(s.euler_rad);
  const bool steep = c < kSteepTiltCosine;
  double tilt = 0.0;
  if (c < min_tilt_cosine_ || steep) {
    tilt = std::acos(c);
    m_.max_tilt_rad = std::max(m_.max_tilt_rad, tilt);
    min_tilt_cosine_ = std::min(min_tilt_cosine_, c);
  }
  m_.max_rotor_speed_rad_s = std::max(m_.max_rotor_speed_rad_s, rotor.cwiseAbs().maxCoeff());
  if (rotor_limit_ > 0.0 && rotor.cwiseAbs().maxCoeff() >= rotor_limit_ * (1.0 - 1e-9)) {
    ++m_.rotor_saturation_steps;
  }

  const double err = (s.position_m - goal_).norm();
  m_.final_position_error_m = err;
  if (!m_.time_to_goal_s && err < goal_tolerance_) m_.time_to_goal_s = t;
  if (m_.time_to_goal_s) {
    m_.max_position_error_after_goal_m = std::max(m_.max_position_error_after_goal_m, err);
  }

  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    ObstacleMetrics& om = m_.obstacles[i];
    const ObstacleTruth& o = obstacles[i];
    const double d = (s.position_m - o.position_m).norm();
    if (first_) {
      om.safety_radius_m = o.radius_m;
      om.started_inside = d <= o.radius_m;
    }
    om.min_distance_m = std::min(om.min_distance_m, d);
    if (om.started_inside && !om.exit_time_s && d > o.radius_m) om.exit_time_s = t;
    const bool applies = !om.started_inside || om.exit_time_s.has_value();
    if (applies) {
      om.min_margin_m = std::min(om.min_margin_m, d - o.radius_m);
      if (d <= o.radius_m) {
        ++om.violation_steps;
        ++m_.safety_violations;
      }
    }
    const double eta = om.started_inside ? scaling(t, exit_times_[i]) : 1.0;  // (11)
    if (eta * o.radius_m >= d) {  // gamma_i >= 1: the barrier (10) is broken
      diverge(t, "gamma_" + std::to_string(om.id) + " >= 1 (barrier crossed)");
    }
  }
  first_ = false;
  if (steep && tilt > kMaxTiltRad) {
    diverge(t, "tilt beyond 89 deg");
    return false;
  }
  if (s.velocity_m_s.norm() > kMaxSpeedMS || err > kMaxGoalDistanceM) {
    diverge(t, "flew away (speed > 300 m/s or 10 km from the goal)");
    return false;
  }
  return true;
}

}  // namespace blf
