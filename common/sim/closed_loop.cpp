#include "sim/closed_loop.hpp"

#include <cmath>

#include "control/mixer.hpp"
#include "control/scaling.hpp"

namespace blf {

Vec3 predict_track(const ObstacleTrack& track, double t) {
  return track.position_m + track.velocity_m_s * (t - track.stamp_s);
}

namespace {
std::vector<int> obstacle_ids(const Scenario& s) {
  std::vector<int> ids;
  for (const auto& o : s.obstacles) ids.push_back(o.id);
  return ids;
}
}  // namespace

ClosedLoopSimulation::ClosedLoopSimulation(const Scenario& s)
    : s_(s),
      plant_(s.vehicle),
      disturbance_(make_disturbance(s)),
      div_(loop_divisors(s.rates)),
      h_(1.0 / s.rates.plant_hz),
      blf_(make_blf_params(s)),
      extraction_(make_extraction_params(s)),
      amfc_(make_amfc_params(s)),
      mixer_geometry_(make_mixer_geometry(s)),
      waypoints_(s.goal.waypoints_m, s.goal.waypoint_tolerance_m),
      metrics_(obstacle_ids(s), s.goal.waypoints_m.back(), s.goal.goal_tolerance_m),
      state_(s.initial_state),
      tracks_(s.obstacles.size()),
      obstacle_inputs_(s.obstacles.size()) {}

void ClosedLoopSimulation::perceive(double t) {
  for (std::size_t i = 0; i < s_.obstacles.size(); ++i) {
    tracks_[i] = {t, obstacle_position(s_.obstacles[i], t), obstacle_velocity(s_.obstacles[i], t)};
  }
}

void ClosedLoopSimulation::position_loop(double t) {
  for (std::size_t i = 0; i < s_.obstacles.size(); ++i) {
    const ObstacleConfig& oc = s_.obstacles[i];
    const SafetyRadius r = safety_radius(s_, oc, t);
    obstacle_inputs_[i] = {predict_track(tracks_[i], t),
                           tracks_[i].velocity_m_s,
                           r.radius_m,
                           r.rate_m_s,
                           oc.k2,
                           oc.c,
                           oc.exit_time_s};
  }
  const Vec3& x_d = waypoints_.update(state_.position_m);
  const double dt = div_.position * h_;
  const BlfTerms& terms =
      blf_.update(t, dt, state_.position_m, state_.velocity_m_s, x_d, obstacle_inputs_);
  setpoint_ = extract_attitude(extraction_, terms.u_N, s_.goal.yaw_rad);
}

void ClosedLoopSimulation::attitude_loop() {
  const double dt = div_.attitude * h_;
  const Vec3 tau = amfc_.update(dt, setpoint_.euler_rad, state_.euler_rad, state_.body_rate_rad_s);
  rotor_speed_ = mix(mixer_geometry_, {setpoint_.thrust_N, tau}).rotor_speed_rad_s;
}

void ClosedLoopSimulation::run(const std::function<void(const StepRecord&)>& on_step) {
  const long steps = std::lround(s_.duration_s * s_.rates.plant_hz);
  std::vector<ObstacleTruth> truth(s_.obstacles.size());
  for (long k = 0; k <= steps; ++k) {
    const double t = static_cast<double>(k) * h_;
    const bool last = k == steps;
    if (!last) {
      if (k % div_.perception == 0) perceive(t);
      if (k % div_.position == 0) position_loop(t);
      if (k % div_.attitude == 0) attitude_loop();
    }
    std::vector<Vec3> obstacle_positions;
    obstacle_positions.reserve(truth.size());
    for (std::size_t i = 0; i < truth.size(); ++i) {
      const ObstacleConfig& oc = s_.obstacles[i];
      const double eta = blf_.started_inside(i) ? scaling(t, oc.exit_time_s) : 1.0;
      truth[i] = {obstacle_position(oc, t), safety_radius(s_, oc, t).radius_m, eta};
      obstacle_positions.push_back(truth[i].position_m);
    }
    const bool ok = metrics_.observe(t, state_, rotor_speed_, truth);
    if (on_step) {
      on_step({t, &state_, rotor_speed_, std::move(obstacle_positions), &blf_.last_terms(),
               blf_.fq_hat(), &setpoint_});
    }
    if (!ok || last) break;
    state_ = rk4_step(plant_, disturbance_, state_, rotor_speed_, t, h_);
  }
}

}  // namespace blf
