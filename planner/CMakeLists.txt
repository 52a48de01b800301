# retarget_planner: the minimum-time pointing solver (issue 3). DDS-free: retarget_core,
# NLopt and Eigen only. The DDS planner process lives in node/ (the lead's).
#   extremal/shooting/solver/planner: the costate method of Secs. III-IV (planner.hpp)
#   switching_time_optimizer: the independent second method (STO, its own owner)
add_library(retarget_planner
  src/extremal.cpp
  src/shooting.cpp
  src/solver.cpp
  src/planner.cpp
  src/frame.cpp
  src/closed_form.cpp
  src/warm_start_cache.cpp
  src/cold_search.cpp
  src/verify.cpp
  src/summary.cpp
  src/plausibility.cpp
  src/fallbacks.cpp
  src/from_switching_times.cpp
  src/momentum_bound.cpp
  src/turn_bound.cpp
  src/stop.cpp
  src/switching_time_optimizer.cpp
)
target_include_directories(retarget_planner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(retarget_planner PUBLIC retarget_core Eigen3::Eigen PRIVATE NLopt::nlopt)

if(BUILD_TESTING)
  add_executable(retarget_planner_test
    tests/extremal_test.cpp
    tests/planner_test.cpp
    tests/global_minimum_test.cpp
    tests/stop_test.cpp
  )
  target_link_libraries(retarget_planner_test PRIVATE retarget_planner GTest::gtest_main)
  add_test(NAME planner.solver COMMAND retarget_planner_test)
  # Under AddressSanitizer (CI's second pass) this executable took about 4 minutes in stop 18;
  # stop 19's clean-clone ASan pass ran it past 480 s beside planner.starting_states (2 cores).
  set_tests_properties(planner.solver PROPERTIES LABELS unit TIMEOUT 900)

  # Failure kinds, the energy bound of a turn, determinism (stop 19): their own executable, so
  # that under AddressSanitizer they run beside planner.solver rather than inside it.
  add_executable(retarget_planner_bounds_test tests/failure_kind_test.cpp tests/turn_bound_test.cpp)
  target_link_libraries(retarget_planner_bounds_test PRIVATE retarget_planner GTest::gtest_main)
  add_test(NAME planner.bounds COMMAND retarget_planner_bounds_test)
  set_tests_properties(planner.bounds PROPERTIES LABELS unit TIMEOUT 600)

  # Issue 8's starting states (rest at any angles, moving): samples of the benchmark's sets.
  add_executable(retarget_starting_states_test tests/starting_states_test.cpp)
  target_link_libraries(retarget_starting_states_test PRIVATE retarget_planner GTest::gtest_main)
  add_test(NAME planner.starting_states COMMAND retarget_starting_states_test)
  # Under AddressSanitizer (CI's second pass) about 4.5 minutes alone.
  set_tests_properties(planner.starting_states PROPERTIES LABELS unit TIMEOUT 900)

  add_executable(retarget_sto_test tests/switching_time_optimizer_test.cpp)
  target_link_libraries(retarget_sto_test PRIVATE retarget_planner GTest::gtest_main)
  add_test(NAME planner.switching_time_optimizer COMMAND retarget_sto_test)
  set_tests_properties(planner.switching_time_optimizer PROPERTIES LABELS unit TIMEOUT 300)

  add_executable(retarget_planner_cross_check_test tests/cross_check_test.cpp)
  target_link_libraries(retarget_planner_cross_check_test PRIVATE retarget_planner GTest::gtest_main)
  add_test(NAME planner.cross_check COMMAND retarget_planner_cross_check_test)
  set_tests_properties(planner.cross_check PROPERTIES LABELS unit TIMEOUT 300)
endif()

# Figures of docs/REPRODUCTION.md (bisection of the structure changes, both methods).
add_executable(retarget_reproduce_paper bench/reproduce_paper.cpp)
target_link_libraries(retarget_reproduce_paper PRIVATE retarget_planner CLI11::CLI11)

if(RETARGET_BENCHMARKS)
  # Convergence and speed, cold and warm (a bench program printing figures, not a test).
  add_executable(retarget_bench_planner bench/planner_bench.cpp)
  target_link_libraries(retarget_bench_planner PRIVATE retarget_planner CLI11::CLI11)
  # The direct-transcription IPOPT baseline (issue 8), only where Debian's
  # coinor-libipopt-dev is installed (scripts/install-deps.sh --with-ipopt): a benchmark-only dependency.
  find_package(PkgConfig QUIET)
  if(PkgConfig_FOUND)
    pkg_check_modules(IPOPT QUIET IMPORTED_TARGET ipopt)
  endif()
  if(IPOPT_FOUND)
    add_executable(retarget_bench_ipopt_baseline bench/ipopt_baseline.cpp)
    target_link_libraries(retarget_bench_ipopt_baseline PRIVATE retarget_planner CLI11::CLI11 PkgConfig::IPOPT)
  else()
    message(STATUS "IPOPT not found: retarget_bench_ipopt_baseline not built (scripts/install-deps.sh --with-ipopt installs it)")
  endif()
endif()

if(NOT RETARGET_UNIT_ONLY AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/node/CMakeLists.txt)
  add_subdirectory(node)
endif()
