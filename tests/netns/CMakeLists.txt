# Multi-host integration test (issue 11): each process in its own Linux network namespace on
# a bridge (10.77.0.0/24, addresses only inside the namespaces the test creates), the operator
# CLI in a fourth. Needs root and `ip netns` (skips with a message otherwise); nftables for
# loss, cut and multicast blocking, faketime for the clock offsets, fastdds-tools for the
# Discovery Server (scripts/install-deps.sh installs them); delay and reordering with `tc netem`
# where the kernel has sch_netem, else with retarget_netns_delay_hub (below).
#
# retarget_netns_lab (library): NetnsLab, the namespace network and its impairments, shared by
#   the test and retarget_bench_netns_latency (tests/bench).
# retarget_netns_delay_hub (program): a userspace Ethernet switch over AF_PACKET that delays
#   every frame by delay +- uniform jitter (frames reorder); see delay_hub.cpp.
#   Run (root, in the bridge's namespace, ports off the kernel bridge):
#     retarget_netns_delay_hub --port IF --port IF [...] [--delay-ms 20] [--jitter-ms 5] [--loss-percent 0]
add_library(retarget_netns_lab STATIC netns_lab.cpp)
target_include_directories(retarget_netns_lab PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(retarget_netns_lab PUBLIC retarget_test_support)

add_executable(retarget_netns_delay_hub delay_hub.cpp)

include(RetargetTesting)
retarget_add_integration_test(netns.multihost
  SOURCES multihost_test.cpp
  LINK retarget_netns_lab nlohmann_json::nlohmann_json
  PROCESSES plant_sim planner executor retarget retarget_netns_delay_hub
  TIMEOUT 300)
find_program(RETARGET_FAST_DISCOVERY_SERVER fast-discovery-server)
target_compile_definitions(netns.multihost PRIVATE
  RETARGET_FAST_DISCOVERY_SERVER="${RETARGET_FAST_DISCOVERY_SERVER}")
