# retarget_planner: the minimum-time pointing solver (issue 3). DDS-free: retarget_core,
# NLopt and Eigen only. The DDS planner process lives in node/ (the lead's).
add_library(retarget_planner
  src/extremal.cpp
  src/shooting.cpp
  src/solver.cpp
  src/planner.cpp
)
target_include_directories(retarget_planner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(retarget_planner PUBLIC retarget_core Eigen3::Eigen PRIVATE NLopt::nlopt)

if(BUILD_TESTING)
  add_executable(retarget_planner_test
    tests/extremal_test.cpp
    tests/planner_test.cpp
    tests/global_minimum_test.cpp
  )
  target_link_libraries(retarget_planner_test PRIVATE retarget_planner GTest::gtest_main)
  add_test(NAME planner.solver COMMAND retarget_planner_test)
  set_tests_properties(planner.solver PROPERTIES LABELS unit TIMEOUT 300)
endif()

if(NOT RETARGET_UNIT_ONLY AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/node/CMakeLists.txt)
  add_subdirectory(node)
endif()
