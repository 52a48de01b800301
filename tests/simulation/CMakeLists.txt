# Deterministic simulation test of the request lifecycle (issue 7): the DDS-free cores
# (PlannerService, Executor) and a fake plant driven by one seeded PRNG over a simulated
# network, with crash-restarts, checking the lifecycle invariants after every step.
# Added by the top-level CMakeLists (not by tests/), so it also runs in the unit-only and
# sanitizer builds.
#
#   ctest --test-dir <build> -R simulation.lifecycle --output-on-failure
#   RETARGET_SIM_SEEDS=20000 <build>/tests/simulation/retarget_lifecycle_simulation_test   (long run)
#   RETARGET_SIM_SEED=1234 RETARGET_SIM_TRACE=1 ...                                      (replay one seed)

# planner/node (which defines retarget_planner_service) is added only with DDS; the service
# itself is DDS-free, so without DDS it is built here from the same source.
if(NOT TARGET retarget_planner_service)
  add_library(retarget_planner_service ${PROJECT_SOURCE_DIR}/planner/node/src/planner_service.cpp)
  target_include_directories(retarget_planner_service PUBLIC ${PROJECT_SOURCE_DIR}/planner/node/include)
  target_link_libraries(retarget_planner_service PUBLIC retarget_planner retarget_config retarget_core retarget_journal retarget_log)
endif()

add_executable(retarget_lifecycle_simulation_test lifecycle_simulation_test.cpp)
target_link_libraries(retarget_lifecycle_simulation_test PRIVATE
  retarget_planner_service retarget_executor retarget_journal retarget_core GTest::gtest_main)
add_test(NAME simulation.lifecycle COMMAND retarget_lifecycle_simulation_test)
set_tests_properties(simulation.lifecycle PROPERTIES LABELS unit TIMEOUT 600)
