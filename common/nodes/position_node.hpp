#pragma once
// position_control as a node: the BLF controller (5)-(14) with (29)-(30) and, when enabled, the
// safety filter (docs/safety_filter.md), on the VehicleState and ObstacleTracks its links have
// delivered. Between track updates each track is predicted forward with its velocity.
#include <map>
#include <optional>
#include <vector>

#include "node/node.hpp"
#include "sim/stages.hpp"

namespace blf::nodes {

class PositionNode : public node::Node {
 public:
  void configure(const Scenario& s) override;
  const node::NodeSpec& spec() const override { return spec_; }
  bool step(const node::StepContext& ctx, const node::Inbox& in, node::Outbox& out) override;
  FailsafeState failsafe_state() const override { return stage_->failsafe().state(); }
  nlohmann::json report() const override;
  const PositionStage& stage() const { return *stage_; }

 private:
  const Scenario* s_ = nullptr;
  node::NodeSpec spec_;
  std::optional<PositionStage> stage_;
  std::map<std::uint32_t, std::size_t> index_;  // obstacle id -> scenario order
  // What the links have delivered; before anything arrives, the scenario's priors (t = 0).
  std::vector<TrackEstimate> tracks_;
  Mat3 vehicle_cov_ = Mat3::Zero();
  msg::VehicleState held_{};
  msg::AttitudeSetpoint sp_{};
  msg::ControllerDiagnostics dg_{};
  std::uint64_t seq_ = 0;
};

}  // namespace blf::nodes
