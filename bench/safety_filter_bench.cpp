// Cost of one safety-filter call (common/control/safety_filter.hpp) with 16 obstacles: all far
// (no constraint binds), a few binding, all 16 around the vehicle, and an infeasible state.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "control/safety_filter.hpp"

namespace {

using blf::FilterObstacle;
using blf::Vec3;

blf::SafetyFilterParams vehicle() {
  blf::SafetyFilterParams p;
  p.thrust = {0.2 * 2.0 * 9.81, 60.0 * M_PI / 180.0, 0.9 * 4e-5 * 1213.0 * 1213.0};
  return p;
}

// 16 spheres of radius 1 m; `near` of them at 1.2-1.6 m from the centre, the rest 15-25 m away.
std::vector<FilterObstacle> spheres(int near, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), r_near(1.2, 1.6), r_far(15.0, 25.0);
  std::vector<FilterObstacle> out(16);
  for (int i = 0; i < 16; ++i) {
    const Vec3 dir = Vec3(u(rng), u(rng), u(rng)).normalized();
    out[i].position_m = dir * (i < near ? r_near(rng) : r_far(rng));
    out[i].velocity_m_s = 0.5 * Vec3(u(rng), u(rng), u(rng));
    out[i].radius_m = 1.0;
  }
  return out;
}

void run(benchmark::State& state, const std::vector<FilterObstacle>& obs, const Vec3& v) {
  blf::SafetyFilter f(vehicle());
  const Vec3 u(6.0, -3.0, 2.0 * 9.81);
  long constrained = 0, fallback = 0;
  for (auto _ : state) {
    const blf::SafetyFilterResult r = f.filter(u, Vec3::Zero(), v, obs, 0.065);
    constrained += r.constrained;
    fallback += r.fallback;
    benchmark::DoNotOptimize(r.u_N);
  }
  state.counters["constrained"] =
      static_cast<double>(constrained) / static_cast<double>(state.iterations());
  state.counters["fallback"] =
      static_cast<double>(fallback) / static_cast<double>(state.iterations());
}

void BM_SafetyFilter16Free(benchmark::State& state) {
  run(state, spheres(0, 1), Vec3(2, 0, 0));
}
BENCHMARK(BM_SafetyFilter16Free);

// A few spheres close by, the vehicle flying at 2 m/s: 1-3 constraints bind.
void BM_SafetyFilter16FewActive(benchmark::State& state) {
  run(state, spheres(3, 2), Vec3(2, 0, 0));
}
BENCHMARK(BM_SafetyFilter16FewActive);

// Dense clutter: all 16 within 0.6 m of their standoff.
void BM_SafetyFilter16AllNear(benchmark::State& state) {
  run(state, spheres(16, 3), Vec3(0.5, 0, 0));
}
BENCHMARK(BM_SafetyFilter16AllNear);

// Boxed in and moving fast: nothing admissible, maximum braking.
void BM_SafetyFilter16Infeasible(benchmark::State& state) {
  run(state, spheres(16, 4), Vec3(6, 0, 0));
}
BENCHMARK(BM_SafetyFilter16Infeasible);

}  // namespace
