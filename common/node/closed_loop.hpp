#pragma once
// The whole flight in one process: the nodes of the system (common/nodes; the state estimator
// when estimator.enabled) on the in-process executor. Each input passes through its link's faults;
// without faults every message is delivered at the step it is sent.
#include <functional>
#include <vector>

#include "node/inprocess_executor.hpp"
#include "nodes/attitude_node.hpp"
#include "nodes/mixer_node.hpp"
#include "nodes/perception_node.hpp"
#include "nodes/plant_node.hpp"
#include "nodes/position_node.hpp"
#include "nodes/state_estimator_node.hpp"
#include "sim/estimate_error.hpp"

namespace blf {

using node::LinkReport;

class ClosedLoopSimulation {
 public:
  explicit ClosedLoopSimulation(const Scenario& scenario);

  // Runs to the scenario's duration (or until divergence). `on_step` sees every plant step, with
  // the position controller's terms.
  void run(const std::function<void(const StepRecord&)>& on_step = {});

  const RunMetrics& metrics() const { return plant_.metrics(); }
  // Injected faults per faulty link, and the failsafe history of each consumer.
  std::vector<LinkReport> fault_report() const { return executor_.fault_report(); }
  node::RejectionCounts rejected() const { return executor_.rejected(); }
  const FailsafeLog& position_failsafe() const { return position_.stage().failsafe(); }
  const PositionStage& position_stage() const { return position_.stage(); }
  const FailsafeLog& attitude_failsafe() const { return attitude_.stage().failsafe(); }
  const FailsafeLog& mixer_failsafe() const { return mixer_.stage().failsafe(); }
  const FailsafeLog& plant_failsafe() const { return plant_.failsafe(); }  // failsafe.plant
  // With estimator.enabled: the estimate against the truth at each estimate's sample time.
  EstimateErrorStats estimate_error() const { return estimate_error_.result(); }

 private:
  std::vector<node::Node*> flight(const Scenario& s);
  std::function<void(const StepRecord&)> on_step_;
  nodes::PlantNode plant_;
  nodes::PerceptionNode perception_;
  nodes::PositionNode position_;
  nodes::AttitudeNode attitude_;
  nodes::MixerNode mixer_;
  nodes::StateEstimatorNode estimator_;  // in the flight only when estimator.enabled
  EstimateErrorAccumulator estimate_error_;
  long long counted_estimate_step_ = -1;
  node::InProcessExecutor executor_;
};

// The in-process run's "faults" and "failsafe" blocks of metrics.json, and "estimator" when
// estimator.enabled.
void add_fault_reports(nlohmann::json& j, const ClosedLoopSimulation& sim);
void add_estimator_report(nlohmann::json& j, const ClosedLoopSimulation& sim);

}  // namespace blf
