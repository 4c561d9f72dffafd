#pragma once
// A multi-vehicle flight in one process (vehicles:, docs/multi_vehicle.md): one plant, perception,
// position control, attitude control and mixer per vehicle, on the in-process executor in
// lockstep. Each vehicle's perception tracks the others from their VehicleState through its own
// noise model, and its controllers keep them at r_i + r_j as obstacles (Prop. 1 radii when
// chance_constraint is on). Besides each plant's metrics, every pair's distance is checked at
// every plant step against the sum of their radii.
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <vector>

#include "node/inprocess_executor.hpp"
#include "nodes/attitude_node.hpp"
#include "nodes/mixer_node.hpp"
#include "nodes/perception_node.hpp"
#include "nodes/plant_node.hpp"
#include "nodes/position_node.hpp"

namespace blf {

struct PairMetrics {
  int vehicle_a = 0, vehicle_b = 0;  // ids
  double radius_sum_m = 0.0;         // R_ab = r_a + r_b
  double min_distance_m = 1e300;     // min_t d_ab(t)
  double min_margin_m = 1e300;       // min_t d_ab(t) - R_ab
  long violation_steps = 0;          // plant steps with d_ab < R_ab
};

// One vehicle's five nodes with the scenario they fly (they keep a pointer to it), and them as a
// group of the in-process executor.
struct VehicleNodes {
  VehicleNodes(Scenario scenario, std::function<void(StepRecord&)> on_step)
      : s(std::move(scenario)), plant(std::move(on_step)) {}
  node::InProcessExecutor::Vehicle group() {
    return {&s, {&plant, &perception, &position, &attitude, &mixer}};
  }
  Scenario s;
  nodes::PlantNode plant;
  nodes::PerceptionNode perception;
  nodes::PositionNode position;
  nodes::AttitudeNode attitude;
  nodes::MixerNode mixer;
};

class MultiVehicleSimulation {
 public:
  // Throws std::invalid_argument if `s` has no vehicles: list, or has estimator.enabled (not yet
  // flown with several vehicles).
  explicit MultiVehicleSimulation(const Scenario& s);
  MultiVehicleSimulation(const MultiVehicleSimulation&) = delete;
  MultiVehicleSimulation& operator=(const MultiVehicleSimulation&) = delete;

  // Runs to the scenario's duration, or until a plant's run diverges. `on_step` sees every plant
  // step of every vehicle (index in vehicles: order), with the position controller's terms.
  void run(const std::function<void(std::size_t, const StepRecord&)>& on_step = {});

  std::size_t vehicle_count() const { return vehicles_.size(); }
  const Scenario& scenario(std::size_t v) const { return vehicles_[v]->s; }
  const RunMetrics& metrics(std::size_t v) const { return vehicles_[v]->plant.metrics(); }
  const std::vector<PairMetrics>& pairs() const { return pairs_; }
  // Steps of any pair closer than its radius sum, and against the shared obstacles.
  long pair_violation_steps() const;
  long obstacle_violation_steps() const;
  // Every vehicle within its goal tolerance at the end.
  bool all_at_goal() const;

 private:
  void observe(std::size_t v, StepRecord& r);

  std::function<void(std::size_t, const StepRecord&)> on_step_;
  std::vector<std::unique_ptr<VehicleNodes>> vehicles_;
  std::vector<Vec3> positions_m_;  // of the plant step being observed
  std::vector<PairMetrics> pairs_;
  std::unique_ptr<node::InProcessExecutor> executor_;
};

// One vehicle of a multi-vehicle scenario flown in a process of its own, the others elsewhere
// (docs/multi_vehicle.md, "One process per vehicle"): vehicle `index`'s five nodes on the
// in-process executor, stepped by the caller. Its own VehicleState goes out through emit()'s
// callback; the others' come in through give_peer(). Its plant computes the shared obstacles'
// truth itself. Stepped in lockstep with every peer's state of each step, it flies bit for bit
// as the vehicle does in MultiVehicleSimulation.
class OneVehicleFlight {
 public:
  // Throws std::invalid_argument as MultiVehicleSimulation does, or if `index` is out of range.
  OneVehicleFlight(const Scenario& s, std::size_t index,
                   std::function<void(const StepRecord&)> on_step = {});
  OneVehicleFlight(const OneVehicleFlight&) = delete;
  OneVehicleFlight& operator=(const OneVehicleFlight&) = delete;

  const Scenario& scenario() const { return v_.s; }
  const RunMetrics& metrics() const { return v_.plant.metrics(); }
  node::InProcessExecutor& executor() { return *executor_; }

 private:
  std::function<void(const StepRecord&)> on_step_;
  VehicleNodes v_;
  std::unique_ptr<node::InProcessExecutor> executor_;
};

// A plant step's record with the position controller's terms (the trajectory file's columns).
void add_position_terms(StepRecord& r, const PositionStage& p);

// metrics.json of a multi-vehicle in-process run: each vehicle's plant metrics (the shared
// obstacles and the others, as obstacles), every pair, and the totals.
nlohmann::json multi_vehicle_metrics_json(const MultiVehicleSimulation& sim);

}  // namespace blf
