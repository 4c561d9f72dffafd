#include "nodes/attitude_node.hpp"

#include "node/flight.hpp"
#include "node/msg_convert.hpp"
#include "sim/report.hpp"

namespace blf::nodes {

void AttitudeNode::configure(const Scenario& s) {
  stage_.emplace(s);
  const LoopDivisors div = loop_divisors(s.rates);
  // Real time: each VehicleState of an attitude step triggers one update, so sense-to-actuate is
  // the chain's transport latency rather than a timer's phase (as PX4 runs attitude control on
  // each new attitude).
  spec_ = {"attitude_control",
           node::Trigger::kOnInput,
           div.attitude,
           s.rates.attitude_hz,
           0.0,
           {{node::state_topic(s), div.attitude, false, false},
            {bus::TopicId::kAttitudeSetpoint, div.position, false, false}},
           {bus::TopicId::kThrustTorque},
           {"attitude_control", "failsafe.attitude", "fixes", "vehicle"}};
  held_ = node::initial_state_message(s);
}

bool AttitudeNode::step(const node::StepContext& ctx, const node::Inbox& in, node::Outbox& out) {
  // The newest state by its stamp: a jittery link can deliver an older one after it.
  for (const msg::VehicleState& m : in.get<msg::VehicleState>()) {
    if (m.stamp.sim_time_s >= held_.stamp.sim_time_s) held_ = m;
  }
  for (const msg::StateEstimate& m : in.get<msg::StateEstimate>()) {
    if (m.stamp.sim_time_s >= held_.stamp.sim_time_s) held_ = node::as_vehicle_state(m);
  }
  for (const msg::AttitudeSetpoint& m : in.get<msg::AttitudeSetpoint>()) {
    sp_held_ = m;
    sp_.thrust_N = m.thrust_N;
    sp_.euler_rad = node::vec3(m.euler_rad);
    have_sp_ = true;
  }
  const Wrench w = stage_->update(ctx.t_s, have_sp_ ? &sp_ : nullptr, sp_held_.stamp.sim_time_s,
                                  node::to_state(held_), ctx.t_s - held_.stamp.sim_time_s);
  msg::ThrustTorque tt{};
  tt.vehicle_id = ctx.vehicle_id;
  tt.stamp = held_.stamp;
  tt.stamp.sim_step = ctx.step;
  tt.stamp.writer_seq = seq_++;
  tt.thrust_N = w.thrust_N;
  tt.torque_N_m = node::arr3(w.torque_N_m);
  out.publish(tt);
  return true;
}

nlohmann::json AttitudeNode::report() const {
  return {{"published", seq_}, {"failsafe", failsafe_to_json(stage_->failsafe())}};
}

}  // namespace blf::nodes
