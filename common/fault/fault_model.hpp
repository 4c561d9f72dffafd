#pragma once
// Fault injection on one link (a topic into one reader service): latency, Bernoulli and burst
// (Gilbert-Elliott) loss, outage windows, duplication and reordering. Pure: the caller supplies
// the times, so the same model runs in simulated time (lockstep, exactly reproducible) or on the
// wall clock (real time). Every random draw is a hash of (seed, link, key, sequence number), not
// a stream: the fate of a message does not depend on the order in which a process handles its
// inputs, so the in-process runner and the distributed services inject the same faults.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace blf::fault {

struct LatencySpec {
  enum class Kind { kNone, kFixed, kUniform, kNormal };
  Kind kind = Kind::kNone;
  double fixed_s = 0.0;                 // kFixed
  double min_s = 0.0, max_s = 0.0;      // kUniform: U(min, max)
  double mean_s = 0.0, stddev_s = 0.0;  // kNormal: max(floor, N(mean, stddev))
  double floor_s = 0.0;
};

// Two-state Markov loss (Gilbert-Elliott): a message is lost with loss_in_bad in the bad state
// and loss_in_good in the good one; the state moves after each message.
struct BurstLossSpec {
  double p_good_to_bad = 0.0;
  double p_bad_to_good = 1.0;
  double loss_in_good = 0.0;
  double loss_in_bad = 1.0;
};

struct OutageWindow {
  double start_s = 0.0;  // simulated time
  double duration_s = 0.0;
};

struct LinkFaultSpec {
  std::string topic;   // e.g. "VehicleState"
  std::string reader;  // service name; empty = every reader of the topic
  LatencySpec latency;
  double drop_probability = 0.0;  // Bernoulli
  std::optional<BurstLossSpec> burst;
  std::vector<OutageWindow> outages;
  double duplicate_probability = 0.0;  // a second copy, delivered right after the first
  double reorder_probability = 0.0;    // held back by reorder_delay_s more than its latency
  double reorder_delay_s = 0.01;
};

struct FaultConfig {
  std::uint64_t seed = 0;  // 0: the scenario's seed
  std::vector<LinkFaultSpec> links;
};

// The spec for (topic, reader), or nullptr. A spec naming the reader wins over one that does not.
const LinkFaultSpec* find_link(const FaultConfig& c, const std::string& topic,
                               const std::string& reader);

struct FaultCounters {
  long messages = 0;        // offered to the link
  long delivered = 0;       // copies delivered (duplicates included)
  long dropped_random = 0;  // Bernoulli
  long dropped_burst = 0;   // Gilbert-Elliott
  long dropped_outage = 0;
  long duplicated = 0;
  long reordered = 0;
  long delayed = 0;  // delivered later than sent
  double max_latency_s = 0.0;
  double sum_latency_s = 0.0;  // over first copies of delivered messages
  long dropped() const { return dropped_random + dropped_burst + dropped_outage; }
};

// What happens to one message: lost, or delivered `copies` times after `latency_s`.
struct Fate {
  bool lost = false;
  int copies = 1;
  double latency_s = 0.0;
  bool reordered = false;
};

// The fault model of one link. Deterministic in (seed, link, key, sequence); the only state is
// the Gilbert-Elliott chain of each key, so each key's messages must be offered in sequence.
class FaultChannel {
 public:
  // `link` names the link for the seed ("Topic>reader"); default: the spec's own names. A spec
  // without a reader applies to several links, and each gets its own draws.
  FaultChannel(const LinkFaultSpec& spec, std::uint64_t seed, const std::string& link = {});
  // `t_s` is the simulated time of the message (outage windows); `key` tells the instances of a
  // keyed topic apart (obstacle id); `seq` numbers the messages of that key (the sim step).
  Fate decide(double t_s, std::uint32_t key, std::uint64_t seq);
  const FaultCounters& counters() const { return counters_; }
  FaultCounters& counters() { return counters_; }
  const LinkFaultSpec& spec() const { return spec_; }

 private:
  double uniform(std::uint32_t key, std::uint64_t seq, std::uint32_t draw) const;
  double sample_latency(std::uint32_t key, std::uint64_t seq) const;

  LinkFaultSpec spec_;
  std::uint64_t link_seed_;
  std::map<std::uint32_t, bool> burst_bad_;  // per key
  FaultCounters counters_;
};

// A counter-based uniform in [0, 1): the same inputs always give the same number.
double hash_uniform(std::uint64_t a, std::uint64_t b, std::uint64_t c, std::uint64_t d);
std::uint64_t hash_string(const std::string& s);

}  // namespace blf::fault
