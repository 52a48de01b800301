# retarget_config: fleet and settings files (yaml-cpp), DDS-free, used by every process.
add_library(retarget_config src/config.cpp)
target_include_directories(retarget_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(retarget_config PUBLIC retarget_core PRIVATE yaml-cpp)

if(BUILD_TESTING)
  add_executable(retarget_config_test tests/config_test.cpp)
  target_link_libraries(retarget_config_test PRIVATE retarget_config GTest::gtest_main)
  target_compile_definitions(retarget_config_test PRIVATE
    RETARGET_SOURCE_CONFIG_DIR="${RETARGET_CONFIG_DIR}")
  add_test(NAME common.config COMMAND retarget_config_test)
  set_tests_properties(common.config PROPERTIES LABELS unit TIMEOUT 60)
endif()

# retarget_dds: Fast DDS participant, typed readers and writers, process helpers.
if(NOT RETARGET_UNIT_ONLY AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/dds/CMakeLists.txt)
  add_subdirectory(dds)
endif()
