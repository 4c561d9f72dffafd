// The five nodes on their own: what each declares, and what one step does with what it was
// given. No executor, no DDS: a node is called like a function.
#include <gtest/gtest.h>

#include <set>

#include "node/msg_convert.hpp"
#include "nodes/attitude_node.hpp"
#include "nodes/mixer_node.hpp"
#include "nodes/perception_node.hpp"
#include "nodes/plant_node.hpp"
#include "nodes/position_node.hpp"
#include "nodes/state_estimator_node.hpp"
#include "scenario/params.hpp"
#include "scenario/scenario.hpp"

namespace blf {
namespace {

const std::string kDir = BLF_SCENARIO_DIR;

Scenario s1(std::vector<std::string> overrides = {}) {
  overrides.push_back("duration_s=1");
  return load_scenario(kDir + "/s1_stationary.yaml", overrides);
}

TEST(PlantNode, EmitsTruthAtPerceptionStepsThenStateAndStopsAtTheLastStep) {
  const Scenario s = s1();
  nodes::PlantNode plant;
  plant.configure(s);
  ASSERT_EQ(plant.steps(), 1000);
  node::Outbox out;
  plant.emit({0, 0.0, false, 0, 7}, out);
  std::vector<bus::TopicId> order;
  out.for_each(
      [&](const auto& m) { order.push_back(bus::TopicOf<std::decay_t<decltype(m)>>::id); });
  ASSERT_EQ(order.size(), s.obstacles.size() + 1);
  EXPECT_EQ(order.front(), bus::TopicId::kObstacleTruth);
  EXPECT_EQ(order.back(), bus::TopicId::kVehicleState);
  out.clear();
  plant.emit({1, 0.001, false, 0, 7}, out);  // not a perception step: the state only
  int n = 0;
  out.for_each([&](const auto&) { ++n; });
  EXPECT_EQ(n, 1);
  node::Inbox in;
  EXPECT_TRUE(plant.step({999, 0.999, false, 0, 7}, in, out));
  EXPECT_FALSE(plant.step({1000, 1.0, false, 0, 7}, in, out));  // the run is over
}

TEST(PlantNode, AppliesTheDeliveredCommandOverTheNextStep) {
  const Scenario s = s1();
  nodes::PlantNode a, b;
  a.configure(s);
  b.configure(s);
  node::Inbox in;
  node::Outbox out;
  msg::RotorCommand cmd{};
  cmd.rotor_speed_rad_s = {800, 800, 800, 800};
  in.add(cmd);
  a.step({0, 0.0, false, 0, 0}, in, out);
  b.step({0, 0.0, false, 0, 0}, node::Inbox{}, out);
  EXPECT_EQ(a.stage().rotor_speed()[0], 800.0);
  // More thrust than none: the vehicle is higher after one step.
  EXPECT_GT(a.stage().state().velocity_m_s.z(), b.stage().state().velocity_m_s.z());
}

// The actuator watchdog (failsafe.plant): after 3 command periods without a RotorCommand the
// last one is held and reported (command_hold); after motors_off_after_s the rotors stop; a new
// command ends either. Off in lockstep unless in_lockstep; never before the first command.
TEST(PlantNode, ActuatorWatchdogHoldsThenStopsTheRotors) {
  const Scenario s =
      s1({"failsafe.plant.in_lockstep=true", "failsafe.plant.motors_off_after_s=0.01"});
  nodes::PlantNode plant;
  plant.configure(s);
  node::Outbox out;
  msg::RotorCommand cmd{};
  cmd.rotor_speed_rad_s = {800, 800, 800, 800};
  node::Inbox with;
  with.add(cmd);
  const auto idle = [&](std::uint64_t from, std::uint64_t to) {
    for (std::uint64_t k = from; k <= to; ++k) {
      plant.step({k, 1e-3 * static_cast<double>(k), false, 0, 0}, node::Inbox{}, out);
    }
  };
  idle(0, 2);
  EXPECT_EQ(plant.failsafe_state(), FailsafeState::kNone);  // no command yet: no watch
  plant.step({3, 0.003, false, 0, 0}, with, out);
  idle(4, 6);
  EXPECT_EQ(plant.failsafe_state(), FailsafeState::kNone);  // 3 periods: still in time
  idle(7, 7);
  EXPECT_EQ(plant.failsafe_state(), FailsafeState::kCommandHold);
  EXPECT_EQ(plant.stage().rotor_speed()[0], 800.0);  // held
  idle(8, 13);
  EXPECT_EQ(plant.failsafe_state(), FailsafeState::kCommandHold);  // 10 ms: not yet
  idle(14, 14);
  EXPECT_EQ(plant.failsafe_state(), FailsafeState::kMotorsOff);
  EXPECT_EQ(plant.stage().rotor_speed()[0], 0.0);
  plant.step({15, 0.015, false, 0, 0}, with, out);
  EXPECT_EQ(plant.failsafe_state(), FailsafeState::kNone);
  EXPECT_EQ(plant.stage().rotor_speed()[0], 800.0);
  EXPECT_EQ(plant.failsafe().activations(), 1);

  // Lockstep without in_lockstep: the paper's runs hold the last command, unwatched.
  const Scenario paper = s1();
  nodes::PlantNode p;
  p.configure(paper);
  p.step({0, 0.0, false, 0, 0}, with, out);
  for (std::uint64_t k = 1; k < 200; ++k) {
    p.step({k, 1e-3 * static_cast<double>(k), false, 0, 0}, node::Inbox{}, out);
  }
  EXPECT_EQ(p.failsafe_state(), FailsafeState::kNone);
  EXPECT_EQ(p.stage().rotor_speed()[0], 800.0);
}

TEST(PositionNode, DeclaresTracksOnlyWithObstaclesAndPublishesEachStep) {
  Scenario s = s1();
  nodes::PositionNode p;
  p.configure(s);
  ASSERT_EQ(p.spec().inputs.size(), 3u);
  EXPECT_TRUE(p.spec().inputs[1].mission);  // the NavigationGoal
  EXPECT_TRUE(p.spec().inputs[2].per_obstacle);
  s.obstacles.clear();
  nodes::PositionNode q;
  q.configure(s);
  EXPECT_EQ(q.spec().inputs.size(), 2u);

  node::Inbox in;
  node::Outbox out;
  in.add(node::initial_state_message(s));
  for (std::uint64_t k = 0; k < 3; ++k) {
    q.step({k * 5, 0.005 * static_cast<double>(k), false, 0, 4}, in, out);
  }
  std::vector<std::uint64_t> seq;
  out.for_each([&](const auto& m) {
    if constexpr (requires { m.vehicle_id; }) {
      EXPECT_EQ(m.vehicle_id, 4u);
    }
    if constexpr (std::is_same_v<std::decay_t<decltype(m)>, msg::AttitudeSetpoint>) {
      seq.push_back(m.stamp.writer_seq);
      EXPECT_GT(m.thrust_N, 0.0);
    }
  });
  EXPECT_EQ(seq, (std::vector<std::uint64_t>{0, 1, 2}));
}

TEST(PerceptionNode, KeepsATrackStampUntilItsNextMeasurement) {
  const Scenario s = s1();
  nodes::PerceptionNode p;
  p.configure(s);
  node::Inbox in;
  node::Outbox out;
  msg::ObstacleTruth t{};
  t.obstacle_id = static_cast<std::uint32_t>(s.obstacles[0].id);
  t.stamp = {20, 0.02, 123, 0};
  t.position_m = node::arr3(s.obstacles[0].initial_position_m);
  in.add(t);
  p.step({20, 0.02, false, 0, 0}, in, out);
  std::vector<double> stamps;
  out.for_each([&](const auto& m) {
    if constexpr (std::is_same_v<std::decay_t<decltype(m)>, msg::ObstacleTrack>)
      stamps.push_back(m.stamp.sim_time_s);
  });
  ASSERT_EQ(stamps.size(), s.obstacles.size());  // every track goes out
  EXPECT_EQ(stamps[0], 0.02);                    // the measured one
  EXPECT_EQ(stamps[1], 0.0);                     // the others: their prior, t = 0
}

TEST(AttitudeNode, WithoutASetpointHoldsLevelAndStampsTheStep) {
  const Scenario s = s1();
  nodes::AttitudeNode a;
  a.configure(s);
  node::Inbox in;
  node::Outbox out;
  a.step({3, 0.003, false, 0, 0}, in, out);
  out.for_each([&](const auto& m) {
    if constexpr (std::is_same_v<std::decay_t<decltype(m)>, msg::ThrustTorque>) {
      EXPECT_EQ(m.stamp.sim_step, 3u);
      EXPECT_GT(m.thrust_N, 0.0);
    }
  });
}

TEST(MixerNode, StaleInputEngagesTheHoverFailsafe) {
  const Scenario s = s1();
  nodes::MixerNode mx;
  mx.configure(s);
  EXPECT_GT(mx.spec().watchdog_s, 0.0);
  node::Inbox in;
  node::Outbox out;
  msg::ThrustTorque tt{};
  tt.thrust_N = 19.62;
  tt.stamp = {0, 0.0, 0, 0};
  in.add(tt);
  mx.step({0, 0.0, false, 0, 0}, in, out);
  EXPECT_EQ(mx.failsafe_state(), FailsafeState::kNone);
  const double late = s.failsafe.mixer_input_timeout_s + 0.01;
  mx.step({1, late, false, 0, 0}, node::Inbox{}, out);
  EXPECT_EQ(mx.failsafe_state(), FailsafeState::kMixerHover);
}

// A restarted estimator in real time: silent until a fix initialises it, never the scenario's
// start as the present. In lockstep it publishes every step, the start until the first fix.
TEST(StateEstimatorNode, InRealTimePublishesNothingBeforeItsFirstFix) {
  const Scenario s = s1({"estimator.enabled=true"});
  const auto count = [](const node::Outbox& out, Vec3* position) {
    int n = 0;
    out.for_each([&](const auto& m) {
      if constexpr (std::is_same_v<std::decay_t<decltype(m)>, msg::StateEstimate>) {
        ++n;
        *position = node::vec3(m.position_m);
      }
    });
    return n;
  };
  msg::SensorReadings imu{};
  imu.accel_m_s2 = {0.0, 0.0, s.vehicle.gravity_m_s2};
  imu.stamp = {2000, 2.0, 0, 0};
  Vec3 p = Vec3::Zero();
  for (const bool realtime : {true, false}) {
    nodes::StateEstimatorNode est;
    est.configure(s);
    node::Inbox in;
    in.add(imu);
    node::Outbox out;
    est.step({2000, 2.0, realtime, 0, 0}, in, out);
    if (realtime) {
      EXPECT_EQ(count(out, &p), 0);
    } else {
      ASSERT_EQ(count(out, &p), 1);
      EXPECT_EQ(p, s.initial_state.position_m);
    }
  }
  nodes::StateEstimatorNode est;
  est.configure(s);
  msg::SensorReadings fix = imu;
  fix.stamp = {2001, 2.001, 0, 0};
  fix.has_fix = true;
  fix.position_m = {1.0, 2.0, 3.0};
  node::Inbox in;
  in.add(imu);
  in.add(fix);
  node::Outbox out;
  est.step({2001, 2.001, true, 0, 0}, in, out);
  ASSERT_EQ(count(out, &p), 1);
  EXPECT_NEAR((p - Vec3(1.0, 2.0, 3.0)).norm(), 0.0, 1e-9);
}

TEST(Nodes, EveryDeclaredParameterSectionIsReadByANode) {
  const Scenario s = s1({"estimator.enabled=true"});  // every node flies
  nodes::PlantNode plant;
  nodes::StateEstimatorNode estimator;
  nodes::PerceptionNode perception;
  nodes::PositionNode position;
  nodes::AttitudeNode attitude;
  nodes::MixerNode mixer;
  std::set<std::string> read;
  for (node::Node* n : std::initializer_list<node::Node*>{&plant, &estimator, &perception,
                                                          &position, &attitude, &mixer}) {
    n->configure(s);
    read.insert(n->spec().parameters.begin(), n->spec().parameters.end());
  }
  // A node that reads a section reads its sub-sections ("fixes" -> "fixes.thrust_floor",
  // "obstacles" -> "obstacles[].radius_variation"). The top level, `faults` and `vehicles` are
  // the executors' (the clock's duration, the fault links, one scenario per vehicle).
  const auto is_read = [&](std::string_view section) {
    if (section == "(top level)" || section == "faults" || section.rfind("faults.", 0) == 0 ||
        section == "vehicles[]") {
      return true;
    }
    for (const std::string& r : read) {
      if (section == r) return true;
      if (section.size() > r.size() && section.substr(0, r.size()) == r &&
          (section[r.size()] == '.' || section[r.size()] == '[')) {
        return true;
      }
    }
    return false;
  };
  for (std::string_view section : declared_sections()) {
    EXPECT_TRUE(is_read(section)) << section << " is read by no node";
  }
}

}  // namespace
}  // namespace blf
