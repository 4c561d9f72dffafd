#include "nodes/state_estimator_node.hpp"

#include "node/msg_convert.hpp"

namespace blf::nodes {

void StateEstimatorNode::configure(const Scenario& s) {
  s_ = &s;
  est_.emplace(s.estimator, s.vehicle.gravity_m_s2);
  have_last_ = false;
  last_stamp_ = {};
  last_rotor_speed_ = {};
  stale_dropped_ = 0;
  estimate_step_ = -1;
  spec_ = {"state_estimator",
           node::Trigger::kOnInput,
           1,
           s.rates.plant_hz,
           0.0,
           {{bus::TopicId::kSensorReadings, 1, false, false}},
           {bus::TopicId::kStateEstimate},
           {"estimator"}};
}

bool StateEstimatorNode::step(const node::StepContext& ctx, const node::Inbox& in,
                              node::Outbox& out) {
  const double nominal_dt = 1.0 / s_->rates.plant_hz;
  for (const msg::SensorReadings& r : in.get<msg::SensorReadings>()) {
    // A jittery link can deliver an older sample after a newer one: it is dropped, and the next
    // sample integrates over the whole gap (its period comes from the stamps).
    if (have_last_ && r.stamp.sim_time_s <= last_stamp_.sim_time_s) {
      ++stale_dropped_;
      continue;
    }
    const double dt = have_last_ ? r.stamp.sim_time_s - last_stamp_.sim_time_s : nominal_dt;
    last_stamp_ = r.stamp;
    last_rotor_speed_ = r.rotor_speed_rad_s;
    have_last_ = true;
    est_->update(node::to_sample(r), dt);
    if (est_->initialized()) estimate_step_ = static_cast<long long>(r.stamp.sim_step);
  }
  // Real time: nothing before the first fix has initialised the filter, so that an estimator
  // restarted mid-flight never publishes the scenario's start as the present; the controllers,
  // which run on each estimate, pause meanwhile and the mixer's failsafe covers the gap.
  if (ctx.realtime && !est_->initialized()) return true;
  // One estimate per step, as every node publishes (the lockstep contract), also when the link
  // delivered nothing new: the held estimate, stamped with the time of its newest sample.
  msg::StateEstimate e{};
  e.vehicle_id = ctx.vehicle_id;
  e.stamp = have_last_ ? last_stamp_ : msg::Provenance{ctx.step, 0.0, 0, 0};
  e.stamp.sim_step = ctx.step;
  e.stamp.writer_seq = seq_++;
  if (est_->initialized()) {
    const QuadState& x = est_->estimate();
    e.position_m = node::arr3(x.position_m);
    e.velocity_m_s = node::arr3(x.velocity_m_s);
    e.euler_rad = node::arr3(x.euler_rad);
    e.body_rate_rad_s = node::arr3(x.body_rate_rad_s);
  } else {
    const msg::VehicleState start = node::initial_state_message(*s_);
    e.position_m = start.position_m;
    e.velocity_m_s = start.velocity_m_s;
    e.euler_rad = start.euler_rad;
    e.body_rate_rad_s = start.body_rate_rad_s;
  }
  e.rotor_speed_rad_s = last_rotor_speed_;
  e.gyro_bias_rad_s = node::arr3(est_->gyro_bias());
  e.position_stddev_m = est_->position_stddev_m();
  out.publish(e);
  return true;
}

nlohmann::json StateEstimatorNode::report() const {
  const Vec3 b = est_->gyro_bias();
  return {{"published", seq_},
          {"stale_dropped", stale_dropped_},
          {"gyro_bias_rad_s", {b.x(), b.y(), b.z()}}};
}

}  // namespace blf::nodes
