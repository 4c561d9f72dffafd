#pragma once
// Safety and performance metrics, evaluated on the true state at every plant step (barrier
// contacts last ~10 ms, so a decimated log would miss them; docs/fixes.md).
#include <optional>
#include <string>
#include <vector>

#include "model/quadrotor.hpp"

namespace blf {

struct ObstacleMetrics {
  int id = 0;
  double safety_radius_m = 0.0;       // R_i at t = 0
  double min_distance_m = 1e300;      // min_t d_i(t)
  double min_margin_m = 1e300;        // min (d_i - R_i) where the constraint applies
  bool started_inside = false;        // d_i(0) <= R_i
  std::optional<double> exit_time_s;  // first t with d_i > R_i, for started_inside
  long violation_steps = 0;           // steps with d_i <= R_i where the constraint applies
};

struct RunMetrics {
  long sim_steps = 0;
  double duration_s = 0.0;  // simulated time reached
  double final_position_error_m = 0.0;
  std::optional<double> time_to_goal_s;
  double max_position_error_after_goal_m = 0.0;
  std::vector<ObstacleMetrics> obstacles;
  long safety_violations = 0;
  double max_rotor_speed_rad_s = 0.0;
  long rotor_saturation_steps = 0;  // steps with a rotor at omega_max (limited rotors only)
  double max_tilt_rad = 0.0;
  bool diverged = false;
  std::string diverged_reason;
  std::optional<double> diverged_time_s;
};

// The truth about one obstacle at one plant step.
struct ObstacleTruth {
  Vec3 position_m;
  double radius_m;  // R_i(t)
};

class MetricsAccumulator {
 public:
  // exit_times_s: T_{s,i} of (11), for the barrier gamma_i = eta_i R_i / d_i on the truth.
  // rotor_limit_rad_s: omega_max for the saturation count, 0 = unlimited.
  MetricsAccumulator(std::vector<int> obstacle_ids, std::vector<double> exit_times_s, Vec3 goal_m,
                     double goal_tolerance_m, double rotor_limit_rad_s = 0.0);

  // Call once per plant step with the state at time t and the rotor speeds applied from t.
  // Returns false once the run has diverged in a way that makes further steps meaningless
  // (non-finite state, tilt beyond 89 deg, or flown away). gamma_i >= 1 marks the run diverged
  // but lets it go on, so that violation_steps counts the whole contact.
  bool observe(double t, const QuadState& s, const Vec4& rotor_speed_rad_s,
               const std::vector<ObstacleTruth>& obstacles);

  const RunMetrics& result() const { return m_; }

 private:
  void diverge(double t, std::string reason);

  RunMetrics m_;
  std::vector<double> exit_times_;
  Vec3 goal_;
  double goal_tolerance_;
  double rotor_limit_;
  bool first_ = true;
  double min_tilt_cosine_ = 2.0;  // the smallest tilt_cosine so far (above any, at first)
};

}  // namespace blf
