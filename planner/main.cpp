// planner: the minimum-time retargeting planner process (options, node, signals: NodeMain).
#include "retarget/dds/node_main.hpp"
#include "retarget/planner_node/planner_node.hpp"

int main(int argc, char** argv) {
  return retarget::dds::NodeMain<retarget::planner_node::PlannerNode>(
      argc, argv, "planner", "solves retarget requests (minimum-time pointing) and publishes torque schedules",
      "planner.yaml", retarget::planner_node::LoadNodeOptions);
}
