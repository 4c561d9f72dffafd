#include "runtime/loop_stats.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <string>

namespace blf::runtime {

nlohmann::json Samples::summary_ms() const {
  if (v_.empty()) return {{"count", 0}};
  std::vector<std::int64_t> s = v_;
  std::sort(s.begin(), s.end());
  auto pct = [&](double p) {
    return static_cast<double>(s[static_cast<std::size_t>(p * static_cast<double>(s.size() - 1))]) *
           1e-6;
  };
  const double mean =
      std::accumulate(s.begin(), s.end(), 0.0,
                      [](double a, std::int64_t b) { return a + static_cast<double>(b); }) /
      static_cast<double>(s.size()) * 1e-6;
  return {{"count", s.size()},
          {"mean", mean},
          {"p50", pct(0.5)},
          {"p99", pct(0.99)},
          {"max", static_cast<double>(s.back()) * 1e-6}};
}

nlohmann::json Samples::histogram_us(const std::vector<std::int64_t>& edges_us) const {
  std::vector<long> counts(edges_us.size() + 1, 0);
  for (std::int64_t v : v_) {
    const auto bin =
        std::upper_bound(edges_us.begin(), edges_us.end(), v / 1000) - edges_us.begin();
    ++counts[static_cast<std::size_t>(bin)];
  }
  return {{"edges_us", edges_us}, {"counts", counts}};
}

nlohmann::json Samples::quantiles_ms() const {
  if (v_.empty()) return {{"percent", nlohmann::json::array()}, {"ms", nlohmann::json::array()}};
  std::vector<std::int64_t> s = v_;
  std::sort(s.begin(), s.end());
  std::vector<double> percent, ms;
  for (int p = 0; p < 100; ++p) percent.push_back(p);
  percent.insert(percent.end(), {99.5, 99.9, 99.99, 100.0});
  for (double p : percent) {
    const auto i = static_cast<std::size_t>(p / 100.0 * static_cast<double>(s.size() - 1));
    ms.push_back(static_cast<double>(s[i]) * 1e-6);
  }
  return {{"percent", percent}, {"ms", ms}};
}

namespace {

void add_context_switches(const std::filesystem::path& status, ContextSwitches& c) {
  std::ifstream in(status);
  if (!in) return;
  ++c.threads;
  for (std::string line; std::getline(in, line);) {
    const auto value = [&] { return std::strtol(line.c_str() + line.find(':') + 1, nullptr, 10); };
    if (line.rfind("voluntary_ctxt_switches:", 0) == 0) c.voluntary += value();
    if (line.rfind("nonvoluntary_ctxt_switches:", 0) == 0) c.involuntary += value();
  }
}

}  // namespace

ContextSwitches read_context_switches() {
  ContextSwitches c;
  add_context_switches("/proc/self/status", c);
  return c;
}

ContextSwitches read_all_threads_context_switches() {
  ContextSwitches c;
  std::error_code ec;
  for (std::filesystem::directory_iterator it("/proc/self/task", ec), end; !ec && it != end;
       it.increment(ec)) {
    add_context_switches(it->path() / "status", c);  // a thread may end meanwhile: skipped
  }
  return c;
}

void LoopStats::tick(std::int64_t now) {
  if (last_ns_ >= 0) {
    const std::int64_t p = now - last_ns_;
    periods_.add(p);
    jitter_.add(std::llabs(p - period_ns_));
  }
  last_ns_ = now;
}

Samples& LoopStats::input_age(const std::string& input) {
  for (auto& [name, s] : ages_) {
    if (name == input) return s;
  }
  ages_.emplace_back(input, Samples{});
  return ages_.back().second;
}

nlohmann::json LoopStats::to_json() const {
  nlohmann::json j;
  j["target_period_ms"] = static_cast<double>(period_ns_) * 1e-6;
  j["period_ms"] = periods_.summary_ms();
  j["jitter_ms"] = jitter_.summary_ms();
  // |period - target| [us]
  j["jitter_histogram_us"] = jitter_.histogram_us({10, 20, 50, 100, 200, 500, 1000, 2000, 5000});
  j["missed_deadlines"] = missed_;
  for (const auto& [name, s] : ages_) j["input_age_ms"][name] = s.summary_ms();
  return j;
}

}  // namespace blf::runtime
