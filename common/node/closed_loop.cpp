#include "node/closed_loop.hpp"

#include <cmath>

#include "sim/report.hpp"

namespace blf {

ClosedLoopSimulation::ClosedLoopSimulation(const Scenario& s)
    : plant_([this, &s](StepRecord& r) {
        if (s.estimator.enabled) {
          estimate_error_.truth(static_cast<std::size_t>(std::llround(r.t_s * s.rates.plant_hz)),
                                *r.state);
          const long long k = estimator_.estimate_step();
          if (k > counted_estimate_step_) {
            estimate_error_.estimate(static_cast<std::size_t>(k),
                                     estimator_.estimator().estimate());
            counted_estimate_step_ = k;
          }
        }
        if (!on_step_) return;
        r.position_terms = &position_.stage().terms();
        r.fq_hat = position_.stage().fq_hat();
        r.setpoint = &position_.stage().setpoint();
        r.position = &position_.stage();
        on_step_(r);
      }),
      executor_(s, flight(s)) {}

std::vector<node::Node*> ClosedLoopSimulation::flight(const Scenario& s) {
  std::vector<node::Node*> out = {&plant_, &perception_, &position_, &attitude_, &mixer_};
  if (s.estimator.enabled) out.push_back(&estimator_);
  return out;
}

void ClosedLoopSimulation::run(const std::function<void(const StepRecord&)>& on_step) {
  on_step_ = on_step;
  executor_.run();
}

void add_fault_reports(nlohmann::json& j, const ClosedLoopSimulation& sim) {
  j["faults"] = nlohmann::json::object();
  for (const LinkReport& r : sim.fault_report()) {
    j["faults"][r.topic + ">" + r.reader] = fault_counters_to_json(r.counters);
  }
  j["failsafe"] = {{"position_control", failsafe_to_json(sim.position_failsafe())},
                   {"attitude_control", failsafe_to_json(sim.attitude_failsafe())},
                   {"mixer", failsafe_to_json(sim.mixer_failsafe())},
                   {"plant_sim", failsafe_to_json(sim.plant_failsafe())}};
  long total = 0;
  for (const auto* log : {&sim.position_failsafe(), &sim.attitude_failsafe(), &sim.mixer_failsafe(),
                          &sim.plant_failsafe()})
    total += log->activations();
  j["failsafe_activations"] = total;
  j["rejected_samples"] = node::rejections_to_json(sim.rejected());
}

void add_estimator_report(nlohmann::json& j, const ClosedLoopSimulation& sim) {
  const EstimateErrorStats e = sim.estimate_error();
  j["estimator"] = {{"samples", e.samples},
                    {"position_rms_m", e.position_rms_m},
                    {"position_max_m", e.position_max_m},
                    {"velocity_rms_m_s", e.velocity_rms_m_s},
                    {"velocity_max_m_s", e.velocity_max_m_s},
                    {"attitude_rms_deg", e.attitude_rms_rad * 180.0 / M_PI},
                    {"attitude_max_deg", e.attitude_max_rad * 180.0 / M_PI},
                    {"body_rate_rms_rad_s", e.body_rate_rms_rad_s}};
}

}  // namespace blf
