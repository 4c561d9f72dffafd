#include "runtime/rate_limit.hpp"

#include <gtest/gtest.h>

namespace blf::runtime {
namespace {

TEST(RateLimit, OneLineAPeriodAndTheHeldBackCountWithTheNext) {
  RateLimit r(1000);
  long held = -1;
  EXPECT_TRUE(r.allow(5, held));
  EXPECT_EQ(held, 0);
  EXPECT_FALSE(r.allow(6, held));
  EXPECT_FALSE(r.allow(1004, held));
  EXPECT_TRUE(r.allow(1005, held));
  EXPECT_EQ(held, 2);
  EXPECT_EQ(r.allowed(), 2);
}

}  // namespace
}  // namespace blf::runtime
