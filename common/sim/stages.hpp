#pragma once
// The five components of the system as plain objects, one per process of the distributed
// system. The in-process runner calls them in the lockstep order; each service wraps one of them
// with the middleware. Same calls, same inputs: same bits.
#include <optional>
#include <random>
#include <vector>

#include "control/amfc_attitude.hpp"
#include "control/attitude_extraction.hpp"
#include "control/blf_position.hpp"
#include "control/cascaded_attitude.hpp"
#include "control/mixer.hpp"
#include "control/waypoints.hpp"
#include "estimation/cv_kalman.hpp"
#include "estimation/force_disturbance_observer.hpp"
#include "scenario/scenario.hpp"
#include "sim/failsafe.hpp"
#include "sim/setup.hpp"

namespace blf {

// Simulated time of plant step k: the one formula every process uses.
inline double step_time(long long k, double plant_hz) {
  return static_cast<double>(k) / plant_hz;
}

struct ObstacleSample {
  Vec3 position_m;
  Vec3 velocity_m_s;
};

class PlantStage {
 public:
  explicit PlantStage(const Scenario& s);
  const QuadState& state() const { return state_; }
  // The rotors' speeds: the applied command, or with vehicle.rotors.time_constant_s > 0 the
  // motors' own (from hover at t = 0: the vehicle was flying).
  const Vec4& rotor_speed() const { return rotor_; }
  void apply(const Vec4& rotor_speed_rad_s);
  // RK4 over [t, t + h] with the applied rotor speeds held, or followed by the motors.
  void step(double t, double h);
  // Each obstacle's truth at t, into `out` (resized; no allocation once it has the size).
  void obstacle_truth(double t, std::vector<ObstacleSample>& out) const;
  // What the sensors read at time t [s] (model/sensors.hpp); with a pose fix if `fix`.
  SensorSample sense(double t, bool fix);

 private:
  const Scenario& s_;
  QuadrotorParams params_;
  Disturbance disturbance_;
  SensorModel sensors_;
  QuadState state_;
  bool motor_lag_;
  Vec4 rotor_ = Vec4::Zero();
  Vec4 command_ = Vec4::Zero();
};

struct TrackEstimate {
  double stamp_s = 0.0;  // time of the last measurement
  Vec3 position_m = Vec3::Zero();
  Vec3 velocity_m_s = Vec3::Zero();
  Mat3 position_cov_m2 = Mat3::Zero();
  Mat3 velocity_cov_m2_s2 = Mat3::Zero();
};

// Noisy position measurements (seeded) into one constant-velocity Kalman filter per obstacle;
// with a zero measurement covariance the tracks are the truth (covariance from the scenario).
class PerceptionStage {
 public:
  explicit PerceptionStage(const Scenario& s);
  // One measurement of obstacle i (scenario order) taken at time t [s]; one older than the
  // track's last is ignored.
  const TrackEstimate& measure(std::size_t i, double t, const ObstacleSample& truth);
  // The latest track of each obstacle; before its first measurement, the prior.
  const std::vector<TrackEstimate>& tracks() const { return tracks_; }
  const Mat3& vehicle_position_cov() const { return s_.chance.vehicle_position_cov_m2; }

