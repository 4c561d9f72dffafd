#include "sim/step_record.hpp"

namespace blf {

MetricsAccumulator make_metrics(const Scenario& s) {
  std::vector<int> ids;
  std::vector<double> exit_times;
  for (const auto& o : s.obstacles) {
    ids.push_back(o.id);
    exit_times.push_back(o.exit_time_s);
  }
  const RotorGeometry& r = s.vehicle.rotors;
  return MetricsAccumulator(ids, exit_times, s.goal.waypoints_m.back(), s.goal.goal_tolerance_m,
                            r.actuator == ActuatorModel::kRotors ? r.max_speed_rad_s : 0.0);
}

void obstacle_truth_for_metrics(const Scenario& s, const std::vector<ObstacleSample>& truth,
                                double t, std::vector<ObstacleTruth>& out) {
  out.resize(truth.size());
  for (std::size_t i = 0; i < truth.size(); ++i) {
    out[i] = {truth[i].position_m, safety_radius(s, s.obstacles[i], t).radius_m};
  }
}

}  // namespace blf
