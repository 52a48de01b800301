# retarget_dds: the DDS plumbing every process uses (Fast DDS 2.9).
#   retarget/dds/topics.hpp          topic names, profile names, TopicTraits<message type>
#   retarget/dds/participant.hpp     Participant: domain id, QoS profiles file, topics
#   retarget/dds/writer.hpp          Writer<T>
#   retarget/dds/reader.hpp          Reader<T>: listener thread only enqueues; Take/WaitFor
#   retarget/dds/blocking_queue.hpp  BlockingQueue<T>
#   retarget/dds/process.hpp         SIGINT/SIGTERM shutdown flag, wall clock, enum names
#   retarget/dds/security.hpp        DDS Security: the files of a `retarget security init` folder, checked
# QoS: config/dds_profiles.xml (default folder: share/retarget/config near the executable, retarget/common/install_paths.hpp).
add_library(retarget_dds STATIC
  src/participant.cpp
  src/endpoints.cpp
  src/process.cpp
  src/security.cpp)
target_include_directories(retarget_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(retarget_dds PUBLIC retarget_idl retarget_core retarget_config retarget_journal retarget_log fastrtps fastcdr Threads::Threads)
# The security files are checked with OpenSSL (the library Fast DDS's security plugins use).
find_package(OpenSSL REQUIRED)
target_link_libraries(retarget_dds PRIVATE OpenSSL::Crypto)

if(BUILD_TESTING)
  # In-process tests (label unit): one process, its own domain.
  add_executable(retarget_dds_process_test tests/process_test.cpp)
  target_link_libraries(retarget_dds_process_test PRIVATE retarget_dds GTest::gtest_main)
  add_test(NAME common.dds.process COMMAND retarget_dds_process_test)
  set_tests_properties(common.dds.process PROPERTIES LABELS unit TIMEOUT 60)

  add_executable(retarget_dds_bounds_test tests/bounds_test.cpp)
  target_link_libraries(retarget_dds_bounds_test PRIVATE retarget_dds GTest::gtest_main)
  add_test(NAME common.dds.bounds COMMAND retarget_dds_bounds_test)
  set_tests_properties(common.dds.bounds PROPERTIES LABELS unit TIMEOUT 60)

  # A raw writer sends the malformed payloads tests/fuzz found; the reading process survives.
  add_executable(retarget_dds_malformed_test tests/malformed_sample_test.cpp)
  target_link_libraries(retarget_dds_malformed_test PRIVATE retarget_dds retarget_test_support GTest::gtest_main)
  target_compile_definitions(retarget_dds_malformed_test PRIVATE RETARGET_TEST_NAME="common.dds.malformed"
    RETARGET_FUZZ_CORPUS_DIR="${CMAKE_SOURCE_DIR}/tests/fuzz/corpus")
  add_test(NAME common.dds.malformed COMMAND retarget_dds_malformed_test)
  set_tests_properties(common.dds.malformed PROPERTIES LABELS unit TIMEOUT 60)

  # Kept apart from participant_test so that no test provoking Fast DDS errors runs first.
  add_executable(retarget_dds_profiles_test tests/profiles_test.cpp)
  target_link_libraries(retarget_dds_profiles_test PRIVATE retarget_dds retarget_test_support GTest::gtest_main)
  target_compile_definitions(retarget_dds_profiles_test PRIVATE RETARGET_TEST_NAME="common.dds.profiles")
  add_test(NAME common.dds.profiles COMMAND retarget_dds_profiles_test)
  set_tests_properties(common.dds.profiles PROPERTIES LABELS unit TIMEOUT 60)

  add_executable(retarget_dds_participant_test tests/participant_test.cpp)
  target_link_libraries(retarget_dds_participant_test PRIVATE retarget_dds retarget_test_support GTest::gtest_main)
  target_compile_definitions(retarget_dds_participant_test PRIVATE RETARGET_TEST_NAME="common.dds.participant")
  add_test(NAME common.dds.participant COMMAND retarget_dds_participant_test)
  set_tests_properties(common.dds.participant PROPERTIES LABELS unit TIMEOUT 60)

  # Cross-process test (label integration): a probe process writes/reads, the test is the peer.
  add_executable(retarget_dds_probe tests/dds_probe.cpp)
  target_link_libraries(retarget_dds_probe PRIVATE retarget_dds CLI11::CLI11)

  include(RetargetTesting)
  retarget_add_integration_test(common.dds.multiprocess
    SOURCES tests/multiprocess_test.cpp
    LINK retarget_dds
    PROCESSES retarget_dds_probe
    TIMEOUT 120)
endif()
