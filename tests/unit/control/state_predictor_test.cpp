// Forward prediction over a state's age (common/control/state_predictor.hpp).
#include <gtest/gtest.h>

#include <vector>

#include "control/state_predictor.hpp"

namespace blf {
namespace {

PredictorParams no_drag() {
  PredictorParams p;
  p.linear_drag_kg_s = 0.0;
  return p;
}

TEST(StatePredictor, NoCommandMeansConstantVelocity) {
  const TranslationalState x{{1, 2, 3}, {0.5, -1, 2}};
  const TranslationalState y = predict_translation(no_drag(), x, Vec3::UnitZ(), 1.0, 1.02, {});
  EXPECT_TRUE(y.position_m.isApprox(Vec3(1.01, 1.98, 3.04), 1e-12));
  EXPECT_EQ(y.velocity_m_s, x.velocity_m_s);
}

TEST(StatePredictor, HoverHoldsTheVelocity) {
  const PredictorParams p = no_drag();
  const std::vector<CommandSample> sent{{0.9, Vec3(0, 0, p.mass_kg * p.gravity_m_s2)}};
  const TranslationalState x{{0, 0, 0}, {1, 0, 0}};
  const TranslationalState y = predict_translation(p, x, Vec3::UnitZ(), 1.0, 1.02, sent);
  EXPECT_NEAR((y.position_m - Vec3(0.02, 0, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((y.velocity_m_s - x.velocity_m_s).norm(), 0.0, 1e-12);
}

// The body axis already along the command: constant acceleration, integrated exactly.
TEST(StatePredictor, ConstantAccelerationIsExact) {
  const PredictorParams p = no_drag();
  const Vec3 u(4, 0, p.mass_kg * p.gravity_m_s2);
  const std::vector<CommandSample> sent{{0.0, u}};
  const Vec3 a = u / p.mass_kg - Vec3(0, 0, p.gravity_m_s2);
  const TranslationalState x{{0, 0, 0}, {0, 1, 0}};
  const double age = 0.0237;
  const TranslationalState y = predict_translation(p, x, u.normalized(), 0.5, 0.5 + age, sent);
  EXPECT_NEAR((y.position_m - (x.velocity_m_s * age + 0.5 * a * age * age)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((y.velocity_m_s - (x.velocity_m_s + a * age)).norm(), 0.0, 1e-12);
}

// A tilt commanded while the body is still level: the predicted acceleration builds up with the
// attitude lag, so less distance is gained than with an instant response.
TEST(StatePredictor, AttitudeLagDelaysTheTilt) {
  PredictorParams p = no_drag();
  p.attitude_lag_s = 0.05;
  const Vec3 u(6, 0, p.mass_kg * p.gravity_m_s2);
  const std::vector<CommandSample> sent{{0.0, u}};
  const TranslationalState x{};
  const TranslationalState lagged = predict_translation(p, x, Vec3::UnitZ(), 0.0, 0.04, sent);
  const TranslationalState instant = predict_translation(p, x, u.normalized(), 0.0, 0.04, sent);
  EXPECT_GT(lagged.velocity_m_s.x(), 0.1 * instant.velocity_m_s.x());
  EXPECT_LT(lagged.velocity_m_s.x(), 0.6 * instant.velocity_m_s.x());
}

// Each command holds from the time it was sent until the next.
TEST(StatePredictor, UsesTheCommandInForceAtEachInstant) {
  const PredictorParams p = no_drag();
  const double w = p.mass_kg * p.gravity_m_s2;
  const std::vector<CommandSample> sent{{0.0, Vec3(0, 0, w)}, {0.010, Vec3(0, 0, 1.5 * w)}};
  const TranslationalState y =
      predict_translation(p, TranslationalState{}, Vec3::UnitZ(), 0.0, 0.020, sent);
  EXPECT_NEAR(y.velocity_m_s.z(), 0.5 * p.gravity_m_s2 * 0.010, 1e-12);
}

}  // namespace
}  // namespace blf
