#include "nodes/perception_node.hpp"

#include <algorithm>

#include "node/msg_convert.hpp"
#include "scenario/vehicles.hpp"

namespace blf::nodes {

void PerceptionNode::configure(const Scenario& s) {
  s_ = &s;
  stage_.emplace(s);
  const LoopDivisors div = loop_divisors(s.rates);
  spec_ = {"perception",
           node::Trigger::kPeriodic,
           div.perception,
           s.rates.perception_hz,
           0.0,
           {},
           {bus::TopicId::kObstacleTrack},
           {"perception", "chance_constraint", "obstacles"}};
  // Shared obstacles from the plant's truth; the other vehicles (docs/multi_vehicle.md) from
  // their VehicleState, through the same noise model and filters.
  const std::size_t vehicles = other_vehicle_count(s);
  if (s.obstacles.size() > vehicles) {
    spec_.inputs.push_back({bus::TopicId::kObstacleTruth, div.perception, true, false});
  }
  if (vehicles > 0) {
    spec_.inputs.push_back({bus::TopicId::kVehicleState, div.perception, false, false, true});
  }
  for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
    index_[static_cast<std::uint32_t>(s.obstacles[i].id)] = i;
  }
  measured_wall_ns_.assign(s.obstacles.size(), 0);
}

bool PerceptionNode::step(const node::StepContext& ctx, const node::Inbox& in, node::Outbox& out) {
  // Measured in the scenario's obstacle order, whatever order the samples came in: each
  // measurement draws its noise from one generator, so the order is part of the flight's bits
  // (the other vehicles' states come from several writers, docs/multi_vehicle.md).
  measurements_.clear();
  for (const msg::ObstacleTruth& m : in.get<msg::ObstacleTruth>()) {
    measurements_.push_back({index_.at(m.obstacle_id), m.stamp.sim_time_s,
                             m.stamp.state_wall_time_ns, node::vec3(m.position_m),
                             node::vec3(m.velocity_m_s)});
  }
  for (const msg::VehicleState& m : in.get<msg::VehicleState>()) {  // the links keep the others'
    measurements_.push_back({index_.at(kVehicleObstacleIdBase + m.vehicle_id), m.stamp.sim_time_s,
                             m.stamp.state_wall_time_ns, node::vec3(m.position_m),
                             node::vec3(m.velocity_m_s)});
  }
  std::stable_sort(measurements_.begin(), measurements_.end(),
                   [](const Measurement& a, const Measurement& b) { return a.index < b.index; });
  for (const Measurement& z : measurements_) {
    stage_->measure(z.index, z.t_s, {z.position_m, z.velocity_m_s});
    measured_wall_ns_[z.index] = z.wall_ns;
  }
  msg::ObstacleTrack tr{};
  tr.vehicle_id = ctx.vehicle_id;
  tr.vehicle_position_cov_m2 = node::arr9(stage_->vehicle_position_cov());
  const std::vector<TrackEstimate>& tracks = stage_->tracks();
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    tr.obstacle_id = static_cast<std::uint32_t>(s_->obstacles[i].id);
    tr.stamp = {ctx.step, tracks[i].stamp_s, measured_wall_ns_[i], seq_++};
    tr.position_m = node::arr3(tracks[i].position_m);
    tr.velocity_m_s = node::arr3(tracks[i].velocity_m_s);
    tr.position_cov_m2 = node::arr9(tracks[i].position_cov_m2);
    tr.velocity_cov_m2_s2 = node::arr9(tracks[i].velocity_cov_m2_s2);
    out.publish(tr);
  }
  return true;
}

}  // namespace blf::nodes
