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
    if (in.other_vehicles) {
      if (!t.reads_from_peers(spec.name, bus::topic_name(in.topic))) {
        throw std::invalid_argument(where + "reads " + bus::topic_name(in.topic) +
                                    " from the other vehicles, which the manifest does not list "
                                    "(peers=)");
      }
      continue;
    }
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
                                     const Topology& topology) {
  add_group(s, std::move(nodes), topology);
}

InProcessExecutor::InProcessExecutor(std::vector<Vehicle> vehicles, const Topology& topology) {
  if (vehicles.empty()) throw std::invalid_argument("no vehicle");
  groups_.reserve(vehicles.size());
  for (Vehicle& v : vehicles) {
    const Scenario& first = *vehicles.front().scenario;
    if (v.scenario->duration_s != first.duration_s ||
        v.scenario->rates.plant_hz != first.rates.plant_hz) {
      throw std::invalid_argument("the vehicles' scenarios disagree on duration or plant rate");
    }
    add_group(*v.scenario, std::move(v.nodes), topology);
  }
}

void InProcessExecutor::add_group(const Scenario& s, std::vector<Node*> nodes,
                                  const Topology& topology) {
  Group& g = groups_.emplace_back();
  g.s = &s;
  steps_ = static_cast<std::uint64_t>(std::llround(s.duration_s * s.rates.plant_hz));
  g.vehicle_id = s.vehicle_id;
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
    g.nodes.push_back(std::make_unique<NodeLinks>(*n, s));
    if (n->spec().trigger == Trigger::kClock) {
      if (g.clock != nullptr) throw std::invalid_argument("more than one clock node");
      g.clock = g.nodes.back().get();
    }
    for (const InputSpec& in : n->spec().inputs) {
      auto& readers = in.mission          ? g.mission_readers
                      : in.other_vehicles ? g.peer_readers
                                          : g.readers;
      readers[static_cast<std::size_t>(in.topic)].push_back(g.nodes.back().get());
    }
  }
  if (g.clock == nullptr) throw std::invalid_argument("no clock node");
}

void InProcessExecutor::route(std::size_t from, const Outbox& out, std::int64_t sent_ns,
                              bool mission, std::uint64_t step) {
  auto give = [&](NodeLinks* n, const auto& m) {
    if (n->accept(m, static_cast<long long>(step)) != Rejection::kNone) return;  // counted
    if (mission) {
      n->give_mission(m);
    } else if constexpr (requires { m.stamp.sim_step; }) {
      n->push(m, sent_ns, true);
    }
  };
  out.for_each([&](const auto& m) {
    using T = std::decay_t<decltype(m)>;
    const auto topic = static_cast<std::size_t>(bus::TopicOf<T>::id);
    const Group& g = groups_[from];
    if constexpr (!requires { m.vehicle_id; }) {
      // Not a vehicle's (ObstacleTruth, the shared world): every vehicle's readers take it, as
      // on the bus, where it has no vehicle key.
      for (const Group& h : groups_) {
        for (NodeLinks* n : (mission ? h.mission_readers : h.readers)[topic]) give(n, m);
      }
      return;
    }
    for (NodeLinks* n : (mission ? g.mission_readers : g.readers)[topic]) give(n, m);
    if (mission) return;
    for (std::size_t other = 0; other < groups_.size(); ++other) {
      if (other == from) continue;
      for (NodeLinks* n : groups_[other].peer_readers[topic]) give(n, m);
    }
  });
}

void InProcessExecutor::begin() {
  for (std::size_t v = 0; v < groups_.size(); ++v) {
    const StepContext start{0, 0.0, false, 0, groups_[v].vehicle_id};
    for (auto& n : groups_[v].nodes) {
      n->node().mission(start, n->outbox());
      route(v, n->outbox(), 0, true, 0);
      n->outbox().clear();
    }
  }
}

void InProcessExecutor::emit(std::uint64_t k, const std::function<void(const Outbox&)>& sent) {
  const double t = plant_step_time(k, groups_.front().s->rates.plant_hz);
  const std::int64_t ns = fault::to_ns(t);
  for (std::size_t v = 0; v < groups_.size(); ++v) {
    NodeLinks* clock = groups_[v].clock;
    clock->node().emit({k, t, false, ns, groups_[v].vehicle_id}, clock->outbox());
    if (sent) sent(clock->outbox());
    if (k < steps_) route(v, clock->outbox(), ns, false, k);  // at the last step no one runs
    clock->outbox().clear();
  }
}

void InProcessExecutor::give_peer(const msg::VehicleState& m, std::uint64_t k) {
  const auto topic = static_cast<std::size_t>(bus::TopicId::kVehicleState);
  for (Group& g : groups_) {
    if (g.vehicle_id == m.vehicle_id) continue;  // its own state is not a peer's
    for (NodeLinks* n : g.peer_readers[topic]) {
      if (n->accept(m, static_cast<long long>(k)) == Rejection::kNone) n->push(m, 0, true);
    }
  }
}

bool InProcessExecutor::advance(std::uint64_t k) {
  const double t = plant_step_time(k, groups_.front().s->rates.plant_hz);
  const std::int64_t ns = fault::to_ns(t);
  if (k < steps_) {
    for (std::size_t v = 0; v < groups_.size(); ++v) {
      const StepContext ctx{k, t, false, ns, groups_[v].vehicle_id};
      for (auto& n : groups_[v].nodes) {
        if (n.get() == groups_[v].clock || k % static_cast<std::uint64_t>(n->spec().divisor) != 0)
          continue;
        n->run(ctx, ns);
        route(v, n->outbox(), ns, false, k);
        n->outbox().clear();
      }
    }
  }
  bool more = true;
  for (std::size_t v = 0; v < groups_.size(); ++v) {
    NodeLinks* clock = groups_[v].clock;
    more = clock->run({k, t, false, ns, groups_[v].vehicle_id}, ns) && more;
    route(v, clock->outbox(), ns, false, k);
    clock->outbox().clear();
  }
  return more;
}

void InProcessExecutor::run() {
  begin();
  for (std::uint64_t k = 0; k <= steps_; ++k) {
    emit(k);
    if (!advance(k)) break;
  }
}

std::vector<LinkReport> InProcessExecutor::fault_report() const {
  std::vector<LinkReport> out;
  for (const Group& g : groups_) {
    // A multi-vehicle flight names the reader's vehicle: "vehicle 2 perception".
    const std::string prefix =
        groups_.size() > 1 ? "vehicle " + std::to_string(g.vehicle_id) + " " : "";
    for (const auto& n : g.nodes) {
      for (const auto& l : n->links()) {
        if (l->channel() != nullptr) {
          out.push_back({bus::topic_name(l->spec().topic), prefix + n->spec().name,
                         l->channel()->counters()});
        }
      }
    }
  }
  return out;
}

RejectionCounts InProcessExecutor::rejected() const {
  RejectionCounts all;
  for (const Group& g : groups_) {
    for (const auto& n : g.nodes) all.merge(n->rejected());
  }
  return all;
}

}  // namespace blf::node
