#pragma once
// The topology manifest (idl/blf_msgs.idl, "@node" and "@topic" lines) as data: which processes
// exist, who writes and who reads each topic. ServiceStatus ids, the fault links, readiness sets
// and the executors' wiring all come from here (docs/architecture.md). The standard topology is
// the generated one; a test may extend a copy with a node of its own.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "topology_table.hpp"

namespace blf {

struct NodeDecl {
  std::string name;
  std::uint8_t id = 0;  // ServiceStatus.service
  topology::Role role = topology::Role::kNode;
  std::string when = {};  // "": in every flight; else the scenario key that puts it in one
};

struct TopicDecl {
  std::string topic;
  std::string writer;                // a node, or "*": any node
  std::vector<std::string> readers;  // tools aside; "*": every node
  topology::Rate rate = topology::Rate::kPlant;
  std::string replaces = {};  // a topic its readers stop reading while its writer flies
  // Nodes that read it from the other vehicles of a multi-vehicle flight (docs/multi_vehicle.md).
  std::vector<std::string> peers = {};
};

// One consumer of one topic: a link that can carry faults (docs/faults.md).
struct LinkDecl {
  std::string topic, writer, reader;
};

class Topology {
 public:
  // The manifest of idl/blf_msgs.idl.
  static const Topology& standard();

  // Throws std::invalid_argument on a repeated name or id, or an unknown topic in `reads`: the
  // node, and the topics it reads (its writes are the topics whose writer is "*" or it).
  void add_node(NodeDecl n, const std::vector<std::string>& reads = {});
  void add_topic(TopicDecl t);
  // Adds `node` to the readers of `topic` (which must exist).
  void add_reader(const std::string& topic, const std::string& node);

  const std::vector<NodeDecl>& nodes() const { return nodes_; }
  const std::vector<TopicDecl>& topics() const { return topics_; }
  const NodeDecl* node(std::string_view name) const;
  const NodeDecl* node(std::uint8_t id) const;
  const TopicDecl* topic(std::string_view name) const;
  // The name of node `id`, or "unknown".
  const char* name_of(std::uint8_t id) const;

  // The processes of a flight (clock and nodes, no tools), in manifest order.
  std::vector<std::string> flight_nodes() const;
  bool writes(std::string_view node, std::string_view topic) const;
  bool reads(std::string_view node, std::string_view topic) const;
  // Whether `node` reads `topic` from the other vehicles (peers=).
  bool reads_from_peers(std::string_view node, std::string_view topic) const;
  // Topics `node` reads (tools aside: they read every topic), in manifest order.
  std::vector<std::string> inputs_of(std::string_view node) const;
  std::vector<std::string> outputs_of(std::string_view node) const;
  // The readers of `topic` among `running` (a "*" reader counts every running node).
  // A reader of a topic that another topic replaces (replaces=) reads it only while the other
  // topic's writer is not running.
  int readers_among(std::string_view topic, const std::vector<std::string>& running) const;
  // Whether `topic` is written in a flight of `running`: its named writer runs, and it has no
  // readers or one of them runs (SensorReadings goes out only to a flying state estimator).
  bool written_among(std::string_view topic, const std::vector<std::string>& running) const;
  // Every (topic, writer, reader) pair with a named writer and reader.
  std::vector<LinkDecl> links() const;

 private:
  std::vector<NodeDecl> nodes_;
  std::vector<TopicDecl> topics_;
};

}  // namespace blf
