#pragma once
// One input of a consumer seen through its link's faults: messages go in when they are sent
// (lockstep: the consumer has received the true sample of its step) and come out when the link
// delivers them. Without a spec every message comes out at once, unchanged: the fault-free path
// is the plain one. Times are integer nanoseconds so that "2 ms later" lands exactly on the
// plant step 2 ms later.
#include <cmath>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <queue>
#include <string>
#include <vector>

#include "fault/fault_model.hpp"

namespace blf::fault {

inline std::int64_t to_ns(double t_s) {
  return std::llround(t_s * 1e9);
}

template <class T>
class FaultyInput {
 public:
  FaultyInput() = default;
  // `spec` may be null (no faults on this link); `link` names it ("Topic>reader").
  FaultyInput(const LinkFaultSpec* spec, std::uint64_t seed, const std::string& link = {}) {
    if (spec != nullptr) channel_ = std::make_unique<FaultChannel>(*spec, seed, link);
  }

  // A message sent at `sent_ns` (the clock deliveries are compared with), of simulated time
  // `t_s` (outage windows), instance `key`, sequence `seq`.
  void push(const T& m, std::int64_t sent_ns, double t_s, std::uint32_t key, std::uint64_t seq) {
    if (!channel_) {  // sent in time order: a queue in arrival order is the delivery order
      fifo_.push_back({sent_ns, order_++, m});
      return;
    }
    FaultCounters& c = channel_->counters();
    const Fate f = channel_->decide(t_s, key, seq);
    if (f.lost) return;
    const std::int64_t at = sent_ns + to_ns(f.latency_s);
    for (int i = 0; i < f.copies; ++i) queue_.push({at, order_++, m});
    c.sum_latency_s += f.latency_s;
    if (f.latency_s > c.max_latency_s) c.max_latency_s = f.latency_s;
    if (f.latency_s > 0.0) ++c.delayed;
  }

  // Hands every copy due at or before `now_ns` to `on(const T&)`, in delivery order (ties in the
  // order sent). Returns how many.
  template <class F>
  int deliver(std::int64_t now_ns, F&& on) {
    int n = 0;
    while (!fifo_.empty() && fifo_.front().at_ns <= now_ns) {
      on(fifo_.front().msg);
      fifo_.pop_front();
      ++n;
    }
    while (!queue_.empty() && queue_.top().at_ns <= now_ns) {
      const T m = queue_.top().msg;
      queue_.pop();
      if (channel_) ++channel_->counters().delivered;
      on(m);
      ++n;
    }
    return n;
  }

  bool faulty() const { return channel_ != nullptr; }
  const FaultChannel* channel() const { return channel_.get(); }

 private:
  struct Entry {
    std::int64_t at_ns;
    std::uint64_t order;
    T msg;
    bool operator>(const Entry& o) const {
      return at_ns != o.at_ns ? at_ns > o.at_ns : order > o.order;
    }
  };
  std::unique_ptr<FaultChannel> channel_;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> queue_;  // with faults
  std::deque<Entry> fifo_;                                                     // without
  std::uint64_t order_ = 0;
};

}  // namespace blf::fault
