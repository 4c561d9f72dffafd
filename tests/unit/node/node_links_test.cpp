// A node's inputs through their faults, as every executor uses them.
#include "node/node_links.hpp"

#include <gtest/gtest.h>

#include "nodes/mixer_node.hpp"
#include "scenario/scenario.hpp"

namespace blf {
namespace {

const std::string kDir = BLF_SCENARIO_DIR;

msg::ThrustTorque at_step(std::uint64_t k) {
  msg::ThrustTorque m{};
  m.stamp = {k, static_cast<double>(k) * 1e-3, 0, k};
  m.thrust_N = static_cast<double>(k);
  return m;
}

TEST(Outbox, KeepsThePublicationOrderAcrossTopics) {
  node::Outbox out;
  msg::VehicleState vs{};
  msg::ObstacleTruth ot{};
  out.publish(ot);
  out.publish(vs);
  out.publish(ot);
  std::vector<bus::TopicId> order;
  out.for_each(
      [&](const auto& m) { order.push_back(bus::TopicOf<std::decay_t<decltype(m)>>::id); });
  EXPECT_EQ(order,
            (std::vector<bus::TopicId>{bus::TopicId::kObstacleTruth, bus::TopicId::kVehicleState,
                                       bus::TopicId::kObstacleTruth}));
  out.clear();
  EXPECT_TRUE(out.empty());
}

TEST(NodeLinks, WithoutFaultsASampleGoesStraightToTheNextStep) {
  const Scenario s = load_scenario(kDir + "/s1_stationary.yaml", {"duration_s=1"});
  nodes::MixerNode mixer;
  mixer.configure(s);
  node::NodeLinks links(mixer, s);
  EXPECT_EQ(links.links()[0]->channel(), nullptr);
  EXPECT_EQ(links.last_delivered(bus::TopicId::kThrustTorque), nullptr);
  links.push(at_step(4), 0, true);
  ASSERT_NE(links.last_delivered(bus::TopicId::kThrustTorque), nullptr);
  EXPECT_EQ(links.last_delivered(bus::TopicId::kThrustTorque)->sim_step, 4u);
  links.run({4, 0.004, false, 0, 0}, fault::to_ns(0.004));
  int n = 0;
  links.outbox().for_each([&](const auto& m) {
    if constexpr (std::is_same_v<std::decay_t<decltype(m)>, msg::RotorCommand>) {
      EXPECT_EQ(m.stamp.sim_step, 4u);
      EXPECT_GT(m.rotor_speed_rad_s[0], 0.0);  // it flew on the delivered thrust
      ++n;
    }
  });
  EXPECT_EQ(n, 1);
}

TEST(NodeLinks, ALockstepLatencyLandsExactlyThatManyStepsLater) {
  const Scenario s =
      load_scenario(kDir + "/s1_stationary.yaml", {"duration_s=1",
                                                   "faults.links=[{topic: ThrustTorque, "
                                                   "reader: mixer, latency_ms: 3}]"});
  nodes::MixerNode mixer;
  mixer.configure(s);
  node::NodeLinks links(mixer, s);
  ASSERT_NE(links.links()[0]->channel(), nullptr);
  links.push(at_step(10), 0, true);
  links.deliver(fault::to_ns(0.012));
  EXPECT_EQ(links.last_delivered(bus::TopicId::kThrustTorque), nullptr);
  links.deliver(fault::to_ns(0.013));
  ASSERT_NE(links.last_delivered(bus::TopicId::kThrustTorque), nullptr);
  EXPECT_EQ(links.last_delivered(bus::TopicId::kThrustTorque)->sim_step, 10u);
  EXPECT_EQ(links.links()[0]->channel()->counters().delayed, 1);
}

}  // namespace
}  // namespace blf
