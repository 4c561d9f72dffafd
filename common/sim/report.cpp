#include "sim/report.hpp"

namespace blf {

namespace {
template <typename T>
nlohmann::json opt(const std::optional<T>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}
}  // namespace

nlohmann::json metrics_to_json(const Scenario& s, const RunMetrics& m, double wall_time_s,
                               const std::string& mode) {
  nlohmann::json j;
  j["scenario"] = s.name;
  j["scenario_file"] = s.source_file.string();
  j["mode"] = mode;
  j["duration_s"] = m.duration_s;
  j["sim_steps"] = m.sim_steps;
  j["wall_time_s"] = wall_time_s;
  j["real_time_factor"] = wall_time_s > 0 ? m.duration_s / wall_time_s : 0.0;
  j["final_position_error_m"] = m.final_position_error_m;
  j["time_to_goal_s"] = opt(m.time_to_goal_s);
  j["max_position_error_after_goal_m"] = m.max_position_error_after_goal_m;
  j["obstacles"] = nlohmann::json::array();
  for (const ObstacleMetrics& o : m.obstacles) {
    j["obstacles"].push_back({{"id", o.id},
                              {"safety_radius_m", o.safety_radius_m},
                              {"min_distance_m", o.min_distance_m},
                              {"min_margin_m", o.min_margin_m},
                              {"started_inside", o.started_inside},
                              {"exit_time_s", opt(o.exit_time_s)},
                              {"violation_steps", o.violation_steps}});
  }
  j["safety_violations"] = m.safety_violations;
  j["max_rotor_speed_rad_s"] = m.max_rotor_speed_rad_s;
  j["rotor_saturation_steps"] = m.rotor_saturation_steps;
  j["max_tilt_rad"] = m.max_tilt_rad;
  j["diverged"] = m.diverged;
  j["diverged_reason"] = m.diverged_reason;
  j["diverged_time_s"] = opt(m.diverged_time_s);
  j["velocity_mode"] = s.velocity_mode == ObstacleVelocityMode::kKnown ? "known" : "unknown";
  j["fixes"] = {{"thrust_floor", s.fixes.thrust_floor},
                {"scale_torque_disturbance", s.fixes.scale_torque_disturbance},
                {"zero_euler_accel_feedforward", s.fixes.zero_euler_accel_feedforward},
                {"attractive_speed_limit", s.fixes.attractive_speed_limit},
                {"adaptive_gain_projection", s.fixes.adaptive_gain_projection}};
  return j;
}

nlohmann::json fault_counters_to_json(const fault::FaultCounters& c) {
  return {{"messages", c.messages},
          {"delivered", c.delivered},
          {"dropped", c.dropped()},
          {"dropped_random", c.dropped_random},
          {"dropped_burst", c.dropped_burst},
          {"dropped_outage", c.dropped_outage},
          {"duplicated", c.duplicated},
          {"reordered", c.reordered},
          {"delayed", c.delayed},
          {"mean_latency_ms",
           c.messages > c.dropped()
               ? 1e3 * c.sum_latency_s / static_cast<double>(c.messages - c.dropped())
               : 0.0},
          {"max_latency_ms", 1e3 * c.max_latency_s}};
}

nlohmann::json failsafe_to_json(const FailsafeLog& log) {
  nlohmann::json tr = nlohmann::json::array();
  for (const FailsafeTransition& t : log.transitions()) {
    if (tr.size() >= 100) break;  // the count below is complete; the list is for reading
    tr.push_back({{"t_s", t.t_s}, {"from", failsafe_name(t.from)}, {"to", failsafe_name(t.to)}});
  }
  return {{"activations", log.activations()},
          {"transitions", log.transitions().size()},
          {"final_state", failsafe_name(log.state())},
          {"first_transitions", tr}};
}

nlohmann::json safety_filter_to_json(const PositionStage& stage) {
  if (!stage.filter_enabled()) return {{"enabled", false}};
  const SafetyFilterStats& s = stage.filter_stats();
  return {{"enabled", true},
          {"steps", s.steps},
          {"active_steps", s.active_steps},
          {"fallback_steps", s.fallback_steps},
          {"max_command_change_N", s.max_change_N},
          {"min_barrier_m_s", s.steps > 0 ? nlohmann::json(s.min_barrier_m_s) : nullptr},
          {"max_state_age_s", s.max_state_age_s},
          {"first_active_s", opt(s.first_active_s)},
          {"last_fallback_s", opt(s.last_fallback_s)}};
}

}  // namespace blf
