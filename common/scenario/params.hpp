#pragma once
// Declared parameters: one declaration per component, as PX4's *_params.yaml. A declaration
// names the key, its unit, range, paper symbol and meaning, and binds it to a field of the typed
// struct, whose member initializer is the default. The loader validates by it, and the tables
// of docs/scenario_schema.md are generated from it (blf_params). Declared so far: rates, the
// numbers of goal, position_control and attitude_control, position_control.safety_filter and
// .disturbance_observer, and failsafe.
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "scenario/range.hpp"
#include "scenario/scenario.hpp"

namespace blf {

template <class T>
struct Param {
  std::string_view key;
  // A number, a bool, or an `auto | true | false` choice (unset = auto).
  std::variant<double T::*, bool T::*, std::optional<bool> T::*> field;
  std::string_view unit;  // "" for a dimensionless number
  scenario_detail::Range range{};
  std::string_view symbol;  // the paper's symbol or equation, "" if none
  std::string_view meaning;
};

template <class T>
struct ParamSet {
  std::string_view section;  // dotted path in the scenario file
  std::string_view struct_name;
  std::vector<Param<T>> params;
};

const ParamSet<LoopRates>& rate_params();
// goal's and attitude_control's numbers (their vectors and lists are read by hand).
const ParamSet<GoalConfig>& goal_params();
const ParamSet<AmfcParams>& amfc_params();
// position_control's numbers (its other keys are read by hand: velocity_mode, z2_0_m_s, ...).
const ParamSet<BlfGains>& blf_gain_params();
const ParamSet<SafetyFilterConfig>& safety_filter_params();
const ParamSet<FailsafeConfig>& failsafe_attitude_params();
const ParamSet<FailsafeConfig>& failsafe_mixer_params();
const ParamSet<FailsafeConfig>& failsafe_position_params();
const ParamSet<DisturbanceObserverConfig>& disturbance_observer_params();

// The sections declared, and the markdown table of one (defaults from the struct), for the docs.
std::vector<std::string_view> declared_sections();
std::string params_markdown(std::string_view section);

}  // namespace blf
