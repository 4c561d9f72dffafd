// runtime::Samples: the quantiles the benchmark plots agree with the summary and the histogram.
#include "runtime/loop_stats.hpp"

#include <gtest/gtest.h>

#include <cstdint>

namespace blf::runtime {
namespace {

TEST(Samples, QuantilesFollowTheSummaryRule) {
  Samples s;
  // 1001 samples, added out of order: 0, 1, ..., 1000 µs.
  for (std::int64_t k = 1000; k >= 0; --k) s.add(((k * 7919) % 1001) * 1000);
  const auto q = s.quantiles_ms();
  const auto sum = s.summary_ms();
  ASSERT_EQ(q["percent"].size(), 104u);
  ASSERT_EQ(q["ms"].size(), 104u);
  EXPECT_DOUBLE_EQ(q["ms"][0].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(q["ms"][50].get<double>(), sum["p50"].get<double>());
  EXPECT_DOUBLE_EQ(q["ms"][99].get<double>(), sum["p99"].get<double>());
  EXPECT_DOUBLE_EQ(q["percent"][101].get<double>(), 99.9);
  EXPECT_DOUBLE_EQ(q["ms"][101].get<double>(), 0.999);  // index 0.999 * 1000
  EXPECT_DOUBLE_EQ(q["ms"][103].get<double>(), sum["max"].get<double>());
  for (std::size_t i = 1; i < 104; ++i) {
    EXPECT_GT(q["percent"][i].get<double>(), q["percent"][i - 1].get<double>());
    EXPECT_GE(q["ms"][i].get<double>(), q["ms"][i - 1].get<double>());
  }
}

TEST(Samples, EmptyQuantilesAreEmpty) {
  const auto q = Samples().quantiles_ms();
  EXPECT_TRUE(q["percent"].empty());
  EXPECT_TRUE(q["ms"].empty());
}

TEST(Samples, OneSampleIsEveryQuantile) {
  Samples s;
  s.add(250'000);
  const auto q = s.quantiles_ms();
  for (const auto& v : q["ms"]) EXPECT_DOUBLE_EQ(v.get<double>(), 0.25);
}

}  // namespace
}  // namespace blf::runtime
