#include "nodes/position_node.hpp"

#include <stdexcept>

#include "node/flight.hpp"
#include "node/msg_convert.hpp"
#include "sim/report.hpp"

namespace blf::nodes {
namespace {

TrackEstimate to_track(const msg::ObstacleTrack& m) {
  TrackEstimate t;
  t.stamp_s = m.stamp.sim_time_s;
  t.position_m = node::vec3(m.position_m);
  t.velocity_m_s = node::vec3(m.velocity_m_s);
  t.position_cov_m2 = node::mat3(m.position_cov_m2);
  t.velocity_cov_m2_s2 = node::mat3(m.velocity_cov_m2_s2);
  return t;
}

// Fix k+1 of docs/fixes.md on <=> bit k.
std::uint32_t active_fixes(const FixesConfig& f) {
  return (f.thrust_floor ? 1u : 0u) | (f.scale_torque_disturbance ? 2u : 0u) |
         (f.zero_euler_accel_feedforward ? 4u : 0u) | (f.attractive_speed_limit ? 8u : 0u) |
         (f.adaptive_gain_projection ? 16u : 0u);
}

}  // namespace

void PositionNode::configure(const Scenario& s) {
  if (s.obstacles.size() > 32) throw std::invalid_argument("at most 32 obstacles are supported");
  s_ = &s;
  stage_.emplace(s);
  const LoopDivisors div = loop_divisors(s.rates);
  spec_ = {"position_control",
           node::Trigger::kPeriodic,
           div.position,
           s.rates.position_hz,
           0.0,
           {{node::state_topic(s), div.position, false, false},
            {bus::TopicId::kNavigationGoal, 0, false, true}},
           {bus::TopicId::kAttitudeSetpoint, bus::TopicId::kControllerDiagnostics},
           {}};
  if (!s.obstacles.empty()) {
    spec_.inputs.push_back({bus::TopicId::kObstacleTrack, div.perception, true, false});
  }
  spec_.parameters = {"position_control",
                      "position_control.safety_filter",
                      "position_control.disturbance_observer",
                      "failsafe.position",
                      "fixes",
                      "chance_constraint",
                      "obstacles",
                      "goal",
                      "vehicle"};
  for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
    index_[static_cast<std::uint32_t>(s.obstacles[i].id)] = i;
  }
  tracks_ = prior_tracks(s);
  vehicle_cov_ = s.chance.vehicle_position_cov_m2;
  held_ = node::initial_state_message(s);
  dg_.obstacle_count = static_cast<std::uint32_t>(s.obstacles.size());
  dg_.active_fixes = active_fixes(s.fixes);
}

bool PositionNode::step(const node::StepContext& ctx, const node::Inbox& in, node::Outbox& out) {
  for (const msg::NavigationGoal& g : in.get<msg::NavigationGoal>()) {
    std::vector<Vec3> waypoints;
    for (std::uint32_t i = 0; i < g.waypoint_count && i < 16; ++i) {
      waypoints.emplace_back(g.waypoints_m[3 * i], g.waypoints_m[3 * i + 1],
                             g.waypoints_m[3 * i + 2]);
    }
    stage_->set_goal(waypoints, g.waypoint_tolerance_m, g.yaw_rad);
  }
  // The newest state by its stamp: a jittery link can deliver an older one after it.
  for (const msg::VehicleState& m : in.get<msg::VehicleState>()) {
    if (m.stamp.sim_time_s >= held_.stamp.sim_time_s) held_ = m;
  }
  for (const msg::StateEstimate& m : in.get<msg::StateEstimate>()) {
    if (m.stamp.sim_time_s >= held_.stamp.sim_time_s) held_ = node::as_vehicle_state(m);
  }
  for (const msg::ObstacleTrack& m : in.get<msg::ObstacleTrack>()) {
    tracks_[index_.at(m.obstacle_id)] = to_track(m);
    vehicle_cov_ = node::mat3(m.vehicle_position_cov_m2);
  }
  const AttitudeSetpoint& u =
      stage_->update(ctx.t_s, node::to_state(held_), held_.stamp.sim_time_s, tracks_, vehicle_cov_);
  const BlfTerms& terms = stage_->terms();
  sp_.vehicle_id = dg_.vehicle_id = ctx.vehicle_id;
  sp_.stamp = held_.stamp;  // the origin of the data: its age travels with it
  sp_.stamp.sim_step = ctx.step;
  sp_.stamp.writer_seq = seq_;
  sp_.thrust_N = u.thrust_N;
  sp_.euler_rad = node::arr3(u.euler_rad);
  sp_.force_N = node::arr3(terms.u_N);
  out.publish(sp_);
  dg_.stamp = sp_.stamp;
  dg_.e1_m = node::arr3(terms.e1);
  dg_.e2_m_s = node::arr3(terms.e2);
  dg_.fq_hat = stage_->fq_hat();
  for (std::size_t i = 0; i < s_->obstacles.size(); ++i) {
    dg_.distance_ratio[i] = terms.distance_ratio[i];
    dg_.safety_radius_m[i] = stage_->radii()[i];
  }
  dg_.attractive_saturated = terms.attractive_saturated;
  dg_.thrust_floor_active = u.u3_floor_active || u.tilt_limit_active;
  if (stage_->filter_enabled()) {
    const SafetyFilterResult& f = stage_->filter_result();
    dg_.filtered_force_N = node::arr3(stage_->command_N());
    dg_.filter_change_N = f.change_N;
    dg_.filter_min_barrier_m_s = f.min_barrier_m_s < 1e300 ? f.min_barrier_m_s : 0.0;
    dg_.filter_active = f.constrained;
    dg_.filter_fallback = f.fallback;
  }
  out.publish(dg_);
  ++seq_;
  return true;
}

nlohmann::json PositionNode::report() const {
  return {{"published", seq_},
          {"failsafe", failsafe_to_json(stage_->failsafe())},
          {"safety_filter", safety_filter_to_json(*stage_)}};
}

}  // namespace blf::nodes
