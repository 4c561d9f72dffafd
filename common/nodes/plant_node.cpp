#include "nodes/plant_node.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "node/msg_convert.hpp"
#include "scenario/vehicles.hpp"
#include "sim/report.hpp"

namespace blf::nodes {

void PlantNode::configure(const Scenario& s) {
  if (s.goal.waypoints_m.size() > 16) throw std::invalid_argument("at most 16 waypoints");
  s_ = &s;
  plant_.emplace(s);
  metrics_.emplace(make_metrics(s));
  div_ = loop_divisors(s.rates);
  steps_ = std::llround(s.duration_s * s.rates.plant_hz);
  spec_ = {
      "plant_sim",
      node::Trigger::kClock,
      1,
      s.rates.plant_hz,
      0.0,
      {{bus::TopicId::kRotorCommand, div_.attitude, false, false}},
      {bus::TopicId::kVehicleState, bus::TopicId::kObstacleTruth, bus::TopicId::kNavigationGoal},
      {"vehicle", "initial_state", "disturbance", "goal", "obstacles", "fixes", "rates", "output",
       "failsafe.plant"}};
  command_timeout_steps_ =
      static_cast<long long>(s.failsafe.plant_command_timeout_periods) * div_.attitude;
  motors_off_steps_ = std::llround(s.failsafe.plant_motors_off_after_s * s.rates.plant_hz);
  last_command_step_ = -1;
  max_gap_steps_ = 0;
  failsafe_ = {};
  // The shared obstacles are one world: the first vehicle's plant publishes their truth for all.
  publishes_truth_ = s.vehicles.empty() || static_cast<int>(s.vehicle_id) == s.vehicles.front().id;
  peer_obstacles_.clear();
  peer_truth_.assign(s.obstacles.size(), {Vec3::Zero(), Vec3::Zero()});
  for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
    if (!s.obstacles[i].vehicle_id) continue;
    peer_obstacles_.push_back(i);
    peer_truth_[i].position_m = s.obstacles[i].initial_position_m;
  }
  if (!peer_obstacles_.empty()) {  // every step: the metrics are taken at every plant step
    spec_.inputs.push_back({bus::TopicId::kVehicleState, 1, false, false, true});
  }
  sensing_ = s.estimator.enabled;
  if (sensing_) {
    spec_.outputs.push_back(bus::TopicId::kSensorReadings);
    spec_.parameters.push_back("sensors");
    fix_divisor_ = std::llround(s.rates.plant_hz / s.sensors.fix_hz);
  }
}

void PlantNode::mission(const node::StepContext& ctx, node::Outbox& out) {
  msg::NavigationGoal g{};
  g.vehicle_id = ctx.vehicle_id;
  g.waypoint_count = static_cast<std::uint32_t>(s_->goal.waypoints_m.size());
  for (std::size_t i = 0; i < s_->goal.waypoints_m.size(); ++i) {
    for (int c = 0; c < 3; ++c)
      g.waypoints_m[3 * i + static_cast<std::size_t>(c)] = s_->goal.waypoints_m[i][c];
  }
  g.waypoint_tolerance_m = s_->goal.waypoint_tolerance_m;
  g.yaw_rad = s_->goal.yaw_rad;
  out.publish(g);
}

