// executor: executes torque schedules in closed loop (options, node, signals: NodeMain).
#include "retarget/dds/node_main.hpp"
#include "retarget/executor_node/executor_node.hpp"

int main(int argc, char** argv) {
  return retarget::dds::NodeMain<retarget::executor_node::ExecutorNode>(
      argc, argv, "executor",
      "turns torque schedules into time-tagged commands, re-plans on drift, reports each request",
      "executor.yaml", retarget::executor_node::LoadNodeOptions);
}
