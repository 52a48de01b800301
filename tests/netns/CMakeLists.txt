# Multi-host integration test (issue 11): each process in its own Linux network namespace on
# a bridge (10.77.0.0/24, addresses only inside the namespaces the test creates), the operator
# CLI in a fourth. Needs root and `ip netns` (skips with a message otherwise); nftables for
# loss, cut and multicast blocking, faketime for the clock offsets, fastdds-tools for the
# Discovery Server (scripts/install-deps.sh installs them).
include(RetargetTesting)
retarget_add_integration_test(netns.multihost
  SOURCES multihost_test.cpp
  PROCESSES plant_sim planner executor retarget
  TIMEOUT 300)
find_program(RETARGET_FAST_DISCOVERY_SERVER fast-discovery-server)
target_compile_definitions(netns.multihost PRIVATE
  RETARGET_FAST_DISCOVERY_SERVER="${RETARGET_FAST_DISCOVERY_SERVER}")
