# retarget_test_support: what multi-process tests share (POSIX only, no DDS, no gtest):
#   retarget/test/child_process.hpp  ChildProcess: posix_spawn, output to files, Stop() by pid
#   retarget/test/domain_id.hpp      UniqueDomainId(): a DDS domain no concurrent test holds
#   retarget/test/files.hpp          MakeTempDir(), ReadFile(), LastLines()
# Integration tests use it through retarget_add_integration_test() (cmake/RetargetTesting.cmake).
add_library(retarget_test_support STATIC
  src/child_process.cpp
  src/domain_id.cpp
  src/files.cpp)
target_include_directories(retarget_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(retarget_test_support PUBLIC Threads::Threads)

if(BUILD_TESTING)
  add_executable(retarget_test_support_test tests/child_process_test.cpp)
  target_link_libraries(retarget_test_support_test PRIVATE retarget_test_support GTest::gtest_main)
  add_test(NAME tests.support COMMAND retarget_test_support_test)
  set_tests_properties(tests.support PROPERTIES LABELS unit TIMEOUT 60)
endif()
