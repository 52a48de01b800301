# Discovery without multicast (issue 11): Fast DDS Discovery Server (fast-discovery-server of
# Debian's fastdds-tools, the program behind `fastdds discovery`).
include(RetargetTesting)
find_program(RETARGET_FAST_DISCOVERY_SERVER fast-discovery-server)
if(RETARGET_FAST_DISCOVERY_SERVER)
  retarget_add_integration_test(discovery.server
    SOURCES discovery_server_test.cpp
    PROCESSES plant_sim planner executor retarget
    TIMEOUT 120)
  target_compile_definitions(discovery.server PRIVATE
    RETARGET_FAST_DISCOVERY_SERVER="${RETARGET_FAST_DISCOVERY_SERVER}")
else()
  message(STATUS "fast-discovery-server not found (apt-get install fastdds-tools): test discovery.server not built")
endif()
