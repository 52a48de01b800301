# retarget_executor: the executor's algorithm (DDS-free), and the executor process.
add_library(retarget_executor src/executor.cpp)
target_include_directories(retarget_executor PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(retarget_executor PUBLIC retarget_core retarget_journal)

if(BUILD_TESTING)
  add_executable(retarget_executor_test tests/executor_test.cpp)
  target_link_libraries(retarget_executor_test PRIVATE retarget_executor GTest::gtest_main)
  add_test(NAME executor.algorithm COMMAND retarget_executor_test)
  set_tests_properties(executor.algorithm PROPERTIES LABELS unit TIMEOUT 60)
endif()

if(NOT RETARGET_UNIT_ONLY AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/node/CMakeLists.txt)
  add_subdirectory(node)
endif()
