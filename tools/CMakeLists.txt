# The operator's command-line tool `retarget`.
#   offline/  plan, sweep: the planner library alone, no DDS (owned with planner/)
#   online/   up, request, echo, record: talk to the running processes over DDS
#   plot/     Python (Debian's /usr/bin/python3 with matplotlib) figures drawn from CSV
# exit_codes.hpp: the one exit-code table every subcommand applies.
add_library(retarget_cli_common INTERFACE)
target_include_directories(retarget_cli_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(retarget_cli_common INTERFACE CLI11::CLI11)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/offline/CMakeLists.txt)
  add_subdirectory(offline)
endif()
if(NOT RETARGET_UNIT_ONLY AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/online/CMakeLists.txt)
  add_subdirectory(online)
endif()
# security/: `retarget security` (DDS Security PKI: init, add-operator, permissions, revoke, check)
if(NOT RETARGET_UNIT_ONLY AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/security/CMakeLists.txt)
  add_subdirectory(security)
endif()

# `retarget`: the offline commands, linked without DDS; the DDS commands (dds_commands.hpp)
# are handed by exec to `retarget-dds`, built beside it (retarget_main.cpp).
add_executable(retarget retarget_main.cpp)
target_link_libraries(retarget PRIVATE CLI11::CLI11 retarget_cli_common retarget_config)
target_compile_definitions(retarget PRIVATE RETARGET_FRONT=1)
if(TARGET retarget_cli_offline)
  target_link_libraries(retarget PRIVATE retarget_cli_offline)
  target_compile_definitions(retarget PRIVATE RETARGET_HAVE_OFFLINE_COMMANDS=1)
endif()
if(TARGET retarget_cli_online)
  add_executable(retarget-dds retarget_main.cpp)
  target_link_libraries(retarget-dds PRIVATE CLI11::CLI11 retarget_cli_common retarget_cli_online)
  target_compile_definitions(retarget-dds PRIVATE RETARGET_HAVE_ONLINE_COMMANDS=1)
  if(TARGET retarget_cli_security)
    target_link_libraries(retarget-dds PRIVATE retarget_cli_security)
    target_compile_definitions(retarget-dds PRIVATE RETARGET_HAVE_SECURITY_COMMANDS=1)
  endif()
  # `retarget up` starts these; every DDS command of `retarget` runs retarget-dds.
  add_dependencies(retarget-dds plant_sim planner executor)
  add_dependencies(retarget retarget-dds)
endif()

if(BUILD_TESTING AND TARGET retarget_cli_online)
  # `retarget plot` on a recording made for the purpose (issue 13): the pointing-error panel
  # (log scale) and the re-plan and identification marks on every panel, read back from the
  # figure (--summary-json); a CSV without record's issue-13 columns still plots. Debian's
  # python3 with matplotlib, as `retarget plot` runs it.
  add_test(NAME tools.plot_loop COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/plot/plot_telemetry_test.py)
  set_tests_properties(tools.plot_loop PROPERTIES TIMEOUT 120
                       ENVIRONMENT "RETARGET_BIN=$<TARGET_FILE:retarget>")
  # `retarget` without Fast DDS, handing the DDS commands to retarget-dds (issue 8).
  add_test(NAME tools.front COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/front_test.sh $<TARGET_FILE:retarget>
                                    $<TARGET_FILE:retarget-dds>)
  set_tests_properties(tools.front PROPERTIES LABELS unit TIMEOUT 60)
  # The exit-code table of every subcommand, the `retarget` binary run as a child process.
  include(RetargetTesting)
  retarget_add_integration_test(tools.exit_codes
    SOURCES cli_exit_codes_test.cpp
    PROCESSES retarget
    TIMEOUT 180)
  # `retarget request` for several vehicles from one process (issue 10): a generated fleet of
  # 12, --all --wait completes all; a list with an unknown vehicle: that one rejected, exit 1.
  retarget_add_integration_test(tools.request_fleet
    SOURCES request_fleet_test.cpp
    LINK nlohmann_json::nlohmann_json
    PROCESSES retarget plant_sim planner executor
    TIMEOUT 300)
endif()
