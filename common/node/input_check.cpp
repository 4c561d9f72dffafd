#include "node/input_check.hpp"

#include <cmath>
#include <numbers>

#include "bus/topics.hpp"

namespace blf::node {

static_assert(bus::kTopicCount <= 16, "RejectionCounts holds 16 topics");

namespace {

constexpr double kAngleBound_rad = std::numbers::pi + 1e-9;  // roll and pitch; yaw is unwrapped

template <std::size_t N>
bool finite(const std::array<double, N>& a, std::size_t n = N) {
  for (std::size_t i = 0; i < n && i < N; ++i) {
    if (!std::isfinite(a[i])) return false;
  }
  return true;
}

// A verdict built field by field: the first failure is the reason.
class Verdict {
 public:
  Verdict& finite(bool ok) {
    if (r_ == Rejection::kNone && !ok) r_ = Rejection::kNotFinite;
    return *this;
  }
  Verdict& range(bool ok) {
    if (r_ == Rejection::kNone && !ok) r_ = Rejection::kOutOfRange;
    return *this;
  }
  Verdict& stamp(const msg::Provenance& p) {
    finite(std::isfinite(p.sim_time_s));
    if (r_ == Rejection::kNone && p.sim_time_s < 0.0) r_ = Rejection::kStampWindow;
    return *this;
  }
  Verdict& rotors(const std::array<double, 4>& w, const InputLimits& l) {
    finite(blf::node::finite(w));
    for (double x : w) range(std::abs(x) <= l.rotor_speed_max_rad_s * (1.0 + 1e-12));
    return *this;
  }
  Verdict& euler(const std::array<double, 3>& e) {
    finite(blf::node::finite(e));
    range(std::abs(e[0]) <= kAngleBound_rad && std::abs(e[1]) <= kAngleBound_rad);
    return *this;
  }
  Verdict& covariance(const std::array<double, 9>& c) {
    finite(blf::node::finite(c));
    range(c[0] >= 0.0 && c[4] >= 0.0 && c[8] >= 0.0);  // variances
    return *this;
  }
  Rejection result() const { return r_; }

