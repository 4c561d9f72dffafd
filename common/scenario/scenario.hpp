#pragma once
// A scenario file (YAML) describes one whole flight. This is its typed form; see
// docs/scenario_schema.md. Angles are degrees in the file and radians here.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "control/amfc_attitude.hpp"
#include "control/blf_position.hpp"
#include "control/cascaded_attitude.hpp"
#include "estimation/state_estimator.hpp"
#include "fault/fault_model.hpp"
#include "model/quadrotor.hpp"
#include "model/sensors.hpp"
#include "model/signal.hpp"

namespace blf {

// Thrown for any invalid scenario. what() is "<file>: <dotted.key>: <problem>".
class ScenarioError : public std::runtime_error {
 public:
  ScenarioError(const std::string& file, const std::string& key, const std::string& problem);
  const std::string& key() const { return key_; }

 private:
  std::string key_;
};

// Bounds every scenario is checked against (docs/scenario_schema.md).
inline constexpr std::size_t kMaxObstacles = 32;  // ControllerDiagnostics' arrays (IDL)
inline constexpr std::size_t kMaxWaypoints = 16;  // NavigationGoal.waypoints_m (IDL)
inline constexpr std::size_t kMaxVehicles = 16;   // vehicles: (docs/multi_vehicle.md)
// A shared obstacle's id is below this; another vehicle, as an obstacle, has this plus its id.
inline constexpr int kVehicleObstacleIdBase = 1000;
inline constexpr double kMaxSteps = 1e9;    // duration_s * rates.plant_hz
inline constexpr double kMaxPlantHz = 1e5;  // rates.plant_hz
inline constexpr std::uintmax_t kMaxFileBytes = std::uintmax_t{1} << 20;  // a scenario file

struct LoopRates {
  double plant_hz = 1000.0;     // plant integration step and VehicleState rate
  double attitude_hz = 1000.0;  // AMFC loop
  double position_hz = 200.0;   // BLF loop
  double perception_hz = 50.0;  // obstacle track updates
};

struct SafetyBound {
  double radius_m = 1.0;     // R_i (nominal)
  double amplitude_m = 0.0;  // Remark 10: R_i(t) = radius + amplitude sin(omega t)
  double omega_rad_s = 0.0;
};

struct ObstacleConfig {
  int id = 0;
  Vec3 initial_position_m = Vec3::Zero();  // world
  Signal3 velocity_m_s;                    // x_dot_{o,i}(t), world
  SafetyBound bound;
  std::optional<Vec3> semi_axes_m;      // Prop. 1 ellipsoid; needed when chance is enabled
  Mat3 position_cov_m2 = Mat3::Zero();  // Sigma_{i,o}
  double k2 = 0.001;                    // k_{2,i}
  double c = 3.0;                       // c_{i,o}
  double exit_time_s = 0.5;             // T_{s,i}
  // Set: another vehicle of the flight (docs/multi_vehicle.md). Its truth is that vehicle's
  // VehicleState, not velocity_m_s; initial_position_m is its start, for the prior track.
  std::optional<std::uint32_t> vehicle_id;
};

struct ChanceConstraintConfig {
  bool enabled = false;
  double delta = 0.05;                          // allowed collision probability, (0, 0.5)
  double vehicle_radius_m = 0.0;                // R_r
  Mat3 vehicle_position_cov_m2 = Mat3::Zero();  // Sigma
};

// The practical fixes: five, docs/fixes.md. All off = the
// paper as printed, with only the sign and unit corrections, which are not optional.
struct FixesConfig {
  bool thrust_floor = true;  // fix 1
  double u3_min_fraction_of_weight = 0.2;
  double tilt_limit_rad = 1.0471975511965976;  // 60 deg
  bool scale_torque_disturbance = true;        // fix 2
  double torque_disturbance_scale = 1e-3;
  bool zero_euler_accel_feedforward = true;  // fix 3
  bool attractive_speed_limit = true;        // fix 4
  double attractive_speed_limit_m_s = 2.0;
  bool adaptive_gain_projection = true;  // fix 5: bound v_hat of the AMFC (33)
  double v_hat_limit = 1.0;
};

struct GoalConfig {
  std::vector<Vec3> waypoints_m;      // Remark 1; the last one is the goal x_d
  double waypoint_tolerance_m = 0.5;  // advance when ||x_1 - waypoint|| < this
  double goal_tolerance_m = 0.1;      // time_to_goal_s uses this
  double yaw_rad = 0.0;               // psi_d (Remark 8)
};

// Perception (obstacle tracks). A zero measurement covariance means noiseless: tracks are the
// true obstacle states sampled at the perception rate, with covariance position_cov_m2.
struct PerceptionConfig {
  Mat3 measurement_cov_m2 = Mat3::Zero();  // Gaussian noise of each position measurement
  double accel_noise_m_s2 = 1.0;           // white-acceleration std of the CV Kalman model
};

// What each consumer does when an input goes stale (docs/faults.md). Ages are in the time of
// the run: simulated in lockstep, wall clock in real time.
struct FailsafeConfig {
  // attitude_control, on a stale AttitudeSetpoint: level at hover thrust, then descend.
  double attitude_setpoint_timeout_s = 0.05;  // 10 position periods at 200 Hz
  double attitude_descend_after_s = 1.0;      // age at which the descent starts
  double descend_rate_m_s = 0.5;              // bounded descent speed
  double descend_gain_1_s = 2.0;              // vertical speed loop gain
  // mixer, on a stale ThrustTorque: hover thrust, zero torque; optionally motors off later.
  double mixer_input_timeout_s = 0.02;    // 20 attitude periods
  double mixer_motors_off_after_s = 0.0;  // 0 = never (Crazyflie: 2 s)
  // plant_sim's actuator watchdog, as an ESC's: no new RotorCommand for this many command
  // periods holds the last command and reports it; for plant_motors_off_after_s, the rotors
  // stop (0: never). Real time only unless plant_in_lockstep (the paper's lockstep holds the
  // last command through an injected gap, as before).
  int plant_command_timeout_periods = 3;
  double plant_motors_off_after_s = 0.1;
  bool plant_in_lockstep = false;
  // position_control, on stale tracks: predict with the last velocity and grow the covariance
  // (CV process noise); older than this, the track is a worst-case obstacle and the vehicle holds.
  double track_hold_after_s = 0.5;
  // Worst case: R_i grows at this rate past the limit, up to the cap. 0.5 m/s diverged S2 when
  // the outage began during the barrier contact (docs/faults.md).
  double stale_radius_growth_m_s = 0.1;
  double stale_radius_max_growth_m = 0.5;
};

// position_control.safety_filter: the safety layer beyond the paper between (12a) and
// (29)-(30) (docs/safety_filter.md). Off by default: the paper's design flies unchanged.
struct SafetyFilterConfig {
  bool enabled = false;
  double standoff_m = 0.1;                   // delta_0, kept beyond R_i
  double barrier_rate_1_s = 5.0;             // gamma of hdot >= -gamma h
  double attitude_lag_s = 0.06;              // response lag of the attitude loop (measured)
  bool predict_state = true;                 // predict over the state's age with sent commands
  double braking_fraction = 0.8;             // of the braking capacity, for the braking distance
  double thrust_reserve_fraction = 0.1;      // of 4 k_l omega_max^2, kept for the torques
  double force_disturbance_bound_N = 1.0;    // |f_d| bound
  double obstacle_accel_bound_m_s2 = 2.0;    // |x_ddot_o| bound
  double tangential_bias_m_s2 = 1.0;         // head-on deadlock breaker
  double velocity_sigmas = 2.0;              // track velocity std added to the closing speed
  double unlimited_thrust_to_weight = 50.0;  // the thrust bound when rotors are unlimited
  // The BLF's distance ratio gamma_i of (10) is capped here in (12)-(13) while the filter is on:
  // a noisy estimate that jumps across R_i then gives a bounded command, and the filter keeps
  // the distance (docs/safety_filter.md).
  double blf_max_distance_ratio = 0.99;
  // Count the vehicle's present acceleration towards a sphere (thrust along its body axis) over
  // the lag, instead of coasting at the present velocity: a slow inner loop that is still
  // turning towards a sphere keeps accelerating into it meanwhile (docs/real_vehicle.md).
  bool closing_acceleration_over_lag = false;
};

// position_control.disturbance_observer: estimates f_d of (2b) and subtracts it from u (12a)
// (docs/safety_filter.md, "Disturbance observer"). `auto` (the default): on exactly when the
// safety filter is, so the paper's mode is unchanged and the real-vehicle mode tracks f_d.
struct DisturbanceObserverConfig {
  std::optional<bool> enabled;   // unset = auto
  double bandwidth_rad_s = 4.0;  // both observer poles at -bandwidth
  double max_force_N = 3.0;      // bound on the estimate
};

// Options of the position controller that are not in the paper.
struct PositionOptions {
  // Predict the vehicle state forward by the age of the VehicleState it uses (the stamps carry
  // it): p += v * age. Off by default (the paper has no latency).
  bool latency_compensation = false;
  SafetyFilterConfig safety_filter;
  DisturbanceObserverConfig disturbance_observer;
  bool disturbance_observer_on() const {
    return disturbance_observer.enabled.value_or(safety_filter.enabled);
  }
};

// attitude_control.law: the paper's AMFC (33), or a cascaded SO(3) law (docs/attitude_control.md).
enum class AttitudeLaw { kAmfc, kCascaded };

// Options of the attitude loop that are not in the paper.
struct AttitudeOptions {
  AttitudeLaw law = AttitudeLaw::kAmfc;
  CascadedAttitudeParams cascaded;
  // Predict the attitude over the age of the state the loop uses (its stamp), with the body rate
  // held: R exp([w] age). Off by default (the paper has no latency).
  bool latency_compensation = false;
};

struct OutputConfig {
  int trajectory_decimation = 10;  // write every N-th plant step to trajectory.csv
};

// One vehicle of a multi-vehicle flight (docs/multi_vehicle.md): its start, goal and size. The
// vehicle model, gains, rates, noise, faults and shared obstacles are the file's, for all.
struct VehicleEntry {
  int id = 0;             // vehicle_id of its topics
  double radius_m = 0.3;  // r_i: vehicles i and j keep d_ij >= r_i + r_j
  QuadState initial_state;
  GoalConfig goal;
};

struct Scenario {
  std::string name;
  std::filesystem::path source_file;
  // Valid but likely not meant: "<dotted.key>: <why>", for the tools to print at start.
  std::vector<std::string> warnings;
  double duration_s = 60.0;
  std::uint64_t seed = 1;
  LoopRates rates;
  QuadrotorParams vehicle;
  QuadState initial_state;
  Disturbance disturbance;  // as written in the file; fixes are applied by the runner
  GoalConfig goal;
  std::vector<ObstacleConfig> obstacles;
  // position_control.obstacle_defaults: the gains an obstacle without its own gets (the other
  // vehicles, as obstacles, too).
  ObstacleConfig obstacle_defaults;
  // vehicles: empty for one vehicle (initial_state, goal); else every vehicle of the flight, and
  // vehicle_scenario() (scenario/vehicles.hpp) gives each one's own scenario.
  std::vector<VehicleEntry> vehicles;
  std::uint32_t vehicle_id = 0;  // the vehicle this scenario flies (vehicle_scenario())
  BlfGains blf;
  ObstacleVelocityMode velocity_mode = ObstacleVelocityMode::kKnown;
  AmfcParams amfc;
  // attitude_control.thrust_projection: command only the thrust along the current body axis,
  // f = max(floor, f_sp b3.b3_sp), while the attitude turns (docs/safety_filter.md). Unset =
  // auto: on exactly when the safety filter is.
  std::optional<bool> thrust_projection;
  bool thrust_projection_on() const {
    return thrust_projection.value_or(position_options.safety_filter.enabled);
  }
  AttitudeOptions attitude_options;
  FixesConfig fixes;
  ChanceConstraintConfig chance;
  PerceptionConfig perception;
  fault::FaultConfig faults;  // empty: no injected faults
  FailsafeConfig failsafe;
  PositionOptions position_options;
  SensorConfig sensors;       // read by the state estimator only
  EstimatorConfig estimator;  // off: the controllers read the true state (the paper)
  OutputConfig output;
};

// Loads and validates a scenario. Each override is "dotted.key=yaml-value" and replaces
// (or adds) that key before validation, e.g. "fixes.thrust_floor.enabled=false".
Scenario load_scenario(const std::filesystem::path& file,
                       const std::vector<std::string>& overrides = {});

// Overrides that fly the paper as printed: every fix off and an ideal actuator (docs/fixes.md).
const std::vector<std::string>& printed_design_overrides();

// Same, from YAML text; `origin` names the source in error messages.
Scenario parse_scenario(const std::string& yaml_text, const std::string& origin,
                        const std::vector<std::string>& overrides = {});

}  // namespace blf
