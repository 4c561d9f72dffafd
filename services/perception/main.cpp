// perception: obstacle tracks with noisy Gaussian estimates, as the node of
// common/nodes/perception_node.hpp on the executor of the chosen timing mode.
#include "common/executor.hpp"
#include "nodes/perception_node.hpp"

int main(int argc, char** argv) {
  blf::nodes::PerceptionNode node;
  return blf::svc::run_node("perception", node, argc, argv);
}
