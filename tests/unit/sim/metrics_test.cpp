// The run metrics (common/sim/metrics.hpp): the largest tilt is the largest tilt_angle of any
// step exactly, though the acos is taken only on new extremes, and a tilt past 89 deg ends the
// run.
#include "sim/metrics.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "model/rotation.hpp"

namespace blf {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

MetricsAccumulator accumulator() {
  return MetricsAccumulator({}, {}, Vec3::Zero(), 0.1, 0.0);
}

QuadState tilted(double roll_rad, double pitch_rad) {
  QuadState s;
  s.euler_rad = Vec3(roll_rad, pitch_rad, 0.3);
  return s;
}

TEST(Metrics, LargestTiltIsTheLargestTiltAngleOfAnyStep) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> angle(-60.0 * kDeg, 60.0 * kDeg);
  MetricsAccumulator m = accumulator();
  double want = 0.0;
  for (int k = 0; k < 20000; ++k) {
    // Mostly small angles, with a rare large one: new maxima both early and late.
    const double scale = k % 997 == 0 ? 1.0 : 0.2;
    const QuadState s = tilted(scale * angle(rng), scale * angle(rng));
    want = std::max(want, tilt_angle(s.euler_rad));
    ASSERT_TRUE(m.observe(0.001 * k, s, Vec4::Zero(), {}));
    ASSERT_EQ(m.result().max_tilt_rad, want) << "step " << k;
  }
  EXPECT_GT(want, 30.0 * kDeg);
}

TEST(Metrics, ATiltPast89DegreesEndsTheRun) {
  MetricsAccumulator m = accumulator();
  EXPECT_TRUE(m.observe(0.0, tilted(85.0 * kDeg, 0.0), Vec4::Zero(), {}));
  EXPECT_TRUE(m.observe(0.001, tilted(0.0, 88.9 * kDeg), Vec4::Zero(), {}));
  EXPECT_FALSE(m.result().diverged);
  // cos 60 cos 88.5 is cos 89.25 deg.
  EXPECT_FALSE(m.observe(0.002, tilted(60.0 * kDeg, 88.5 * kDeg), Vec4::Zero(), {}));
  EXPECT_TRUE(m.result().diverged);
  EXPECT_EQ(m.result().diverged_reason, "tilt beyond 89 deg");
  EXPECT_EQ(m.result().max_tilt_rad, tilt_angle(tilted(60.0 * kDeg, 88.5 * kDeg).euler_rad));
}

}  // namespace
}  // namespace blf
