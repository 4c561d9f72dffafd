#pragma once
// A node's inputs and outputs on the bus: one reader or writer per declared topic, type-erased
// so that the executors (executor.hpp) handle every node alike. Samples go from a reader into
// the node's fault links (node/node_links.hpp); outputs go from its outbox to the writers.
#include <deque>
#include <memory>
#include <stdexcept>
#include <vector>

#include "common/service.hpp"
#include "node/node_links.hpp"

namespace blf::svc {

class InputPort {
 public:
  InputPort(const node::InputSpec& spec, std::size_t instances, bus::StepFilter filter)
      : spec_(spec), filter_(filter), newest_step_(instances, -1) {}
  virtual ~InputPort() = default;
  const node::InputSpec& spec() const { return spec_; }
  virtual int matched_writers() const = 0;
  virtual bool wait(std::chrono::nanoseconds timeout) = 0;
  // Takes one sample into `links` (a mission sample: into its first step). False if none.
  // A sample the links refuse (node/input_check.hpp) is taken and dropped: true, with
  // last_accepted() false (a refused mission sample: false, the caller waits on).
  // Lockstep: a sample newer than `step` cannot come from its writer
  // (the flight cannot have reached it): refused as out of the stamp window, like any forgery.
  // A sample truly lost shows as the input timeout.
  // `step`: lockstep, the step being assembled; real time, the latest step the run can be at
  // (-1: unknown), which bounds the stamps accepted.
  virtual bool take_one(node::NodeLinks& links, std::int64_t now_ns, bool lockstep,
                        long long step) = 0;
  // The reader's step filter (stride 1: none), and the samples taken from it so far.
  bus::StepFilter filter() const { return filter_; }
  long taken() const { return taken_; }
  // Takes every available sample; returns how many.
  int take_all(node::NodeLinks& links, std::int64_t now_ns, bool lockstep, long long step) {
    int n = 0;
    while (take_one(links, now_ns, lockstep, step)) ++n;
    return n;
  }
  // Whether the sample take_one() took last went into the links.
  bool last_accepted() const { return last_accepted_; }
  // Every instance's newest received sample is the one of `step`.
  bool has_step(std::uint64_t step) const {
    for (long long s : newest_step_) {
      if (s != static_cast<long long>(step)) return false;
    }
    return true;
  }
  // Every instance has received a sample.
  bool received_all() const {
    for (long long s : newest_step_) {
      if (s < 0) return false;
    }
    return true;
  }
  // The stamp of the newest sample received (any instance); valid once one was.
  const msg::Provenance& newest() const { return newest_; }
  bool received_any() const { return received_; }

 protected:
  void received(long instance, const msg::Provenance& p) {
    newest_step_[static_cast<std::size_t>(instance)] = static_cast<long long>(p.sim_step);
    newest_ = p;
    received_ = true;
  }
  void received_mission() { received_ = true; }
  bool last_accepted_ = false;
  long taken_ = 0;

 private:
  node::InputSpec spec_;
  bus::StepFilter filter_;
  std::vector<long long> newest_step_;  // per instance; -1: none yet
  msg::Provenance newest_{};
  bool received_ = false;
};

template <class T>
class TypedInputPort : public InputPort {
 public:
  // `ahead`: lockstep, its writers are other vehicles' (docs/multi_vehicle.md), which may be up to
  // a perception period ahead of this node: a sample of a later step is kept for that step, not
  // refused as a forgery.
  // `filter`: lockstep, only the samples of the steps it is due at (bus::StepFilter).
  TypedInputPort(Service& s, const node::InputSpec& spec, std::size_t instances, bool ahead,
                 bus::StepFilter filter)
      : InputPort(spec, instances, filter), r_(s.reader<T>(filter)), ahead_(ahead) {}
  int matched_writers() const override { return r_->matched_writers(); }
  bool wait(std::chrono::nanoseconds timeout) override { return r_->wait(timeout); }
  bool take_one(node::NodeLinks& links, std::int64_t now_ns, bool lockstep,
                long long step) override {
    T m;
    if (!from_backlog(m, step)) {
      if (!r_->take(m)) return false;
      ++taken_;
    }
    last_accepted_ = false;
    if constexpr (requires { m.stamp.sim_step; }) {
      const long instance = links.instance(m);
      if (instance < 0) return true;  // an obstacle this scenario does not have
      if (ahead_ && lockstep && static_cast<long long>(m.stamp.sim_step) > step &&
          backlog_.size() < kMaxBacklog) {
        backlog_.push_back(m);  // for its own step
        return true;
      }
      // `step`: the step being assembled (lockstep), or the latest the run can be at (real
      // time; -1: unknown, node/input_check.hpp).
      const long long newest = lockstep ? step : -1;
      if (links.accept(m, step, newest) != node::Rejection::kNone) {
        return true;  // dropped and counted
      }
      received(instance, m.stamp);
      links.push(m, now_ns, lockstep);
      last_accepted_ = true;
    } else {
      // Another vehicle's mission is not this one's; refused (counted): not the mission. The
      // caller waits on for its own writer's.
      if (links.instance(m) < 0 || links.accept(m) != node::Rejection::kNone) return false;
      links.give_mission(m);
      received_mission();
      last_accepted_ = true;
    }
    return true;
  }

 private:
  // A kept sample of `step` or earlier, in the order they came (any writer may be the ahead one).
  bool from_backlog(T& m, long long step) {
    if constexpr (requires { m.stamp.sim_step; }) {
      for (auto it = backlog_.begin(); it != backlog_.end(); ++it) {
        if (static_cast<long long>(it->stamp.sim_step) <= step) {
          m = *it;
          backlog_.erase(it);
          return true;
        }
      }
    }
    return false;
  }
  // 16 vehicles a perception period (20 steps) ahead, with room: beyond it, refused.
  static constexpr std::size_t kMaxBacklog = 4096;
  std::unique_ptr<bus::Reader<T>> r_;
  bool ahead_;
  std::deque<T> backlog_;
};

class OutputPort {
 public:
  explicit OutputPort(bus::TopicId topic) : topic_(topic) {}
  virtual ~OutputPort() = default;
  bus::TopicId topic() const { return topic_; }
  virtual void write(const void* msg) = 0;
  virtual int matched_readers() const = 0;
  virtual bool wait_acknowledged(std::chrono::nanoseconds timeout) = 0;

 private:
  bus::TopicId topic_;
};

template <class T>
class TypedOutputPort : public OutputPort {
 public:
  explicit TypedOutputPort(Service& s) : OutputPort(bus::TopicOf<T>::id), w_(s.writer<T>()) {}
  void write(const void* msg) override { w_->write(*static_cast<const T*>(msg)); }
  int matched_readers() const override { return w_->matched_readers(); }
  bool wait_acknowledged(std::chrono::nanoseconds timeout) override {
    return w_->wait_acknowledged(timeout);
  }

 private:
  std::unique_ptr<bus::Writer<T>> w_;
};

// The ports of one node.
struct Ports {
  Ports(Service& s, const node::NodeSpec& spec);
  // Writes the outbox, in the order published, and clears it.
  void write(node::Outbox& out);

  std::vector<std::unique_ptr<InputPort>> inputs;
  std::vector<std::unique_ptr<OutputPort>> outputs;
};

}  // namespace blf::svc
