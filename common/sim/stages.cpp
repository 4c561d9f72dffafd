#include "sim/stages.hpp"

#include <algorithm>
#include <cmath>

#include "control/chance_radius.hpp"
#include "model/rotation.hpp"

namespace blf {

PlantStage::PlantStage(const Scenario& s)
    : s_(s),
      params_(s.vehicle),
      disturbance_(make_disturbance(s)),
      sensors_(s.sensors, s.seed ^ 0x5e75025ULL),  // a stream of its own, apart from perception's
      state_(s.initial_state),
      motor_lag_(s.vehicle.rotors.time_constant_s > 0.0) {
  if (motor_lag_) rotor_ = command_ = Vec4::Constant(hover_rotor_speed(s.vehicle));
}

void PlantStage::apply(const Vec4& rotor_speed_rad_s) {
  command_ = rotor_speed_rad_s;
  if (motor_lag_) return;  // the motors follow it in step()
  // The idle speed applies to a running motor's command; 0 stops it.
  rotor_ = params_.rotors.min_speed_rad_s > 0.0
               ? reachable_rotor_speeds(params_.rotors, rotor_speed_rad_s)
               : rotor_speed_rad_s;
}

void PlantStage::step(double t, double h) {
  if (!motor_lag_) {  // the paper's instantaneous rotors
    state_ = rk4_step(params_, disturbance_, state_, rotor_, t, h);
    return;
  }
  state_ = rk4_step_with_motors(params_, disturbance_, state_, rotor_, command_, t, h);
  rotor_ = motor_speeds_after(params_.rotors, rotor_, command_, h);
}

SensorSample PlantStage::sense(double t, bool fix) {
  const Wrench w = wrench_from_rotor_speeds(params_.rotors, rotor_);
  const Vec3 accel =
      dynamics(params_, state_, w, disturbance_.force_N.value(t), disturbance_.torque_N_m.value(t))
          .velocity_m_s;
  return sensors_.sample(state_, accel, params_.gravity_m_s2, fix);
}

void PlantStage::obstacle_truth(double t, std::vector<ObstacleSample>& out) const {
  out.resize(s_.obstacles.size());
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i] = {obstacle_position(s_.obstacles[i], t), obstacle_velocity(s_.obstacles[i], t)};
}

const char* failsafe_name(FailsafeState s) {
  switch (s) {
    case FailsafeState::kNone:
      return "none";
    case FailsafeState::kLevelHover:
      return "level_hover";
    case FailsafeState::kDescend:
      return "descend";
    case FailsafeState::kMixerHover:
      return "mixer_hover";
    case FailsafeState::kMotorsOff:
      return "motors_off";
    case FailsafeState::kTrackHold:
      return "track_hold";
    case FailsafeState::kCommandHold:
      return "command_hold";
  }
  return "unknown";
}

std::vector<TrackEstimate> prior_tracks(const Scenario& s) {
  std::vector<TrackEstimate> out(s.obstacles.size());
  for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
    out[i].position_m = obstacle_position(s.obstacles[i], 0.0);
    out[i].velocity_m_s = obstacle_velocity(s.obstacles[i], 0.0);
    out[i].position_cov_m2 = s.obstacles[i].position_cov_m2;
  }
  return out;
}

PerceptionStage::PerceptionStage(const Scenario& s)
    : s_(s),
      noiseless_(s.perception.measurement_cov_m2.isZero()),
      rng_(s.seed),
      noise_factor_(s.perception.measurement_cov_m2),
      tracks_(prior_tracks(s)) {
  for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
    filters_.emplace_back(s.perception.measurement_cov_m2, s.perception.accel_noise_m_s2);
  }
}

const TrackEstimate& PerceptionStage::measure(std::size_t i, double t,
                                              const ObstacleSample& truth) {
  TrackEstimate& tr = tracks_[i];
  if (t < tr.stamp_s) return tr;  // older than the track (a reordered link): no news
  tr.stamp_s = t;
  if (noiseless_) {
    tr.position_m = truth.position_m;
    tr.velocity_m_s = truth.velocity_m_s;
    tr.position_cov_m2 = s_.obstacles[i].position_cov_m2;
    return tr;
  }
  const Vec3 white(n01_(rng_), n01_(rng_), n01_(rng_));
  filters_[i].update(t, truth.position_m + noise_factor_.matrixL() * white);
  tr.position_m = filters_[i].position();
  tr.velocity_m_s = filters_[i].velocity();
  tr.position_cov_m2 = filters_[i].position_cov();
  tr.velocity_cov_m2_s2 = filters_[i].velocity_cov();
  return tr;
}

