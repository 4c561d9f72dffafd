#pragma once
// A log line at most once per period; the lines held back are counted and reported with the next
// one (docs: "never log on the hot path at more than about 1 Hz").
#include <cstdint>
#include <limits>

namespace blf::runtime {

class RateLimit {
 public:
  explicit RateLimit(std::int64_t period_ns = 1'000'000'000) : period_ns_(period_ns) {}
  // True if a line may go out at `now_ns`; `held_back` then says how many did not since the last.
  bool allow(std::int64_t now_ns, long& held_back) {
    if (last_ns_ != kNever && now_ns - last_ns_ < period_ns_) {
      ++held_back_;
      return false;
    }
    held_back = held_back_;
    held_back_ = 0;
    last_ns_ = now_ns;
    ++allowed_;
    return true;
  }
  long allowed() const { return allowed_; }

 private:
  static constexpr std::int64_t kNever = std::numeric_limits<std::int64_t>::min();
  std::int64_t period_ns_;
  std::int64_t last_ns_ = kNever;
  long held_back_ = 0;
  long allowed_ = 0;
};

}  // namespace blf::runtime
