# retarget_cli_online: the subcommands that talk to the running system over DDS.
add_library(retarget_cli_online
  online_commands.cpp
  online_common.cpp
  request_command.cpp
  request_fleet.cpp
  echo_command.cpp
  record_command.cpp
  up_command.cpp
  plot_command.cpp
)
target_include_directories(retarget_cli_online PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(retarget_cli_online PUBLIC CLI11::CLI11 retarget_cli_common PRIVATE retarget_dds retarget_config nlohmann_json::nlohmann_json)
# `retarget up` finds its sibling processes relative to its own executable: installed, in
# ../libexec/retarget/ (cmake/RetargetInstall.cmake); in the build tree, at these paths
# relative to the `retarget` binary's folder (no absolute path compiled in).
file(RELATIVE_PATH RETARGET_UP_TOP ${CMAKE_BINARY_DIR}/tools ${CMAKE_BINARY_DIR})
target_compile_definitions(retarget_cli_online PRIVATE
  RETARGET_BUILD_PLANT_SIM_REL="${RETARGET_UP_TOP}/plant_sim/plant_sim"
  RETARGET_BUILD_PLANNER_REL="${RETARGET_UP_TOP}/planner/node/planner"
  RETARGET_BUILD_EXECUTOR_REL="${RETARGET_UP_TOP}/executor/node/executor")
# plot_telemetry.py: share/retarget/plot/ found relative to the executable (install_paths.hpp).
