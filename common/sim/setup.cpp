#include "sim/setup.hpp"

#include <cmath>
#include <numbers>

#include "control/chance_radius.hpp"

namespace blf {

BlfParams make_blf_params(const Scenario& s) {
  BlfParams p;
  p.gains = s.blf;
  p.velocity_mode = s.velocity_mode;
  p.attractive_speed_limit_m_s =
      s.fixes.attractive_speed_limit ? s.fixes.attractive_speed_limit_m_s : 0.0;
  p.mass_kg = s.vehicle.mass_kg;
  p.linear_drag_kg_s = s.vehicle.linear_drag_kg_s;
  p.gravity_m_s2 = s.vehicle.gravity_m_s2;
  if (s.position_options.safety_filter.enabled) {
    const double r = s.position_options.safety_filter.blf_max_distance_ratio;
    p.max_gamma_squared = r * r;
  }
  return p;
}

ExtractionParams make_extraction_params(const Scenario& s) {
  ExtractionParams p;
  if (s.fixes.thrust_floor) {
    p.u3_min_N = s.fixes.u3_min_fraction_of_weight * s.vehicle.mass_kg * s.vehicle.gravity_m_s2;
    p.tilt_limit_rad = s.fixes.tilt_limit_rad;
  }
  return p;
}

AmfcParams make_amfc_params(const Scenario& s) {
  AmfcParams p = s.amfc;
  p.euler_accel_feedforward = !s.fixes.zero_euler_accel_feedforward;
  p.v_hat_limit = s.fixes.adaptive_gain_projection ? s.fixes.v_hat_limit : 0.0;
  return p;
}

SafetyFilterParams make_safety_filter_params(const Scenario& s) {
  const SafetyFilterConfig& c = s.position_options.safety_filter;
  const double weight = s.vehicle.mass_kg * s.vehicle.gravity_m_s2;
  SafetyFilterParams p;
  p.mass_kg = s.vehicle.mass_kg;
  p.gravity_m_s2 = s.vehicle.gravity_m_s2;
  p.linear_drag_kg_s = s.vehicle.linear_drag_kg_s;
  const double floor = s.fixes.thrust_floor ? s.fixes.u3_min_fraction_of_weight * weight : 0.0;
  const double deg = std::numbers::pi / 180.0;
  const double tilt =
      s.fixes.thrust_floor ? std::min(s.fixes.tilt_limit_rad, 89.0 * deg) : 85.0 * deg;
  const double limit = rotor_thrust_limit_N(s.vehicle.rotors);
  const double thrust_max = limit > 0.0 ? (1.0 - c.thrust_reserve_fraction) * limit
                                        : c.unlimited_thrust_to_weight * weight;
  p.thrust = ThrustSet(floor, tilt, thrust_max);
  p.force_disturbance_bound_N = c.force_disturbance_bound_N;
  p.obstacle_accel_bound_m_s2 = c.obstacle_accel_bound_m_s2;
  p.standoff_m = c.standoff_m;
  p.barrier_rate_1_s = c.barrier_rate_1_s;
  p.braking_fraction = c.braking_fraction;
  p.tangential_bias_m_s2 = c.tangential_bias_m_s2;
  p.velocity_sigmas = c.velocity_sigmas;
  return p;
}

PredictorParams make_predictor_params(const Scenario& s) {
  PredictorParams p;
  p.mass_kg = s.vehicle.mass_kg;
  p.gravity_m_s2 = s.vehicle.gravity_m_s2;
  p.linear_drag_kg_s = s.vehicle.linear_drag_kg_s;
  p.attitude_lag_s = s.position_options.safety_filter.attitude_lag_s;
  p.step_s = 1.0 / s.rates.plant_hz;
  return p;
}

DisturbanceObserverParams make_disturbance_observer_params(const Scenario& s) {
  DisturbanceObserverParams p;
  p.mass_kg = s.vehicle.mass_kg;
  p.gravity_m_s2 = s.vehicle.gravity_m_s2;
  p.linear_drag_kg_s = s.vehicle.linear_drag_kg_s;
  p.bandwidth_rad_s = s.position_options.disturbance_observer.bandwidth_rad_s;
  p.max_force_N = s.position_options.disturbance_observer.max_force_N;
  return p;
}

Disturbance make_disturbance(const Scenario& s) {
  Disturbance d = s.disturbance;
  if (s.fixes.scale_torque_disturbance) {
    d.torque_N_m = d.torque_N_m.scaled(s.fixes.torque_disturbance_scale);
  }
  return d;
}

RotorGeometry make_mixer_geometry(const Scenario& s) {
  return s.vehicle.rotors;
}

Vec3 obstacle_position(const ObstacleConfig& o, double t) {
  return o.initial_position_m + o.velocity_m_s.integral(t);
}

Vec3 obstacle_velocity(const ObstacleConfig& o, double t) {
  return o.velocity_m_s.value(t);
}

SafetyRadius safety_radius(const Scenario& s, const ObstacleConfig& o, double t) {
  if (s.chance.enabled) {
    return {chance_constrained_radius(*o.semi_axes_m, s.chance.vehicle_radius_m,
                                      s.chance.vehicle_position_cov_m2, o.position_cov_m2,
                                      s.chance.delta),
            0.0};
  }
  const SafetyBound& b = o.bound;
  return {b.radius_m + b.amplitude_m * std::sin(b.omega_rad_s * t),
          b.amplitude_m * b.omega_rad_s * std::cos(b.omega_rad_s * t)};
}

LoopDivisors loop_divisors(const LoopRates& r) {
  auto div = [&](double hz) { return static_cast<int>(std::lround(r.plant_hz / hz)); };
  return {div(r.attitude_hz), div(r.position_hz), div(r.perception_hz)};
}

}  // namespace blf
