#pragma once
// perception as a node: noisy position measurements of each obstacle, one constant-velocity
// Kalman filter per track, every track published at each perception step with mean and
// covariance (and the vehicle's own position covariance, for Prop. 1). A track without a new
// measurement goes out again with its old stamp. In a multi-vehicle flight the other vehicles are
// tracked the same way, from their VehicleState (docs/multi_vehicle.md).
#include <optional>
#include <vector>

#include "node/node.hpp"
#include "sim/stages.hpp"

namespace blf::nodes {

class PerceptionNode : public node::Node {
 public:
  void configure(const Scenario& s) override;
  const node::NodeSpec& spec() const override { return spec_; }
  bool step(const node::StepContext& ctx, const node::Inbox& in, node::Outbox& out) override;
  nlohmann::json report() const override { return {{"published", seq_}}; }

 private:
  const Scenario* s_ = nullptr;
  node::NodeSpec spec_;
  std::optional<PerceptionStage> stage_;
  std::map<std::uint32_t, std::size_t> index_;
  std::vector<std::int64_t> measured_wall_ns_;  // of each track's measurement; 0: the prior
  struct Measurement {
    std::size_t index;  // the obstacle's, in scenario order
    double t_s;
    std::int64_t wall_ns;
    Vec3 position_m, velocity_m_s;
  };
  std::vector<Measurement> measurements_;  // of one step; kept: no allocation per step
  std::uint64_t seq_ = 0;
};

}  // namespace blf::nodes