void PlantNode::emit(const node::StepContext& ctx, node::Outbox& out) {
  const auto k = static_cast<long long>(ctx.step);
  plant_->obstacle_truth(ctx.t_s, truth_);
  for (std::size_t i : peer_obstacles_) truth_[i] = peer_truth_[i];
  if (k != steps_ && k % div_.perception == 0 && publishes_truth_) {
    msg::ObstacleTruth ot{};
    for (std::size_t i = 0; i < truth_.size(); ++i) {
      if (s_->obstacles[i].vehicle_id) continue;  // another vehicle: its own VehicleState
      ot.obstacle_id = static_cast<std::uint32_t>(s_->obstacles[i].id);
      ot.stamp = {ctx.step, ctx.t_s, ctx.wall_ns, truth_seq_++};
      ot.position_m = node::arr3(truth_[i].position_m);
      ot.velocity_m_s = node::arr3(truth_[i].velocity_m_s);
      out.publish(ot);
    }
  }
  const QuadState& x = plant_->state();
  msg::VehicleState vs{};
  vs.vehicle_id = ctx.vehicle_id;
  vs.stamp = {ctx.step, ctx.t_s, ctx.wall_ns, ctx.step};
  vs.position_m = node::arr3(x.position_m);
  vs.velocity_m_s = node::arr3(x.velocity_m_s);
  vs.euler_rad = node::arr3(x.euler_rad);
  vs.body_rate_rad_s = node::arr3(x.body_rate_rad_s);
  vs.rotor_speed_rad_s = node::arr4(plant_->rotor_speed());
  out.publish(vs);
  if (sensing_) {
    const SensorSample z = plant_->sense(ctx.t_s, k % fix_divisor_ == 0);
    msg::SensorReadings r{};
    r.vehicle_id = ctx.vehicle_id;
    r.stamp = vs.stamp;
    r.gyro_rad_s = node::arr3(z.gyro_rad_s);
    r.accel_m_s2 = node::arr3(z.accel_m_s2);
    r.has_fix = z.has_fix;
    r.position_m = node::arr3(z.position_m);
    r.velocity_m_s = node::arr3(z.velocity_m_s);
    r.euler_rad = node::arr3(z.euler_rad);
    r.rotor_speed_rad_s = vs.rotor_speed_rad_s;
    out.publish(r);
  }
}

bool PlantNode::step(const node::StepContext& ctx, const node::Inbox& in, node::Outbox&) {
  const auto k = static_cast<long long>(ctx.step);
  for (const msg::RotorCommand& c : in.get<msg::RotorCommand>()) {
    plant_->apply(node::vec4(c.rotor_speed_rad_s));
    last_command_step_ = k;
  }
  const double t = ctx.t_s;
  // The actuator watchdog, as an ESC's: no new command for the timeout holds the last one and
  // reports it; a longer silence stops the rotors. Not before the first command.
  if (last_command_step_ >= 0 && (ctx.realtime || s_->failsafe.plant_in_lockstep)) {
    const long long gap = k - last_command_step_;
    max_gap_steps_ = std::max(max_gap_steps_, gap);
    FailsafeState want = FailsafeState::kNone;
    if (motors_off_steps_ > 0 && gap > motors_off_steps_) {
      want = FailsafeState::kMotorsOff;
      plant_->apply(Vec4::Zero());
    } else if (gap > command_timeout_steps_) {
      want = FailsafeState::kCommandHold;
    }
    failsafe_.set(t, want);
  }
  for (const msg::VehicleState& m : in.get<msg::VehicleState>()) {  // the others' at step k
    const std::optional<std::size_t> i = vehicle_obstacle_index(*s_, m.vehicle_id);
    if (!i) continue;
    peer_truth_[*i] = {node::vec3(m.position_m), node::vec3(m.velocity_m_s)};
    truth_[*i] = peer_truth_[*i];
  }
  const QuadState& x = plant_->state();
  obstacle_truth_for_metrics(*s_, truth_, t, metrics_truth_);
  const bool ok = metrics_->observe(t, x, plant_->rotor_speed(), metrics_truth_);
  if (on_step_) {
    record_.t_s = t;
    record_.state = &x;
    record_.rotor_speed_rad_s = plant_->rotor_speed();
    record_.obstacle_position_m.resize(truth_.size());
    for (std::size_t i = 0; i < truth_.size(); ++i)
      record_.obstacle_position_m[i] = truth_[i].position_m;
    on_step_(record_);
  }
  if (!ok || static_cast<long long>(ctx.step) == steps_) return false;
  plant_->step(t, 1.0 / s_->rates.plant_hz);
  return true;
}

nlohmann::json PlantNode::report() const {
  return {{"failsafe", failsafe_to_json(failsafe_)},
          {"command_gap_max_s", static_cast<double>(max_gap_steps_) / s_->rates.plant_hz}};
}

}  // namespace blf::nodes
