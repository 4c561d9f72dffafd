#pragma once
// The whole flight in one process: plant, perception (truth sampled at its rate), BLF position
// loop, attitude extraction, AMFC and mixer, each run at its own rate with zero-order hold in
// between -- the same schedule the distributed system runs in lockstep.
#include <functional>
#include <vector>

#include "control/amfc_attitude.hpp"
#include "control/attitude_extraction.hpp"
#include "control/blf_position.hpp"
#include "control/waypoints.hpp"
#include "scenario/scenario.hpp"
#include "sim/metrics.hpp"
#include "sim/setup.hpp"

namespace blf {

// One obstacle track as perception hands it to the position controller.
struct ObstacleTrack {
  double stamp_s = 0.0;
  Vec3 position_m = Vec3::Zero();
  Vec3 velocity_m_s = Vec3::Zero();
};

// Predicts a track forward to time t with its velocity (constant-velocity model).
Vec3 predict_track(const ObstacleTrack& track, double t_s);

struct StepRecord {
  double t_s;
  const QuadState* state;
  Vec4 rotor_speed_rad_s;
  std::vector<Vec3> obstacle_position_m;  // truth
  const BlfTerms* position_terms;         // last BLF evaluation
  double fq_hat;
  const AttitudeSetpoint* setpoint;
};

class ClosedLoopSimulation {
 public:
  explicit ClosedLoopSimulation(const Scenario& scenario);

  // Runs to the scenario's duration (or until divergence). `on_step` sees every plant step.
  void run(const std::function<void(const StepRecord&)>& on_step = {});

  const RunMetrics& metrics() const { return metrics_.result(); }

 private:
  void perceive(double t);
  void position_loop(double t);
  void attitude_loop();

  const Scenario& s_;
  QuadrotorParams plant_;
  Disturbance disturbance_;
  LoopDivisors div_;
  double h_;
  BlfPositionController blf_;
  ExtractionParams extraction_;
  AmfcAttitudeController amfc_;
  RotorGeometry mixer_geometry_;
  WaypointSequence waypoints_;
  MetricsAccumulator metrics_;

  QuadState state_;
  std::vector<ObstacleTrack> tracks_;
  std::vector<BlfPositionController::ObstacleInput> obstacle_inputs_;
  AttitudeSetpoint setpoint_;
  Vec4 rotor_speed_ = Vec4::Zero();
};

}  // namespace blf
