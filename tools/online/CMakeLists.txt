# retarget_cli_online: the subcommands that talk to the running system over DDS.
add_library(retarget_cli_online
  online_commands.cpp
  online_common.cpp
  request_command.cpp
  echo_command.cpp
  record_command.cpp
  up_command.cpp
  plot_command.cpp
)
target_include_directories(retarget_cli_online PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(retarget_cli_online PUBLIC CLI11::CLI11 retarget_cli_common PRIVATE retarget_dds retarget_config nlohmann_json::nlohmann_json)
target_compile_definitions(retarget_cli_online PRIVATE
  RETARGET_PLANT_SIM_BIN="$<TARGET_FILE:plant_sim>"
  RETARGET_PLANNER_BIN="$<TARGET_FILE:planner>"
  RETARGET_EXECUTOR_BIN="$<TARGET_FILE:executor>"
  RETARGET_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/../plot/plot_telemetry.py")
