#pragma once
// The in-process executor: every node of a flight in one process, in lockstep, in manifest order
// at each plant step (the clock emits, the consumers run, the clock steps). Each output goes into
// the links of its consumers, through the same faults a distributed run injects, so the two runs
// agree bit for bit (docs/architecture.md). A multi-vehicle flight (docs/multi_vehicle.md) is
// one group of nodes per vehicle, each with its own clock, in lockstep: at step k every clock
// emits first, then every vehicle's consumers run, then every clock steps; a topic with peers=
// also goes to those nodes of the other vehicles.
#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "node/node_links.hpp"
#include "node/topology.hpp"

namespace blf::node {

struct LinkReport {
  std::string topic;
  std::string reader;
  fault::FaultCounters counters;
};

class InProcessExecutor {
 public:
  // Configures every node and wires them by their specs. Throws std::invalid_argument if a spec
  // disagrees with `topology` (an input the manifest does not let the node read, an output it
  // does not let it write), if there is not exactly one clock, or a node is not in the manifest.
  InProcessExecutor(const Scenario& s, std::vector<Node*> nodes,
                    const Topology& topology = Topology::standard());
  struct Vehicle {
    const Scenario* scenario;  // vehicle_scenario() of the flight: its vehicle_id, its obstacles
    std::vector<Node*> nodes;
  };
  // One group per vehicle; the scenarios must agree on duration and rates.
  InProcessExecutor(std::vector<Vehicle> vehicles, const Topology& topology = Topology::standard());
  // Runs until a clock is done (the scenario's duration, or a divergence).
  void run();
  // The same, step by step, for one vehicle in a process of its own with the other vehicles
  // elsewhere (docs/multi_vehicle.md, "One process per vehicle"): begin() hands out the missions;
  // at plant step k (0 .. steps()), emit(k) has every clock emit (`sent` sees what they emitted),
  // give_peer() hands in another vehicle's sample, and advance(k) runs the consumers and steps the
  // clocks; it returns false once a clock is done.
  void begin();
  void emit(std::uint64_t k, const std::function<void(const Outbox&)>& sent = {});
  void give_peer(const msg::VehicleState& m, std::uint64_t k);
  bool advance(std::uint64_t k);
  std::uint64_t steps() const { return steps_; }
  // Injected faults per faulty link.
  std::vector<LinkReport> fault_report() const;
  // Samples refused at the readers (node/input_check.hpp), over every node.
  RejectionCounts rejected() const;

 private:
  using Readers = std::array<std::vector<NodeLinks*>, bus::kTopicCount>;
  struct Group {
    const Scenario* s;
    std::uint32_t vehicle_id;
    std::vector<std::unique_ptr<NodeLinks>> nodes;  // manifest order
    NodeLinks* clock = nullptr;
    // Per topic, the nodes that read it as a stream, as a mission, and from the other vehicles.
    Readers readers, mission_readers, peer_readers;
  };
  void add_group(const Scenario& s, std::vector<Node*> nodes, const Topology& topology);
  void route(std::size_t from, const Outbox& out, std::int64_t sent_ns, bool mission,
             std::uint64_t step);

  std::vector<Group> groups_;
  std::uint64_t steps_ = 0;  // plant steps of the run: the clocks run k = 0 .. steps_
};

// Checks `spec` against the manifest; throws std::invalid_argument naming the disagreement.
void check_against_topology(const NodeSpec& spec, const Topology& topology);

}  // namespace blf::node
