#pragma once
// Declared parameters: one declaration per component, as PX4's *_params.yaml. A declaration
// names the key, its type, unit, range, paper symbol and meaning, and binds it to a field of the
// typed struct, whose member initializer is the default. The loader reads and validates by it,
// and the tables of docs/scenario_schema.md are generated from it (blf_params). Every section of
// the scenario file is declared.
#include <numbers>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "scenario/range.hpp"
#include "scenario/scenario.hpp"

namespace blf {

namespace scenario_detail {
class Value;
}

// A 3x3 matrix key, checked to be symmetric and positive (semi-)definite.
enum class MatrixKind { kPositiveDefinite, kPositiveSemiDefinite };
template <class T>
struct MatrixField {
  Mat3 T::*field;
  MatrixKind kind;
};

// A key with a reader of its own: choices, signals, lists, keys stored elsewhere in T.
template <class T>
struct CustomField {
  std::string_view type;                                // as the docs name it
  void (*read)(const scenario_detail::Value&, T& out);  // validates; errors name the key
  std::string (*show_default)(const T& defaults);       // nullptr: no default (a required key)
};

template <class T>
using ParamField = std::variant<double T::*, bool T::*, std::optional<bool> T::*, int T::*,
                                Vec3 T::*, MatrixField<T>, CustomField<T>>;

inline constexpr bool kRequired = true;
inline constexpr double kDegrees = std::numbers::pi / 180.0;  // file [deg] -> field [rad]

template <class T>
struct Param {
  std::string_view key;
  ParamField<T> field;
  std::string_view unit;  // "" for a dimensionless number
  // Numbers, integers and each entry of a vec3 must lie in it, in the file's unit.
  scenario_detail::Range range{};
  std::string_view symbol;  // the paper's symbol or equation, "" if none
  std::string_view meaning;
  bool required = false;
  double scale = 1.0;  // field = file value * scale (degrees: kDegrees)
};

template <class T>
struct ParamSet {
  std::string_view section;  // dotted path in the scenario file; "(top level)" is the root
  std::string_view struct_name;
  std::vector<Param<T>> params;
};

// Top level: name, description, duration_s, seed.
const ParamSet<Scenario>& top_level_params();
const ParamSet<LoopRates>& rate_params();
const ParamSet<QuadrotorParams>& vehicle_params();
const ParamSet<RotorGeometry>& rotor_params();
const ParamSet<QuadState>& initial_state_params();
const ParamSet<Disturbance>& disturbance_params();
const ParamSet<GoalConfig>& goal_params();
const ParamSet<ObstacleConfig>& obstacle_params();
// One entry of vehicles: (its initial_state and goal are the sections of those names).
const ParamSet<VehicleEntry>& vehicle_entry_params();
const ParamSet<SafetyBound>& radius_variation_params();
// position_control: the gains of (12)-(14), then its keys stored outside BlfGains.
const ParamSet<BlfGains>& blf_gain_params();
const ParamSet<Scenario>& position_option_params();
const ParamSet<ObstacleConfig>& obstacle_default_params();
const ParamSet<SafetyFilterConfig>& safety_filter_params();
const ParamSet<DisturbanceObserverConfig>& disturbance_observer_params();
// attitude_control: the AMFC's numbers (33), then law, thrust_projection, latency_compensation.
const ParamSet<AmfcParams>& amfc_params();
const ParamSet<Scenario>& attitude_option_params();
const ParamSet<CascadedAttitudeParams>& cascaded_attitude_params();
// fixes.<name>, one set per fix (docs/fixes.md).
const std::vector<const ParamSet<FixesConfig>*>& fix_params();
const ParamSet<ChanceConstraintConfig>& chance_params();
const ParamSet<PerceptionConfig>& perception_params();
const ParamSet<SensorConfig>& sensor_params();
const ParamSet<EstimatorConfig>& estimator_params();
const ParamSet<fault::FaultConfig>& fault_params();
const ParamSet<fault::LinkFaultSpec>& link_fault_params();
const ParamSet<fault::BurstLossSpec>& burst_loss_params();
const ParamSet<FailsafeConfig>& failsafe_attitude_params();
const ParamSet<FailsafeConfig>& failsafe_mixer_params();
const ParamSet<FailsafeConfig>& failsafe_plant_params();
const ParamSet<FailsafeConfig>& failsafe_position_params();
const ParamSet<OutputConfig>& output_params();

// The sections declared, in file order, and the markdown table of one (defaults from the
// structs; a section declared by two sets gets one table), for the docs.
std::vector<std::string_view> declared_sections();
std::string params_markdown(std::string_view section);

}  // namespace blf
