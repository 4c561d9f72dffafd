// Declared parameters of the flight, the vehicle, its start, the disturbance, the obstacles,
// perception and output (scenario/params.hpp).
#include <cctype>
#include <cstring>

#include "scenario/declared_reader.hpp"

namespace blf {
namespace {

using scenario_detail::format_number;
using scenario_detail::ge;
using scenario_detail::gt;
using scenario_detail::interval;
using scenario_detail::Map;
using scenario_detail::Value;

void check_name(const Value& v, const std::string& name) {
  if (name.empty()) v.fail("must not be empty");
  for (const char ch : name) {
    if (!std::isalnum(static_cast<unsigned char>(ch)) && std::strchr("_-.", ch) == nullptr) {
      v.fail("may contain only letters, digits, '_', '-' and '.' (got '" + name + "')");
    }
  }
}

// Signal3: {constant: [x,y,z], terms: [{omega_rad_s, sin, cos}, ...]}.
Signal3 read_signal(const Value& v) {
  const Map m = v.map({"constant", "terms"});
  Signal3 s;
  m.get("constant", s.constant);
  if (auto terms = m.find("terms")) {
    for (const Value& item : terms->list()) {
      const Map t = item.map({"omega_rad_s", "sin", "cos"});
      SinusoidTerm term;
      term.omega_rad_s = t.at("omega_rad_s").number(gt(0));
      t.get("sin", term.sin_amplitude);
      t.get("cos", term.cos_amplitude);
      s.terms.push_back(term);
    }
  }
  return s;
}

constexpr std::string_view kSignal3 = "Signal3";

template <class T>
std::string zero(const T&) {
  return "zero";
}

}  // namespace

const ParamSet<Scenario>& top_level_params() {
  using C = Scenario;
  static const ParamSet<C> set{
      "(top level)",
      "Scenario",
      {
          {"name",
           CustomField<C>{"string",
                          [](const Value& v, C& s) {
                            s.name = v.string();
                            check_name(v, s.name);
                          },
                          nullptr},
           "",
           {},
           "",
           "non-empty, `[A-Za-z0-9_.-]`; used for output names",
           kRequired},
          {"description",
           CustomField<C>{"string", [](const Value& v, C&) { v.string(); }, nullptr},
           "",
           {},
           "",
           "free text; not stored"},
          {"duration_s", &C::duration_s, "s", gt(0), "", "simulated flight time", kRequired},
          {"seed",
           CustomField<C>{"integer", [](const Value& v, C& s) { s.seed = v.unsigned_integer(); },
                          [](const C& s) { return std::to_string(s.seed); }},
           "",
           {},
           "",
           "random seed (noise, faults); >= 0 (uint64)"},
      }};
  return set;
}

const ParamSet<QuadrotorParams>& vehicle_params() {
  using C = QuadrotorParams;
  static const ParamSet<C> set{
      "vehicle",
      "QuadrotorParams",
      {
          {"mass_kg", &C::mass_kg, "kg", gt(0), "M", "known to the controllers", kRequired},
          {"inertia_kg_m2",
           MatrixField<C>{&C::inertia_kg_m2, MatrixKind::kPositiveDefinite},
           "kg m²",
           {},
           "J",
           "the plant's only; no controller reads it",
           kRequired},
          {"linear_drag_kg_s", &C::linear_drag_kg_s, "kg/s", ge(0), "K_d", "(2b)"},
          {"angular_drag_kg_m2_s", &C::angular_drag_kg_m2_s, "kg m²/s", ge(0), "K_a", "(2d)"},
          {"gravity_m_s2", &C::gravity_m_s2, "m/s²", gt(0), "g", ""},
      }};
  return set;
}

const ParamSet<RotorGeometry>& rotor_params() {
  using C = RotorGeometry;
  static const ParamSet<C> set{
      "vehicle.rotors",
      "RotorGeometry",
      {
          {"arm_length_m", &C::arm_length_m, "m", gt(0), "L", "(1)"},
          {"lift_coeff", &C::lift_coeff, "N s²/rad²", gt(0), "k_l", "(1)"},
          {"drag_torque_coeff", &C::drag_torque_coeff, "N m s²/rad²", gt(0), "k_d", "(1)"},
          {"max_speed_rad_s", &C::max_speed_rad_s, "rad/s", ge(0), "ω_max", "0 = unlimited"},
          {"min_speed_rad_s", &C::min_speed_rad_s, "rad/s", ge(0), "",
           "not in the paper: idle speed of a running motor (a command of 0 stops it)"},
          {"time_constant_s", &C::time_constant_s, "s", interval(0, false, 1, false), "",
           "not in the paper: first-order motors (0 = instantaneous); they start at hover"},
          {"actuator",
           CustomField<C>{"`rotors` \\| `ideal`",
                          [](const Value& v, C& r) {
                            r.actuator = v.choice({"rotors", "ideal"}) == "ideal"
                                             ? ActuatorModel::kIdeal
                                             : ActuatorModel::kRotors;
                          },
                          [](const C& r) {
                            return std::string(r.actuator == ActuatorModel::kIdeal ? "`ideal`"
                                                                                   : "`rotors`");
                          }},
           "",
           {},
           "",
           "`rotors`: ω_k² >= 0, clamped; `ideal`: any wrench (signed squares)"},
      }};
  return set;
}

const ParamSet<QuadState>& initial_state_params() {
  using C = QuadState;
  static const ParamSet<C> set{
      "initial_state",
      "QuadState",
      {
          {"position_m", &C::position_m, "m (world)", {}, "x_1(0)", "", kRequired},
          {"velocity_m_s", &C::velocity_m_s, "m/s (world)", {}, "x_2(0)", ""},
          {"euler_deg",
           CustomField<C>{"vec3",
                          [](const Value& v, C& s) {
                            const Vec3 deg = v.vec3();
                            const std::vector<Value> angles = v.list();
                            // the Euler-rate kinematics are singular at +-90 deg
                            for (std::size_t i = 0; i < 2; ++i) {
                              angles[i].number(interval(-90, true, 90, true));
                            }
                            s.euler_rad = deg * kDegrees;
                          },
                          [](const C&) { return std::string("`[0, 0, 0]`"); }},
           "deg",
           {},
           "Φ(0)",
           "`[roll, pitch, yaw]`; roll and pitch in (-90, 90)"},
          {"body_rate_rad_s", &C::body_rate_rad_s, "rad/s (body)", {}, "ω(0)", ""},
      }};
  return set;
}

const ParamSet<Disturbance>& disturbance_params() {
  using C = Disturbance;
  static const ParamSet<C> set{
      "disturbance",
      "Disturbance",
      {
          {"force_N",
           CustomField<C>{kSignal3, [](const Value& v, C& d) { d.force_N = read_signal(v); },
                          zero<C>},
           "N (world)",
           {},
           "f_d",
           "the paper: sin(t) [0, 0, 1]"},
          {"torque_N_m",
           CustomField<C>{kSignal3, [](const Value& v, C& d) { d.torque_N_m = read_signal(v); },
                          zero<C>},
           "N m (body)",
           {},
           "τ_d",
           "the paper: sin(t) [1, 1, 1]; scaled by fix 2 (docs/fixes.md)"},
      }};
  return set;
}

const ParamSet<ObstacleConfig>& obstacle_default_params() {
  using C = ObstacleConfig;
  static const ParamSet<C> set{
      "position_control.obstacle_defaults",
      "ObstacleConfig",
      {
          {"k2", &C::k2, "", gt(0), "k_{2,i}", "(12b); per obstacle"},
          {"c", &C::c, "", gt(0), "c_{i,o}", "(13a), (13c); per obstacle"},
          {"exit_time_s", &C::exit_time_s, "s", ge(0), "T_{s,i}", "exit time of (11)"},
      }};
  return set;
}

const ParamSet<VehicleEntry>& vehicle_entry_params() {
  using C = VehicleEntry;
  static const ParamSet<C> set{
      "vehicles[]",
      "VehicleEntry",
      {
          {"id", &C::id, "", interval(0, true, 65535, true), "",
           "unique; the vehicle_id of its topics", kRequired},
          {"radius_m", &C::radius_m, "m", gt(0), "r_i",
           "its size: vehicles i and j keep d_ij >= r_i + r_j; the others see it as an obstacle "
           "of this radius"},
      }};
  return set;
}

const ParamSet<ObstacleConfig>& obstacle_params() {
  using C = ObstacleConfig;
  static const ParamSet<C> set = [] {
    ParamSet<C> s{
        "obstacles[]",
        "ObstacleConfig",
        {
            {"id", &C::id, "", ge(0), "i", "unique", kRequired},
            {"initial_position_m",
             &C::initial_position_m,
             "m (world)",
             {},
             "x_{o,i}(0)",
             "",
             kRequired},
            {"velocity_m_s",
             CustomField<C>{kSignal3, [](const Value& v, C& o) { o.velocity_m_s = read_signal(v); },
                            zero<C>},
             "m/s (world)",
             {},
             "ẋ_{o,i}(t)",
             ""},
            {"safety_radius_m",
             CustomField<C>{"number",
                            [](const Value& v, C& o) { o.bound.radius_m = v.number(gt(0)); },
                            nullptr},
             "m",
             {},
             "R_i",
             "> 0; → `bound.radius_m`",
             kRequired},
            {"semi_axes_m",
             CustomField<C>{"vec3", [](const Value& v, C& o) { o.semi_axes_m = v.vec3(gt(0)); },
                            [](const C&) { return std::string("none"); }},
             "m",
             {},
             "",
             "each > 0; Prop. 1 ellipsoid; required when `chance_constraint.enabled`"},
            {"position_cov_m2",
             MatrixField<C>{&C::position_cov_m2, MatrixKind::kPositiveSemiDefinite},
             "m²",
             {},
             "Σ_{i,o}",
             "Prop. 1"},
        }};
    // k2, c and exit_time_s: as declared for the defaults, which they override.
    for (const Param<C>& p : obstacle_default_params().params) {
      Param<C> q = p;
      q.meaning = "default: `position_control.obstacle_defaults`";
      s.params.push_back(q);
    }
    return s;
  }();
  return set;
}

const ParamSet<SafetyBound>& radius_variation_params() {
  using C = SafetyBound;
  static const ParamSet<C> set{
      "obstacles[].radius_variation",
      "SafetyBound",
      {
          {"amplitude_m", &C::amplitude_m, "m", ge(0), "",
           "Remark 10: R_i(t) = R_i + a sin(ω t); < `safety_radius_m`"},
          {"omega_rad_s", &C::omega_rad_s, "rad/s", ge(0), "ω", "Remark 10"},
      }};
  return set;
}

const ParamSet<ChanceConstraintConfig>& chance_params() {
  using C = ChanceConstraintConfig;
  static const ParamSet<C> set{
      "chance_constraint",
      "ChanceConstraintConfig",
      {
          {"enabled", &C::enabled, "", {}, "", "inflate R_i by Prop. 1"},
          {"delta", &C::delta, "", interval(0, true, 0.5, true), "δ",
           "allowed collision probability"},
          {"vehicle_radius_m", &C::vehicle_radius_m, "m", ge(0), "R_r", ""},
          {"vehicle_position_cov_m2",
           MatrixField<C>{&C::vehicle_position_cov_m2, MatrixKind::kPositiveSemiDefinite},
           "m²",
           {},
           "Σ",
           "the vehicle's position uncertainty"},
      }};
  return set;
}

const ParamSet<PerceptionConfig>& perception_params() {
  using C = PerceptionConfig;
  static const ParamSet<C> set{
      "perception",
      "PerceptionConfig",
      {
          {"measurement_cov_m2",
           MatrixField<C>{&C::measurement_cov_m2, MatrixKind::kPositiveSemiDefinite},
           "m²",
           {},
           "",
           "Gaussian noise of each position measurement; zero = noiseless"},
          {"accel_noise_m_s2", &C::accel_noise_m_s2, "m/s²", gt(0), "",
           "white-acceleration std of the constant-velocity Kalman model"},
      }};
  return set;
}

const ParamSet<SensorConfig>& sensor_params() {
  using C = SensorConfig;
  static const ParamSet<C> set{
      "sensors",
      "SensorConfig",
      {
          {"gyro_noise_rad_s", &C::gyro_noise_rad_s, "rad/s", ge(0), "",
           "white noise std per sample and axis"},
          {"gyro_bias_rad_s",
           &C::gyro_bias_rad_s,
           "rad/s",
           {},
           "",
           "constant, unknown to the estimator"},
          {"accel_noise_m_s2", &C::accel_noise_m_s2, "m/s²", ge(0), "",
           "white noise std per sample and axis"},
          {"accel_bias_m_s2", &C::accel_bias_m_s2, "m/s²", {}, "", "constant, body frame"},
          {"position_noise_m", &C::position_noise_m, "m", ge(0), "", "fix noise std per axis"},
          {"velocity_noise_m_s", &C::velocity_noise_m_s, "m/s", ge(0), "",
           "fix noise std per axis"},
          {"attitude_noise_rad", &C::attitude_noise_rad, "rad", ge(0), "",
           "fix noise std per Euler angle"},
          {"fix_hz", &C::fix_hz, "Hz", gt(0), "", "rate of the fixes; divides `rates.plant_hz`"},
      }};
  return set;
}

const ParamSet<OutputConfig>& output_params() {
  using C = OutputConfig;
  static const ParamSet<C> set{"output",
                               "OutputConfig",
                               {
                                   {"trajectory_decimation", &C::trajectory_decimation, "", ge(1),
                                    "", "write every N-th plant step to trajectory.csv"},
                               }};
  return set;
}

}  // namespace blf
