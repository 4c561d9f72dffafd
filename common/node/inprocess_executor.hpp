#pragma once
// The in-process executor: every node of a flight in one process, in lockstep, in manifest order
// at each plant step (the clock emits, the consumers run, the clock steps). Each output goes into
// the links of its consumers, through the same faults a distributed run injects, so the two runs
// agree bit for bit (docs/architecture.md).
#include <array>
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
  // Runs until the clock is done (the scenario's duration, or divergence).
  void run();
  // Injected faults per faulty link.
  std::vector<LinkReport> fault_report() const;
  // Samples refused at the readers (node/input_check.hpp), over every node.
  RejectionCounts rejected() const;

 private:
  void route(const Outbox& out, std::int64_t sent_ns, bool mission, std::uint64_t step);

  const Scenario& s_;
  std::vector<std::unique_ptr<NodeLinks>> nodes_;  // manifest order
  NodeLinks* clock_ = nullptr;
  // Per topic, the nodes that read it as a stream and as a mission.
  std::array<std::vector<NodeLinks*>, bus::kTopicCount> readers_, mission_readers_;
};

// Checks `spec` against the manifest; throws std::invalid_argument naming the disagreement.
void check_against_topology(const NodeSpec& spec, const Topology& topology);

}  // namespace blf::node
