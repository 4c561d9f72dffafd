#include "node/multi_vehicle.hpp"

#include <stdexcept>

#include "scenario/vehicles.hpp"
#include "sim/report.hpp"

namespace blf {

MultiVehicleSimulation::MultiVehicleSimulation(const Scenario& s) {
  if (s.vehicles.empty()) throw std::invalid_argument("the scenario has no vehicles: list");
  if (s.estimator.enabled) {
    throw std::invalid_argument(
        "estimator.enabled: the state estimator is not flown with several vehicles yet");
  }
  for (std::size_t v = 0; v < s.vehicles.size(); ++v) {
    vehicles_.push_back(std::make_unique<VehicleNodes>(
        vehicle_scenario(s, v), [this, v](StepRecord& r) { observe(v, r); }));
  }
  positions_m_.assign(vehicles_.size(), Vec3::Zero());
  for (std::size_t a = 0; a < s.vehicles.size(); ++a) {
    for (std::size_t b = a + 1; b < s.vehicles.size(); ++b) {
      PairMetrics p;
      p.vehicle_a = s.vehicles[a].id;
      p.vehicle_b = s.vehicles[b].id;
      p.radius_sum_m = s.vehicles[a].radius_m + s.vehicles[b].radius_m;
      pairs_.push_back(p);
    }
  }
  std::vector<node::InProcessExecutor::Vehicle> groups;
  for (auto& v : vehicles_) {
    groups.push_back(v->group());
  }
  executor_ = std::make_unique<node::InProcessExecutor>(std::move(groups));
}

// The clocks step in vehicle order: when the last one observes step k, every position is k's.
void MultiVehicleSimulation::observe(std::size_t v, StepRecord& r) {
  positions_m_[v] = r.state->position_m;
  if (on_step_) {
    add_position_terms(r, vehicles_[v]->position.stage());
    on_step_(v, r);
  }
  if (v + 1 != vehicles_.size()) return;
  std::size_t i = 0;
  for (std::size_t a = 0; a < positions_m_.size(); ++a) {
    for (std::size_t b = a + 1; b < positions_m_.size(); ++b, ++i) {
      PairMetrics& p = pairs_[i];
      const double d = (positions_m_[a] - positions_m_[b]).norm();
      p.min_distance_m = std::min(p.min_distance_m, d);
      p.min_margin_m = std::min(p.min_margin_m, d - p.radius_sum_m);
      if (d < p.radius_sum_m) ++p.violation_steps;
    }
  }
}

void MultiVehicleSimulation::run(
    const std::function<void(std::size_t, const StepRecord&)>& on_step) {
  on_step_ = on_step;
  executor_->run();
}

void add_position_terms(StepRecord& r, const PositionStage& p) {
  r.position_terms = &p.terms();
  r.fq_hat = p.fq_hat();
  r.setpoint = &p.setpoint();
  r.position = &p;
}

namespace {

// vehicle_scenario(s, index), once `s` is one a vehicle of its own can fly.
Scenario checked_vehicle_scenario(const Scenario& s, std::size_t index) {
  if (s.estimator.enabled) {
    throw std::invalid_argument(
        "estimator.enabled: the state estimator is not flown with several vehicles yet");
  }
  if (index >= s.vehicles.size()) {
    throw std::invalid_argument("vehicle index out of the scenario's vehicles: list");
  }
  return vehicle_scenario(s, index);
}

}  // namespace

OneVehicleFlight::OneVehicleFlight(const Scenario& s, std::size_t index,
                                   std::function<void(const StepRecord&)> on_step)
    : on_step_(std::move(on_step)), v_(checked_vehicle_scenario(s, index), [this](StepRecord& r) {
        if (!on_step_) return;
        add_position_terms(r, v_.position.stage());
        on_step_(r);
      }) {
  std::vector<node::InProcessExecutor::Vehicle> group{v_.group()};
  executor_ = std::make_unique<node::InProcessExecutor>(std::move(group));
  v_.plant.publish_truth();  // after configure(), which the executor ran
}

long MultiVehicleSimulation::pair_violation_steps() const {
  long n = 0;
  for (const PairMetrics& p : pairs_) n += p.violation_steps;
  return n;
}

long MultiVehicleSimulation::obstacle_violation_steps() const {
  long n = 0;
  for (std::size_t v = 0; v < vehicles_.size(); ++v) {
    for (const ObstacleMetrics& o : metrics(v).obstacles) {
      if (o.id < kVehicleObstacleIdBase) n += o.violation_steps;
    }
  }
  return n;
}

bool MultiVehicleSimulation::all_at_goal() const {
  for (std::size_t v = 0; v < vehicles_.size(); ++v) {
    if (metrics(v).diverged ||
        !(metrics(v).final_position_error_m <= scenario(v).goal.goal_tolerance_m))
      return false;
  }
  return true;
}

nlohmann::json multi_vehicle_metrics_json(const MultiVehicleSimulation& sim) {
  nlohmann::json j;
  j["vehicles"] = nlohmann::json::array();
  for (std::size_t v = 0; v < sim.vehicle_count(); ++v) {
    nlohmann::json m = metrics_to_json(sim.scenario(v), sim.metrics(v), 0.0, "inprocess");
    m["vehicle_id"] = sim.scenario(v).vehicle_id;
    j["vehicles"].push_back(std::move(m));
  }
  j["pairs"] = nlohmann::json::array();
  for (const PairMetrics& p : sim.pairs()) {
    j["pairs"].push_back({{"vehicles", {p.vehicle_a, p.vehicle_b}},
                          {"radius_sum_m", p.radius_sum_m},
                          {"min_distance_m", p.min_distance_m},
                          {"min_margin_m", p.min_margin_m},
                          {"violation_steps", p.violation_steps}});
  }
  j["pair_violation_steps"] = sim.pair_violation_steps();
  j["obstacle_violation_steps"] = sim.obstacle_violation_steps();
  j["all_at_goal"] = sim.all_at_goal();
  return j;
}

}  // namespace blf
