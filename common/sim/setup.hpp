#pragma once
// Turns a validated Scenario into the parameters of each component, applying the practical fixes
// (docs/fixes.md). Every process of the system derives its part through these functions, so the
// in-process runner and the distributed services agree bit for bit.
#include <vector>

#include "control/amfc_attitude.hpp"
#include "control/attitude_extraction.hpp"
#include "control/blf_position.hpp"
#include "control/safety_filter.hpp"
#include "control/state_predictor.hpp"
#include "estimation/force_disturbance_observer.hpp"
#include "scenario/scenario.hpp"

namespace blf {

BlfParams make_blf_params(const Scenario& s);
ExtractionParams make_extraction_params(const Scenario& s);
AmfcParams make_amfc_params(const Scenario& s);
// The safety filter's model of the vehicle: thrust floor and tilt of fix 1 (a floor of 0 and
// 85 deg when fix 1 is off), rotor limit less the torque reserve (docs/safety_filter.md).
SafetyFilterParams make_safety_filter_params(const Scenario& s);
PredictorParams make_predictor_params(const Scenario& s);
DisturbanceObserverParams make_disturbance_observer_params(const Scenario& s);
// The plant's disturbance, with fix 2 (torque scale) applied.
Disturbance make_disturbance(const Scenario& s);
// What the mixer knows of the vehicle: rotor geometry, not the inertia.
RotorGeometry make_mixer_geometry(const Scenario& s);

// Ground truth of obstacle motion (sim only): x_{o,i}(t) = x_{o,i}(0) + int_0^t x_dot_{o,i}.
Vec3 obstacle_position(const ObstacleConfig& o, double t_s);
Vec3 obstacle_velocity(const ObstacleConfig& o, double t_s);

struct SafetyRadius {
  double radius_m;
  double rate_m_s;
};
// R_i(t) and R_dot_i(t): Prop. 1's radius when the chance constraint is on, else the configured
// bound with its Remark 10 variation.
SafetyRadius safety_radius(const Scenario& s, const ObstacleConfig& o, double t_s);

// Plant steps per loop period; the scenario loader guarantees these divide exactly.
struct LoopDivisors {
  int attitude;
  int position;
  int perception;
};
LoopDivisors loop_divisors(const LoopRates& r);

}  // namespace blf