 private:
  Rejection r_ = Rejection::kNone;
};

}  // namespace

std::string_view rejection_name(Rejection r) {
  switch (r) {
    case Rejection::kNone:
      return "none";
    case Rejection::kNotFinite:
      return "not_finite";
    case Rejection::kOutOfRange:
      return "out_of_range";
    case Rejection::kStampBackwards:
      return "stamp_backwards";
    case Rejection::kStampWindow:
      return "stamp_window";
  }
  return "?";
}

InputLimits input_limits(const Scenario& s) {
  InputLimits l;
  l.plant_hz = s.rates.plant_hz;
  const double w = s.vehicle.rotors.max_speed_rad_s;
  l.rotor_speed_max_rad_s = w > 0.0 ? w : kRotorSpeedCap_rad_s;
  l.run_steps = std::llround(s.duration_s * s.rates.plant_hz);
  return l;
}

Rejection check_content(const msg::VehicleState& m, const InputLimits& l) {
  Verdict v;
  v.stamp(m.stamp).finite(finite(m.position_m) && finite(m.velocity_m_s));
  v.euler(m.euler_rad).finite(finite(m.body_rate_rad_s)).rotors(m.rotor_speed_rad_s, l);
  return v.result();
}

Rejection check_content(const msg::SensorReadings& m, const InputLimits& l) {
  Verdict v;
  v.stamp(m.stamp).finite(finite(m.gyro_rad_s) && finite(m.accel_m_s2));
  // Without a fix the pose fields are zeros (idl/blf_msgs.idl); they are checked all the same,
  // so no accepted sample carries a NaN (tests/fuzz/reader_cdr_fuzz.cpp).
  v.finite(finite(m.position_m) && finite(m.velocity_m_s)).euler(m.euler_rad);
  v.rotors(m.rotor_speed_rad_s, l);
  return v.result();
}

Rejection check_content(const msg::StateEstimate& m, const InputLimits& l) {
  Verdict v;
  v.stamp(m.stamp).finite(finite(m.position_m) && finite(m.velocity_m_s));
  v.euler(m.euler_rad).finite(finite(m.body_rate_rad_s) && finite(m.gyro_bias_rad_s));
  v.rotors(m.rotor_speed_rad_s, l).finite(std::isfinite(m.position_stddev_m));
  v.range(m.position_stddev_m >= 0.0);
  return v.result();
}

Rejection check_content(const msg::ObstacleTruth& m, const InputLimits&) {
  Verdict v;
  v.stamp(m.stamp).finite(finite(m.position_m) && finite(m.velocity_m_s));
  return v.result();
}

Rejection check_content(const msg::ObstacleTrack& m, const InputLimits&) {
  Verdict v;
  v.stamp(m.stamp).finite(finite(m.position_m) && finite(m.velocity_m_s));
  v.covariance(m.position_cov_m2).covariance(m.velocity_cov_m2_s2);
  v.covariance(m.vehicle_position_cov_m2);
  return v.result();
}

Rejection check_content(const msg::NavigationGoal& m, const InputLimits&) {
  Verdict v;
  v.range(m.waypoint_count >= 1 && m.waypoint_count <= m.waypoints_m.size() / 3);
  if (v.result() != Rejection::kNone) return v.result();
  // Every entry, those past waypoint_count too: no accepted sample carries a NaN.
  v.finite(finite(m.waypoints_m) && std::isfinite(m.waypoint_tolerance_m) &&
           std::isfinite(m.yaw_rad));
  v.range(m.waypoint_tolerance_m > 0.0);
  return v.result();
}

Rejection check_content(const msg::AttitudeSetpoint& m, const InputLimits&) {
  Verdict v;
  v.stamp(m.stamp).finite(std::isfinite(m.thrust_N) && finite(m.force_N));
  v.euler(m.euler_rad).range(m.thrust_N >= 0.0);
  return v.result();
}

Rejection check_content(const msg::ThrustTorque& m, const InputLimits&) {
  Verdict v;
  v.stamp(m.stamp).finite(std::isfinite(m.thrust_N) && finite(m.torque_N_m));
  v.range(m.thrust_N >= 0.0);
  return v.result();
}

Rejection check_content(const msg::RotorCommand& m, const InputLimits& l) {
  Verdict v;
  v.stamp(m.stamp).rotors(m.rotor_speed_rad_s, l);
  return v.result();
}

Rejection check_content(const msg::ControllerDiagnostics& m, const InputLimits&) {
  Verdict v;
  v.stamp(m.stamp).range(m.obstacle_count <= m.distance_ratio.size());
  return v.result();
}

Rejection check_content(const msg::BarrierClearance& m, const InputLimits&) {
  Verdict v;
  v.stamp(m.stamp).finite(std::isfinite(m.clearance_m));
  return v.result();
}

Rejection check_stamp(const msg::Provenance& p, long long last_step, long long reader_step,
                      const InputLimits& l) {
  if (p.sim_step > std::uint64_t{1} << 62) return Rejection::kStampWindow;
  const auto step = static_cast<long long>(p.sim_step);
  if (last_step >= 0 && step < last_step) return Rejection::kStampBackwards;
  // Ahead of the reader (else of the run's end) by more than the window, in its step or in its
  // time of origin.
  const double window = l.stamp_window_s * l.plant_hz;
  const double limit = static_cast<double>(reader_step >= 0 ? reader_step : l.run_steps) + window;
  if (static_cast<double>(step) > limit || p.sim_time_s * l.plant_hz > limit) {
    return Rejection::kStampWindow;
  }
  return Rejection::kNone;
}

long RejectionCounts::total() const {
  long t = 0;
  for (const auto& row : n_) {
    for (long c : row) t += c;
  }
  return t;
}

void RejectionCounts::merge(const RejectionCounts& o) {
  for (std::size_t i = 0; i < n_.size(); ++i) {
    for (std::size_t j = 0; j < kRejectionKinds; ++j) n_[i][j] += o.n_[i][j];
  }
}

nlohmann::json rejections_to_json(const RejectionCounts& c) {
  nlohmann::json j = nlohmann::json::object();
  for (std::size_t t = 0; t < bus::kTopicCount; ++t) {
    for (std::size_t r = 1; r < kRejectionKinds; ++r) {
      const long n = c.count(t, static_cast<Rejection>(r));
      if (n > 0) {
        j[std::string(bus::topic_name(static_cast<bus::TopicId>(t)))]
         [std::string(rejection_name(static_cast<Rejection>(r)))] = n;
      }
    }
  }
  return j;
}

}  // namespace blf::node
