# tests: support for multi-process tests, cross-process integration tests, and the DDS
# round-trip benchmark. (Added by the top-level CMakeLists only without RETARGET_UNIT_ONLY.)
#
# How an integration test is written and registered: cmake/RetargetTesting.cmake
# (retarget_add_integration_test: label `integration`, TIMEOUT, RETARGET_PROCESS_<TARGET>
# compile definitions holding $<TARGET_FILE:...> of each process it starts). Tests of one
# process live next to it (e.g. plant_sim/tests/); tests spanning several processes live here.
#
# Run them:   ctest --test-dir <build> -L integration --output-on-failure

add_subdirectory(support)

if(RETARGET_BENCHMARKS)
  add_subdirectory(bench)
endif()

# ---- End-to-end integration tests (issue 4): add one add_subdirectory() line per folder ----
# Each folder calls include(RetargetTesting) and retarget_add_integration_test(...).
add_subdirectory(end_to_end)
add_subdirectory(security)
add_subdirectory(install)
add_subdirectory(discovery)
add_subdirectory(netns)
# ---- end of the integration-test list ----

# libFuzzer harnesses (RETARGET_FUZZ=ON) and the replay of their corpus (every build).
add_subdirectory(fuzz)
