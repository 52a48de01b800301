# The operator's command-line tool `retarget`.
#   offline/  plan, sweep: the planner library alone, no DDS (owned with planner/)
#   online/   up, request, echo, record: talk to the running processes over DDS
#   plot/     Python (Debian's /usr/bin/python3 with matplotlib) figures drawn from CSV
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/offline/CMakeLists.txt)
  add_subdirectory(offline)
endif()
if(NOT RETARGET_UNIT_ONLY AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/online/CMakeLists.txt)
  add_subdirectory(online)
endif()

add_executable(retarget retarget_main.cpp)
target_link_libraries(retarget PRIVATE CLI11::CLI11)
if(TARGET retarget_cli_offline)
  target_link_libraries(retarget PRIVATE retarget_cli_offline)
  target_compile_definitions(retarget PRIVATE RETARGET_HAVE_OFFLINE_COMMANDS=1)
endif()
if(TARGET retarget_cli_online)
  target_link_libraries(retarget PRIVATE retarget_cli_online)
  target_compile_definitions(retarget PRIVATE RETARGET_HAVE_ONLINE_COMMANDS=1)
  # `retarget up` starts these.
  add_dependencies(retarget plant_sim planner executor)
endif()
