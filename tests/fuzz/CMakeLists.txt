# Fuzzing (issue 9): one libFuzzer harness per input the processes take from outside.
#   settings_yaml  planner.yaml / executor.yaml / plant_sim.yaml -> declarations -> loaders
#   fleet_yaml     vehicles.yaml -> LoadFleet -> accepted identically by plant, executor, planner
#   request        CDR RetargetRequest -> SampleProblem -> planner admission
#   schedule       CDR TorqueSchedule -> SampleProblem -> executor
#   command        CDR TorqueCommand -> SampleProblem -> plant command validation
#   telemetry      CDR Telemetry -> SampleProblem -> executor, planner
#   status         CDR RetargetStatus -> SampleProblem -> executor, planner
# With -DRETARGET_FUZZ=ON (clang; the top-level CMakeLists adds the instrumentation) each is
# built as retarget_fuzz_<name> (scripts/fuzz.sh runs them). In every build each is also a
# replay program, ctest fuzz.replay.<name>, over corpus/<name>: the seeds and every crash
# found (regression inputs).

set(retarget_fuzz_harnesses settings_yaml fleet_yaml request schedule command telemetry status)
set(retarget_fuzz_links_settings_yaml retarget_planner_node retarget_executor_node retarget_sim)
set(retarget_fuzz_links_fleet_yaml retarget_sim retarget_executor retarget_planner_service)
set(retarget_fuzz_links_request retarget_planner_service)
set(retarget_fuzz_links_schedule retarget_executor)
set(retarget_fuzz_links_command retarget_sim)
set(retarget_fuzz_links_telemetry retarget_executor retarget_planner_service)
set(retarget_fuzz_links_status retarget_executor retarget_planner_service)

add_library(retarget_fuzz_support STATIC fuzz_support.cpp)
target_include_directories(retarget_fuzz_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(retarget_fuzz_support PUBLIC retarget_dds retarget_config)

foreach(harness IN LISTS retarget_fuzz_harnesses)
  if(RETARGET_FUZZ)
    add_executable(retarget_fuzz_${harness} ${harness}_fuzzer.cpp)
    target_link_libraries(retarget_fuzz_${harness} PRIVATE retarget_fuzz_support ${retarget_fuzz_links_${harness}})
    target_link_options(retarget_fuzz_${harness} PRIVATE -fsanitize=fuzzer)
  elseif(BUILD_TESTING)
    add_executable(retarget_fuzz_replay_${harness} ${harness}_fuzzer.cpp replay_main.cpp)
    target_link_libraries(retarget_fuzz_replay_${harness} PRIVATE retarget_fuzz_support ${retarget_fuzz_links_${harness}})
    add_test(NAME fuzz.replay.${harness}
             COMMAND retarget_fuzz_replay_${harness} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${harness})
    set_tests_properties(fuzz.replay.${harness} PROPERTIES LABELS unit TIMEOUT 120)
  endif()
endforeach()

if(NOT RETARGET_FUZZ)
  add_executable(retarget_fuzz_make_seeds make_seeds.cpp)
  target_link_libraries(retarget_fuzz_make_seeds PRIVATE retarget_fuzz_support)
endif()
