#pragma once
// A node's inputs through their scenario faults (common/fault, docs/faults.md), shared by every
// executor so that in-process and distributed runs deliver the same samples at the same steps.
// Lockstep: a sample is sent at the simulated time of its step, with the step as its sequence
// number. Real time: it is sent when it arrives, with its writer's sequence number, and
// delivered on the wall clock. Outage windows are in simulated time in both modes.
#include <algorithm>
#include <array>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "fault/faulty_input.hpp"
#include "node/input_check.hpp"
#include "node/node.hpp"
#include "scenario/vehicles.hpp"

namespace blf::node {

inline double plant_step_time(std::uint64_t step, double plant_hz) {
  return static_cast<double>(step) / plant_hz;  // as step_time() of sim/stages.hpp
}

class InputLink {
 public:
  explicit InputLink(InputSpec spec) : spec_(spec) {}
  virtual ~InputLink() = default;
  const InputSpec& spec() const { return spec_; }
  // Adds every sample due by `now_ns` to `in`; returns how many.
  virtual int deliver(std::int64_t now_ns, Inbox& in) = 0;
  virtual const fault::FaultChannel* channel() const = 0;
  const msg::Provenance* last_delivered() const { return have_ ? &last_ : nullptr; }

 protected:
  void delivered(const msg::Provenance& p) {
    last_ = p;
    have_ = true;
  }

 private:
  InputSpec spec_;
  msg::Provenance last_{};
  bool have_ = false;
};

template <class T>
class TypedInputLink : public InputLink {
 public:
  TypedInputLink(InputSpec spec, const Scenario& s, const std::string& reader)
      : InputLink(spec),
        in_(fault::find_link(s.faults, bus::TopicOf<T>::name, reader), s.faults.seed,
            std::string(bus::TopicOf<T>::name) + ">" + reader) {}
  // `key` tells the instances of a keyed topic apart (the obstacle's scenario index).
  void push(const T& m, std::uint32_t key, std::int64_t sent_ns, double plant_hz, bool lockstep) {
    const double t = plant_step_time(m.stamp.sim_step, plant_hz);
    in_.push(m, lockstep ? fault::to_ns(t) : sent_ns, t, key,
             lockstep ? m.stamp.sim_step : m.stamp.writer_seq);
  }
  // A fault-free link delivers at once: the sample goes straight to the inbox (the same order and
  // the same step as through an empty queue, without the copies).
  bool pass_through() const { return !in_.faulty(); }
  void pass(const T& m, Inbox& in) {
    delivered(m.stamp);
    in.add(m);
  }
  int deliver(std::int64_t now_ns, Inbox& in) override {
    return in_.deliver(now_ns, [&](const T& m) {
      delivered(m.stamp);
      in.add(m);
    });
  }
  const fault::FaultChannel* channel() const override { return in_.channel(); }

 private:
  fault::FaultyInput<T> in_;
};

// The obstacle_id -> scenario index map of keyed inputs.
inline std::map<std::uint32_t, std::uint32_t> obstacle_index(const Scenario& s) {
  std::map<std::uint32_t, std::uint32_t> m;
  for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
    m[static_cast<std::uint32_t>(s.obstacles[i].id)] = static_cast<std::uint32_t>(i);
  }
  return m;
}

// The vehicle_id -> instance map of the other vehicles (0, 1, ... in scenario order).
inline std::map<std::uint32_t, std::uint32_t> other_vehicle_index(const Scenario& s) {
  std::map<std::uint32_t, std::uint32_t> m;
  for (const ObstacleConfig& o : s.obstacles) {
    if (o.vehicle_id) m.emplace(*o.vehicle_id, static_cast<std::uint32_t>(m.size()));
  }
  return m;
}

// The instances of an input, each due at its steps: ObstacleTruth, the shared obstacles (the
// other vehicles have their own VehicleState); another input per obstacle (the tracks), every
// obstacle; from the other vehicles, those; else one.
inline std::size_t input_instances(const InputSpec& in, const Scenario& s) {
  const std::size_t vehicles = other_vehicle_count(s);
  if (in.per_obstacle) {
    return s.obstacles.size() - (in.topic == bus::TopicId::kObstacleTruth ? vehicles : 0);
  }
  if (in.other_vehicles) return vehicles;
  return 1;
}

// One node with its input links, inbox and outbox.
class NodeLinks {
 public:
  NodeLinks(Node& node, const Scenario& s)
      : node_(node),
        plant_hz_(s.rates.plant_hz),
        vehicle_id_(s.vehicle_id),
        index_(obstacle_index(s)),
        vehicle_index_(other_vehicle_index(s)),
        limits_(input_limits(s)) {
    for (const InputSpec& in : node.spec().inputs) {
      if (in.mission) continue;
      bus::with_topic_type(in.topic, [&](const auto* type) {
        using T = std::remove_cv_t<std::remove_pointer_t<decltype(type)>>;
        if constexpr (requires(const T& m) { m.stamp.sim_step; }) {
          slot(in.topic) = links_.size();
          links_.push_back(std::make_unique<TypedInputLink<T>>(in, s, node.spec().name));
          last_step_.emplace_back(std::max<std::size_t>(input_instances(in, s), 1), -1);
          if (in.other_vehicles) peers_[static_cast<std::size_t>(in.topic)] = true;
        } else {
          throw std::invalid_argument(node.spec().name + ": input " + bus::topic_name(in.topic) +
                                      " has no stamp");
        }
      });
    }
  }

