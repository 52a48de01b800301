# retarget_cli_offline: `retarget plan` and `retarget sweep` (the planner library alone, no
# DDS) and `retarget fleet generate` (a fleet file of N vehicles), linked into the `retarget` executable by tools/CMakeLists.txt.
add_library(retarget_cli_offline
  offline_commands.cpp
  offline_common.cpp
  plan_command.cpp
  sweep_command.cpp
  fleet_command.cpp
)
target_include_directories(retarget_cli_offline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(retarget_cli_offline
  PUBLIC CLI11::CLI11 retarget_cli_common retarget_planner nlohmann_json::nlohmann_json PRIVATE retarget_config)
# paper_figures.py: share/retarget/plot/ found relative to the executable (install_paths.hpp).

if(BUILD_TESTING)
  add_executable(retarget_cli_offline_test offline_commands_test.cpp)
  target_link_libraries(retarget_cli_offline_test PRIVATE retarget_cli_offline retarget_config GTest::gtest_main)
  # The shipped fleet (config/vehicles.yaml), read by `plan --fleet` as every process reads it.
  target_compile_definitions(retarget_cli_offline_test PRIVATE RETARGET_SOURCE_CONFIG_DIR="${RETARGET_CONFIG_DIR}")
  add_test(NAME tools.offline COMMAND retarget_cli_offline_test)
  set_tests_properties(tools.offline PROPERTIES LABELS unit TIMEOUT 120)
endif()
