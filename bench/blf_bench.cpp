// Benchmarks: the in-process runner's real-time factor on S1, and the cost of one BLF step
// against the number of obstacles (Gamma_3 as the O(m) identity and as the literal O(m^2) sum).
#include <benchmark/benchmark.h>

#include <random>

#include "control/blf_position.hpp"
#include "node/closed_loop.hpp"
#include "scenario/scenario.hpp"

namespace {

void BM_InProcessS1(benchmark::State& state) {
  const blf::Scenario s = blf::load_scenario(BLF_SCENARIO_DIR "/s1_stationary.yaml");
  double simulated = 0.0;
  for (auto _ : state) {
    blf::ClosedLoopSimulation sim(s);
    sim.run();
    simulated += sim.metrics().duration_s;
    benchmark::DoNotOptimize(sim.metrics().final_position_error_m);
  }
  // Simulated seconds per wall second.
  state.counters["real_time_factor"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_InProcessS1)->Unit(benchmark::kMillisecond)->MinTime(2.0);

std::vector<blf::BarrierObstacle> random_obstacles(int m, const blf::Vec3& x1) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<blf::BarrierObstacle> obs(static_cast<std::size_t>(m));
  for (auto& o : obs) {
    const blf::Vec3 dir = blf::Vec3(u(rng), u(rng), u(rng)).normalized();
    o.radius_m = 1.0;
    o.position_m = x1 + dir * (2.0 + 10.0 * (u(rng) + 1.0));
    o.velocity_m_s = blf::Vec3(u(rng), u(rng), u(rng));
  }
  return obs;
}

void BM_BlfEvaluate(benchmark::State& state) {
  const blf::BlfParams p;
  const blf::Vec3 x1(10, 10, 10), x2(-1, 0, 1), z2(0.1, 0.1, 0.1), xd = blf::Vec3::Zero();
  const auto obs = random_obstacles(static_cast<int>(state.range(0)), x1);
  for (auto _ : state) {
    benchmark::DoNotOptimize(blf::blf_evaluate(p, x1, x2, z2, 0.1, xd, obs).u_N);
  }
  state.SetComplexityN(state.range(0));
}
BENCHMARK(BM_BlfEvaluate)->RangeMultiplier(4)->Range(1, 256)->Complexity();

void BM_Gamma3DoubleSum(benchmark::State& state) {
  const blf::BlfParams p;
  const blf::Vec3 x1(10, 10, 10);
  const auto obs = random_obstacles(static_cast<int>(state.range(0)), x1);
  for (auto _ : state) benchmark::DoNotOptimize(blf::gamma3_double_sum(p, x1, obs));
  state.SetComplexityN(state.range(0));
}
BENCHMARK(BM_Gamma3DoubleSum)->RangeMultiplier(4)->Range(1, 256)->Complexity();

}  // namespace

BENCHMARK_MAIN();
