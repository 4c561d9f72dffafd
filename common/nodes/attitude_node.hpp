#pragma once
// attitude_control as a node: AMFC (33) at the attitude rate on the delivered VehicleState and
// the latest delivered setpoint (zero-order hold); a stale setpoint engages the failsafe
// (docs/faults.md).
#include <optional>

#include "node/node.hpp"
#include "sim/stages.hpp"

namespace blf::nodes {

class AttitudeNode : public node::Node {
 public:
  void configure(const Scenario& s) override;
  const node::NodeSpec& spec() const override { return spec_; }
  bool step(const node::StepContext& ctx, const node::Inbox& in, node::Outbox& out) override;
  FailsafeState failsafe_state() const override { return stage_->failsafe().state(); }
  nlohmann::json report() const override;
  const AttitudeStage& stage() const { return *stage_; }

 private:
  node::NodeSpec spec_;
  std::optional<AttitudeStage> stage_;
  msg::VehicleState held_{};
  msg::AttitudeSetpoint sp_held_{};
  AttitudeSetpoint sp_;
  bool have_sp_ = false;
  std::uint64_t seq_ = 0;
};

}  // namespace blf::nodes
