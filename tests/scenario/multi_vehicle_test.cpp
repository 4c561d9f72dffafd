// Many vehicles (docs/multi_vehicle.md): each one an obstacle to the others. Reciprocal avoidance
// must keep every pair at d_ij >= r_i + r_j at every plant step, keep the shared obstacles'
// spheres, and not deadlock: every vehicle reaches its goal. Flown in-process in lockstep.
#include <gtest/gtest.h>

#include <array>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "node/multi_vehicle.hpp"

namespace blf {
namespace {

const std::string kDir = BLF_SCENARIO_DIR;

void expect_safe_and_arrived(const MultiVehicleSimulation& sim) {
  for (const PairMetrics& p : sim.pairs()) {
    EXPECT_GE(p.min_distance_m, p.radius_sum_m)
        << "vehicles " << p.vehicle_a << " and " << p.vehicle_b;
    EXPECT_EQ(p.violation_steps, 0);
  }
  EXPECT_EQ(sim.pair_violation_steps(), 0);
  EXPECT_EQ(sim.obstacle_violation_steps(), 0);
  for (std::size_t v = 0; v < sim.vehicle_count(); ++v) {
    const RunMetrics& m = sim.metrics(v);
    EXPECT_FALSE(m.diverged) << "vehicle " << sim.scenario(v).vehicle_id << ": "
                             << m.diverged_reason;
    EXPECT_EQ(m.safety_violations, 0) << "vehicle " << sim.scenario(v).vehicle_id;
    EXPECT_LE(m.final_position_error_m, sim.scenario(v).goal.goal_tolerance_m)
        << "vehicle " << sim.scenario(v).vehicle_id << " did not reach its goal";
  }
  EXPECT_TRUE(sim.all_at_goal());
}

// Exactly head-on, no disturbance, no noise: nothing but the law's and the vehicles' own
// asymmetries (the filter's tangential bias, the rotors' spin) can break the tie.
TEST(MultiVehicle, HeadOnSwapPassesWithoutContactOrDeadlock) {
  const Scenario s = load_scenario(kDir + "/swap_head_on_2.yaml");
  MultiVehicleSimulation sim(s);
  sim.run();
  expect_safe_and_arrived(sim);
  // They met: on the straight line they would have collided (d = 0 at t ~ 2.3 s).
  ASSERT_EQ(sim.pairs().size(), 1u);
  EXPECT_LT(sim.pairs()[0].min_distance_m, 1.5);
}

TEST(MultiVehicle, EightVehiclesSwapThroughACircleWithFourObstacles) {
  const Scenario s = load_scenario(kDir + "/circle_swap_8.yaml");
  ASSERT_EQ(s.vehicles.size(), 8u);
  ASSERT_EQ(s.obstacles.size(), 4u);
  MultiVehicleSimulation sim(s);
  sim.run();
  expect_safe_and_arrived(sim);
  EXPECT_EQ(sim.pairs().size(), 28u);
  double closest = 1e300;
  for (const PairMetrics& p : sim.pairs()) closest = std::min(closest, p.min_distance_m);
  EXPECT_LT(closest, 2.0);  // they crowd the centre; avoidance, not luck, kept them apart
}

TEST(MultiVehicle, SameFlightSameBits) {
  const Scenario s =
      load_scenario(kDir + "/swap_head_on_2.yaml",
                    {"duration_s=4", "perception.measurement_cov_m2=[0.01, 0.01, 0.01]"});
  MultiVehicleSimulation a(s), b(s);
  a.run();
  b.run();
  EXPECT_EQ(multi_vehicle_metrics_json(a).dump(), multi_vehicle_metrics_json(b).dump());
}

// One vehicle per process (blf_vehicle): each vehicle's nodes alone, the others' states handed
// in at each step as the bus would deliver them, fly every vehicle bit for bit as one process
// with all of them does (the noise draws, the shared obstacles' truth and the tracks included).
TEST(MultiVehicle, OneVehicleFlightsTradingStatesFlyAsTheFleetInOneProcess) {
  const Scenario s = load_scenario(kDir + "/circle_swap_4.yaml", {"duration_s=5"});
  using Rows = std::vector<std::array<double, 6>>;
  auto row = [](const StepRecord& r) {
    const QuadState& x = *r.state;
    return std::array<double, 6>{x.position_m.x(),   x.position_m.y(),   x.position_m.z(),
                                 x.velocity_m_s.x(), x.velocity_m_s.y(), x.velocity_m_s.z()};
  };
  std::vector<Rows> fleet(s.vehicles.size()), alone(s.vehicles.size());
  MultiVehicleSimulation sim(s);
  sim.run([&](std::size_t v, const StepRecord& r) { fleet[v].push_back(row(r)); });

  std::vector<std::unique_ptr<OneVehicleFlight>> flights;
  for (std::size_t v = 0; v < s.vehicles.size(); ++v) {
    flights.push_back(std::make_unique<OneVehicleFlight>(
        s, v, [&, v](const StepRecord& r) { alone[v].push_back(row(r)); }));
    flights.back()->executor().begin();
  }
  const std::uint64_t steps = flights[0]->executor().steps();
  bool more = true;
  for (std::uint64_t k = 0; k <= steps && more; ++k) {
    std::vector<msg::VehicleState> sent;
    for (auto& f : flights) {
      f->executor().emit(k, [&](const node::Outbox& out) {
        out.for_each([&](const auto& m) {
          if constexpr (std::is_same_v<std::decay_t<decltype(m)>, msg::VehicleState>)
            sent.push_back(m);
        });
      });
    }
    for (auto& f : flights) {
      if (k < steps) {
        for (const msg::VehicleState& m : sent) f->executor().give_peer(m, k);
      }
    }
    for (auto& f : flights) more = f->executor().advance(k) && more;
  }
  for (std::size_t v = 0; v < s.vehicles.size(); ++v) {
    ASSERT_EQ(alone[v].size(), fleet[v].size()) << "vehicle " << s.vehicles[v].id;
    long differ = 0;
    for (std::size_t i = 0; i < fleet[v].size(); ++i) differ += alone[v][i] != fleet[v][i];
    EXPECT_EQ(differ, 0) << "vehicle " << s.vehicles[v].id << ": rows differ";
    const RunMetrics &a = flights[v]->metrics(), &b = sim.metrics(v);
    EXPECT_EQ(a.final_position_error_m, b.final_position_error_m);
    ASSERT_EQ(a.obstacles.size(), b.obstacles.size());
    for (std::size_t o = 0; o < a.obstacles.size(); ++o)  // the others, as obstacles, included
      EXPECT_EQ(a.obstacles[o].min_distance_m, b.obstacles[o].min_distance_m) << o;
  }
}

TEST(MultiVehicle, RefusesTheEstimatorAndOneVehicle) {
  const Scenario one = load_scenario(kDir + "/s1_stationary.yaml");
  EXPECT_THROW(MultiVehicleSimulation{one}, std::invalid_argument);
  const Scenario est = load_scenario(kDir + "/swap_head_on_2.yaml", {"estimator.enabled=true"});
  EXPECT_THROW(MultiVehicleSimulation{est}, std::invalid_argument);
}

}  // namespace
}  // namespace blf
