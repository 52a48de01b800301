# DDS Security tests (issue 12). Each program makes its PKI once (`retarget security init`
# into a temp folder) and runs on a DDS domain of its own (UniqueDomainId); every process it
# starts is bounded by --duration and ended by pid. Intruders run as separate processes
# (retarget_security_probe), so they meet the system only over the network.
#   security.pki     init, the file checks and their messages (participant, processes, CLI)
#   security.system  secure system: nominal retarget; no credentials, operator commanding,
#                    another CA, expired permissions all refused
# RETARGET_SECURITY_TEST_WEAKEN=<mode> removes one protection so its test can be seen to fail
# (docs/SECURITY.md).
include(RetargetTesting)

add_executable(retarget_security_probe security_probe.cpp)
target_link_libraries(retarget_security_probe PRIVATE retarget_dds CLI11::CLI11)

retarget_add_integration_test(security.pki
  SOURCES pki_test.cpp
  LINK retarget_dds fastrtps
  PROCESSES retarget planner plant_sim
  TIMEOUT 180)

retarget_add_integration_test(security.system
  SOURCES system_test.cpp
  LINK retarget_dds
  PROCESSES retarget planner executor plant_sim retarget_security_probe
  TIMEOUT 300)
target_compile_definitions(security.system PRIVATE
  RETARGET_SECURITY_SCRIPT="${PROJECT_SOURCE_DIR}/tools/security/retarget-security.sh"
  RETARGET_SECURITY_TEMPLATES="${RETARGET_CONFIG_DIR}/security")
