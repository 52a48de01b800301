#pragma once

/// @file
/// A bare DDS round trip between two processes, the baseline beside the end-to-end latency
/// of issue 4: a TorqueSchedule the size of a typical plan (10 segments) goes to an echo peer
/// process and back, N times, over the RELIABLE schedule QoS of config/dds_profiles.xml, through
/// the same Writer<T>/Reader<T> path the nodes use (listener thread enqueues, the node's own
/// thread takes and answers). Topics "retarget/bench/ping" and "retarget/bench/pong".
///
/// Embedding it in another benchmark program:
/// @code
///   int main(int argc, char** argv) {
///     if (auto code = retarget::bench::RunEchoPeerIfRequested(argc, argv)) return *code;  // first!
///     ...
///     retarget::bench::RoundTripOptions options;
///     options.domain_id = domain;       // any domain no one else uses during the run
///     const auto result = retarget::bench::RunDdsRoundTrip(options);  // spawns this program as the peer
///     std::cout << result.BriefReport() << "\n";
///   }
/// @endcode

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace retarget::bench {

/// Latency figures of a set of samples, microseconds.
struct LatencyStats {
  int count = 0;
  double median_us = 0.0;
  double p99_us = 0.0;  ///< nearest-rank 99th percentile
  double min_us = 0.0;
  double max_us = 0.0;
  double mean_us = 0.0;
};

/// Median, nearest-rank 99th percentile, min, max and mean; all zero for no samples.
LatencyStats Summarize(std::vector<double> samples_us);

/// How to run the round trip. Every field has a default.
struct RoundTripOptions {
  /// DDS domain of the run, 0..232; the echo peer joins it too.
  int domain_id = 0;
  /// Fast DDS profiles file; empty: the default config folder's dds_profiles.xml.
  std::string profiles_file;
  /// Program started as the echo peer with "--dds-roundtrip-echo ..."; it must call
  /// RunEchoPeerIfRequested() first in main. Empty: this very program (/proc/self/exe).
  std::string echo_executable;
  /// Measured round trips (more: steadier p99, longer run).
  int round_trips = 1000;
  /// Round trips done first and not measured (discovery, allocation, caches).
  int warmup = 50;
  /// Segments in each schedule; 10 is a typical plan.
  int segments = 10;
  /// Give up on one round trip after this long (counted as lost), seconds.
  double round_trip_timeout_s = 2.0;
  /// Give up if the peer has not matched after this long, seconds.
  double match_timeout_s = 20.0;

  /// False, with a message naming the field, if a value is out of range.
  bool IsValid(std::string* error) const;
};

/// What one run measured.
struct RoundTripResult {
  LatencyStats round_trip;        ///< measured round trips (lost ones excluded)
  int lost = 0;                   ///< round trips without an answer within the timeout
  std::size_t message_bytes = 0;  ///< serialized size of one schedule, CDR + encapsulation
  int segments = 0;
  int domain_id = 0;
  /// Two lines: what was measured and the figures.
  std::string BriefReport() const;
};

/// Spawns the echo peer (by pid, always stopped and reaped), waits for it to match, runs the
/// round trips and returns the figures.
/// @throws std::runtime_error if the options are invalid, the peer cannot be started, or it
///         does not match within match_timeout_s (the message includes the peer's output).
RoundTripResult RunDdsRoundTrip(const RoundTripOptions& options);

/// If argv[1] is "--dds-roundtrip-echo", runs the echo peer and returns its exit code;
/// otherwise returns nothing and the program goes on. Peer arguments:
///   --dds-roundtrip-echo --domain-id N [--profiles FILE] [--max-duration-s S] [--parent-pid P]
/// The peer exits on SIGTERM/SIGINT, after S seconds (default 300), or when process P is gone.
std::optional<int> RunEchoPeerIfRequested(int argc, char** argv);

}  // namespace retarget::bench
