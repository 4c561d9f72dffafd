// The in-process executor: wiring by the manifest, and a node added with one class and one
// manifest entry (docs/architecture.md, "How to add a node").
#include "node/inprocess_executor.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "node/closed_loop.hpp"
#include "node/msg_convert.hpp"
#include "scenario/scenario.hpp"
#include "sim/setup.hpp"

namespace blf {
namespace {

const std::string kDir = BLF_SCENARIO_DIR;

// The test's new node: the clearance of the vehicle to the nearest safety sphere, from what
// position control sees (VehicleState and the tracks), at the position rate.
class BarrierMonitor : public node::Node {
 public:
  void configure(const Scenario& s) override {
    s_ = &s;
    const int div = loop_divisors(s.rates).position;
    spec_ = {"barrier_monitor",
             node::Trigger::kPeriodic,
             div,
             s.rates.position_hz,
             0.0,
             {{bus::TopicId::kVehicleState, div, false, false},
              {bus::TopicId::kObstacleTrack, loop_divisors(s.rates).perception, true, false}},
             {bus::TopicId::kBarrierClearance},
             {"obstacles"}};
    obstacle_m_.assign(s.obstacles.size(), Vec3::Zero());
    for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
      obstacle_m_[i] = s.obstacles[i].initial_position_m;
    }
  }
  const node::NodeSpec& spec() const override { return spec_; }
  bool step(const node::StepContext& ctx, const node::Inbox& in, node::Outbox& out) override {
    for (const auto& m : in.get<msg::VehicleState>()) p_ = node::vec3(m.position_m);
    for (const auto& m : in.get<msg::ObstacleTrack>()) {
      for (std::size_t i = 0; i < s_->obstacles.size(); ++i) {
        if (s_->obstacles[i].id == static_cast<int>(m.obstacle_id))
          obstacle_m_[i] = node::vec3(m.position_m);
      }
    }
    msg::BarrierClearance c{};
    c.node = 6;
    c.stamp.sim_step = ctx.step;
    c.clearance_m = 1e300;
    for (std::size_t i = 0; i < obstacle_m_.size(); ++i) {
      const double d =
          (p_ - obstacle_m_[i]).norm() - safety_radius(*s_, s_->obstacles[i], ctx.t_s).radius_m;
      if (d < c.clearance_m) {
        c.clearance_m = d;
        c.obstacle_id = static_cast<std::uint32_t>(s_->obstacles[i].id);
      }
    }
    out.publish(c);
    samples.push_back(c);
    return true;
  }
  std::vector<msg::BarrierClearance> samples;

 private:
  const Scenario* s_ = nullptr;
  node::NodeSpec spec_;
  Vec3 p_ = Vec3::Zero();
  std::vector<Vec3> obstacle_m_;
};

TEST(InProcessExecutor, ANewNodeTakesOneClassAndOneManifestEntry) {
  const Scenario s = load_scenario(kDir + "/s1_stationary.yaml", {"duration_s=8"});
  Topology topo = Topology::standard();
  topo.add_node({"barrier_monitor", 7, topology::Role::kNode}, {"VehicleState", "ObstacleTrack"});

  nodes::PlantNode plant;
  nodes::PerceptionNode perception;
  nodes::PositionNode position;
  nodes::AttitudeNode attitude;
  nodes::MixerNode mixer;
  BarrierMonitor monitor;
  node::InProcessExecutor ex(s, {&plant, &perception, &position, &attitude, &mixer, &monitor},
                             topo);
  ex.run();

  // One sample per position step, and the flight is the one without the monitor, bit for bit.
  EXPECT_EQ(monitor.samples.size(), 8u * 200u);
  ClosedLoopSimulation reference(s);
  reference.run();
  const RunMetrics& m = plant.metrics();
  EXPECT_FALSE(m.diverged);
  EXPECT_DOUBLE_EQ(m.duration_s, 8.0);
  ASSERT_EQ(m.obstacles.size(), reference.metrics().obstacles.size());
  EXPECT_EQ(m.final_position_error_m, reference.metrics().final_position_error_m);
  // Its clearance agrees with the metrics' margin (every plant step, from the truth) to within
  // what the vehicle moves in one position period.
  double monitor_min = 1e300, metrics_min = 1e300;
  for (const auto& c : monitor.samples) monitor_min = std::min(monitor_min, c.clearance_m);
  for (const auto& o : m.obstacles) metrics_min = std::min(metrics_min, o.min_margin_m);
  EXPECT_GE(monitor_min, metrics_min - 1e-9);
  EXPECT_LT(monitor_min - metrics_min, 0.05);
}

TEST(InProcessExecutor, RefusesANodeTheManifestDoesNotKnow) {
  const Scenario s = load_scenario(kDir + "/s1_stationary.yaml", {"duration_s=1"});
  nodes::PlantNode plant;
  BarrierMonitor monitor;  // not in the standard manifest
  try {
    node::InProcessExecutor ex(s, {&plant, &monitor});
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("barrier_monitor"), std::string::npos) << e.what();
  }
}

TEST(InProcessExecutor, RefusesAReadTheManifestDoesNotList) {
  const Scenario s = load_scenario(kDir + "/s1_stationary.yaml", {"duration_s=1"});
  Topology topo = Topology::standard();
  topo.add_node({"barrier_monitor", 7, topology::Role::kNode}, {"VehicleState"});  // no tracks
  nodes::PlantNode plant;
  BarrierMonitor monitor;
  try {
    node::InProcessExecutor ex(s, {&plant, &monitor}, topo);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("reads ObstacleTrack"), std::string::npos) << e.what();
  }
}

TEST(InProcessExecutor, RefusesTwoClocksAndNone) {
  const Scenario s = load_scenario(kDir + "/s1_stationary.yaml", {"duration_s=1"});
  nodes::PlantNode a, b;
  nodes::MixerNode mixer;
  EXPECT_THROW(node::InProcessExecutor(s, {&a, &b}), std::invalid_argument);
  EXPECT_THROW(node::InProcessExecutor(s, {&mixer}), std::invalid_argument);
}

}  // namespace
}  // namespace blf
