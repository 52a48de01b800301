# Benchmarks of the DDS layer (programs that print figures; never timed tests).
#
# retarget_dds_roundtrip (library): RunDdsRoundTrip() + RunEchoPeerIfRequested(), so the
#   end-to-end latency bench of issue 4 can measure the bare DDS round trip in the same run:
#   link it, call RunEchoPeerIfRequested(argc, argv) first in main(), then RunDdsRoundTrip().
# retarget_bench_dds_roundtrip (program): the same, stand-alone.
#   Run:  <build>/tests/bench/retarget_bench_dds_roundtrip [--round-trips 1000] [--segments 10] [--json]
add_library(retarget_dds_roundtrip STATIC dds_roundtrip.cpp)
target_include_directories(retarget_dds_roundtrip PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(retarget_dds_roundtrip PUBLIC retarget_dds PRIVATE retarget_test_support)

add_executable(retarget_bench_dds_roundtrip dds_roundtrip_bench.cpp)
target_link_libraries(retarget_bench_dds_roundtrip PRIVATE
  retarget_dds_roundtrip retarget_test_support CLI11::CLI11 nlohmann_json::nlohmann_json)

# retarget_bench_e2e_latency (program): the latency a user sees (issue 4) beside the bare
# DDS round trip, in one run. Starts planner and plant_sim as children.
#   Run:  <build>/tests/bench/retarget_bench_e2e_latency [--requests 200] [--commands 200] [--kills 15]
add_executable(retarget_bench_e2e_latency e2e_latency_bench.cpp)
target_link_libraries(retarget_bench_e2e_latency PRIVATE
  retarget_dds_roundtrip retarget_test_support retarget_dds CLI11::CLI11)
target_compile_definitions(retarget_bench_e2e_latency PRIVATE
  RETARGET_PROCESS_PLANNER="$<TARGET_FILE:planner>"
  RETARGET_PROCESS_EXECUTOR="$<TARGET_FILE:executor>"
  RETARGET_PROCESS_PLANT_SIM="$<TARGET_FILE:plant_sim>")
add_dependencies(retarget_bench_e2e_latency planner executor plant_sim)

# retarget_bench_soak (program, issue 7): 1,000 sequential retargets on sc-c and sc-d with
# plant_sim, planner and executor as children (private config copy, plant sped up), RSS of each
# process sampled every 50 requests and its growth after warm-up, every final state checked.
#   Run:  <build>/tests/bench/retarget_bench_soak [--requests 1000] [--quick] [--real-time-factor 5]
add_executable(retarget_bench_soak soak_bench.cpp)
target_link_libraries(retarget_bench_soak PRIVATE retarget_test_support retarget_dds CLI11::CLI11)
target_compile_definitions(retarget_bench_soak PRIVATE
  RETARGET_TEST_CONFIG_DIR="${RETARGET_CONFIG_DIR}"
  RETARGET_PROCESS_PLANNER="$<TARGET_FILE:planner>"
  RETARGET_PROCESS_EXECUTOR="$<TARGET_FILE:executor>"
  RETARGET_PROCESS_PLANT_SIM="$<TARGET_FILE:plant_sim>")
add_dependencies(retarget_bench_soak planner executor plant_sim)

# retarget_bench_security (program, issue 12): DDS Security off and on in the same run:
# request -> schedule minus solve time, command -> telemetry (20 Hz and 1000 Hz), the plant's
# throughput with 100 vehicles, the shipped rate with 100 vehicles and three subscribers (late
# samples, share received), start -> matched; ratios on/off. Makes its PKI with `retarget
# security init` in a temp folder; --governance FILE compares another governance.
#   Run:  <build>/tests/bench/retarget_bench_security [--requests 100] [--commands 100] [--rounds 2]
add_executable(retarget_bench_security security_bench.cpp)
target_link_libraries(retarget_bench_security PRIVATE
  retarget_dds_roundtrip retarget_test_support retarget_dds CLI11::CLI11)  # LatencyStats, Summarize
target_compile_definitions(retarget_bench_security PRIVATE
  RETARGET_TEST_CONFIG_DIR="${RETARGET_CONFIG_DIR}"
  RETARGET_PROCESS_RETARGET="$<TARGET_FILE:retarget>"
  RETARGET_PROCESS_PLANNER="$<TARGET_FILE:planner>"
  RETARGET_PROCESS_PLANT_SIM="$<TARGET_FILE:plant_sim>")
add_dependencies(retarget_bench_security retarget planner plant_sim)

# retarget_bench_netns_latency (program, issue 11): request -> completed over the namespace
# network of netns.multihost (retarget_netns_lab), unimpaired and with 10 % loss per host and
# 20 ms +- 5 ms delay on every link (tc netem, or retarget_netns_delay_hub), beside the bare DDS
# round trip between two of its hosts, alternating in rounds. Needs root (else prints why, exit 0).
#   Run:  <build>/tests/bench/retarget_bench_netns_latency [--requests 8] [--rounds 2] [--plant-sim PATH]
add_executable(retarget_bench_netns_latency netns_latency_bench.cpp)
target_link_libraries(retarget_bench_netns_latency PRIVATE
  retarget_dds_roundtrip retarget_netns_lab retarget_test_support retarget_dds CLI11::CLI11)
target_compile_definitions(retarget_bench_netns_latency PRIVATE
  RETARGET_TEST_CONFIG_DIR="${RETARGET_CONFIG_DIR}"
  RETARGET_PROCESS_PLANNER="$<TARGET_FILE:planner>"
  RETARGET_PROCESS_EXECUTOR="$<TARGET_FILE:executor>"
  RETARGET_PROCESS_PLANT_SIM="$<TARGET_FILE:plant_sim>"
  RETARGET_PROCESS_DELAY_HUB="$<TARGET_FILE:retarget_netns_delay_hub>")
add_dependencies(retarget_bench_netns_latency planner executor plant_sim retarget_netns_delay_hub)