 private:
  const Scenario& s_;
  bool noiseless_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> n01_{0.0, 1.0};
  Eigen::LLT<Mat3> noise_factor_;
  std::vector<CvKalmanTrack> filters_;
  std::vector<TrackEstimate> tracks_;
};

// What is known of the obstacles before any measurement: the scenario's initial positions and
// velocities, stamped t = 0, with their configured covariance.
std::vector<TrackEstimate> prior_tracks(const Scenario& s);

// What the safety filter did over a run (docs/safety_filter.md).
struct SafetyFilterStats {
  long steps = 0;           // position updates with the filter on
  long active_steps = 0;    // updates where an obstacle constraint changed the command
  long fallback_steps = 0;  // updates with no feasible command: maximum braking
  double max_change_N = 0.0;
  double min_barrier_m_s = 1e300;
  double max_state_age_s = 0.0;  // the age of the VehicleState it acted on
  std::optional<double> first_active_s, last_fallback_s;
};

class PositionStage {
 public:
  explicit PositionStage(const Scenario& s);
  // Replaces the waypoint sequence (NavigationGoal); the scenario's goal is the default.
  void set_goal(std::vector<Vec3> waypoints_m, double tolerance_m, double yaw_rad);
  // BLF update at time t [s] from the vehicle state of time state_time_s (older than t under
  // latency; predicted forward when position_options.latency_compensation is on) and the tracks,
  // each predicted forward from its stamp to t. A track older than failsafe.track_hold_after_s
  // becomes a worst-case obstacle and the vehicle holds its position (docs/faults.md).
  const AttitudeSetpoint& update(double t, const QuadState& state, double state_time_s,
                                 const std::vector<TrackEstimate>& tracks,
                                 const Mat3& vehicle_position_cov_m2);
  const FailsafeLog& failsafe() const { return failsafe_; }
  const BlfTerms& terms() const { return blf_.last_terms(); }
  double fq_hat() const { return blf_.fq_hat(); }
  const std::vector<double>& radii() const { return radii_; }
  const AttitudeSetpoint& setpoint() const { return setpoint_; }
  bool filter_enabled() const { return filter_.has_value(); }
  const SafetyFilterStats& filter_stats() const { return filter_stats_; }
  // The disturbance observer's estimate of f_d [N], world; zero when it is off.
  Vec3 disturbance_estimate_N() const { return dob_ ? dob_->force_N() : Vec3::Zero(); }
  // The last update's filter outcome and the command it produced (the BLF's when off).
  const SafetyFilterResult& filter_result() const { return filter_result_; }
  const Vec3& command_N() const { return command_N_; }

 private:
  void apply_filter(double t, double state_age_s, const QuadState& x,
                    const std::vector<TrackEstimate>& tracks);

  const Scenario& s_;
  double dt_;
  BlfPositionController blf_;
  std::optional<SafetyFilter> filter_;
  std::optional<ForceDisturbanceObserver> dob_;
  PredictorParams predictor_;
  // The thrust vectors sent (the setpoint's axis, the thrust the rotors give), for the predictor
  // and the observer; a second of them.
  std::vector<CommandSample> sent_;
  Vec3 body_z_ = Vec3::UnitZ();  // the body axis when the command applies
  std::vector<FilterObstacle> filter_obstacles_;
  SafetyFilterResult filter_result_;
  SafetyFilterStats filter_stats_;
  Vec3 command_N_ = Vec3::Zero();
  ExtractionParams extraction_;
  WaypointSequence waypoints_;
  double yaw_rad_;
  std::vector<BlfPositionController::ObstacleInput> inputs_;
  std::vector<double> radii_;
  AttitudeSetpoint setpoint_;
  FailsafeLog failsafe_;
  Vec3 hold_position_m_ = Vec3::Zero();
  std::optional<double> t0_;  // time of the first update
};

class AttitudeStage {
 public:
  explicit AttitudeStage(const Scenario& s);
  Wrench update(const AttitudeSetpoint& sp, const QuadState& state);
  // At time t [s] with the setpoint of time sp_time_s (none yet: nullptr). A setpoint older than
  // failsafe.attitude_setpoint_timeout_s is replaced by level hover, and after
  // attitude_descend_after_s by a descent at descend_rate_m_s. `state_age_s` is the age of the
  // state, for attitude_control.latency_compensation.
  Wrench update(double t, const AttitudeSetpoint* sp, double sp_time_s, const QuadState& state,
                double state_age_s = 0.0);
  const FailsafeLog& failsafe() const { return failsafe_; }

 private:
  const Scenario& s_;
  double dt_;
  AttitudeLaw law_;
  AmfcAttitudeController amfc_;
  CascadedAttitudeController cascaded_;
  bool thrust_projection_;
  double thrust_floor_N_;
  FailsafeLog failsafe_;
  double last_yaw_rad_;
};

class MixerStage {
 public:
  explicit MixerStage(const Scenario& s) : s_(s), geometry_(make_mixer_geometry(s)) {}
  // At time t [s] with the thrust/torque of time w_time_s (none yet: nullptr): older than
  // failsafe.mixer_input_timeout_s gives hover thrust with zero torque, and after
  // mixer_motors_off_after_s (when > 0) stopped rotors.
  MixerOutput update(double t, const Wrench* w, double w_time_s);
  const FailsafeLog& failsafe() const { return failsafe_; }

 private:
  const Scenario& s_;
  RotorGeometry geometry_;
  FailsafeLog failsafe_;
};

}  // namespace blf
