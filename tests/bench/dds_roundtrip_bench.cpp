// retarget_bench_dds_roundtrip: a bare DDS round trip between two processes (this program
// and itself, spawned as the echo peer and ended by pid), printing the median and 99th
// percentile in microseconds. A benchmark, not a test: it asserts nothing about speed.
//
//   retarget_bench_dds_roundtrip [--round-trips N] [--warmup W] [--segments S]
//                                [--domain-id D] [--config DIR] [--json]
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "retarget/bench/dds_roundtrip.hpp"
#include "retarget/dds/participant.hpp"
#include "retarget/test/domain_id.hpp"

int main(int argc, char** argv) {
  if (auto exit_code = retarget::bench::RunEchoPeerIfRequested(argc, argv)) return *exit_code;

  CLI::App app{"Bare DDS round trip of a TorqueSchedule between two processes (median, p99)"};
  retarget::bench::RoundTripOptions options;
  int domain_id = -1;
  std::string config_dir = retarget::dds::DefaultConfigDir();
  bool json = false;
  app.add_option("--round-trips", options.round_trips, "measured round trips")->check(CLI::Range(1, 100000000));
  app.add_option("--warmup", options.warmup, "round trips before measuring")->check(CLI::Range(0, 100000000));
  app.add_option("--segments", options.segments, "segments per TorqueSchedule (10 = a typical plan)")
      ->check(CLI::Range(1, 100000));
  app.add_option("--domain-id", domain_id, "DDS domain (default: a free one, see UniqueDomainId)")
      ->check(CLI::Range(0, retarget::dds::kMaxDomainId));
  app.add_option("--config", config_dir, "folder holding dds_profiles.xml");
  app.add_flag("--json", json, "print one JSON object instead of the report");
  CLI11_PARSE(app, argc, argv);

  try {
    options.domain_id = domain_id >= 0 ? domain_id : retarget::test::UniqueDomainId("retarget_bench_dds_roundtrip");
    options.profiles_file = retarget::dds::ProfilesFileIn(config_dir);
    const retarget::bench::RoundTripResult result = retarget::bench::RunDdsRoundTrip(options);
    if (json) {
      nlohmann::json out = {{"round_trips", result.round_trip.count}, {"lost", result.lost},
                            {"segments", result.segments},           {"message_bytes", result.message_bytes},
                            {"median_us", result.round_trip.median_us}, {"p99_us", result.round_trip.p99_us},
                            {"min_us", result.round_trip.min_us},     {"mean_us", result.round_trip.mean_us},
                            {"max_us", result.round_trip.max_us},     {"domain_id", result.domain_id}};
      std::cout << out.dump() << "\n";
    } else {
      std::cout << result.BriefReport() << "\n";
    }
    return result.lost == 0 ? 0 : 1;
  } catch (const std::exception& error) {
    std::cerr << "retarget_bench_dds_roundtrip: " << error.what() << "\n";
    return 1;
  }
}
