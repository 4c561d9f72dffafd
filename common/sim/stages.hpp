#pragma once
// The five components of the system as plain objects, one per process of the distributed
// system. The in-process runner calls them in the lockstep order; each service wraps one of them
// with the middleware. Same calls, same inputs: same bits.
#include <random>
#include <vector>

#include "control/amfc_attitude.hpp"
#include "control/attitude_extraction.hpp"
#include "control/blf_position.hpp"
#include "control/mixer.hpp"
#include "control/waypoints.hpp"
#include "estimation/cv_kalman.hpp"
#include "scenario/scenario.hpp"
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
  const Vec4& rotor_speed() const { return rotor_; }
  void apply(const Vec4& rotor_speed_rad_s) { rotor_ = rotor_speed_rad_s; }
  // RK4 over [t, t + h] with the applied rotor speeds held.
  void step(double t, double h);
  std::vector<ObstacleSample> obstacle_truth(double t) const;

 private:
  const Scenario& s_;
  QuadrotorParams params_;
  Disturbance disturbance_;
  QuadState state_;
  Vec4 rotor_ = Vec4::Zero();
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
  const std::vector<TrackEstimate>& update(double t, const std::vector<ObstacleSample>& truth);
  const Mat3& vehicle_position_cov() const { return s_.chance.vehicle_position_cov_m2; }

 private:
  const Scenario& s_;
  bool noiseless_;
  std::mt19937_64 rng_;
  Eigen::LLT<Mat3> noise_factor_;
  std::vector<CvKalmanTrack> filters_;
  std::vector<TrackEstimate> tracks_;
};

class PositionStage {
 public:
  explicit PositionStage(const Scenario& s);
  // Replaces the waypoint sequence (NavigationGoal); the scenario's goal is the default.
  void set_goal(std::vector<Vec3> waypoints_m, double tolerance_m, double yaw_rad);
  // BLF update at time t from the vehicle state and the tracks (predicted forward to t).
  const AttitudeSetpoint& update(double t, const QuadState& state,
                                 const std::vector<TrackEstimate>& tracks,
                                 const Mat3& vehicle_position_cov_m2);
  const BlfTerms& terms() const { return blf_.last_terms(); }
  double fq_hat() const { return blf_.fq_hat(); }
  const std::vector<double>& radii() const { return radii_; }
  const AttitudeSetpoint& setpoint() const { return setpoint_; }

 private:
  const Scenario& s_;
  double dt_;
  BlfPositionController blf_;
  ExtractionParams extraction_;
  WaypointSequence waypoints_;
  double yaw_rad_;
  std::vector<BlfPositionController::ObstacleInput> inputs_;
  std::vector<double> radii_;
  AttitudeSetpoint setpoint_;
};

class AttitudeStage {
 public:
  explicit AttitudeStage(const Scenario& s);
  Wrench update(const AttitudeSetpoint& sp, const QuadState& state);

 private:
  double dt_;
  AmfcAttitudeController amfc_;
};

class MixerStage {
 public:
  explicit MixerStage(const Scenario& s) : geometry_(make_mixer_geometry(s)) {}
  MixerOutput update(const Wrench& w) const { return mix(geometry_, w); }

 private:
  RotorGeometry geometry_;
};

}  // namespace blf
