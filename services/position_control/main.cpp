// position_control: the BLF controller (5)-(14) with (29)-(30) and the safety filter, as the
// node of common/nodes/position_node.hpp on the executor of the chosen timing mode.
#include "common/executor.hpp"
#include "nodes/position_node.hpp"

int main(int argc, char** argv) {
  blf::nodes::PositionNode node;
  return blf::svc::run_node("position_control", node, argc, argv);
}
