# RetargetTesting.cmake: the convention for multi-process (integration) tests.
#
#   include(RetargetTesting)
#   retarget_add_integration_test(<name>
#       SOURCES   <test sources...>            # a GoogleTest program (gtest_main is linked)
#       [LINK      <libraries...>]             # e.g. retarget_dds retarget_config
#       [PROCESSES <executable targets...>]    # the processes the test starts
#       [TIMEOUT   <seconds>]                  # default 120; every test gets one
#       [LABELS    <extra labels...>])         # "integration" is always set
#
# Creates executable target <name> and CTest test <name> (label `integration`, TIMEOUT) that
# links GTest::gtest_main and retarget_test_support (tests/support: ChildProcess,
# UniqueDomainId, MakeTempDir). For every target P in PROCESSES it
#   - adds a build dependency, so `cmake --build . --target <name>` also builds P, and
#   - defines RETARGET_PROCESS_<P> = "$<TARGET_FILE:P>", the absolute build-tree path of P's
#     binary, with <P> upper-cased and non-alphanumerics turned into '_':
#       PROCESSES plant_sim planner   ->   RETARGET_PROCESS_PLANT_SIM, RETARGET_PROCESS_PLANNER
# It also defines RETARGET_TEST_NAME = "<name>" (pass it to UniqueDomainId()) and
# RETARGET_TEST_CONFIG_DIR = the source tree's config folder (pass it as --config).
#
# Rules every integration test follows (see tests/support/include/retarget/test/*.hpp):
#   - own DDS domain: UniqueDomainId(RETARGET_TEST_NAME), passed to each process as --domain-id;
#   - every process is a ChildProcess (posix_spawn, output captured to files) that the test
#     ends by pid (Stop(): SIGTERM then SIGKILL) and reaps; never by process name;
#   - every process also gets a --duration bound so nothing outlives a crashed test;
#   - on failure, print ChildProcess::Describe() (command line, exit status, output tails).

include_guard(GLOBAL)

function(retarget_add_integration_test name)
  cmake_parse_arguments(PARSE_ARGV 1 ARG "" "TIMEOUT" "SOURCES;LINK;PROCESSES;LABELS")
  if(ARG_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "retarget_add_integration_test(${name}): unexpected arguments '${ARG_UNPARSED_ARGUMENTS}'")
  endif()
  if(NOT ARG_SOURCES)
    message(FATAL_ERROR "retarget_add_integration_test(${name}): SOURCES is required")
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()

  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE retarget_test_support GTest::gtest_main ${ARG_LINK})
  target_compile_definitions(${name} PRIVATE
    RETARGET_TEST_NAME="${name}"
    RETARGET_TEST_CONFIG_DIR="${RETARGET_CONFIG_DIR}")
  foreach(process IN LISTS ARG_PROCESSES)
    string(TOUPPER "${process}" macro_suffix)
    string(MAKE_C_IDENTIFIER "${macro_suffix}" macro_suffix)
    target_compile_definitions(${name} PRIVATE RETARGET_PROCESS_${macro_suffix}="$<TARGET_FILE:${process}>")
    add_dependencies(${name} ${process})
  endforeach()

  set(labels integration ${ARG_LABELS})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES
    LABELS "${labels}"
    TIMEOUT ${ARG_TIMEOUT})
endfunction()
