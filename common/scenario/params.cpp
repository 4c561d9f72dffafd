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
  return {safety_filter_params().section, disturbance_observer_params().section};
}

std::string params_markdown(std::string_view section) {
  if (section == safety_filter_params().section) return table(safety_filter_params());
  if (section == disturbance_observer_params().section) return table(disturbance_observer_params());
  throw std::invalid_argument("no declared parameters for '" + std::string(section) + "'");
}

}  // namespace blf
