#include "outputs.hpp"

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace blf {

TrajectoryCsv::TrajectoryCsv(const std::filesystem::path& file, const Scenario& s,
                             bool controller_columns)
    : file_(file),
      out_(file),
      controller_columns_(controller_columns),
      filter_columns_(controller_columns && s.position_options.safety_filter.enabled) {
  if (!out_)
    throw std::runtime_error("cannot write " + file.string() + ": " + std::strerror(errno));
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

void TrajectoryCsv::close() {
  out_.flush();
  out_.close();
  if (!out_)
    throw std::runtime_error("cannot write " + file_.string() + ": " + std::strerror(errno));
}

void write_file_atomically(const std::filesystem::path& file, const std::string& text) {
  const std::filesystem::path tmp = file.string() + ".tmp";
  errno = 0;
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    out.flush();
    out.close();
    if (!out) {
      const int err = errno != 0 ? errno : EIO;
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw std::runtime_error("cannot write " + file.string() + ": " + std::strerror(err));
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) throw std::runtime_error("cannot write " + file.string() + ": " + ec.message());
}

void TrajectoryCsv::write(const StepRecord& r) {
  // One row in a buffer, each double as printf's %.17g would print it (std::to_chars with a
  // precision is specified so, and is several times faster than the stream): the text, and so
  // the files' digests, are those of the stream with precision(17) this replaced.
  row_.clear();
  auto num = [&](double v) {
    char buf[32];
    const auto res = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 17);
    row_.append(buf, res.ptr);
  };
  auto next = [&](double v) {
    row_ += ',';
    num(v);
  };
  auto v3 = [&](const Vec3& v) {
    next(v[0]);
    next(v[1]);
    next(v[2]);
  };
  const QuadState& x = *r.state;
  num(r.t_s);
  v3(x.position_m);
  v3(x.velocity_m_s);
  v3(x.euler_rad);
  v3(x.body_rate_rad_s);
  for (int k = 0; k < 4; ++k) next(r.rotor_speed_rad_s[k]);
  for (const Vec3& p : r.obstacle_position_m) v3(p);
  if (controller_columns_) {
    v3(r.position_terms->e1);
    next(r.fq_hat);
    next(r.setpoint->thrust_N);
    next(r.setpoint->euler_rad[0]);
    next(r.setpoint->euler_rad[1]);
    for (double g : r.position_terms->distance_ratio) next(g);
  }
  if (filter_columns_) {
    const SafetyFilterResult& f = r.position->filter_result();
    v3(r.position_terms->u_N);
    v3(r.position->command_N());
    row_ += f.constrained ? ",1" : ",0";
    row_ += f.fallback ? ",1" : ",0";
    next(f.change_N);
    next(f.min_barrier_m_s < 1e300 ? f.min_barrier_m_s : 0.0);
  }
  row_ += '\n';
  out_.write(row_.data(), static_cast<std::streamsize>(row_.size()));
  if (!out_)
    throw std::runtime_error("cannot write " + file_.string() + ": " + std::strerror(errno));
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
