#include "node/flight.hpp"

#include <stdexcept>

namespace blf::node {

bool in_flight(const NodeDecl& n, const Scenario& s) {
  if (n.role == topology::Role::kTool) return false;
  if (n.when.empty()) return true;
  if (n.when == "estimator.enabled") return s.estimator.enabled;
  throw std::logic_error("node " + n.name + ": unknown when=" + n.when);
}

std::vector<std::string> flight_nodes(const Topology& t, const Scenario& s) {
  std::vector<std::string> out;
  for (const NodeDecl& n : t.nodes()) {
    if (in_flight(n, s)) out.push_back(n.name);
  }
  return out;
}

}  // namespace blf::node
