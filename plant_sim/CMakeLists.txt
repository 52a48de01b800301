# plant_sim: the plant simulator (issue 2).
#   retarget_sim             DDS-free: CVODE integration of each vehicle under time-tagged
#                            torque segments, the fleet, the settings file.
#   retarget_plant_sim_node  DDS shell around retarget_sim (needs retarget_dds, retarget_idl).
#   plant_sim                the process (main.cpp: options, node, signals, join).

add_library(retarget_sim
  src/vehicle_simulator.cpp
  src/plant_simulation.cpp
  src/settings.cpp
  src/analytic_slew.cpp
  src/faults.cpp
)
target_include_directories(retarget_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(retarget_sim
  PUBLIC retarget_core retarget_config
  PRIVATE
    SUNDIALS::cvode_shared
    SUNDIALS::nvecserial_shared
    SUNDIALS::sunmatrixdense_shared
    SUNDIALS::sunlinsoldense_shared
    SUNDIALS::sunnonlinsolfixedpoint_shared
)

if(BUILD_TESTING)
  add_executable(retarget_sim_test
    tests/vehicle_simulator_test.cpp
    tests/plant_simulation_test.cpp
    tests/settings_test.cpp
    tests/analytic_slew_test.cpp
    tests/faults_test.cpp
  )
  target_link_libraries(retarget_sim_test PRIVATE retarget_sim GTest::gtest_main)
  target_compile_definitions(retarget_sim_test PRIVATE
    RETARGET_SOURCE_CONFIG_DIR="${RETARGET_CONFIG_DIR}")
  add_test(NAME plant_sim.simulator COMMAND retarget_sim_test)
  set_tests_properties(plant_sim.simulator PROPERTIES LABELS unit TIMEOUT 60)
endif()

if(NOT RETARGET_UNIT_ONLY)
  # The DDS shell around retarget_sim.
  add_library(retarget_plant_sim_node node/src/plant_sim_node.cpp)
  target_include_directories(retarget_plant_sim_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/node/include)
  target_link_libraries(retarget_plant_sim_node PUBLIC retarget_sim retarget_config retarget_dds)

  # The process.
  add_executable(plant_sim main.cpp)
  target_link_libraries(plant_sim PRIVATE retarget_plant_sim_node CLI11::CLI11)
endif()

if(NOT RETARGET_UNIT_ONLY)
  # Demo client: the analytic model-A bang-bang slew sent to a running plant_sim.
  add_executable(plant_sim_demo demo/slew_demo.cpp)
  target_link_libraries(plant_sim_demo PRIVATE retarget_plant_sim_node CLI11::CLI11)
endif()

if(NOT RETARGET_UNIT_ONLY AND BUILD_TESTING)
  # Multi-process test: plant_sim as a child process, this test as its DDS client.
  include(RetargetTesting)
  retarget_add_integration_test(plant_sim.process
    SOURCES tests/plant_sim_process_test.cpp
    LINK retarget_plant_sim_node
    PROCESSES plant_sim
    TIMEOUT 120)
  # The node's real-time loop stalled once: its late samples and lag are counted.
  retarget_add_integration_test(plant_sim.node_lag
    SOURCES tests/plant_sim_node_lag_test.cpp
    LINK retarget_plant_sim_node
    TIMEOUT 60)
endif()

if(RETARGET_BENCHMARKS)
  # Benchmark (not a test): simulated time per wall second, 1 and 100 vehicles, 100 Hz telemetry.
  add_executable(retarget_bench_plant_sim bench/plant_sim_bench.cpp)
  target_link_libraries(retarget_bench_plant_sim PRIVATE retarget_sim benchmark::benchmark)
  if(NOT RETARGET_UNIT_ONLY)
    target_link_libraries(retarget_bench_plant_sim PRIVATE retarget_plant_sim_node retarget_test_support)
    target_compile_definitions(retarget_bench_plant_sim PRIVATE RETARGET_BENCH_WITH_DDS)
    # Fleet scale (issue 10): 100-1,000 vehicles at the shipped telemetry rate, real-time ratio
    # and where the time goes (CVODE, telemetry messages, DDS writes), idle and slewing.
    add_executable(retarget_bench_plant_sim_scale bench/plant_sim_scale_bench.cpp)
    target_link_libraries(retarget_bench_plant_sim_scale PRIVATE
      retarget_plant_sim_node retarget_planner retarget_test_support CLI11::CLI11)
  endif()
endif()
