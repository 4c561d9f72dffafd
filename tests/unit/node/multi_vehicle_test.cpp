// The in-process executor with several vehicles (docs/multi_vehicle.md): a vehicle's nodes get
// their own vehicle's samples, a peers= reader gets every other vehicle's of the same step, and
// the manifest is enforced for both.
#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

#include "node/inprocess_executor.hpp"
#include "node/msg_convert.hpp"
#include "scenario/vehicles.hpp"

namespace blf {
namespace {

const std::string kTwo = R"(
name: two
duration_s: 0.003
vehicle: {mass_kg: 2, inertia_kg_m2: [1.24e-3, 1.24e-3, 2.48e-3]}
vehicles:
  - {id: 3, initial_state: {position_m: [5, 0, 5]}, goal: {waypoints_m: [[-5, 0, 5]]}}
  - {id: 8, initial_state: {position_m: [-5, 0, 5]}, goal: {waypoints_m: [[5, 0, 5]]}}
  - {id: 5, initial_state: {position_m: [0, 5, 5]}, goal: {waypoints_m: [[0, -5, 5]]}}
obstacles: []
)";

// Emits VehicleState(k) with x = its vehicle id; runs steps 0..3.
class Clock : public node::Node {
 public:
  void configure(const Scenario& s) override {
    spec_ = {"clock", node::Trigger::kClock,         1, s.rates.plant_hz, 0.0,
             {},      {bus::TopicId::kVehicleState}, {}};
  }
  const node::NodeSpec& spec() const override { return spec_; }
  void emit(const node::StepContext& ctx, node::Outbox& out) override {
    msg::VehicleState m{};
    m.vehicle_id = ctx.vehicle_id;
    m.stamp = {ctx.step, ctx.t_s, ctx.wall_ns, ctx.step};
    m.position_m[0] = ctx.vehicle_id;
    out.publish(m);
  }
  bool step(const node::StepContext&, const node::Inbox&, node::Outbox&) override { return true; }

 private:
  node::NodeSpec spec_;
};

// Records (its step, the sample's vehicle id, the sample's step) of what it was given.
class Watcher : public node::Node {
 public:
  Watcher(std::string name, bool peers) : name_(std::move(name)), peers_(peers) {}
  void configure(const Scenario&) override {
    spec_ = {name_, node::Trigger::kPeriodic,
             1,     1000.0,
             0.0,   {{bus::TopicId::kVehicleState, 1, false, false, peers_}},
             {},    {}};
  }
  const node::NodeSpec& spec() const override { return spec_; }
  bool step(const node::StepContext& ctx, const node::Inbox& in, node::Outbox&) override {
    for (const auto& m : in.get<msg::VehicleState>()) {
      seen.push_back({ctx.step, m.vehicle_id, m.stamp.sim_step});
      EXPECT_EQ(m.position_m[0], m.vehicle_id);
    }
    return true;
  }
  struct Seen {
    std::uint64_t step;
    std::uint32_t vehicle;
    std::uint64_t sample_step;
  };
  std::vector<Seen> seen;

 private:
  std::string name_;
  bool peers_;
  node::NodeSpec spec_;
};

Topology topology(bool declare_peers) {
  Topology t;
  t.add_node({"clock", 0, topology::Role::kClock});
  t.add_node({"own", 1, topology::Role::kNode});
  t.add_node({"peer", 2, topology::Role::kNode});
  TopicDecl vs{"VehicleState", "clock", {"own"}, topology::Rate::kPlant};
  if (declare_peers) vs.peers = {"peer"};
  t.add_topic(vs);
  return t;
}

TEST(MultiVehicleExecutor, OwnSamplesToOwnNodesAndTheOthersToPeerReaders) {
  const Scenario s = parse_scenario(kTwo, "two.yaml");
  std::vector<Scenario> scenarios;
  for (std::size_t v = 0; v < s.vehicles.size(); ++v) scenarios.push_back(vehicle_scenario(s, v));
  std::vector<Clock> clocks(3);
  std::vector<Watcher> own, peer;
  for (int v = 0; v < 3; ++v) {
    own.emplace_back("own", false);
    peer.emplace_back("peer", true);
  }
  std::vector<node::InProcessExecutor::Vehicle> groups;
  for (std::size_t v = 0; v < 3; ++v)
    groups.push_back({&scenarios[v], {&clocks[v], &own[v], &peer[v]}});
  const Topology t = topology(true);
  node::InProcessExecutor ex(std::move(groups), t);
  ex.run();
  const std::uint32_t ids[3] = {3, 8, 5};
  for (std::size_t v = 0; v < 3; ++v) {
    ASSERT_EQ(own[v].seen.size(), 3u);  // steps 0, 1, 2 (the last step only observes)
    for (const auto& e : own[v].seen) {
      EXPECT_EQ(e.vehicle, ids[v]);
      EXPECT_EQ(e.sample_step, e.step);
    }
    ASSERT_EQ(peer[v].seen.size(), 6u);  // two others at each step
    for (const auto& e : peer[v].seen) {
      EXPECT_NE(e.vehicle, ids[v]);
      EXPECT_EQ(e.sample_step, e.step);  // lockstep: step k's samples at k
    }
  }
  EXPECT_EQ(ex.rejected().total(), 0);
}

TEST(MultiVehicleExecutor, PeerReaderMustBeInTheManifest) {
  const Scenario s = parse_scenario(kTwo, "two.yaml");
  const Scenario a = vehicle_scenario(s, 0);
  Clock clock;
  Watcher peer("peer", true);
  const Topology t = topology(false);
  try {
    node::InProcessExecutor ex(std::vector<node::InProcessExecutor::Vehicle>{{&a, {&clock, &peer}}},
                               t);
    FAIL() << "a peers= input outside the manifest was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("node peer: reads VehicleState from the other vehicles"),
              std::string::npos)
        << e.what();
  }
}

TEST(MultiVehicleExecutor, AnotherVehiclesSampleIsNotOwn) {
  // A one-vehicle reader ignores a sample keyed with another vehicle_id (a second vehicle on the
  // domain is not its own state).
  const Scenario s = parse_scenario(kTwo, "two.yaml");
  const Scenario a = vehicle_scenario(s, 0);
  Watcher own("own", false);
  own.configure(a);
  node::NodeLinks links(own, a);
  msg::VehicleState m{};
  m.vehicle_id = 8;
  EXPECT_EQ(links.instance(m), -1);
  m.vehicle_id = 3;
  EXPECT_EQ(links.instance(m), 0);
}

}  // namespace
}  // namespace blf
