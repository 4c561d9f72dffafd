#pragma once
// Statistics of a periodic loop and of the ages of its inputs, for real-time runs.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace blf::runtime {

// Percentiles over recorded samples [ns]; keeps every sample (a 60 s run at 1 kHz is 480 KB).
class Samples {
 public:
  void add(std::int64_t v) { v_.push_back(v); }
  std::size_t count() const { return v_.size(); }
  // {count, mean, p50, p99, max} in milliseconds.
  nlohmann::json summary_ms() const;
  // {"edges_us": E, "counts": C}: C[i] samples below E[i] (and at or above E[i-1]), the last
  // entry of C those at or above E.back().
  nlohmann::json histogram_us(const std::vector<std::int64_t>& edges_us) const;
  // The empirical distribution for plots [ms]: {"percent": P, "ms": Q}, Q[i] the P[i]-th
  // percentile (0, 1, ..., 99, then 99.5, 99.9, 99.99 and 100), by the rule of summary_ms().
  nlohmann::json quantiles_ms() const;

 private:
  std::vector<std::int64_t> v_;
};

class LoopStats {
 public:
  explicit LoopStats(double rate_hz) : period_ns_(static_cast<std::int64_t>(1e9 / rate_hz)) {}
  // Call at the start of each iteration with the monotonic time.
  void tick(std::int64_t now_ns);
  // An iteration that ended after its next release time.
  void missed_deadline() { ++missed_; }
  Samples& input_age(const std::string& input);
  nlohmann::json to_json() const;

 private:
  std::int64_t period_ns_;
  std::int64_t last_ns_ = -1;
  Samples periods_, jitter_;
  long missed_ = 0;
  std::vector<std::pair<std::string, Samples>> ages_;
};

// Context switches so far (zeros if unreadable): a wake-up per blocking wait is voluntary, a
// preemption involuntary (issue 13: wake-ups per step).
struct ContextSwitches {
  long voluntary = 0, involuntary = 0;
  int threads = 0;  // how many threads were summed
};
// The main thread's (/proc/self/status counts the thread-group leader only): the node's loop.
ContextSwitches read_context_switches();
// Every live thread's (/proc/self/task/*/status): the loop and the middleware's threads.
ContextSwitches read_all_threads_context_switches();

}  // namespace blf::runtime
