# The executor process: DDS node around retarget_executor.
add_library(retarget_executor_node src/executor_node.cpp src/executor_settings.cpp)
target_include_directories(retarget_executor_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(retarget_executor_node PUBLIC retarget_executor retarget_config retarget_dds)

add_executable(executor ../main.cpp)
target_link_libraries(executor PRIVATE retarget_executor_node CLI11::CLI11)

if(BUILD_TESTING)
  add_executable(retarget_executor_settings_test tests/executor_settings_test.cpp)
  target_link_libraries(retarget_executor_settings_test PRIVATE retarget_executor_node GTest::gtest_main)
  target_compile_definitions(retarget_executor_settings_test PRIVATE RETARGET_SOURCE_CONFIG_DIR="${RETARGET_CONFIG_DIR}")
  add_test(NAME executor.settings COMMAND retarget_executor_settings_test)
  set_tests_properties(executor.settings PROPERTIES LABELS unit TIMEOUT 60)
endif()
