#include "node/inprocess_executor.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace blf::node {

void check_against_topology(const NodeSpec& spec, const Topology& t) {
  const NodeDecl* decl = t.node(spec.name);
  const std::string where = "node " + spec.name + ": ";
  if (decl == nullptr)
    throw std::invalid_argument(where + "not in the manifest (idl/blf_msgs.idl)");
  if ((decl->role == topology::Role::kClock) != (spec.trigger == Trigger::kClock)) {
    throw std::invalid_argument(where + "the manifest and the node disagree on which is the clock");
  }
  for (const InputSpec& in : spec.inputs) {
    if (!t.reads(spec.name, bus::topic_name(in.topic))) {
      throw std::invalid_argument(where + "reads " + bus::topic_name(in.topic) +
                                  ", which the manifest does not list it as reading");
    }
  }
  for (bus::TopicId out : spec.outputs) {
    if (!t.writes(spec.name, bus::topic_name(out))) {
      throw std::invalid_argument(where + "writes " + bus::topic_name(out) +
                                  ", which the manifest does not list it as writing");
    }
  }
}

InProcessExecutor::InProcessExecutor(const Scenario& s, std::vector<Node*> nodes,
                                     const Topology& topology)
    : s_(s) {
  for (Node* n : nodes) n->configure(s);
  // Manifest order: the order a lockstep step runs its consumers in.
  auto rank = [&](Node* n) {
    const auto& all = topology.nodes();
    return std::find_if(all.begin(), all.end(),
                        [&](const NodeDecl& d) { return d.name == n->spec().name; }) -
           all.begin();
  };
  std::stable_sort(nodes.begin(), nodes.end(), [&](Node* a, Node* b) { return rank(a) < rank(b); });
  for (Node* n : nodes) {
    check_against_topology(n->spec(), topology);
    nodes_.push_back(std::make_unique<NodeLinks>(*n, s));
    if (n->spec().trigger == Trigger::kClock) {
      if (clock_ != nullptr) throw std::invalid_argument("more than one clock node");
      clock_ = nodes_.back().get();
    }
    for (const InputSpec& in : n->spec().inputs) {
      auto& readers = in.mission ? mission_readers_ : readers_;
      readers[static_cast<std::size_t>(in.topic)].push_back(nodes_.back().get());
    }
  }
  if (clock_ == nullptr) throw std::invalid_argument("no clock node");
}

void InProcessExecutor::route(const Outbox& out, std::int64_t sent_ns, bool mission,
                              std::uint64_t step) {
  out.for_each([&](const auto& m) {
    using T = std::decay_t<decltype(m)>;
    const auto topic = static_cast<std::size_t>(bus::TopicOf<T>::id);
    for (NodeLinks* n : (mission ? mission_readers_ : readers_)[topic]) {
      if (n->accept(m, static_cast<long long>(step)) != Rejection::kNone) continue;  // counted
      if (mission) {
        n->give_mission(m);
      } else if constexpr (requires { m.stamp.sim_step; }) {
        n->push(m, sent_ns, true);
      }
    }
  });
}

void InProcessExecutor::run() {
  const double plant_hz = s_.rates.plant_hz;
  const auto steps = static_cast<std::uint64_t>(std::llround(s_.duration_s * plant_hz));
  const StepContext start{0, 0.0, false, 0, 0};
  for (auto& n : nodes_) {
    n->node().mission(start, n->outbox());
    route(n->outbox(), 0, true, 0);
    n->outbox().clear();
  }
  for (std::uint64_t k = 0; k <= steps; ++k) {
    const double t = plant_step_time(k, plant_hz);
    const std::int64_t ns = fault::to_ns(t);
    const StepContext ctx{k, t, false, ns, 0};
    clock_->node().emit(ctx, clock_->outbox());
    if (k < steps) route(clock_->outbox(), ns, false, k);  // at the last step no consumer runs
    clock_->outbox().clear();
    if (k < steps) {
      for (auto& n : nodes_) {
        if (n.get() == clock_ || k % static_cast<std::uint64_t>(n->spec().divisor) != 0) continue;
        n->run(ctx, ns);
        route(n->outbox(), ns, false, k);
        n->outbox().clear();
      }
    }
    if (!clock_->run(ctx, ns)) break;
    route(clock_->outbox(), ns, false, k);
    clock_->outbox().clear();
  }
}

std::vector<LinkReport> InProcessExecutor::fault_report() const {
  std::vector<LinkReport> out;
  for (const auto& n : nodes_) {
    for (const auto& l : n->links()) {
      if (l->channel() != nullptr) {
        out.push_back({bus::topic_name(l->spec().topic), n->spec().name, l->channel()->counters()});
      }
    }
  }
  return out;
}

RejectionCounts InProcessExecutor::rejected() const {
  RejectionCounts all;
  for (const auto& n : nodes_) all.merge(n->rejected());
  return all;
}

}  // namespace blf::node
