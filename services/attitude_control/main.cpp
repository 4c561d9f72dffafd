// attitude_control: AMFC (33), as the node of common/nodes/attitude_node.hpp on the executor of
// the chosen timing mode.
#include "common/executor.hpp"
#include "nodes/attitude_node.hpp"

int main(int argc, char** argv) {
  blf::nodes::AttitudeNode node;
  return blf::svc::run_node("attitude_control", node, argc, argv);
}
