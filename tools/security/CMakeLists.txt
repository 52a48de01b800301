# retarget_cli_security: `retarget security` (init, add-operator, permissions, revoke, check).
# The PKI is made by retarget-security.sh (OpenSSL) from the templates of config/security/;
# `check` is retarget::dds::CheckSecurityFiles, the check each participant makes. Both are
# found relative to the executable (retarget/common/install_paths.hpp): the script as
# share/retarget/security/retarget-security.sh, the templates as share/retarget/config/security/
# (cmake/RetargetInstall.cmake installs them and links them into the build tree's share/).
add_library(retarget_cli_security security_command.cpp)
target_include_directories(retarget_cli_security PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(retarget_cli_security PUBLIC CLI11::CLI11 retarget_cli_common PRIVATE retarget_dds retarget_config)
