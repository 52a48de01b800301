# retarget_config: fleet and settings files (yaml-cpp), DDS-free, used by every process.
# Every setting of every process is declared once, in src/declared_settings.cpp.
# src/install_paths.cpp: config and data found relative to the executable (relocatable install).
add_library(retarget_config src/config.cpp src/settings_scheme.cpp src/declared_settings.cpp src/install_paths.cpp)
target_include_directories(retarget_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(retarget_config PUBLIC retarget_core PRIVATE yaml-cpp)

# Prints docs/SETTINGS.md from the declarations.
add_executable(retarget_settings_reference tools/settings_reference.cpp)
target_link_libraries(retarget_settings_reference PRIVATE retarget_config)

# retarget_log: the processes' log (spdlog): timestamp, level, process name; --log-level.
add_library(retarget_log src/log.cpp)
target_include_directories(retarget_log PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(retarget_log PUBLIC spdlog::spdlog)

# retarget_journal: the durable journal of the planner and the executor (docs/PROTOCOL.md).
add_library(retarget_journal src/journal.cpp)
target_include_directories(retarget_journal PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)

if(BUILD_TESTING)
  add_executable(retarget_journal_test tests/journal_test.cpp)
  target_link_libraries(retarget_journal_test PRIVATE retarget_journal GTest::gtest_main)
  add_test(NAME common.journal COMMAND retarget_journal_test)
  set_tests_properties(common.journal PROPERTIES LABELS unit TIMEOUT 60)

  add_executable(retarget_config_test tests/config_test.cpp)
  target_link_libraries(retarget_config_test PRIVATE retarget_config GTest::gtest_main GTest::gmock)
  target_compile_definitions(retarget_config_test PRIVATE
    RETARGET_SOURCE_CONFIG_DIR="${RETARGET_CONFIG_DIR}")
  add_test(NAME common.config COMMAND retarget_config_test)
  set_tests_properties(common.config PROPERTIES LABELS unit TIMEOUT 60)

  add_executable(retarget_declared_settings_test tests/declared_settings_test.cpp)
  target_link_libraries(retarget_declared_settings_test PRIVATE retarget_config yaml-cpp GTest::gtest_main GTest::gmock)
  target_compile_definitions(retarget_declared_settings_test PRIVATE
    RETARGET_SOURCE_CONFIG_DIR="${RETARGET_CONFIG_DIR}"
    RETARGET_SETTINGS_DOC="${CMAKE_SOURCE_DIR}/docs/SETTINGS.md")
  add_test(NAME common.declared_settings COMMAND retarget_declared_settings_test)
  set_tests_properties(common.declared_settings PROPERTIES LABELS unit TIMEOUT 60)
endif()

# retarget_dds: Fast DDS participant, typed readers and writers, process helpers.
if(NOT RETARGET_UNIT_ONLY AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/dds/CMakeLists.txt)
  add_subdirectory(dds)
endif()
