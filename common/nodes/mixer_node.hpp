#pragma once
// mixer as a node: ThrustTorque -> RotorCommand, the inverse of (1) with saturation priority, on
// every delivered sample. On stale input it commands hover thrust (docs/faults.md); in real time
// the executor's watchdog runs it when the input stops.
#include <optional>

#include "node/node.hpp"
#include "sim/stages.hpp"

namespace blf::nodes {

class MixerNode : public node::Node {
 public:
  void configure(const Scenario& s) override;
  const node::NodeSpec& spec() const override { return spec_; }
  bool step(const node::StepContext& ctx, const node::Inbox& in, node::Outbox& out) override;
  FailsafeState failsafe_state() const override { return stage_->failsafe().state(); }
  nlohmann::json report() const override;
  const MixerStage& stage() const { return *stage_; }

 private:
  node::NodeSpec spec_;
  std::optional<MixerStage> stage_;
  msg::ThrustTorque held_{};
  bool have_held_ = false;
  long handled_ = 0, saturated_ = 0;
};

}  // namespace blf::nodes
