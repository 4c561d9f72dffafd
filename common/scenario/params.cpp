#include "scenario/params.hpp"

#include <stdexcept>

namespace blf {
namespace {

using scenario_detail::ge;
using scenario_detail::gt;
using scenario_detail::interval;

template <class T>
std::string table(const ParamSet<T>& set) {
  static const T defaults{};  // the struct's member initializers are the defaults
  std::string out =
      "| key | type | unit | default | range | paper | meaning |\n"
      "|---|---|---|---|---|---|---|\n";
  for (const Param<T>& p : set.params) {
    std::string type, def, range;
    std::visit(
        [&](auto field) {
          using F = std::remove_cvref_t<decltype(defaults.*field)>;
          if constexpr (std::is_same_v<F, double>) {
            type = "number";
            def = scenario_detail::format_number(defaults.*field);
            range = p.range.describe();
          } else if constexpr (std::is_same_v<F, bool>) {
            type = "bool";
            def = defaults.*field ? "true" : "false";
          } else {
            type = "`auto` \\| `true` \\| `false`";
            const F& v = defaults.*field;
            def = !v.has_value() ? "`auto`" : (*v ? "true" : "false");
          }
        },
        p.field);
    out += "| `" + std::string(p.key) + "` | " + type + " | " + std::string(p.unit) + " | " + def +
           " | " + range + " | " + std::string(p.symbol) + " | " + std::string(p.meaning) + " |\n";
  }
  return out;
}

}  // namespace

const ParamSet<LoopRates>& rate_params() {
  using C = LoopRates;
  static const ParamSet<C> set{
      "rates",
      "LoopRates",
      {
          {"plant_hz", &C::plant_hz, "Hz", gt(0), "", "plant integration step and VehicleState"},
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
          {"waypoint_tolerance_m", &C::waypoint_tolerance_m, "m", gt(0), "Remark 1",
           "advance to the next waypoint when closer than this"},
          {"goal_tolerance_m", &C::goal_tolerance_m, "m", gt(0), "",
           "time_to_goal_s counts from within this"},
      }};
  return set;
}

const ParamSet<AmfcParams>& amfc_params() {
  using C = AmfcParams;
  static const ParamSet<C> set{"attitude_control",
                               "AmfcParams",
                               {
                                   {"beta1", &C::beta1, "", gt(0), "β̃_1", "leakage of Ĝ (33)"},
                                   {"beta2", &C::beta2, "", gt(0), "β̃_2", "leakage of v̂ (33)"},
                                   {"euler_p_gain_1_s", &C::euler_p_gain, "1/s", gt(0), "K_p",
                                    "Φ̇_d = K_p (Φ_d − Φ) (docs/fixes.md, fix 3)"},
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

std::vector<std::string_view> declared_sections() {
  return {rate_params().section,
          goal_params().section,
          blf_gain_params().section,
          amfc_params().section,
          safety_filter_params().section,
          disturbance_observer_params().section,
          failsafe_attitude_params().section,
          failsafe_mixer_params().section,
          failsafe_position_params().section};
}

std::string params_markdown(std::string_view section) {
  if (section == rate_params().section) return table(rate_params());
  if (section == goal_params().section) return table(goal_params());
  if (section == amfc_params().section) return table(amfc_params());
  if (section == blf_gain_params().section) return table(blf_gain_params());
  if (section == safety_filter_params().section) return table(safety_filter_params());
  if (section == disturbance_observer_params().section) return table(disturbance_observer_params());
  for (const auto* f :
       {&failsafe_attitude_params(), &failsafe_mixer_params(), &failsafe_position_params()}) {
    if (section == f->section) return table(*f);
  }
  throw std::invalid_argument("no declared parameters for '" + std::string(section) + "'");
}

}  // namespace blf
