# The planner process: request handling (DDS-free, unit-tested) and its DDS node.
add_library(retarget_planner_service src/planner_service.cpp)
target_include_directories(retarget_planner_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(retarget_planner_service PUBLIC retarget_planner retarget_config retarget_core)

if(BUILD_TESTING)
  add_executable(retarget_planner_service_test tests/planner_service_test.cpp)
  target_link_libraries(retarget_planner_service_test PRIVATE retarget_planner_service GTest::gtest_main)
  add_test(NAME planner.service COMMAND retarget_planner_service_test)
  set_tests_properties(planner.service PROPERTIES LABELS unit TIMEOUT 120)
endif()

add_library(retarget_planner_node src/planner_node.cpp)
target_include_directories(retarget_planner_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(retarget_planner_node PUBLIC retarget_planner_service retarget_dds)

add_executable(planner ../main.cpp)
target_link_libraries(planner PRIVATE retarget_planner_node CLI11::CLI11)