  Node& node() { return node_; }
  const NodeSpec& spec() const { return node_.spec(); }
  // The scenario index of a keyed sample, or -1 for an obstacle the scenario does not have. A
  // vehicle topic read from the other vehicles: that vehicle's instance (other_vehicle_index;
  // -1 for this vehicle's own or an unknown one); else 0 for this vehicle's own, -1 for another's.
  template <class T>
  long instance(const T& m) const {
    if constexpr (requires { m.obstacle_id; }) {
      if constexpr (requires { m.vehicle_id; }) {  // a track: of this vehicle's perception
        if (m.vehicle_id != vehicle_id_) return -1;
      }
      const auto it = index_.find(m.obstacle_id);
      return it == index_.end() ? -1 : static_cast<long>(it->second);
    } else if constexpr (requires { m.vehicle_id; }) {
      if (peers_[static_cast<std::size_t>(bus::TopicOf<T>::id)]) {
        const auto it = vehicle_index_.find(m.vehicle_id);
        return it == vehicle_index_.end() ? -1 : static_cast<long>(it->second);
      }
      return m.vehicle_id == vehicle_id_ ? 0 : -1;
    } else {
      return 0;
    }
  }
  // Checks a sample before it may enter (node/input_check.hpp): its content, and its stamp
  // against the newest accepted of the same instance and the step this reader has reached, or
  // `known_step` if that is later (lockstep: the step being assembled, known before the node
  // first runs). `max_step` (lockstep: the step being assembled; -1:
  // none) is the newest step a sample can have: one from later can only be forged, and is refused
  // as out of the stamp window. A rejected sample is counted, and must be dropped. Call it before
  // push() or give_mission().
  template <class T>
  Rejection accept(const T& m, long long known_step = -1, long long max_step = -1) {
    Rejection r = Rejection::kNone;
    if constexpr (requires { check_content(m, limits_); }) r = check_content(m, limits_);
    if constexpr (requires { m.stamp.sim_step; }) {
      const long key = instance(m);
      const std::size_t i = slot(bus::TopicOf<T>::id);
      if (r == Rejection::kNone && key >= 0 && i != kNone) {
        long long& last = last_step_[i][static_cast<std::size_t>(key)];
        r = check_stamp(m.stamp, last, std::max(reader_step_, known_step), limits_);
        if (r == Rejection::kNone && max_step >= 0 &&
            static_cast<long long>(m.stamp.sim_step) > max_step)
          r = Rejection::kStampWindow;
        if (r == Rejection::kNone) last = static_cast<long long>(m.stamp.sim_step);
      }
    }
    if (r != Rejection::kNone) rejected_.add(static_cast<std::size_t>(bus::TopicOf<T>::id), r);
    return r;
  }
  const RejectionCounts& rejected() const { return rejected_; }
  // A sample of an input, into its link; one of an unknown obstacle is ignored.
  template <class T>
  void push(const T& m, std::int64_t sent_ns, bool lockstep) {
    const long key = instance(m);
    const std::size_t i = slot(bus::TopicOf<T>::id);
    if (key < 0 || i == kNone) return;
    auto& link = static_cast<TypedInputLink<T>&>(*links_[i]);
    if (link.pass_through()) {
      link.pass(m, inbox_);
    } else {
      link.push(m, static_cast<std::uint32_t>(key), sent_ns, plant_hz_, lockstep);
    }
  }
  // A durable input, for the first step.
  template <class T>
  void give_mission(const T& m) {
    inbox_.add(m);
  }
  // Moves what the links deliver by `now_ns` into the inbox.
  void deliver(std::int64_t now_ns) {
    for (auto& l : links_) l->deliver(now_ns, inbox_);
  }
  // Runs the node on the inbox, then empties it. Returns step()'s value; the outputs are in
  // outbox() until the caller clears it.
  bool step(const StepContext& ctx) {
    reader_step_ = std::max(reader_step_, static_cast<long long>(ctx.step));
    const bool more = node_.step(ctx, inbox_, outbox_);
    inbox_.clear();
    return more;
  }
  bool run(const StepContext& ctx, std::int64_t now_ns) {
    deliver(now_ns);
    return step(ctx);
  }
  // The newest sample of `topic` delivered so far (its stamp), if any: input ages in real time.
  const msg::Provenance* last_delivered(bus::TopicId topic) const {
    const std::size_t i = slot(topic);
    return i == kNone ? nullptr : links_[i]->last_delivered();
  }
  Outbox& outbox() { return outbox_; }
  const std::vector<std::unique_ptr<InputLink>>& links() const { return links_; }

 private:
  static constexpr std::size_t kNone = ~std::size_t{0};
  std::size_t& slot(bus::TopicId t) { return slots_[static_cast<std::size_t>(t)]; }
  std::size_t slot(bus::TopicId t) const { return slots_[static_cast<std::size_t>(t)]; }

  Node& node_;
  double plant_hz_;
  std::uint32_t vehicle_id_;  // of this node's vehicle
  std::map<std::uint32_t, std::uint32_t> index_, vehicle_index_;
  std::array<bool, bus::kTopicCount> peers_{};  // topics read from the other vehicles
  InputLimits limits_;
  std::vector<std::unique_ptr<InputLink>> links_;
  std::vector<std::vector<long long>> last_step_;  // per link, per instance; -1: none yet
  long long reader_step_ = -1;                     // the newest step this node ran; -1: none
  RejectionCounts rejected_;
  std::array<std::size_t, bus::kTopicCount> slots_ = filled();
  Inbox inbox_;
  Outbox outbox_;

  static std::array<std::size_t, bus::kTopicCount> filled() {
    std::array<std::size_t, bus::kTopicCount> a{};
    a.fill(kNone);
    return a;
  }
};

}  // namespace blf::node
