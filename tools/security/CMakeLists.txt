# retarget_cli_security: `retarget security` (init, add-operator, permissions, revoke, check).
# The PKI is made by retarget-security.sh (OpenSSL) from the templates of config/security/;
# `check` is retarget::dds::CheckSecurityFiles, the check each participant makes.
add_library(retarget_cli_security security_command.cpp)
target_include_directories(retarget_cli_security PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(retarget_cli_security PUBLIC CLI11::CLI11 retarget_cli_common PRIVATE retarget_dds)
target_compile_definitions(retarget_cli_security PRIVATE
  RETARGET_SECURITY_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/retarget-security.sh"
  RETARGET_SECURITY_TEMPLATES="${RETARGET_CONFIG_DIR}/security")
