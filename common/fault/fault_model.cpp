#include "fault/fault_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace blf::fault {

namespace {

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// The independent draws one message may need.
enum Draw : std::uint32_t {
  kBernoulli,
  kBurstLoss,
  kBurstMove,
  kLatency1,
  kLatency2,
  kDuplicate,
  kReorder
};

}  // namespace

double hash_uniform(std::uint64_t a, std::uint64_t b, std::uint64_t c, std::uint64_t d) {
  std::uint64_t h = splitmix64(a);
  h = splitmix64(h ^ b);
  h = splitmix64(h ^ c);
  h = splitmix64(h ^ d);
  return static_cast<double>(h >> 11) * 0x1.0p-53;  // 53 random bits
}

std::uint64_t hash_string(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a
  for (const unsigned char ch : s) h = (h ^ ch) * 1099511628211ull;
  return h;
}

const LinkFaultSpec* find_link(const FaultConfig& c, const std::string& topic,
                               const std::string& reader) {
  const LinkFaultSpec* any = nullptr;
  for (const LinkFaultSpec& l : c.links) {
    if (l.topic != topic) continue;
    if (l.reader == reader) return &l;
    if (l.reader.empty() && any == nullptr) any = &l;
  }
  return any;
}

FaultChannel::FaultChannel(const LinkFaultSpec& spec, std::uint64_t seed, const std::string& link)
    : spec_(spec),
      link_seed_(splitmix64(seed) ^
                 hash_string(link.empty() ? spec.topic + ">" + spec.reader : link)) {}

double FaultChannel::uniform(std::uint32_t key, std::uint64_t seq, std::uint32_t draw) const {
  return hash_uniform(link_seed_, key, seq, draw);
}

double FaultChannel::sample_latency(std::uint32_t key, std::uint64_t seq) const {
  const LatencySpec& l = spec_.latency;
  switch (l.kind) {
    case LatencySpec::Kind::kNone:
      return 0.0;
    case LatencySpec::Kind::kFixed:
      return l.fixed_s;
    case LatencySpec::Kind::kUniform:
      return l.min_s + (l.max_s - l.min_s) * uniform(key, seq, kLatency1);
    case LatencySpec::Kind::kNormal: {                       // Box-Muller on two hashed uniforms
      const double u1 = 1.0 - uniform(key, seq, kLatency1);  // in (0, 1]
      const double u2 = uniform(key, seq, kLatency2);
      const double z = std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
      return std::max(l.floor_s, l.mean_s + l.stddev_s * z);
    }
  }
  return 0.0;
}

Fate FaultChannel::decide(double t_s, std::uint32_t key, std::uint64_t seq) {
  ++counters_.messages;
  Fate f;
  for (const OutageWindow& w : spec_.outages) {
    if (t_s >= w.start_s && t_s < w.start_s + w.duration_s) {
      ++counters_.dropped_outage;
      f.lost = true;
      return f;
    }
  }
  if (spec_.burst) {
    const BurstLossSpec& b = *spec_.burst;
    bool& bad = burst_bad_[key];
    const bool lost = uniform(key, seq, kBurstLoss) < (bad ? b.loss_in_bad : b.loss_in_good);
    const double move = uniform(key, seq, kBurstMove);
    bad = bad ? !(move < b.p_bad_to_good) : move < b.p_good_to_bad;
    if (lost) {
      ++counters_.dropped_burst;
      f.lost = true;
      return f;
    }
  }
  if (uniform(key, seq, kBernoulli) < spec_.drop_probability) {
    ++counters_.dropped_random;
    f.lost = true;
    return f;
  }
  f.latency_s = sample_latency(key, seq);
  if (uniform(key, seq, kReorder) < spec_.reorder_probability) {
    f.latency_s += spec_.reorder_delay_s;
    f.reordered = true;
    ++counters_.reordered;
  }
  if (uniform(key, seq, kDuplicate) < spec_.duplicate_probability) {
    f.copies = 2;
    ++counters_.duplicated;
  }
  return f;
}

}  // namespace blf::fault
