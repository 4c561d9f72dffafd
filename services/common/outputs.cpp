#include "outputs.hpp"

#include <cstdio>
#include <stdexcept>

namespace blf {

TrajectoryCsv::TrajectoryCsv(const std::filesystem::path& file, const Scenario& s,
                             bool controller_columns)
    : out_(file),
      controller_columns_(controller_columns),
      filter_columns_(controller_columns && s.position_options.safety_filter.enabled) {
  if (!out_) throw std::runtime_error("cannot write " + file.string());
  out_.precision(17);
  out_ << "t_s,px_m,py_m,pz_m,vx_m_s,vy_m_s,vz_m_s,roll_rad,pitch_rad,yaw_rad,"
          "wx_rad_s,wy_rad_s,wz_rad_s,rotor1_rad_s,rotor2_rad_s,rotor3_rad_s,rotor4_rad_s";
  for (const auto& o : s.obstacles) {
    const std::string p = "obs" + std::to_string(o.id);
    out_ << ',' << p << "_x_m," << p << "_y_m," << p << "_z_m";
  }
  if (controller_columns_) {
    out_ << ",e1x_m,e1y_m,e1z_m,fq_hat,thrust_sp_N,roll_sp_rad,pitch_sp_rad";
    for (const auto& o : s.obstacles) out_ << ",gamma" << o.id;
  }
  if (filter_columns_) {
    out_ << ",u_blf_x_N,u_blf_y_N,u_blf_z_N,u_cmd_x_N,u_cmd_y_N,u_cmd_z_N,filter_active,"
            "filter_fallback,filter_change_N,filter_min_barrier_m_s";
  }
  out_ << '\n';
}

void TrajectoryCsv::write(const StepRecord& r) {
  const QuadState& x = *r.state;
  auto v3 = [&](const Vec3& v) { out_ << ',' << v[0] << ',' << v[1] << ',' << v[2]; };
  out_ << r.t_s;
  v3(x.position_m);
  v3(x.velocity_m_s);
  v3(x.euler_rad);
  v3(x.body_rate_rad_s);
  for (int k = 0; k < 4; ++k) out_ << ',' << r.rotor_speed_rad_s[k];
  for (const Vec3& p : r.obstacle_position_m) v3(p);
  if (controller_columns_) {
    v3(r.position_terms->e1);
    out_ << ',' << r.fq_hat << ',' << r.setpoint->thrust_N << ',' << r.setpoint->euler_rad[0] << ','
         << r.setpoint->euler_rad[1];
    for (double g : r.position_terms->distance_ratio) out_ << ',' << g;
  }
  if (filter_columns_) {
    const SafetyFilterResult& f = r.position->filter_result();
    v3(r.position_terms->u_N);
    v3(r.position->command_N());
    out_ << ',' << (f.constrained ? 1 : 0) << ',' << (f.fallback ? 1 : 0) << ',' << f.change_N
         << ',' << (f.min_barrier_m_s < 1e300 ? f.min_barrier_m_s : 0.0);
  }
  out_ << '\n';
}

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

void add_fault_reports(nlohmann::json& j, const ClosedLoopSimulation& sim) {
  j["faults"] = nlohmann::json::object();
  for (const LinkReport& r : sim.fault_report()) {
    j["faults"][r.topic + ">" + r.reader] = fault_counters_to_json(r.counters);
  }
  j["failsafe"] = {{"position_control", failsafe_to_json(sim.position_failsafe())},
                   {"attitude_control", failsafe_to_json(sim.attitude_failsafe())},
                   {"mixer", failsafe_to_json(sim.mixer_failsafe())}};
  long total = 0;
  for (const auto* log :
       {&sim.position_failsafe(), &sim.attitude_failsafe(), &sim.mixer_failsafe()})
    total += log->activations();
  j["failsafe_activations"] = total;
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

void print_summary(const RunMetrics& m, double wall_s) {
  std::printf("simulated %.3f s in %.3f s wall (%.0fx real time), %ld plant steps\n", m.duration_s,
              wall_s, wall_s > 0 ? m.duration_s / wall_s : 0.0, m.sim_steps);
  std::printf("final |e1| = %.4f m, time to goal = %s, safety violations = %ld\n",
              m.final_position_error_m,
              m.time_to_goal_s ? (std::to_string(*m.time_to_goal_s) + " s").c_str() : "never",
              m.safety_violations);
  std::printf("%4s %8s %10s %10s %7s %8s %10s\n", "obs", "R_i[m]", "min_d[m]", "margin[m]",
              "inside", "exit[s]", "viol_steps");
  for (const auto& o : m.obstacles) {
    std::printf("%4d %8.3f %10.4f %10.4f %7s %8s %10ld\n", o.id, o.safety_radius_m,
                o.min_distance_m, o.min_margin_m, o.started_inside ? "yes" : "no",
                o.exit_time_s ? std::to_string(*o.exit_time_s).substr(0, 6).c_str() : "-",
                o.violation_steps);
  }
  std::printf("max rotor speed = %.1f rad/s (%ld steps at the limit), max tilt = %.2f deg\n",
              m.max_rotor_speed_rad_s, m.rotor_saturation_steps,
              m.max_tilt_rad * 180.0 / 3.14159265358979);
  if (m.diverged)
    std::printf("DIVERGED at t = %.4f s: %s\n", *m.diverged_time_s, m.diverged_reason.c_str());
}

}  // namespace blf
