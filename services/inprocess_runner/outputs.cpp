#include "outputs.hpp"

#include <stdexcept>

namespace blf {

TrajectoryCsv::TrajectoryCsv(const std::filesystem::path& file, const Scenario& s) : out_(file) {
  if (!out_) throw std::runtime_error("cannot write " + file.string());
  out_.precision(9);
  out_ << "t_s,px_m,py_m,pz_m,vx_m_s,vy_m_s,vz_m_s,roll_rad,pitch_rad,yaw_rad,"
          "wx_rad_s,wy_rad_s,wz_rad_s,rotor1_rad_s,rotor2_rad_s,rotor3_rad_s,rotor4_rad_s,"
          "e1x_m,e1y_m,e1z_m,fq_hat,thrust_sp_N,roll_sp_rad,pitch_sp_rad";
  for (const auto& o : s.obstacles) {
    const std::string p = "obs" + std::to_string(o.id);
    out_ << ',' << p << "_x_m," << p << "_y_m," << p << "_z_m";
  }
  for (const auto& o : s.obstacles) out_ << ",gamma" << o.id;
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
  v3(r.position_terms->e1);
  out_ << ',' << r.fq_hat << ',' << r.setpoint->thrust_N << ',' << r.setpoint->euler_rad[0] << ','
       << r.setpoint->euler_rad[1];
  for (const Vec3& p : r.obstacle_position_m) v3(p);
  for (double g : r.position_terms->distance_ratio) out_ << ',' << g;
  out_ << '\n';
}

namespace {
template <typename T>
nlohmann::json opt(const std::optional<T>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}
}  // namespace

nlohmann::json metrics_to_json(const Scenario& s, const RunMetrics& m, double wall_time_s) {
  nlohmann::json j;
  j["scenario"] = s.name;
  j["scenario_file"] = s.source_file.string();
  j["mode"] = "inprocess";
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
  j["max_tilt_rad"] = m.max_tilt_rad;
  j["diverged"] = m.diverged;
  j["diverged_reason"] = m.diverged_reason;
  j["diverged_time_s"] = opt(m.diverged_time_s);
  j["velocity_mode"] = s.velocity_mode == ObstacleVelocityMode::kKnown ? "known" : "unknown";
  j["fixes"] = {{"thrust_floor", s.fixes.thrust_floor},
                {"scale_torque_disturbance", s.fixes.scale_torque_disturbance},
                {"zero_euler_accel_feedforward", s.fixes.zero_euler_accel_feedforward},
                {"attractive_speed_limit", s.fixes.attractive_speed_limit}};
  return j;
}

}  // namespace blf
