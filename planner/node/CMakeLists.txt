# The planner process: request handling (DDS-free, unit-tested) and its DDS node.
add_library(retarget_planner_service src/planner_service.cpp)
target_include_directories(retarget_planner_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(retarget_planner_service PUBLIC retarget_planner retarget_config retarget_core retarget_journal retarget_log)

if(BUILD_TESTING)
  add_executable(retarget_planner_service_test tests/planner_service_test.cpp)
  target_link_libraries(retarget_planner_service_test PRIVATE retarget_planner_service GTest::gtest_main)
  add_test(NAME planner.service COMMAND retarget_planner_service_test)
  set_tests_properties(planner.service PROPERTIES LABELS unit TIMEOUT 120)
  # Several planners on one simulated bus: ownership, takeover, restart (docs/PROTOCOL.md).
  add_executable(retarget_planner_failover_test tests/planner_failover_test.cpp)
  target_link_libraries(retarget_planner_failover_test PRIVATE retarget_planner_service GTest::gtest_main)
  add_test(NAME planner.failover COMMAND retarget_planner_failover_test)
  set_tests_properties(planner.failover PROPERTIES LABELS unit TIMEOUT 120)
endif()

add_library(retarget_planner_node src/planner_node.cpp src/planner_settings.cpp)
target_include_directories(retarget_planner_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(retarget_planner_node PUBLIC retarget_planner_service retarget_dds)

add_executable(planner ../main.cpp)
target_link_libraries(planner PRIVATE retarget_planner_node CLI11::CLI11)

if(BUILD_TESTING)
  add_executable(retarget_planner_settings_test tests/planner_settings_test.cpp)
  target_link_libraries(retarget_planner_settings_test PRIVATE retarget_planner_node GTest::gtest_main)
  target_compile_definitions(retarget_planner_settings_test PRIVATE RETARGET_SOURCE_CONFIG_DIR="${RETARGET_CONFIG_DIR}")
  add_test(NAME planner.settings COMMAND retarget_planner_settings_test)
  set_tests_properties(planner.settings PROPERTIES LABELS unit TIMEOUT 60)
endif()
