#pragma once
// What a run observes at every plant step: the truth for the metrics, and a record for the
// trajectory file (the controller's terms when the observer has them).
#include <vector>

#include "scenario/scenario.hpp"
#include "sim/metrics.hpp"
#include "sim/stages.hpp"

namespace blf {

struct StepRecord {
  double t_s = 0.0;
  const QuadState* state = nullptr;
  Vec4 rotor_speed_rad_s = Vec4::Zero();
  std::vector<Vec3> obstacle_position_m;     // truth
  const BlfTerms* position_terms = nullptr;  // last BLF evaluation (in-process only)
  double fq_hat = 0.0;
  const AttitudeSetpoint* setpoint = nullptr;
  const PositionStage* position = nullptr;  // its safety filter's outcome, when enabled
};

// The metrics every run reports, from the truth at each plant step.
MetricsAccumulator make_metrics(const Scenario& s);
// Truth for the metrics at time t, into `out` (resized).
void obstacle_truth_for_metrics(const Scenario& s, const std::vector<ObstacleSample>& truth,
                                double t, std::vector<ObstacleTruth>& out);

}  // namespace blf
