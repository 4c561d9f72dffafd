// state_estimator: the vehicle's state from its sensors (estimation/state_estimator.hpp), as the
// node of common/nodes/state_estimator_node.hpp; it flies when estimator.enabled.
#include "common/executor.hpp"
#include "nodes/state_estimator_node.hpp"

int main(int argc, char** argv) {
  blf::nodes::StateEstimatorNode node;
  return blf::svc::run_node("state_estimator", node, argc, argv);
}
