#include "sim/stages.hpp"

#include "control/chance_radius.hpp"

namespace blf {

PlantStage::PlantStage(const Scenario& s)
    : s_(s), params_(s.vehicle), disturbance_(make_disturbance(s)), state_(s.initial_state) {}

void PlantStage::step(double t, double h) {
  state_ = rk4_step(params_, disturbance_, state_, rotor_, t, h);
}

std::vector<ObstacleSample> PlantStage::obstacle_truth(double t) const {
  std::vector<ObstacleSample> out;
  out.reserve(s_.obstacles.size());
  for (const auto& o : s_.obstacles)
    out.push_back({obstacle_position(o, t), obstacle_velocity(o, t)});
  return out;
}

PerceptionStage::PerceptionStage(const Scenario& s)
    : s_(s),
      noiseless_(s.perception.measurement_cov_m2.isZero()),
      rng_(s.seed),
      noise_factor_(s.perception.measurement_cov_m2),
      tracks_(s.obstacles.size()) {
  for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
    filters_.emplace_back(s.perception.measurement_cov_m2, s.perception.accel_noise_m_s2);
  }
}

const std::vector<TrackEstimate>& PerceptionStage::update(
    double t, const std::vector<ObstacleSample>& truth) {
  std::normal_distribution<double> n01(0.0, 1.0);
  for (std::size_t i = 0; i < truth.size(); ++i) {
    TrackEstimate& tr = tracks_[i];
    tr.stamp_s = t;
    if (noiseless_) {
      tr.position_m = truth[i].position_m;
      tr.velocity_m_s = truth[i].velocity_m_s;
      tr.position_cov_m2 = s_.obstacles[i].position_cov_m2;
      continue;
    }
    const Vec3 white(n01(rng_), n01(rng_), n01(rng_));
    filters_[i].update(t, truth[i].position_m + noise_factor_.matrixL() * white);
    tr.position_m = filters_[i].position();
    tr.velocity_m_s = filters_[i].velocity();
    tr.position_cov_m2 = filters_[i].position_cov();
    tr.velocity_cov_m2_s2 = filters_[i].velocity_cov();
  }
  return tracks_;
}

PositionStage::PositionStage(const Scenario& s)
    : s_(s),
      dt_(static_cast<double>(loop_divisors(s.rates).position) / s.rates.plant_hz),
      blf_(make_blf_params(s)),
      extraction_(make_extraction_params(s)),
      waypoints_(s.goal.waypoints_m, s.goal.waypoint_tolerance_m),
      yaw_rad_(s.goal.yaw_rad),
      inputs_(s.obstacles.size()),
      radii_(s.obstacles.size()) {}

void PositionStage::set_goal(std::vector<Vec3> waypoints_m, double tolerance_m, double yaw_rad) {
  waypoints_ = WaypointSequence(std::move(waypoints_m), tolerance_m);
  yaw_rad_ = yaw_rad;
}

const AttitudeSetpoint& PositionStage::update(double t, const QuadState& x,
                                              const std::vector<TrackEstimate>& tracks,
                                              const Mat3& vehicle_cov) {
  for (std::size_t i = 0; i < s_.obstacles.size(); ++i) {
    const ObstacleConfig& oc = s_.obstacles[i];
    const TrackEstimate& tr = tracks[i];
    SafetyRadius r = safety_radius(s_, oc, t);
    if (s_.chance.enabled) {  // Prop. 1 with the covariances perception reports
      r = {chance_constrained_radius(*oc.semi_axes_m, s_.chance.vehicle_radius_m, vehicle_cov,
                                     tr.position_cov_m2, s_.chance.delta),
           0.0};
    }
    radii_[i] = r.radius_m;
    // Between track updates, each track is predicted forward with its velocity estimate.
    inputs_[i] = {tr.position_m + tr.velocity_m_s * (t - tr.stamp_s),
                  tr.velocity_m_s,
                  r.radius_m,
                  r.rate_m_s,
                  oc.k2,
                  oc.c,
                  oc.exit_time_s};
  }
  const Vec3& x_d = waypoints_.update(x.position_m);
  const BlfTerms& terms = blf_.update(t, dt_, x.position_m, x.velocity_m_s, x_d, inputs_);
  setpoint_ = extract_attitude(extraction_, terms.u_N, yaw_rad_);
  return setpoint_;
}

AttitudeStage::AttitudeStage(const Scenario& s)
    : dt_(static_cast<double>(loop_divisors(s.rates).attitude) / s.rates.plant_hz),
      amfc_(make_amfc_params(s)) {}

Wrench AttitudeStage::update(const AttitudeSetpoint& sp, const QuadState& x) {
  return {sp.thrust_N, amfc_.update(dt_, sp.euler_rad, x.euler_rad, x.body_rate_rad_s)};
}

}  // namespace blf
