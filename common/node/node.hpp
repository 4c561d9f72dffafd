#pragma once
// A node: one loop of the flight as a plain object (docs/architecture.md), as a PX4 module's
// library or a ros2_control component's update(time, period). It declares what it reads and
// writes; an executor owns time, waiting, faults and the middleware, and calls step() with what
// the links delivered. A node holds no waiting, no clock, no heartbeat and no DDS.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "bus/topics.hpp"
#include "scenario/scenario.hpp"
#include "sim/failsafe.hpp"

namespace blf::node {

struct InputSpec {
  bus::TopicId topic;
  // Lockstep: due at plant steps k with k % divisor == 0, when the executor waits for the samples
  // of step k before the node runs.
  int divisor = 1;
  // Keyed by obstacle_id: one instance per scenario obstacle, every one of them due.
  bool per_obstacle = false;
  // Durable state (NavigationGoal): one sample taken before the node reports ready, handed to
  // its first step, never through faults.
  bool mission = false;
  // From the other vehicles of a multi-vehicle flight (the manifest's peers=), keyed by
  // vehicle_id: one instance per other vehicle, every one of them due (docs/multi_vehicle.md).
  bool other_vehicles = false;
};

enum class Trigger {
  kClock,     // owns simulated time: emit(k), then step(k) on the inputs due at k
  kPeriodic,  // real time: a loop at rate_hz on the latest of each input
  kOnInput,   // real time: runs on each sample of its first input whose step % divisor == 0
};

struct NodeSpec {
  std::string name;  // as in the manifest (idl/blf_msgs.idl)
  Trigger trigger = Trigger::kPeriodic;
  int divisor = 1;       // lockstep: runs at plant steps k % divisor == 0
  double rate_hz = 0.0;  // real time: the loop rate (kClock, kPeriodic) or the expected one
  // kOnInput: also runs when its first input has been silent this long [s] (0: never).
  double watchdog_s = 0.0;
  std::vector<InputSpec> inputs;  // the first non-mission input is the node's clock in real time
  std::vector<bus::TopicId> outputs;
  // The scenario sections it reads (dotted, as in the file; declared ones: scenario/params.hpp).
  std::vector<std::string> parameters;
};

// The plant step a node runs at, and its time: the step's in lockstep; in real time, the newest
// sample of its clock input advanced by the wall time since (docs/architecture.md).
struct StepContext {
  std::uint64_t step = 0;
  double t_s = 0.0;
  bool realtime = false;
  // For stamps only: the monotonic wall time of this step in a distributed run, the simulated
  // time in nanoseconds in-process (docs/architecture.md) [ns].
  std::int64_t wall_ns = 0;
  std::uint32_t vehicle_id = 0;  // the key of every vehicle topic
};

namespace detail {
#define BLF_TOPIC_VECTOR(Type, Name) std::vector<msg::Type>,
using Vectors = std::tuple<BLF_FOR_EACH_TOPIC(BLF_TOPIC_VECTOR) std::vector<int>>;
#undef BLF_TOPIC_VECTOR
}  // namespace detail

// What the links delivered to a node for one step, per topic, in delivery order.
class Inbox {
 public:
  template <class T>
  const std::vector<T>& get() const {
    return std::get<std::vector<T>>(v_);
  }
  template <class T>
  void add(const T& m) {
    std::get<std::vector<T>>(v_).push_back(m);
  }
  void clear() {
    std::apply([](auto&... v) { (v.clear(), ...); }, v_);
  }

 private:
  detail::Vectors v_;
};

// What a node published in one step, in publication order.
class Outbox {
 public:
  template <class T>
  void publish(const T& m) {
    auto& v = std::get<std::vector<T>>(v_);
    order_.emplace_back(bus::TopicOf<T>::id, v.size());
    v.push_back(m);
  }
  // Calls f(const T&) for each message, in the order published.
  template <class F>
  void for_each(F&& f) const {
    for (const auto& [topic, i] : order_) {
      bus::with_topic_type(topic, [&](const auto* type) {
        using T = std::remove_cv_t<std::remove_pointer_t<decltype(type)>>;
        f(std::get<std::vector<T>>(v_)[i]);
      });
    }
  }
  bool empty() const { return order_.empty(); }
  void clear() {
    std::apply([](auto&... v) { (v.clear(), ...); }, v_);
    order_.clear();
  }

 private:
  detail::Vectors v_;
  std::vector<std::pair<bus::TopicId, std::size_t>> order_;
};

class Node {
 public:
  virtual ~Node() = default;
  // Reads the node's part of the scenario; spec() is valid afterwards. Throws on bad input.
  virtual void configure(const Scenario& s) = 0;
  virtual const NodeSpec& spec() const = 0;
  // Durable outputs (a mission), published once before the run starts.
  virtual void mission(const StepContext&, Outbox&) {}
  // The clock only: its outputs at plant step k, before any consumer runs at k.
  virtual void emit(const StepContext&, Outbox&) {}
  // Handles what was delivered for this step. Returns false when the node is done (the clock:
  // the run is over).
  virtual bool step(const StepContext& ctx, const Inbox& in, Outbox& out) = 0;
  virtual FailsafeState failsafe_state() const { return FailsafeState::kNone; }
  // The node's counters for its <name>.json (the executor adds its own).
  virtual nlohmann::json report() const { return nlohmann::json::object(); }
};

}  // namespace blf::node
