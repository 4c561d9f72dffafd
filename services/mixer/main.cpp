// mixer: ThrustTorque -> RotorCommand, the inverse of (1) with saturation priority, as the node
// of common/nodes/mixer_node.hpp on the executor of the chosen timing mode.
#include "common/executor.hpp"
#include "nodes/mixer_node.hpp"

int main(int argc, char** argv) {
  blf::nodes::MixerNode node;
  return blf::svc::run_node("mixer", node, argc, argv);
}
