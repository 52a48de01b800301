# Install rules, the build tree's share/ folder and the Debian package (issue 11).
#
#   <prefix>/bin/retarget                                the CLI
#   <prefix>/libexec/retarget/{plant_sim,planner,executor}
#   <prefix>/libexec/retarget/retarget-dds                the CLI's DDS commands (tools/dds_commands.hpp)
#   <prefix>/share/retarget/config/                      default config (copied from config/)
#   <prefix>/share/retarget/plot/                        matplotlib scripts of tools/plot/
#   <prefix>/share/retarget/security/                    retarget-security.sh (`retarget security`)
#   <prefix>/lib/systemd/system/retarget-<role>.service  one unit per role (packaging/systemd/)
#
# Every program finds share/retarget/ relative to its own executable
# (common/include/retarget/common/install_paths.hpp), so the prefix can be anything
# (`cmake --install build --prefix DIR`, or /usr in the package: `cpack -G DEB` in build/).
include(GNUInstallDirs)
# `cmake --install` and `cpack` need only the installed programs built, not every test and
# benchmark of `all` (build them first: cmake --build build --target retarget plant_sim planner executor).
set(CMAKE_SKIP_INSTALL_ALL_DEPENDENCY ON)

# The build tree gets the same share/retarget/ at its top, as links to the source tree, so a
# program run from build/<dir>/ finds config and scripts exactly as an installed one does.
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/share/retarget)
foreach(pair "config=config" "plot=tools/plot" "security=tools/security")
  string(REPLACE "=" ";" pair "${pair}")
  list(GET pair 0 link)
  list(GET pair 1 target)
  if(NOT EXISTS ${CMAKE_BINARY_DIR}/share/retarget/${link})
    file(CREATE_LINK ${CMAKE_SOURCE_DIR}/${target} ${CMAKE_BINARY_DIR}/share/retarget/${link} SYMBOLIC)
  endif()
endforeach()

if(RETARGET_UNIT_ONLY)
  return()
endif()

set(RETARGET_INSTALL_PROCESS_DIR ${CMAKE_INSTALL_LIBEXECDIR}/retarget)
install(TARGETS retarget RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS plant_sim planner executor retarget-dds RUNTIME DESTINATION ${RETARGET_INSTALL_PROCESS_DIR})
install(DIRECTORY ${CMAKE_SOURCE_DIR}/config/ DESTINATION ${CMAKE_INSTALL_DATADIR}/retarget/config)
install(PROGRAMS ${CMAKE_SOURCE_DIR}/tools/plot/plot_telemetry.py ${CMAKE_SOURCE_DIR}/tools/plot/paper_figures.py
        DESTINATION ${CMAKE_INSTALL_DATADIR}/retarget/plot)
install(FILES ${CMAKE_SOURCE_DIR}/README.md ${CMAKE_SOURCE_DIR}/docs/PROTOCOL.md ${CMAKE_SOURCE_DIR}/docs/SETTINGS.md
        ${CMAKE_SOURCE_DIR}/docs/SECURITY.md
        DESTINATION ${CMAKE_INSTALL_DOCDIR} OPTIONAL)
install(FILES ${CMAKE_SOURCE_DIR}/packaging/retarget.default DESTINATION ${CMAKE_INSTALL_DATADIR}/retarget)
# `retarget security` (DDS Security PKI, issue 12): its OpenSSL script; the templates are in config/security/.
install(PROGRAMS ${CMAKE_SOURCE_DIR}/tools/security/retarget-security.sh DESTINATION ${CMAKE_INSTALL_DATADIR}/retarget/security)

# systemd units: written at install time, so ExecStart names the prefix actually installed
# into (/usr in the package, DIR of --prefix DIR otherwise).
foreach(role plant_sim planner executor)
  install(CODE "
    set(retarget_unit_prefix \"\${CMAKE_INSTALL_PREFIX}\")
    set(RETARGET_ROLE ${role})
    set(RETARGET_PROCESS \"\${retarget_unit_prefix}/${RETARGET_INSTALL_PROCESS_DIR}/${role}\")
    set(RETARGET_CONFIG \"\${retarget_unit_prefix}/${CMAKE_INSTALL_DATADIR}/retarget/config\")
    configure_file(${CMAKE_SOURCE_DIR}/packaging/systemd/retarget-role.service.in
                   ${CMAKE_BINARY_DIR}/packaging/retarget-${role}.service @ONLY)
    file(INSTALL ${CMAKE_BINARY_DIR}/packaging/retarget-${role}.service
         DESTINATION \"\${retarget_unit_prefix}/lib/systemd/system\")
  ")
endforeach()

# ---- Debian package: cd build && cpack -G DEB -> retarget_<version>_<arch>.deb ----
set(CPACK_PACKAGE_NAME retarget)
set(CPACK_PACKAGE_VENDOR "retarget")
set(CPACK_PACKAGE_CONTACT "retarget maintainers <retarget@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "minimum-time retargeting of a multibody spacecraft over DDS (planner, executor, plant_sim, retarget CLI)")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
# Staged with DESTDIR, so CMAKE_INSTALL_PREFIX is /usr while installing (the units name /usr/...).
set(CPACK_SET_DESTDIR ON)
set(CPACK_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_STRIP_FILES ON)  # 60 MB -> a few MB: no debug information in the package
set(CPACK_DEBIAN_PACKAGE_SECTION science)
# Shared-library dependencies computed by dpkg-shlibdeps (libfastrtps2.9, libyaml-cpp0.7,
# libnlopt0, libsundials-cvode6, ...), plus what the programs run but do not link.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "python3, python3-numpy, python3-matplotlib, openssl")
# `fastdds discovery` (Discovery Server) and faketime are only needed for some setups.
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "fastdds-tools")
include(CPack)
