// Declared parameters of the controllers, the fixes and the failsafes (scenario/params.hpp).
#include "scenario/declared_reader.hpp"

namespace blf {
namespace {

using scenario_detail::ge;
using scenario_detail::gt;
using scenario_detail::interval;
using scenario_detail::Value;

}  // namespace

const ParamSet<LoopRates>& rate_params() {
  using C = LoopRates;
  static const ParamSet<C> set{
      "rates",
      "LoopRates",
      {
          {"plant_hz", &C::plant_hz, "Hz", interval(0, true, kMaxPlantHz, false), "",
           "plant integration step and VehicleState"},
          {"attitude_hz", &C::attitude_hz, "Hz", gt(0), "", "AMFC loop; divides plant_hz"},
          {"position_hz", &C::position_hz, "Hz", gt(0), "", "BLF loop; divides plant_hz"},
          {"perception_hz", &C::perception_hz, "Hz", gt(0), "",
           "obstacle track updates; divides plant_hz"},
      }};
  return set;
}

const ParamSet<GoalConfig>& goal_params() {
  using C = GoalConfig;
  static const ParamSet<C> set{
      "goal",
      "GoalConfig",
      {
          {"waypoints_m",
           CustomField<C>{"list of vec3",
                          [](const Value& v, C& g) {
                            g.waypoints_m.clear();
                            for (const Value& w : v.list()) g.waypoints_m.push_back(w.vec3());
                            if (g.waypoints_m.empty()) {
                              v.fail("must contain at least one waypoint (the last is the goal)");
                            }
                          },
                          nullptr},
           "m (world)",
           {},
           "Remark 1",
           "non-empty; the last is the goal x_d",
           kRequired},
          {"waypoint_tolerance_m", &C::waypoint_tolerance_m, "m", gt(0), "Remark 1",
           "advance to the next waypoint when closer than this"},
          {"goal_tolerance_m", &C::goal_tolerance_m, "m", gt(0), "",
           "time_to_goal_s counts from within this"},
          {"yaw_deg", &C::yaw_rad, "deg", {}, "ψ_d", "Remark 8", false, kDegrees},
      }};
  return set;
}

const ParamSet<AmfcParams>& amfc_params() {
  using C = AmfcParams;
  static const ParamSet<C> set{
      "attitude_control",
      "AmfcParams",
      {
          {"beta1", &C::beta1, "", gt(0), "β̃_1", "leakage of Ĝ (33)"},
          {"beta2", &C::beta2, "", gt(0), "β̃_2", "leakage of v̂ (33)"},
          {"euler_p_gain_1_s", &C::euler_p_gain, "1/s", gt(0), "K_p",
           "Φ̇_d = K_p (Φ_d − Φ) (docs/fixes.md, fix 3)"},
          {"q_diag", &C::q_diag, "", gt(0), "Q", "(33)"},
          {"gamma1_diag", &C::gamma1_diag, "", gt(0), "γ̃_1", "learning rate of Ĝ (33)"},
          {"gamma2_diag", &C::gamma2_diag, "", gt(0), "γ̃_2", "learning rate of v̂ (33)"},
          {"p0_diag", &C::p0_diag, "", ge(0), "P(0)", "0 = start at the Riccati equilibrium"},
      }};
  return set;
}

const ParamSet<BlfGains>& blf_gain_params() {
  using C = BlfGains;
  static const ParamSet<C> set{
      "position_control",
      "BlfGains",
      {
          {"k1", &C::k1, "1/s", gt(0), "k_1", "(12b), (13e)"},
          {"k2", &C::k2, "1/s", gt(0), "k_2", "(12a)"},
          {"adapt_leak", &C::adapt_leak, "1/s", gt(0), "k_d", "leak of the adaptive law (14)"},
          {"c1", &C::c1, "", gt(0), "c_1", "(12b)"},
          {"c2", &C::c2, "", gt(0), "c_2", "(12a), (14)"},
          {"alpha_d_m_s", &C::alpha_d, "m/s", gt(0), "α_d", "robust term of (12a), (14)"},
          {"tau2_s", &C::tau2, "s", interval(0, true, 1, true), "τ_2",
           "low-pass time constant of (9)"},
          {"eps1", &C::eps1, "", gt(0), "ε_1", "Remark 5 regulariser"},
          {"fq_hat0", &C::fq_hat0, "m/s²", ge(0), "f̂_q(0)", "initial estimate of (14)"},
          {"z2_0_m_s", &C::z2_0, "m/s", {}, "z(0)", "initial state of the filter (9)"},
      }};
  return set;
}

const ParamSet<FailsafeConfig>& failsafe_attitude_params() {
  using C = FailsafeConfig;
  static const ParamSet<C> set{
      "failsafe.attitude",
      "FailsafeConfig",
      {
          {"setpoint_timeout_s", &C::attitude_setpoint_timeout_s, "s", gt(0), "",
           "an older AttitudeSetpoint is replaced by level hover"},
          {"descend_after_s", &C::attitude_descend_after_s, "s", gt(0), "",
           "at this age, descend (>= setpoint_timeout_s)"},
          {"descend_rate_m_s", &C::descend_rate_m_s, "m/s", ge(0), "", "bounded descent speed"},
          {"descend_gain_1_s", &C::descend_gain_1_s, "1/s", gt(0), "",
           "gain of the vertical speed loop"},
      }};
  return set;
}

const ParamSet<FailsafeConfig>& failsafe_mixer_params() {
  using C = FailsafeConfig;
  static const ParamSet<C> set{"failsafe.mixer",
                               "FailsafeConfig",
                               {
                                   {"input_timeout_s", &C::mixer_input_timeout_s, "s", gt(0), "",
                                    "an older ThrustTorque gives hover thrust and zero torque"},
                                   {"motors_off_after_s", &C::mixer_motors_off_after_s, "s", ge(0),
                                    "", "at this age, stop the rotors (0: never)"},
                               }};
  return set;
}

const ParamSet<FailsafeConfig>& failsafe_plant_params() {
  using C = FailsafeConfig;
  static const ParamSet<C> set{
      "failsafe.plant",
      "FailsafeConfig",
      {
          {"command_timeout_periods", &C::plant_command_timeout_periods, "",
           interval(1, false, 100000, false), "",
           "no new RotorCommand for more command periods than this: the last one is held and "
           "reported (`command_hold`)"},
          {"motors_off_after_s", &C::plant_motors_off_after_s, "s", ge(0), "",
           "no new RotorCommand for this long: the rotors stop, as an ESC's without a signal "
           "(0: never)"},
          {"in_lockstep",
           &C::plant_in_lockstep,
           "",
           {},
           "",
           "also in lockstep (off: a lockstep gap holds the last command, as the paper's runs)"},
      }};
  return set;
}

const ParamSet<FailsafeConfig>& failsafe_position_params() {
  using C = FailsafeConfig;
  static const ParamSet<C> set{
      "failsafe.position",
      "FailsafeConfig",
      {
          {"track_hold_after_s", &C::track_hold_after_s, "s", gt(0), "",
           "an older track is a worst-case obstacle and the vehicle holds"},
          {"stale_radius_growth_m_s", &C::stale_radius_growth_m_s, "m/s", ge(0), "",
           "R_i grows at this rate past the limit"},
          {"stale_radius_max_growth_m", &C::stale_radius_max_growth_m, "m", ge(0), "",
           "up to this much"},
      }};
  return set;
}

const ParamSet<SafetyFilterConfig>& safety_filter_params() {
  using C = SafetyFilterConfig;
  static const ParamSet<C> set{
      "position_control.safety_filter",
      "SafetyFilterConfig",
      {
          {"enabled", &C::enabled, "", {}, "", "turn the filter on"},
          {"standoff_m", &C::standoff_m, "m", ge(0), "δ₀", "kept beyond R_i"},
          {"barrier_rate_1_s", &C::barrier_rate_1_s, "1/s", gt(0), "γ", "rate of ḣ ≥ −γ h"},
          {"attitude_lag_s", &C::attitude_lag_s, "s", interval(0, true, 1, false), "",
           "the attitude loop's response lag (63 % of a tilt step: 52 ms measured)"},
          {"predict_state",
           &C::predict_state,
           "",
           {},
           "",
           "predict over the VehicleState's age with the commands sent; off: the age is added to "
           "the lag"},
          {"braking_fraction", &C::braking_fraction, "", interval(0, true, 1, false), "",
           "share of the braking capacity the braking distance may count on"},
          {"thrust_reserve_fraction", &C::thrust_reserve_fraction, "",
           interval(0, false, 0.9, false), "", "share of 4 k_l ω_max² kept for the torques"},
          {"force_disturbance_bound_N", &C::force_disturbance_bound_N, "N", ge(0), "‖f_d‖",
           "bound on the force disturbance of (2b)"},
          {"obstacle_accel_bound_m_s2", &C::obstacle_accel_bound_m_s2, "m/s²", ge(0), "",
           "bound on an obstacle's acceleration"},
          {"tangential_bias_m_s2", &C::tangential_bias_m_s2, "m/s²", ge(0), "",
           "sideways push that breaks head-on deadlocks"},
          {"velocity_sigmas", &C::velocity_sigmas, "", ge(0), "",
           "track velocity standard deviations added to the closing speed"},
          {"unlimited_thrust_to_weight", &C::unlimited_thrust_to_weight, "", gt(1), "",
           "the thrust bound assumed when the rotors are unlimited"},
          {"closing_acceleration_over_lag",
           &C::closing_acceleration_over_lag,
           "",
           {},
           "",
           "count the present acceleration towards a sphere over the lag, not coasting "
           "(docs/real_vehicle.md)"},
          {"blf_max_distance_ratio", &C::blf_max_distance_ratio, "", interval(0, true, 1, true),
           "γ_i of (10)", "capped here in (12)-(13) while the filter is on"},
      }};
  return set;
}

const ParamSet<DisturbanceObserverConfig>& disturbance_observer_params() {
  using C = DisturbanceObserverConfig;
  static const ParamSet<C> set{
      "position_control.disturbance_observer",
      "DisturbanceObserverConfig",
      {
          {"enabled",
           &C::enabled,
           "",
           {},
           "",
           "`auto`: on exactly when `safety_filter.enabled` is"},
          {"bandwidth_rad_s", &C::bandwidth_rad_s, "rad/s", gt(0), "",
           "both observer poles at −bandwidth"},
          {"max_force_N", &C::max_force_N, "N", ge(0), "‖f̂_d‖", "bound on the estimate"},
      }};
  return set;
}

const ParamSet<Scenario>& position_option_params() {
  using C = Scenario;
  static const ParamSet<C> set{
      "position_control",
      "Scenario",
      {
          {"velocity_mode",
           CustomField<C>{"`known` \\| `unknown`",
                          [](const Value& v, C& s) {
                            s.velocity_mode = v.choice({"known", "unknown"}) == "unknown"
                                                  ? ObstacleVelocityMode::kUnknown
                                                  : ObstacleVelocityMode::kKnown;
                          },
                          [](const C&) { return std::string("`known`"); }},
           "",
           {},
           "",
           "Theorem 1 (13a) / Prop. 2 (27)"},
          {"latency_compensation",
           CustomField<C>{
               "bool",
               [](const Value& v, C& s) { s.position_options.latency_compensation = v.boolean(); },
               [](const C& s) {
                 return std::string(s.position_options.latency_compensation ? "true" : "false");
               }},
           "",
           {},
           "",
           "not in the paper: predict the state forward by its age (docs/faults.md)"},
      }};
  return set;
}

const ParamSet<Scenario>& attitude_option_params() {
  using C = Scenario;
  static const ParamSet<C> set{
      "attitude_control",
      "Scenario",
      {
          {"law",
           CustomField<C>{"`amfc` \\| `cascaded`",
                          [](const Value& v, C& s) {
                            s.attitude_options.law = v.choice({"amfc", "cascaded"}) == "cascaded"
                                                         ? AttitudeLaw::kCascaded
                                                         : AttitudeLaw::kAmfc;
                          },
                          [](const C&) { return std::string("`amfc`"); }},
           "",
           {},
           "",
           "`amfc`: the paper's (33); `cascaded`: SO(3) attitude P, body-rate PID "
           "(docs/attitude_control.md)"},
          {"thrust_projection",
           &C::thrust_projection,
           "",
           {},
           "",
           "not in the paper: command f_sp (b3·b3_sp), at least the floor, while the attitude "
           "turns; `auto`: on exactly when the safety filter is (docs/safety_filter.md)"},
          {"latency_compensation",
           CustomField<C>{
               "bool",
               [](const Value& v, C& s) { s.attitude_options.latency_compensation = v.boolean(); },
               [](const C&) { return std::string("false"); }},
           "",
           {},
           "",
           "not in the paper: predict the attitude over the state's age "
           "(docs/attitude_control.md)"},
      }};
  return set;
}

const ParamSet<CascadedAttitudeParams>& cascaded_attitude_params() {
  using C = CascadedAttitudeParams;
  static const ParamSet<C> set{
      "attitude_control.cascaded",
      "CascadedAttitudeParams",
      {
          {"attitude_gain_1_s", &C::attitude_gain_1_s, "1/s", gt(0), "K_R",
           "ω_d = −K_R e_R, [roll, pitch, yaw]"},
          {"rate_p_gain_1_s", &C::rate_p_gain_1_s, "1/s", ge(0), "K_ω", "on e_ω = ω_d − ω"},
          {"rate_i_gain_1_s2", &C::rate_i_gain_1_s2, "1/s²", ge(0), "K_i", "on ∫e_ω"},
          {"rate_d_gain", &C::rate_d_gain, "", ge(0), "K_d", "on dω/dt"},
          {"max_rate_rad_s", &C::max_rate_rad_s, "rad/s", gt(0), "", "saturation of ω_d"},
          {"rate_integral_limit_rad", &C::rate_integral_limit_rad, "rad", ge(0), "",
           "anti-windup: |∫e_ω| per axis"},
          {"inertia_kg_m2",
           MatrixField<C>{&C::inertia_kg_m2, MatrixKind::kPositiveDefinite},
           "kg m²",
           {},
           "Ĵ",
           "the known or identified inertia; never the plant's `vehicle.inertia_kg_m2`"},
      }};
  return set;
}

const ParamSet<EstimatorConfig>& estimator_params() {
  using C = EstimatorConfig;
  static const ParamSet<C> set{
      "estimator",
      "EstimatorConfig",
      {
          {"enabled",
           &C::enabled,
           "",
           {},
           "",
           "the state_estimator process runs and the controllers fly on its estimate"},
          {"attitude_gain_1_s", &C::attitude_gain_1_s, "1/s", gt(0), "k_P",
           "complementary filter: pull towards each attitude fix"},
          {"gyro_bias_gain_1_s2", &C::gyro_bias_gain_1_s2, "1/s²", ge(0), "k_I",
           "complementary filter: gyro bias learning"},
          {"max_gyro_bias_rad_s", &C::max_gyro_bias_rad_s, "rad/s", ge(0), "",
           "bound on the bias estimate, per axis"},
          {"accel_noise_m_s2", &C::accel_noise_m_s2, "m/s²", gt(0), "",
           "assumed accelerometer noise (process noise of [p, v])"},
          {"position_noise_m", &C::position_noise_m, "m", gt(0), "", "assumed position fix noise"},
          {"velocity_noise_m_s", &C::velocity_noise_m_s, "m/s", gt(0), "",
           "assumed velocity fix noise"},
      }};
  return set;
}

const std::vector<const ParamSet<FixesConfig>*>& fix_params() {
  using C = FixesConfig;
  static const ParamSet<C> thrust_floor{
      "fixes.thrust_floor",
      "FixesConfig",
      {
          {"enabled", &C::thrust_floor, "", {}, "", "fix 1: a floor on u3 and a tilt limit"},
          {"u3_min_fraction_of_weight", &C::u3_min_fraction_of_weight, "of M g",
           interval(0, true, 1, false), "", "the floor on u3 of (29)"},
          {"tilt_limit_deg", &C::tilt_limit_rad, "deg", interval(0, true, 90, true), "",
           "before (29)-(30)", false, kDegrees},
      }};
  static const ParamSet<C> torque_scale{
      "fixes.torque_disturbance_scale",
      "FixesConfig",
      {
          {"enabled", &C::scale_torque_disturbance, "", {}, "", "fix 2: scale τ_d"},
          {"scale", &C::torque_disturbance_scale, "", ge(0), "", "τ_d of the file is times this"},
      }};
  static const ParamSet<C> zero_ff{
      "fixes.zero_euler_accel_feedforward",
      "FixesConfig",
      {
          {"enabled", &C::zero_euler_accel_feedforward, "", {}, "", "fix 3: Φ̈_d = 0 in (33)"},
      }};
  static const ParamSet<C> speed_limit{
      "fixes.attractive_speed_limit",
      "FixesConfig",
      {
          {"enabled",
           &C::attractive_speed_limit,
           "",
           {},
           "",
           "fix 4: saturate the attractive part of α_1"},
          {"max_speed_m_s", &C::attractive_speed_limit_m_s, "m/s", gt(0), "", ""},
      }};
  static const ParamSet<C> projection{
      "fixes.adaptive_gain_projection",
      "FixesConfig",
      {
          {"enabled", &C::adaptive_gain_projection, "", {}, "", "fix 5: bound v̂ of (33)"},
          {"v_hat_limit", &C::v_hat_limit, "", gt(0), "", "v̂ is projected onto [−limit, limit]"},
      }};
  static const std::vector<const ParamSet<C>*> sets = {&thrust_floor, &torque_scale, &zero_ff,
                                                       &speed_limit, &projection};
  return sets;
}

}  // namespace blf
