#include "nodes/mixer_node.hpp"

#include "node/msg_convert.hpp"
#include "sim/report.hpp"

namespace blf::nodes {

void MixerNode::configure(const Scenario& s) {
  stage_.emplace(s);
  const LoopDivisors div = loop_divisors(s.rates);
  spec_ = {"mixer",
           node::Trigger::kOnInput,
           div.attitude,
           s.rates.attitude_hz,
           s.failsafe.mixer_input_timeout_s,
           {{bus::TopicId::kThrustTorque, div.attitude, false, false}},
           {bus::TopicId::kRotorCommand},
           {"failsafe.mixer", "vehicle.rotors"}};
}

bool MixerNode::step(const node::StepContext& ctx, const node::Inbox& in, node::Outbox& out) {
  for (const msg::ThrustTorque& m : in.get<msg::ThrustTorque>()) {
    held_ = m;
    have_held_ = true;
  }
  const Wrench w{held_.thrust_N, node::vec3(held_.torque_N_m)};
  const MixerOutput m = stage_->update(ctx.t_s, have_held_ ? &w : nullptr, held_.stamp.sim_time_s);
  msg::RotorCommand cmd{};
  cmd.vehicle_id = ctx.vehicle_id;
  cmd.stamp = have_held_ ? held_.stamp : msg::Provenance{ctx.step, ctx.t_s, ctx.wall_ns, 0};
  cmd.stamp.sim_step = ctx.step;
  cmd.stamp.writer_seq = static_cast<std::uint64_t>(handled_++);
  cmd.rotor_speed_rad_s = node::arr4(m.rotor_speed_rad_s);
  cmd.saturated = m.saturated;
  saturated_ += m.saturated ? 1 : 0;
  out.publish(cmd);
  return true;
}

nlohmann::json MixerNode::report() const {
  return {{"commands", handled_},
          {"saturated", saturated_},
          {"failsafe", failsafe_to_json(stage_->failsafe())}};
}

}  // namespace blf::nodes
