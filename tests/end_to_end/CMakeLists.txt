# End-to-end tests of issue 4: the three processes on their own DDS domain, driven by an
# in-test client. Each executable is one CTest (label integration) with its own timeout.
include(RetargetTesting)
foreach(scenario nominal mismatch bad_requests bad_samples fleet_file faults)
  retarget_add_integration_test(e2e.${scenario}
    SOURCES ${scenario}_test.cpp
    LINK retarget_dds
    PROCESSES plant_sim planner executor
    TIMEOUT 240)
endforeach()
# Brake to rest (issue 13): stops of moving vehicles, and `retarget stop` from the CLI.
retarget_add_integration_test(e2e.stop
  SOURCES stop_test.cpp
  LINK retarget_dds nlohmann_json::nlohmann_json
  PROCESSES plant_sim planner executor retarget
  TIMEOUT 240)
# Closed loop on a vehicle that is not the planner's: identification in flight (issue 13).
# Also recorded and plotted: `retarget record` and `retarget plot --summary-json` of one loop.
retarget_add_integration_test(e2e.identification
  SOURCES identification_test.cpp
  LINK retarget_dds retarget_planner nlohmann_json::nlohmann_json
  PROCESSES plant_sim planner executor retarget
  TIMEOUT 300)

# The nominal case under CPU load: the same executable, one case, run alone.
set_tests_properties(e2e.nominal PROPERTIES ENVIRONMENT "GTEST_FILTER=-*UnderCpuLoad*")
add_test(NAME e2e.under_load COMMAND e2e.nominal --gtest_filter=*UnderCpuLoad*)
set_tests_properties(e2e.under_load PROPERTIES LABELS integration TIMEOUT 240 RUN_SERIAL TRUE)

# The request lifecycle under a storm and process faults (issue 7); starts the CLI too.
retarget_add_integration_test(e2e.lifecycle
  SOURCES lifecycle_test.cpp
  LINK retarget_dds
  PROCESSES plant_sim planner executor retarget
  TIMEOUT 400)

# Two planners, one SIGKILLed with requests pending: the survivor takes its vehicles over
# (issue 10, docs/PROTOCOL.md "Several planners").
retarget_add_integration_test(e2e.failover
  SOURCES failover_test.cpp
  LINK retarget_dds retarget_planner_service
  PROCESSES plant_sim planner executor
  TIMEOUT 300)