PositionStage::PositionStage(const Scenario& s)
    : s_(s),
      dt_(static_cast<double>(loop_divisors(s.rates).position) / s.rates.plant_hz),
      blf_(make_blf_params(s)),
      extraction_(make_extraction_params(s)),
      waypoints_(s.goal.waypoints_m, s.goal.waypoint_tolerance_m),
      yaw_rad_(s.goal.yaw_rad),
      inputs_(s.obstacles.size()),
      radii_(s.obstacles.size()) {
  if (s.position_options.safety_filter.enabled) {
    filter_.emplace(make_safety_filter_params(s));
    predictor_ = make_predictor_params(s);
  }
  if (s.position_options.disturbance_observer_on()) {
    dob_.emplace(make_disturbance_observer_params(s));
  }
}

void PositionStage::set_goal(std::vector<Vec3> waypoints_m, double tolerance_m, double yaw_rad) {
  waypoints_ = WaypointSequence(std::move(waypoints_m), tolerance_m);
  yaw_rad_ = yaw_rad;
}

const AttitudeSetpoint& PositionStage::update(double t, const QuadState& x_in, double state_time_s,
                                              const std::vector<TrackEstimate>& tracks,
                                              const Mat3& vehicle_cov) {
  QuadState x = x_in;
  const double state_age = t - state_time_s;
  if (dob_) {  // on the measured state, with the thrust in force when it was measured
    const CommandSample* c = command_in_force(sent_, state_time_s);
    const double thrust = c ? c->u_N.norm() : s_.vehicle.mass_kg * s_.vehicle.gravity_m_s2;
    dob_->update(state_time_s, x_in.velocity_m_s, rotation_from_euler(x_in.euler_rad).col(2),
                 thrust);
  }
  if (filter_ && s_.position_options.safety_filter.predict_state) {
    // Over the measured age with the commands actually sent (docs/safety_filter.md).
    const TranslationalState pr = predict_translation(
        predictor_, {x.position_m, x.velocity_m_s}, rotation_from_euler(x.euler_rad).col(2),
        state_time_s, t, sent_, disturbance_estimate_N());
    x.position_m = pr.position_m;
    x.velocity_m_s = pr.velocity_m_s;
    body_z_ = pr.body_z;
  } else if (filter_) {
    body_z_ = rotation_from_euler(x.euler_rad).col(2);
  } else if (s_.position_options.latency_compensation) {
    x.position_m += x.velocity_m_s * state_age;  // constant velocity over the age
  }
  const FailsafeConfig& fs = s_.failsafe;
  const double q = s_.perception.accel_noise_m_s2;
  bool stale = false;
  for (std::size_t i = 0; i < s_.obstacles.size(); ++i) {
    const ObstacleConfig& oc = s_.obstacles[i];
    const TrackEstimate& tr = tracks[i];
    const double age = t - tr.stamp_s;
    SafetyRadius r = safety_radius(s_, oc, t);
    if (s_.chance.enabled) {  // Prop. 1 with the covariance predicted to t (CV process noise)
      const Mat3 cov = tr.position_cov_m2 + age * age * tr.velocity_cov_m2_s2 +
                       (q * q * age * age * age / 3.0) * Mat3::Identity();
      r = {chance_constrained_radius(*oc.semi_axes_m, s_.chance.vehicle_radius_m, vehicle_cov, cov,
                                     s_.chance.delta),
           0.0};
    }
    if (age > fs.track_hold_after_s) {  // worst case: the unseen obstacle may have come closer
      stale = true;
      const double growth = fs.stale_radius_growth_m_s * (age - fs.track_hold_after_s);
      const bool capped = growth >= fs.stale_radius_max_growth_m;
      r.radius_m += capped ? fs.stale_radius_max_growth_m : growth;
      r.rate_m_s += capped ? 0.0 : fs.stale_radius_growth_m_s;
    }
    radii_[i] = r.radius_m;
    // Between track updates, each track is predicted forward with its velocity estimate.
    inputs_[i] = {tr.position_m + tr.velocity_m_s * age,
                  tr.velocity_m_s,
                  r.radius_m,
                  r.rate_m_s,
                  oc.k2,
                  oc.c,
                  oc.exit_time_s};
  }
  if (stale && failsafe_.state() != FailsafeState::kTrackHold) hold_position_m_ = x.position_m;
  failsafe_.set(t, stale ? FailsafeState::kTrackHold : FailsafeState::kNone);
  const Vec3 x_d = stale ? hold_position_m_ : waypoints_.update(x.position_m);
  // The BLF's own time starts with this controller, so that the exit time (11) counts from the
  // first update; a controller (re)started mid-flight, later than 0.1 s into it, also starts its
  // filter at the measured velocity.
  if (!t0_) {
    t0_ = t;
    if (t > 0.1) blf_.warm_start(x.velocity_m_s);
  }
  const BlfTerms& terms = blf_.update(t - *t0_, dt_, x.position_m, x.velocity_m_s, x_d, inputs_);
  command_N_ = terms.u_N;
  if (dob_) command_N_ -= dob_->force_N();  // the estimated f_d, cancelled
  if (filter_) apply_filter(t, state_age, x, tracks);
  setpoint_ = extract_attitude(extraction_, command_N_, yaw_rad_);
  // While the body turns, the thrust it would push into a sphere with is held back.
  if (filter_ && filter_result_.thrust_N > 0.0) setpoint_.thrust_N = filter_result_.thrust_N;
  if (filter_ || dob_) {  // what the vehicle will make of it: the mixer caps the thrust
    const double limit = rotor_thrust_limit_N(s_.vehicle.rotors);
    const double thrust = limit > 0.0 ? std::min(setpoint_.thrust_N, limit) : setpoint_.thrust_N;
    sent_.push_back({t, thrust * rotation_from_euler(setpoint_.euler_rad).col(2)});
    if (sent_.size() > 2 && sent_[1].t_s < t - 1.0) sent_.erase(sent_.begin());
  }
  return setpoint_;
}

