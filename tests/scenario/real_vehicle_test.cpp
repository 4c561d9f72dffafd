// The real-vehicle files (deploy/scenarios/s*_real_vehicle.yaml, docs/real_vehicle.md) flown
// in-process: 30 ms motors with an idle speed, MEMS sensors and the state estimator, 5-7 ms on
// every link, the cascaded attitude law and the safety filter. 0 violations on the true state at
// every plant step; the paper's AMFC under the same settings diverges; the filter's attitude lag
// covers the measured tilt response; the estimate stays near the truth.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <deque>
#include <string>
#include <vector>

#include "node/closed_loop.hpp"
#include "scenario/scenario.hpp"
#include "sim/stages.hpp"

namespace blf {
namespace {

const std::string kDir = BLF_SCENARIO_DIR;
const std::vector<std::string> kFiles = {"s1_real_vehicle.yaml", "s2_real_vehicle.yaml",
                                         "s3_real_vehicle.yaml"};

struct Flight {
  RunMetrics metrics;
  EstimateErrorStats estimate;
  long failsafe_activations = 0;  // of the three consumers
};

Flight fly(const std::string& file, const std::vector<std::string>& overrides = {}) {
  const Scenario s = load_scenario(kDir + "/" + file, overrides);
  ClosedLoopSimulation sim(s);
  sim.run();
  return {sim.metrics(), sim.estimate_error(),
          sim.position_failsafe().activations() + sim.attitude_failsafe().activations() +
              sim.mixer_failsafe().activations()};
}

class RealVehicle : public ::testing::TestWithParam<std::string> {};

TEST_P(RealVehicle, FliesSafelyWithTheCascadedLawOnTheEstimate) {
  const Flight f = fly(GetParam());
  EXPECT_FALSE(f.metrics.diverged) << f.metrics.diverged_reason;
  EXPECT_EQ(f.metrics.safety_violations, 0);
  EXPECT_LE(f.metrics.max_rotor_speed_rad_s, 1213.0 + 1e-9);
  EXPECT_LT(f.metrics.final_position_error_m, 0.5);
  // No failsafe fires on inputs that are in time: the chain to the mixer is up to 24 ms old, and
  // the files' 50 ms mixer timeout covers it (the 20 ms default hovered on ~12 000 steps).
  EXPECT_EQ(f.failsafe_activations, 0);
  double margin = 1e300;
  for (const auto& o : f.metrics.obstacles) margin = std::min(margin, o.min_margin_m);
  // The estimate against the truth at each sample's time: below 1 cm and 0.5 deg rms with
  // 5 mm / 0.57 deg fixes (docs/estimation.md).
  // Jitter delivers some samples together (one estimate counted) and out of order (dropped).
  EXPECT_GT(f.estimate.samples, 30000);
  EXPECT_LT(f.estimate.position_rms_m, 0.01);
  EXPECT_LT(f.estimate.attitude_rms_rad, 0.5 * M_PI / 180.0);
  std::printf("%s: min margin %.4f m, final |e1| %.4f m, estimate %.4f m / %.3f deg rms\n",
              GetParam().c_str(), margin, f.metrics.final_position_error_m,
              f.estimate.position_rms_m, f.estimate.attitude_rms_rad * 180.0 / M_PI);
}

// Not vacuous: the paper's attitude law (33) under the same motors, sensors and latency tips over.
TEST_P(RealVehicle, TheAmfcDivergesUnderTheSameSettings) {
  const Flight f = fly(GetParam(), {"attitude_control.law=amfc"});
  EXPECT_TRUE(f.metrics.diverged);
}

INSTANTIATE_TEST_SUITE_P(Files, RealVehicle, ::testing::ValuesIn(kFiles),
                         [](const auto& param_info) { return param_info.param.substr(0, 2); });

// The 63 % time of a 10 deg tilt step through the cascaded loop, the file's motors and the mean
// latency of its links (sensor -> estimate -> attitude 12 ms, ThrustTorque and RotorCommand 6 ms
// each): the lag the safety filter must assume (position_control.safety_filter.attitude_lag_s).
TEST(RealVehicleTiming, FilterLagCoversTheMeasuredTiltResponse) {
  const Scenario s = load_scenario(kDir + "/s1_real_vehicle.yaml",
                                   {"initial_state.velocity_m_s=[0, 0, 0]", "disturbance={}",
                                    "obstacles=[]", "faults={}", "estimator.enabled=false"});
  PlantStage plant(s);
  AttitudeStage attitude(s);
  MixerStage mixer(s);
  const std::size_t state_delay = 12, torque_delay = 6, rotor_delay = 6;  // steps of 1 ms
  const double step = 10.0 * M_PI / 180.0, h = 1.0 / s.rates.plant_hz;
  AttitudeSetpoint sp;
  sp.euler_rad = Vec3(step, 0.0, 0.0);
  sp.thrust_N = s.vehicle.mass_kg * s.vehicle.gravity_m_s2 / std::cos(step);
  std::deque<QuadState> states;
  std::deque<Wrench> torques;
  std::deque<Vec4> rotors;
  const auto delayed = [](const auto& q, std::size_t d) {
    return q.size() > d ? q[q.size() - 1 - d] : q.front();
  };
  double t63 = -1.0;
  for (long k = 0; k < 2000 && t63 < 0.0; ++k) {
    const double t = static_cast<double>(k) * h;
    states.push_back(plant.state());
    torques.push_back(attitude.update(t, &sp, t, delayed(states, state_delay),
                                      static_cast<double>(state_delay) * h));
    const Wrench w = delayed(torques, torque_delay);
    rotors.push_back(mixer.update(t, &w, t).rotor_speed_rad_s);
    plant.apply(delayed(rotors, rotor_delay));
    plant.step(t, h);
    if (plant.state().euler_rad.x() >= 0.632 * step) t63 = t + h;
  }
  std::printf("real vehicle tilt step 10 deg: 63 %% at %.1f ms\n", 1e3 * t63);
  ASSERT_GT(t63, 0.0);
  EXPECT_GT(t63, 0.1);  // well beyond the AMFC's 52 ms: the filter must not assume that
  EXPECT_LE(t63, s.position_options.safety_filter.attitude_lag_s);
}

}  // namespace
}  // namespace blf
