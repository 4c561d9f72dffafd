// The force-disturbance observer (common/estimation/force_disturbance_observer.hpp) on the
// translational dynamics (2b) with the thrust direction measured.
#include <gtest/gtest.h>

#include <cmath>

#include "estimation/force_disturbance_observer.hpp"

namespace blf {
namespace {

constexpr double kM = 2.0, kG = 9.81, kKd = 0.01, kDt = 0.005;  // the position loop's period

// Integrates (2b) with hover thrust and a disturbance f(t), measuring at every kDt.
template <class F>
ForceDisturbanceObserver run(double seconds, F disturbance, double& worst_error_late) {
  ForceDisturbanceObserver obs({kM, kG, kKd, 4.0, 3.0});
  Vec3 v = Vec3::Zero();
  worst_error_late = 0.0;
  const double thrust = kM * kG;
  for (int k = 0; k * kDt <= seconds; ++k) {
    const double t = k * kDt;
    obs.update(t, v, Vec3::UnitZ(), thrust);
    if (t > seconds - 2.0) {
      worst_error_late = std::max(worst_error_late, (obs.force_N() - disturbance(t)).norm());
    }
    for (int i = 0; i < 5; ++i) {  // the plant at 1 kHz
      const double ti = t + i * 1e-3;
      v += 1e-3 * (thrust * Vec3::UnitZ() - kKd * v - kM * kG * Vec3::UnitZ() + disturbance(ti)) /
           kM;
    }
  }
  return obs;
}

TEST(ForceDisturbanceObserver, ConvergesToAConstantDisturbance) {
  double err = 0.0;
  run(
      6.0, [](double) { return Vec3(0.3, -0.5, 0.8); }, err);
  EXPECT_LT(err, 0.02);  // N
}

// f_d = sin(t) [0, 0, 1] N, the paper's: both poles at -4 rad/s track 1 rad/s with a small
// lag (|H(j1)| within a few per cent; the error is the phase lag, about 0.5 rad / 4 = 0.12).
TEST(ForceDisturbanceObserver, TracksThePapersSinusoid) {
  double err = 0.0;
  run(
      20.0, [](double t) { return Vec3(0, 0, std::sin(t)); }, err);
  EXPECT_LT(err, 0.6);
  EXPECT_GT(err, 0.1);  // not exact: a first-order model cannot lead the signal
}

TEST(ForceDisturbanceObserver, IsBounded) {
  double err = 0.0;
  const ForceDisturbanceObserver obs = run(
      5.0, [](double) { return Vec3(0, 0, -20.0); }, err);
  EXPECT_NEAR(obs.force_N().norm(), 3.0, 1e-9);  // max_force_N: saturation cannot wind it up
}

// An older or repeated measurement carries no news.
TEST(ForceDisturbanceObserver, IgnoresStaleMeasurements) {
  ForceDisturbanceObserver obs({kM, kG, kKd, 4.0, 3.0});
  obs.update(0.0, Vec3::Zero(), Vec3::UnitZ(), kM * kG);
  obs.update(0.1, Vec3(0, 0, 0.05), Vec3::UnitZ(), kM * kG);
  const Vec3 f = obs.force_N();
  obs.update(0.05, Vec3(0, 0, 9.0), Vec3::UnitZ(), kM * kG);
  obs.update(0.1, Vec3(0, 0, 9.0), Vec3::UnitZ(), kM * kG);
  EXPECT_EQ(obs.force_N(), f);
}

}  // namespace
}  // namespace blf
