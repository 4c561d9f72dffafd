// The safety filter's claims (docs/safety_filter.md), flown in-process on the full plant: S1-S3
// at thrust-to-weight 2, 3 and 4, with track noise and Prop. 1 radii, and under state latency;
// 0 violations at every plant step on the true state. Also the attitude lag it assumes.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "node/closed_loop.hpp"
#include "scenario/scenario.hpp"
#include "sim/stages.hpp"

namespace blf {
namespace {

const std::string kDir = BLF_SCENARIO_DIR;
const std::vector<std::string> kPaper = {"s1_stationary.yaml", "s2_moving.yaml",
                                         "s3_start_inside.yaml"};

struct Flight {
  RunMetrics metrics;
  SafetyFilterStats filter;
};

Flight fly(const std::string& file, std::vector<std::string> overrides) {
  const Scenario s = load_scenario(kDir + "/" + file, overrides);
  ClosedLoopSimulation sim(s);
  sim.run();
  return {sim.metrics(), sim.position_stage().filter_stats()};
}

std::vector<std::string> with_filter(double omega_max, std::vector<std::string> more = {}) {
  more.push_back("vehicle.rotors.max_speed_rad_s=" + std::to_string(omega_max));
  more.push_back("position_control.safety_filter.enabled=true");
  return more;
}

double min_margin(const RunMetrics& m) {
  double v = 1e300;
  for (const auto& o : m.obstacles) v = std::min(v, o.min_margin_m);
  return v;
}

void expect_safe(const RunMetrics& m, double omega_max, const std::string& what) {
  EXPECT_FALSE(m.diverged) << what << ": " << m.diverged_reason << " at "
                           << m.diverged_time_s.value_or(-1);
  EXPECT_EQ(m.safety_violations, 0) << what;
  EXPECT_LE(m.max_rotor_speed_rad_s, omega_max + 1e-9) << what;
}

// Step response of the tilt under the shipped AMFC gains (33): the lag the filter's
// attitude_lag_s must cover.
TEST(SafetyFilterTiming, AttitudeLagOfTheShippedGainsIsCovered) {
  const Scenario s =
      load_scenario(kDir + "/s1_safety_filter.yaml",
                    {"initial_state.velocity_m_s=[0, 0, 0]", "disturbance={}", "obstacles=[]"});
  PlantStage plant(s);
  AttitudeStage attitude(s);
  MixerStage mixer(s);
  const double step = 10.0 * M_PI / 180.0, h = 1.0 / s.rates.plant_hz;
  AttitudeSetpoint sp;
  sp.euler_rad = Vec3(step, 0.0, 0.0);
  sp.thrust_N = s.vehicle.mass_kg * s.vehicle.gravity_m_s2 / std::cos(step);
  double t63 = -1.0, t90 = -1.0;
  for (long k = 0; k < 1000 && t90 < 0.0; ++k) {
    const double t = static_cast<double>(k) * h;
    const Wrench w = attitude.update(t, &sp, t, plant.state());
    plant.apply(mixer.update(t, &w, t).rotor_speed_rad_s);
    plant.step(t, h);
    const double roll = plant.state().euler_rad.x();
    if (t63 < 0.0 && roll >= 0.632 * step) t63 = t + h;
    if (t90 < 0.0 && roll >= 0.9 * step) t90 = t + h;
  }
  RecordProperty("t63_ms", std::to_string(1e3 * t63));
  RecordProperty("t90_ms", std::to_string(1e3 * t90));
  std::printf("tilt step 10 deg: 63 %% at %.1f ms, 90 %% at %.1f ms\n", 1e3 * t63, 1e3 * t90);
  ASSERT_GT(t63, 0.0);
  ASSERT_GT(t90, t63);
  EXPECT_GT(t63, 0.02);  // the AMFC is not instantaneous: the lag is physics, not latency
  EXPECT_LE(t63, s.position_options.safety_filter.attitude_lag_s);
}

struct Limit {
  const char* name;
  double omega_max;  // thrust-to-weight 2, 3, 4 (M = 2 kg, k_l = 1e-5)
};

class RealThrust : public ::testing::TestWithParam<std::tuple<std::string, Limit>> {};

TEST_P(RealThrust, SafeWithinTheRotorLimitAndArrivesAsThePaperModeDoes) {
  const auto& [file, limit] = GetParam();
  const Flight paper = fly(file, {});
  const Flight f = fly(file, with_filter(limit.omega_max));
  expect_safe(f.metrics, limit.omega_max, file);
  EXPECT_LE(f.metrics.final_position_error_m, paper.metrics.final_position_error_m + 0.05);
  EXPECT_GT(f.filter.active_steps, 0);  // it did act: these flights need it
  EXPECT_EQ(f.filter.fallback_steps, 0);
  RecordProperty("min_margin_m", std::to_string(min_margin(f.metrics)));
  std::printf(
      "%s at %.0f rad/s: min margin %.4f m, final |e1| %.4f m (paper mode %.4f m), "
      "filter active %ld of %ld steps, max change %.2f N\n",
      file.c_str(), limit.omega_max, min_margin(f.metrics), f.metrics.final_position_error_m,
      paper.metrics.final_position_error_m, f.filter.active_steps, f.filter.steps,
      f.filter.max_change_N);
}

INSTANTIATE_TEST_SUITE_P(SafetyFilter, RealThrust,
                         ::testing::Combine(::testing::ValuesIn(kPaper),
                                            ::testing::Values(Limit{"tw2", 990}, Limit{"tw3", 1213},
                                                              Limit{"tw4", 1401})),
                         [](const auto& param_info) {
                           return std::get<0>(param_info.param).substr(0, 2) + "_" +
                                  std::get<1>(param_info.param).name;
                         });

// Without the filter the same rotor limit crosses a barrier: the tests above are not vacuous.
TEST(SafetyFilter, ThePaperModeCrossesABarrierAtTheSameRotorLimit) {
  for (const std::string& file : kPaper) {
    const Flight f = fly(file, {"vehicle.rotors.max_speed_rad_s=1213"});
    EXPECT_TRUE(f.metrics.diverged) << file;
  }
}

// Exactly head on: start, sphere and goal on one vertical line, no disturbance, no initial
// velocity or filter bias to break the symmetry. Without the tangential bias the vehicle stalls
// above the sphere; with it, it slides round and arrives.
TEST(SafetyFilter, BreaksAnExactlyHeadOnDeadlock) {
  const std::vector<std::string> head_on = {
      "obstacles=[{id: 1, initial_position_m: [0, 0, 5], safety_radius_m: 2}]", "disturbance={}",
      "initial_state={position_m: [0, 0, 10]}", "position_control.z2_0_m_s=[0, 0, 0]"};
  std::vector<std::string> stall = head_on;
  stall.push_back("position_control.safety_filter.tangential_bias_m_s2=0");
  const Flight stalled = fly("s1_safety_filter.yaml", stall);
  const Flight biased = fly("s1_safety_filter.yaml", head_on);
  expect_safe(stalled.metrics, 1213, "no bias");
  expect_safe(biased.metrics, 1213, "bias");
  EXPECT_FALSE(stalled.metrics.time_to_goal_s.has_value());
  EXPECT_GT(stalled.metrics.final_position_error_m, 5.0);  // parked on the sphere's top
  ASSERT_TRUE(biased.metrics.time_to_goal_s.has_value());
  EXPECT_LT(*biased.metrics.time_to_goal_s, 30.0);
  EXPECT_LT(biased.metrics.final_position_error_m, 0.1);
}

class TrackNoise : public ::testing::TestWithParam<std::string> {};

// 10 cm of track noise, Prop. 1 radii on the spheres (semi-axes = R_i), 100 seeds.
TEST_P(TrackNoise, HundredSeedsStaySafe) {
  const Scenario base = load_scenario(kDir + "/" + GetParam());
  std::vector<std::string> o =
      with_filter(1213, {"perception.measurement_cov_m2=[0.01, 0.01, 0.01]",
                         "chance_constraint={enabled: true, delta: 0.05, vehicle_radius_m: 0.0}"});
  for (std::size_t i = 0; i < base.obstacles.size(); ++i) {
    const double r = base.obstacles[i].bound.radius_m;
    o.push_back("obstacles[" + std::to_string(i) + "].semi_axes_m=[" + std::to_string(r) + "," +
                std::to_string(r) + "," + std::to_string(r) + "]");
  }
  double worst = 1e300;
  for (int seed = 1; seed <= 100; ++seed) {
    std::vector<std::string> os = o;
    os.push_back("seed=" + std::to_string(seed));
    const Flight f = fly(GetParam(), os);
    expect_safe(f.metrics, 1213, GetParam() + " seed " + std::to_string(seed));
    worst = std::min(worst, min_margin(f.metrics));
  }
  std::printf("%s, 100 seeds: smallest margin %.4f m\n", GetParam().c_str(), worst);
}

INSTANTIATE_TEST_SUITE_P(SafetyFilter, TrackNoise, ::testing::ValuesIn(kPaper),
                         [](const auto& param_info) { return param_info.param.substr(0, 2); });

class StateLatency : public ::testing::TestWithParam<std::string> {};

// VehicleState -> position_control: 0, 5, 10, 20 ms fixed, 5-20 ms uniform, 20 ms with 10 % loss.
TEST_P(StateLatency, SafeUpTo20msAndUnderLoss) {
  for (const std::string fault :
       {"latency_ms: 0", "latency_ms: 5", "latency_ms: 10", "latency_ms: 20",
        "latency_ms: {uniform: [5, 20]}", "latency_ms: 20, drop_probability: 0.1"}) {
    const Flight f =
        fly(GetParam(), with_filter(1213, {"faults={links: [{topic: VehicleState, reader: "
                                           "position_control, " +
                                           fault + "}]}"}));
    expect_safe(f.metrics, 1213, GetParam() + " " + fault);
    std::printf("%s [%s]: min margin %.4f m, final |e1| %.4f m\n", GetParam().c_str(),
                fault.c_str(), min_margin(f.metrics), f.metrics.final_position_error_m);
  }
}

INSTANTIATE_TEST_SUITE_P(SafetyFilter, StateLatency, ::testing::ValuesIn(kPaper),
                         [](const auto& param_info) { return param_info.param.substr(0, 2); });

}  // namespace
}  // namespace blf
