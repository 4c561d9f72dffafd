#include "sim/closed_loop.hpp"

#include <cmath>
#include <optional>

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
      links_(s),
      metrics_(make_metrics(s)) {}

void ClosedLoopSimulation::run(const std::function<void(const StepRecord&)>& on_step) {
  const LoopDivisors div = loop_divisors(s_.rates);
  const double h = 1.0 / s_.rates.plant_hz;
  const long long steps = std::llround(s_.duration_s * s_.rates.plant_hz);
  InProcessLinks& L = links_;
  // What each consumer holds until its link delivers: the scenario's initial state and obstacles
  // (priors, stamped t = 0), no setpoint and no wrench (their failsafes cover that).
  Stamped<QuadState> pos_state{s_.initial_state, 0.0}, att_state{s_.initial_state, 0.0};
  std::vector<TrackEstimate> tracks = prior_tracks(s_);
  std::optional<Stamped<AttitudeSetpoint>> sp;
  std::optional<Stamped<Wrench>> wrench;
  for (long long k = 0; k <= steps; ++k) {
    const double t = step_time(k, s_.rates.plant_hz);
    const std::int64_t ns = fault::to_ns(t);
    const auto seq = static_cast<std::uint64_t>(k);
    const bool last = k == steps;
    const std::vector<ObstacleSample> truth = plant_.obstacle_truth(t);
    if (!last) {
      if (k % div.perception == 0) {
        for (std::size_t i = 0; i < truth.size(); ++i) {
          L.truth_to_perception.push({{i, truth[i]}, t}, ns, t, static_cast<std::uint32_t>(i), seq);
        }
        L.truth_to_perception.deliver(ns, [&](const Stamped<Indexed<ObstacleSample>>& m) {
          perception_.measure(m.value.index, m.t_s, m.value.value);
        });
        // Every track goes out each perception step; one without a new measurement keeps its stamp.
        const std::vector<TrackEstimate>& out = perception_.tracks();
        for (std::size_t i = 0; i < out.size(); ++i) {
          L.tracks_to_position.push({{i, out[i]}, out[i].stamp_s}, ns, t,
                                    static_cast<std::uint32_t>(i), seq);
        }
      }
      // VehicleState goes out every plant step; each consumer takes the newest its link delivered.
      L.state_to_position.push({plant_.state(), t}, ns, t, 0, seq);
      if (k % div.position == 0) {
        L.state_to_position.deliver(ns, [&](const Stamped<QuadState>& m) { pos_state = m; });
        L.tracks_to_position.deliver(ns, [&](const Stamped<Indexed<TrackEstimate>>& m) {
          tracks[m.value.index] = m.value.value;
        });
        const AttitudeSetpoint& out = position_.update(t, pos_state.value, pos_state.t_s, tracks,
                                                       perception_.vehicle_position_cov());
        L.setpoint_to_attitude.push({out, pos_state.t_s}, ns, t, 0, seq);
      }
      L.state_to_attitude.push({plant_.state(), t}, ns, t, 0, seq);
      if (k % div.attitude == 0) {
        L.state_to_attitude.deliver(ns, [&](const Stamped<QuadState>& m) { att_state = m; });
        L.setpoint_to_attitude.deliver(ns, [&](const Stamped<AttitudeSetpoint>& m) { sp = m; });
        const Wrench w =
            attitude_.update(t, sp ? &sp->value : nullptr, sp ? sp->t_s : 0.0, att_state.value);
        L.wrench_to_mixer.push({w, att_state.t_s}, ns, t, 0, seq);
        L.wrench_to_mixer.deliver(ns, [&](const Stamped<Wrench>& m) { wrench = m; });
        const MixerOutput mo =
            mixer_.update(t, wrench ? &wrench->value : nullptr, wrench ? wrench->t_s : 0.0);
        L.rotors_to_plant.push({mo.rotor_speed_rad_s, wrench ? wrench->t_s : t}, ns, t, 0, seq);
        L.rotors_to_plant.deliver(ns, [&](const Stamped<Vec4>& m) { plant_.apply(m.value); });
      }
    }
    const bool ok = metrics_.observe(t, plant_.state(), plant_.rotor_speed(),
                                     obstacle_truth_for_metrics(s_, truth, t));
    if (on_step) {
      std::vector<Vec3> positions;
      for (const auto& o : truth) positions.push_back(o.position_m);
      on_step({t, &plant_.state(), plant_.rotor_speed(), std::move(positions), &position_.terms(),
               position_.fq_hat(), &position_.setpoint(), &position_});
    }
    if (!ok || last) break;
    plant_.step(t, h);
  }
}

}  // namespace blf