void PositionStage::apply_filter(double t, double age, const QuadState& x,
                                 const std::vector<TrackEstimate>& tracks) {
  const SafetyFilterConfig& c = s_.position_options.safety_filter;
  filter_obstacles_.resize(inputs_.size());
  for (std::size_t i = 0; i < inputs_.size(); ++i) {
    FilterObstacle& o = filter_obstacles_[i];
    o.position_m = inputs_[i].position_m;
    o.velocity_m_s = inputs_[i].velocity_m_s;
    o.velocity_cov_m2_s2 = tracks[i].velocity_cov_m2_s2;
    o.radius_m = inputs_[i].radius_m;
    o.radius_rate_m_s = inputs_[i].radius_rate_m_s;
    o.exiting = blf_.started_inside(i);  // eq. (11), latched at the first update
    o.time_s = t - *t0_;
    o.exit_time_s = inputs_[i].exit_time_s;
  }
  // The time before this command acts: the attitude loop's lag and one position period, plus
  // the state's age when it is not predicted away.
  const double tau = c.attitude_lag_s + dt_ + (c.predict_state ? 0.0 : std::max(age, 0.0));
  Vec3 accel = Vec3::Zero();
  if (c.closing_acceleration_over_lag && !sent_.empty()) {
    // The acceleration the vehicle has now (its thrust along its body axis), which a slow inner
    // loop keeps for much of the lag (docs/real_vehicle.md).
    const double m = s_.vehicle.mass_kg;
    accel = (sent_.back().u_N.norm() * body_z_ - s_.vehicle.linear_drag_kg_s * x.velocity_m_s +
             disturbance_estimate_N()) /
                m -
            Vec3(0.0, 0.0, s_.vehicle.gravity_m_s2);
  }
  filter_result_ = filter_->filter(command_N_, x.position_m, x.velocity_m_s, filter_obstacles_, tau,
                                   body_z_, accel);
  command_N_ = filter_result_.u_N;
  SafetyFilterStats& st = filter_stats_;
  ++st.steps;
  st.max_state_age_s = std::max(st.max_state_age_s, age);
  st.min_barrier_m_s = std::min(st.min_barrier_m_s, filter_result_.min_barrier_m_s);
  if (filter_result_.constrained) {
    ++st.active_steps;
    if (!st.first_active_s) st.first_active_s = t;
    st.max_change_N = std::max(st.max_change_N, filter_result_.change_N);
  }
  if (filter_result_.fallback) {
    ++st.fallback_steps;
    st.last_fallback_s = t;
  }
}

