#pragma once
// plant_sim as the clock node: the quadrotor (1)-(3) and the obstacles. At each plant step k it
// emits VehicleState(k) and, at perception steps, ObstacleTruth(k); step(k) applies the
// RotorCommand delivered for step k, observes the truth (metrics at every plant step), and
// integrates to k + 1. The mission (NavigationGoal) goes out once, before the run. In a
// multi-vehicle flight (docs/multi_vehicle.md) the other vehicles' VehicleState of step k is
// their truth for the metrics. The first vehicle's plant publishes the shared obstacles'
// ObstacleTruth for every vehicle's perception.
#include <functional>
#include <optional>
#include <vector>

#include "node/node.hpp"
#include "sim/failsafe.hpp"
#include "sim/step_record.hpp"

namespace blf::nodes {

class PlantNode : public node::Node {
 public:
  // `on_step` sees every observed plant step (the trajectory file); it may fill in the record's
  // controller fields before it uses it.
  explicit PlantNode(std::function<void(StepRecord&)> on_step = {})
      : on_step_(std::move(on_step)) {}
  void configure(const Scenario& s) override;
  const node::NodeSpec& spec() const override { return spec_; }
  // The scenario's NavigationGoal.
  void mission(const node::StepContext& ctx, node::Outbox& out) override;
  void emit(const node::StepContext& ctx, node::Outbox& out) override;
  bool step(const node::StepContext& ctx, const node::Inbox& in, node::Outbox& out) override;
  FailsafeState failsafe_state() const override { return failsafe_.state(); }
  // The actuator watchdog's failsafe log and the longest gap between commands.
  nlohmann::json report() const override;
  const FailsafeLog& failsafe() const { return failsafe_; }
  const RunMetrics& metrics() const { return metrics_->result(); }
  const PlantStage& stage() const { return *plant_; }
  // Plant steps of the run: the clock runs k = 0 .. steps().
  long long steps() const { return steps_; }
  // After configure(): publish the shared obstacles' truth even if this is not the first
  // vehicle's plant. A vehicle flown in a process of its own computes the same samples the first
  // vehicle's plant sends the others in one process (docs/multi_vehicle.md).
  void publish_truth() { publishes_truth_ = true; }

 private:
  const Scenario* s_ = nullptr;
  std::function<void(StepRecord&)> on_step_;
  StepRecord record_{};  // reused: no allocation per step
  node::NodeSpec spec_;
  std::optional<PlantStage> plant_;
  std::optional<MetricsAccumulator> metrics_;
  LoopDivisors div_{1, 1, 1};
  long long steps_ = 0;
  std::vector<ObstacleSample> truth_;         // of the step emitted last
  std::vector<std::size_t> peer_obstacles_;   // the scenario indices of the other vehicles
  bool publishes_truth_ = true;               // of the shared obstacles: the first vehicle's
  std::vector<ObstacleSample> peer_truth_;    // per obstacle: the newest of the other vehicles
  std::vector<ObstacleTruth> metrics_truth_;  // kept: no allocation per step
  bool sensing_ = false;                      // SensorReadings for the state estimator
  long long fix_divisor_ = 1;
  std::uint64_t truth_seq_ = 0;
  // The actuator watchdog (failsafe.plant): steps since the last delivered RotorCommand.
  long long command_timeout_steps_ = 0;
  long long motors_off_steps_ = 0;    // 0: never
  long long last_command_step_ = -1;  // -1: none yet (no watch before the first)
  long long max_gap_steps_ = 0;
  FailsafeLog failsafe_;
};

}  // namespace blf::nodes
