# The installed system (issue 11): `cmake --install` of this build tree into a temporary
# prefix, then a nominal retarget run entirely from that prefix (no source or build tree on
# PATH, in the working directory, or compiled into the installed binaries).
include(RetargetTesting)
retarget_add_integration_test(install.relocated
  SOURCES install_test.cpp
  PROCESSES plant_sim planner executor retarget
  TIMEOUT 180)
target_compile_definitions(install.relocated PRIVATE
  RETARGET_BUILD_DIR="${CMAKE_BINARY_DIR}"
  RETARGET_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  RETARGET_CMAKE_COMMAND="${CMAKE_COMMAND}")

# `retarget up --only` (one role per host): two subsets make the system (issue 11).
retarget_add_integration_test(up.only
  SOURCES up_only_test.cpp
  PROCESSES plant_sim planner executor retarget
  TIMEOUT 120)
