#pragma once
// state_estimator as a node (estimation/state_estimator.hpp): the SensorReadings its link
// delivered in, one StateEstimate out per step, stamped with the newest sample's origin (so its
// age counts the sensor link and any hold); a sample older than one already used is dropped. Before
// its first pose fix it publishes the scenario's initial state (the vehicle's known start).
#include <array>
#include <optional>

#include "estimation/state_estimator.hpp"
#include "node/node.hpp"

namespace blf::nodes {

class StateEstimatorNode : public node::Node {
 public:
  void configure(const Scenario& s) override;
  const node::NodeSpec& spec() const override { return spec_; }
  bool step(const node::StepContext& ctx, const node::Inbox& in, node::Outbox& out) override;
  nlohmann::json report() const override;
  const StateEstimator& estimator() const { return *est_; }
  // The plant step of the sensor sample the latest estimate is of (none yet: -1).
  long long estimate_step() const { return estimate_step_; }

 private:
  const Scenario* s_ = nullptr;
  node::NodeSpec spec_;
  std::optional<StateEstimator> est_;
  msg::Provenance last_stamp_{};  // of the newest sample used
  std::array<double, 4> last_rotor_speed_{};
  bool have_last_ = false;
  std::uint64_t seq_ = 0;
  std::uint64_t stale_dropped_ = 0;  // samples older than one already used
  long long estimate_step_ = -1;
};

}  // namespace blf::nodes
