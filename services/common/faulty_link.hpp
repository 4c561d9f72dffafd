#pragma once
// A service's input seen through its scenario faults (common/fault, docs/faults.md), the same
// model the in-process runner uses. Lockstep: a message is sent at the simulated time of its step
// and delivered in simulated time, with the step as its sequence number, so a faulty distributed
// run repeats the in-process one bit for bit. Real time: it is sent when it arrives and delivered
// on the wall clock. Outage windows are in simulated time in both modes.
#include <nlohmann/json.hpp>

#include "common/convert.hpp"
#include "common/outputs.hpp"
#include "common/service.hpp"
#include "fault/faulty_input.hpp"
#include "sim/stages.hpp"

namespace blf::svc {

// What a consumer of VehicleState holds before its link delivers anything: the scenario's initial
// state, stamped t = 0 (as the in-process runner does).
inline msg::VehicleState initial_state_message(const Scenario& sc) {
  msg::VehicleState m{};
  m.stamp = {0, 0.0, 0, 0};
  m.position_m = arr3(sc.initial_state.position_m);
  m.velocity_m_s = arr3(sc.initial_state.velocity_m_s);
  m.euler_rad = arr3(sc.initial_state.euler_rad);
  m.body_rate_rad_s = arr3(sc.initial_state.body_rate_rad_s);
  return m;
}

template <class T>
class FaultyLink {
 public:
  FaultyLink(Service& s, const char* topic)
      : topic_(topic),
        lockstep_(s.lockstep()),
        plant_hz_(s.scenario().rates.plant_hz),
        in_(fault::find_link(s.scenario().faults, topic, s.name()), s.scenario().faults.seed,
            std::string(topic) + ">" + s.name()) {}

  // The clock deliveries are compared with: the time of plant step `step` in lockstep, the wall
  // clock in real time.
  std::int64_t now_ns(std::uint64_t step) const {
    return lockstep_ ? fault::to_ns(step_time(static_cast<long long>(step), plant_hz_))
                     : runtime::monotonic_ns();
  }

  // `key` tells the instances of a keyed topic apart (the obstacle's scenario index).
  void push(const T& m, std::uint32_t key = 0) {
    const double t = step_time(static_cast<long long>(m.stamp.sim_step), plant_hz_);
    in_.push(m, lockstep_ ? fault::to_ns(t) : runtime::monotonic_ns(), t, key,
             lockstep_ ? m.stamp.sim_step : m.stamp.writer_seq);
  }

  // Hands every message delivered by `now_ns` to `on(const T&)`; returns how many.
  template <class F>
  int deliver(std::int64_t now_ns, F&& on) {
    return in_.deliver(now_ns, std::forward<F>(on));
  }

  bool faulty() const { return in_.faulty(); }
  // Adds this link's counters to `stats["faults"]` when it has faults.
  void report(nlohmann::json& stats) const {
    if (in_.faulty()) stats["faults"][topic_] = fault_counters_to_json(in_.channel()->counters());
  }

 private:
  std::string topic_;
  bool lockstep_;
  double plant_hz_;
  fault::FaultyInput<T> in_;
};

}  // namespace blf::svc
