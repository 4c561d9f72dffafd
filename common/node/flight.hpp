#pragma once
// Which processes fly a scenario: the manifest's clock and nodes (idl/blf_msgs.idl), less those
// whose `when=` key the scenario leaves false (the state estimator without estimator.enabled).
#include <string>
#include <vector>

#include "bus/topics.hpp"
#include "node/topology.hpp"
#include "scenario/scenario.hpp"

namespace blf::node {

// The topic the controllers take the vehicle's state from: the estimate when estimator.enabled,
// else the truth (the paper's Assumption 1).
inline bus::TopicId state_topic(const Scenario& s) {
  return s.estimator.enabled ? bus::TopicId::kStateEstimate : bus::TopicId::kVehicleState;
}

// Throws std::logic_error for a when= key this function does not know.
bool in_flight(const NodeDecl& n, const Scenario& s);
std::vector<std::string> flight_nodes(const Topology& t, const Scenario& s);

}  // namespace blf::node
