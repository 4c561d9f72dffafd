#include "sim/closed_loop.hpp"

#include <cmath>

namespace blf {

MetricsAccumulator make_metrics(const Scenario& s) {
  std::vector<int> ids;
  std::vector<double> exit_times;
  for (const auto& o : s.obstacles) {
    ids.push_back(o.id);
    exit_times.push_back(o.exit_time_s);
  }
  return MetricsAccumulator(ids, exit_times, s.goal.waypoints_m.back(), s.goal.goal_tolerance_m);
}

std::vector<ObstacleTruth> obstacle_truth_for_metrics(const Scenario& s,
                                                      const std::vector<ObstacleSample>& truth,
                                                      double t) {
  std::vector<ObstacleTruth> out(truth.size());
  for (std::size_t i = 0; i < truth.size(); ++i) {
    out[i] = {truth[i].position_m, safety_radius(s, s.obstacles[i], t).radius_m};
  }
  return out;
}

ClosedLoopSimulation::ClosedLoopSimulation(const Scenario& s)
    : s_(s),
      plant_(s),
      perception_(s),
      position_(s),
      attitude_(s),
      mixer_(s),
      metrics_(make_metrics(s)) {}

void ClosedLoopSimulation::run(const std::function<void(const StepRecord&)>& on_step) {
  const LoopDivisors div = loop_divisors(s_.rates);
  const double h = 1.0 / s_.rates.plant_hz;
  const long long steps = std::llround(s_.duration_s * s_.rates.plant_hz);
  std::vector<TrackEstimate> tracks;
  for (long long k = 0; k <= steps; ++k) {
    const double t = step_time(k, s_.rates.plant_hz);
    const bool last = k == steps;
    const std::vector<ObstacleSample> truth = plant_.obstacle_truth(t);
    if (!last) {
      if (k % div.perception == 0) tracks = perception_.update(t, truth);
      if (k % div.position == 0) {
        position_.update(t, plant_.state(), tracks, perception_.vehicle_position_cov());
      }
      if (k % div.attitude == 0) {
        const Wrench w = attitude_.update(position_.setpoint(), plant_.state());
        plant_.apply(mixer_.update(w).rotor_speed_rad_s);
      }
    }
    const bool ok = metrics_.observe(t, plant_.state(), plant_.rotor_speed(),
                                     obstacle_truth_for_metrics(s_, truth, t));
    if (on_step) {
      std::vector<Vec3> positions;
      for (const auto& o : truth) positions.push_back(o.position_m);
      on_step({t, &plant_.state(), plant_.rotor_speed(), std::move(positions), &position_.terms(),
               position_.fq_hat(), &position_.setpoint()});
    }
    if (!ok || last) break;
    plant_.step(t, h);
  }
}

}  // namespace blf