AttitudeStage::AttitudeStage(const Scenario& s)
    : s_(s),
      dt_(static_cast<double>(loop_divisors(s.rates).attitude) / s.rates.plant_hz),
      law_(s.attitude_options.law),
      amfc_(make_amfc_params(s)),
      cascaded_(s.attitude_options.cascaded),
      thrust_projection_(s.thrust_projection_on()),
      thrust_floor_N_(make_extraction_params(s).u3_min_N),
      last_yaw_rad_(s.goal.yaw_rad) {}

Wrench AttitudeStage::update(const AttitudeSetpoint& sp, const QuadState& x) {
  double thrust = sp.thrust_N;
  if (thrust_projection_) {  // only what the current body axis can give towards the setpoint's
    const double c =
        rotation_from_euler(x.euler_rad).col(2).dot(rotation_from_euler(sp.euler_rad).col(2));
    thrust = std::max(std::min(thrust, thrust_floor_N_), thrust * c);
  }
  const Vec3 tau = law_ == AttitudeLaw::kCascaded
                       ? cascaded_.update(dt_, sp.euler_rad, x.euler_rad, x.body_rate_rad_s)
                       : amfc_.update(dt_, sp.euler_rad, x.euler_rad, x.body_rate_rad_s);
  return {thrust, tau};
}

Wrench AttitudeStage::update(double t, const AttitudeSetpoint* sp, double sp_time_s,
                             const QuadState& measured, double state_age_s) {
  QuadState x = measured;
  if (s_.attitude_options.latency_compensation && state_age_s > 0.0) {
    // The attitude the vehicle has now, with the body rate held over the age.
    x.euler_rad = euler_from_rotation(
        rotation_from_euler(x.euler_rad) * rotation_exp(x.body_rate_rad_s * state_age_s),
        x.euler_rad.z());
  }
  const FailsafeConfig& fs = s_.failsafe;
  const double age = sp != nullptr ? t - sp_time_s : t;  // none yet: stale since t = 0, and at
                                                         // least level hover
  FailsafeState want = FailsafeState::kNone;
  if (age > fs.attitude_descend_after_s) {
    want = FailsafeState::kDescend;
  } else if (age > fs.attitude_setpoint_timeout_s || sp == nullptr) {
    want = FailsafeState::kLevelHover;
  }
  failsafe_.set(t, want, sp == nullptr && age <= fs.attitude_setpoint_timeout_s);
  if (want == FailsafeState::kNone) {
    last_yaw_rad_ = sp->euler_rad.z();
    return update(*sp, x);
  }
  // Level at the last commanded yaw; hover thrust (tilt-compensated), plus a vertical speed loop
  // towards -descend_rate_m_s once descending.
  const double m = s_.vehicle.mass_kg, g = s_.vehicle.gravity_m_s2;
  const double vz_ref = want == FailsafeState::kDescend ? -fs.descend_rate_m_s : 0.0;
  const double tilt = std::max(std::cos(x.euler_rad.x()) * std::cos(x.euler_rad.y()), 0.5);
  double thrust = m * (g + fs.descend_gain_1_s * (vz_ref - x.velocity_m_s.z())) / tilt;
  thrust = std::clamp(thrust, 0.2 * m * g, 2.0 * m * g);
  AttitudeSetpoint level;
  level.thrust_N = thrust;
  level.euler_rad = Vec3(0.0, 0.0, last_yaw_rad_);
  return update(level, x);
}

MixerOutput MixerStage::update(double t, const Wrench* w, double w_time_s) {
  const FailsafeConfig& fs = s_.failsafe;
  const double age = w != nullptr ? t - w_time_s : t;
  FailsafeState want = FailsafeState::kNone;
  if (fs.mixer_motors_off_after_s > 0.0 && age > fs.mixer_motors_off_after_s) {
    want = FailsafeState::kMotorsOff;
  } else if (age > fs.mixer_input_timeout_s || w == nullptr) {
    want = FailsafeState::kMixerHover;
  }
  failsafe_.set(t, want, w == nullptr && age <= fs.mixer_input_timeout_s);
  switch (want) {
    case FailsafeState::kMotorsOff:
      return MixerOutput{};  // rotors stopped
    case FailsafeState::kMixerHover:
      return mix(geometry_, {s_.vehicle.mass_kg * s_.vehicle.gravity_m_s2, Vec3::Zero()});
    default:
      return mix(geometry_, *w);
  }
}

}  // namespace blf
