# retarget_core: the multibody dynamics of models A-D. Needs only Eigen: no DDS, no CVODE.
add_library(retarget_core
  src/dynamics.cpp
  src/identification.cpp
  src/propagate.cpp
)
target_include_directories(retarget_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(retarget_core PUBLIC Eigen3::Eigen)

if(BUILD_TESTING)
  add_executable(retarget_core_test tests/dynamics_test.cpp tests/propagate_test.cpp tests/identification_test.cpp)
  target_link_libraries(retarget_core_test PRIVATE retarget_core GTest::gtest_main)
  add_test(NAME core.dynamics COMMAND retarget_core_test)
  set_tests_properties(core.dynamics PROPERTIES LABELS unit TIMEOUT 120)
endif()
