#pragma once
// The whole flight in one process: the five stages run at their own rates with zero-order hold
// in between, in the order the distributed system runs them in lockstep. Each input passes
// through its link's faults; without faults every message is delivered at once.
#include <functional>
#include <vector>

#include "scenario/scenario.hpp"
#include "sim/links.hpp"
#include "sim/metrics.hpp"
#include "sim/stages.hpp"

namespace blf {

struct StepRecord {
  double t_s;
  const QuadState* state;
  Vec4 rotor_speed_rad_s;
  std::vector<Vec3> obstacle_position_m;  // truth
  const BlfTerms* position_terms;         // last BLF evaluation
  double fq_hat;
  const AttitudeSetpoint* setpoint;
  const PositionStage* position;  // its safety filter's outcome, when enabled
};

// The metrics every run reports, from the truth at each plant step.
MetricsAccumulator make_metrics(const Scenario& s);
// Truth for the metrics at time t.
std::vector<ObstacleTruth> obstacle_truth_for_metrics(const Scenario& s,
                                                      const std::vector<ObstacleSample>& truth,
                                                      double t);

class ClosedLoopSimulation {
 public:
  explicit ClosedLoopSimulation(const Scenario& scenario);

  // Runs to the scenario's duration (or until divergence). `on_step` sees every plant step.
  void run(const std::function<void(const StepRecord&)>& on_step = {});

  const RunMetrics& metrics() const { return metrics_.result(); }
  // Injected faults per faulty link, and the failsafe history of each consumer.
  std::vector<LinkReport> fault_report() const { return links_.report(); }
  const FailsafeLog& position_failsafe() const { return position_.failsafe(); }
  const PositionStage& position_stage() const { return position_; }
  const FailsafeLog& attitude_failsafe() const { return attitude_.failsafe(); }
  const FailsafeLog& mixer_failsafe() const { return mixer_.failsafe(); }

 private:
  const Scenario& s_;
  PlantStage plant_;
  PerceptionStage perception_;
  PositionStage position_;
  AttitudeStage attitude_;
  MixerStage mixer_;
  InProcessLinks links_;
  MetricsAccumulator metrics_;
};

}  // namespace blf
