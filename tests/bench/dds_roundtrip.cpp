#include "retarget/bench/dds_roundtrip.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <limits>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include "retarget/dds/participant.hpp"
#include "retarget/dds/process.hpp"
#include "retarget/dds/reader.hpp"
#include "retarget/dds/writer.hpp"
#include "retarget/test/child_process.hpp"

namespace retarget::bench {

namespace {

using Clock = std::chrono::steady_clock;

constexpr const char* kEchoFlag = "--dds-roundtrip-echo";
constexpr const char* kPingTopic = "retarget/bench/ping";
constexpr const char* kPongTopic = "retarget/bench/pong";

// A schedule shaped like a real plan of `segments` bang-bang arcs.
msg::TorqueSchedule MakePing(int segments) {
  msg::TorqueSchedule schedule;
  schedule.vehicle_id("sc-c");
  schedule.optimal(true);
  schedule.status(msg::PlanStatus::PLAN_OPTIMAL);
  schedule.reason("all necessary conditions verified");
  schedule.model(msg::Model::MODEL_C);
  schedule.target_angle_rad(1.5707963267948966);
  schedule.target_distance(std::numeric_limits<double>::infinity());
  schedule.final_time(2.0 * segments);
  std::vector<msg::TorqueSegment> list(static_cast<std::size_t>(segments));
  for (int i = 0; i < segments; ++i) {
    list[i].start_time(0.2 * i);
    list[i].end_time(0.2 * (i + 1));
    list[i].u1(i % 2 ? 1.0 : -1.0);
    list[i].u2(i < segments / 2 ? 1.0 : -1.0);
  }
  schedule.segments(list);
  schedule.u1_switch_times(std::vector<double>{0.6, 1.1, 1.7});
  schedule.u2_switch_times(std::vector<double>{1.0});
  schedule.predicted_final_state({1.5, 0.0, 0.3, 0.0});
  schedule.boundary_residual(1e-11);
  schedule.hamiltonian_max_abs(1e-10);
  schedule.solve_time_ms(3.2);
  return schedule;
}

dds::ParticipantOptions ParticipantFor(int domain_id, const std::string& profiles_file, const char* name) {
  dds::ParticipantOptions options;
  options.domain_id = domain_id;
  options.profiles_file = profiles_file;
  options.name = name;
  return options;
}

std::string Fixed(double value, int digits) {
  std::ostringstream text;
  text << std::fixed << std::setprecision(digits) << value;
  return text.str();
}

int RunEchoPeer(int domain_id, const std::string& profiles_file, double max_duration_s, pid_t parent_pid) {
  dds::InstallShutdownHandlers();
  dds::Participant participant(ParticipantFor(domain_id, profiles_file, "retarget_bench_dds_echo"));
  dds::ReaderOptions<msg::TorqueSchedule> ping_options;
  ping_options.topic_name = kPingTopic;
  dds::Reader<msg::TorqueSchedule> pings(participant, ping_options);
  dds::WriterOptions pong_options;
  pong_options.topic_name = kPongTopic;
  dds::Writer<msg::TorqueSchedule> pongs(participant, pong_options);
  std::cout << "echo ready" << std::endl;

  const auto stop_at = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(max_duration_s));
  while (!dds::ShutdownRequested() && Clock::now() < stop_at) {
    if (auto ping = pings.WaitFor(std::chrono::milliseconds(50))) {
      pongs.Write(*ping);
    }
    if (parent_pid > 0 && ::getppid() != parent_pid) break;  // orphaned: the bench is gone
  }
  return 0;
}

}  // namespace

LatencyStats Summarize(std::vector<double> samples_us) {
  LatencyStats stats;
  if (samples_us.empty()) return stats;
  std::sort(samples_us.begin(), samples_us.end());
  const std::size_t n = samples_us.size();
  stats.count = static_cast<int>(n);
  stats.min_us = samples_us.front();
  stats.max_us = samples_us.back();
  stats.median_us = n % 2 ? samples_us[n / 2] : 0.5 * (samples_us[n / 2 - 1] + samples_us[n / 2]);
  const std::size_t rank = static_cast<std::size_t>(std::ceil(0.99 * static_cast<double>(n)));
  stats.p99_us = samples_us[std::max<std::size_t>(rank, 1) - 1];
  stats.mean_us = std::accumulate(samples_us.begin(), samples_us.end(), 0.0) / static_cast<double>(n);
  return stats;
}

bool RoundTripOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& message) {
    if (error != nullptr) *error = message;
    return false;
  };
  if (domain_id < 0 || domain_id > dds::kMaxDomainId) {
    return fail("domain_id " + std::to_string(domain_id) + " is not in 0.." + std::to_string(dds::kMaxDomainId));
  }
  if (round_trips < 1) return fail("round_trips " + std::to_string(round_trips) + " must be >= 1");
  if (warmup < 0) return fail("warmup " + std::to_string(warmup) + " must be >= 0");
  if (segments < 1) return fail("segments " + std::to_string(segments) + " must be >= 1");
  if (!(round_trip_timeout_s > 0.0) || !std::isfinite(round_trip_timeout_s)) {
    return fail("round_trip_timeout_s must be a positive number of seconds");
  }
  if (!(match_timeout_s > 0.0) || !std::isfinite(match_timeout_s)) {
    return fail("match_timeout_s must be a positive number of seconds");
  }
  return true;
}

std::string RoundTripResult::BriefReport() const {
  std::ostringstream text;
  text << "DDS round trip between two processes: TorqueSchedule with " << segments << " segments ("
       << message_bytes << " bytes), RELIABLE schedule QoS, domain " << domain_id << "\n"
       << "  " << round_trip.count << " round trips, " << lost << " lost: median " << Fixed(round_trip.median_us, 1)
       << " us, p99 " << Fixed(round_trip.p99_us, 1) << " us (min " << Fixed(round_trip.min_us, 1) << ", mean "
       << Fixed(round_trip.mean_us, 1) << ", max " << Fixed(round_trip.max_us, 1) << ")";
  return text.str();
}

RoundTripResult RunDdsRoundTrip(const RoundTripOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw std::runtime_error("RunDdsRoundTrip: " + error);

  std::string executable = options.echo_executable;
  if (executable.empty()) {  // this very program; the resolved path reads better in ps and messages
    std::error_code error_code;
    const auto self = std::filesystem::read_symlink("/proc/self/exe", error_code);
    executable = error_code ? std::string("/proc/self/exe") : self.string();
  }
  std::vector<std::string> argv{executable, kEchoFlag, "--domain-id", std::to_string(options.domain_id),
                                "--parent-pid", std::to_string(::getpid()), "--max-duration-s", "600"};
  if (!options.profiles_file.empty()) {
    argv.push_back("--profiles");
    argv.push_back(options.profiles_file);
  }
  test::ChildProcessOptions child_options;
  child_options.name = "dds_roundtrip_echo";
  test::ChildProcess echo(argv, child_options);  // stopped by pid when this function returns

  dds::Participant participant(ParticipantFor(options.domain_id, options.profiles_file, "retarget_bench_dds_roundtrip"));
  dds::ReaderOptions<msg::TorqueSchedule> pong_options;
  pong_options.topic_name = kPongTopic;
  dds::Reader<msg::TorqueSchedule> pongs(participant, pong_options);
  dds::WriterOptions ping_options;
  ping_options.topic_name = kPingTopic;
  dds::Writer<msg::TorqueSchedule> pings(participant, ping_options);

  const auto match_timeout = std::chrono::duration<double>(options.match_timeout_s);
  if (!pings.WaitForReaders(1, match_timeout) || !pongs.WaitForWriters(1, match_timeout)) {
    throw std::runtime_error("RunDdsRoundTrip: the echo peer did not match within " +
                             Fixed(options.match_timeout_s, 1) + " s\n" + echo.Describe());
  }

  msg::TorqueSchedule ping = MakePing(options.segments);
  RoundTripResult result;
  result.segments = options.segments;
  result.domain_id = options.domain_id;
  result.message_bytes = msg::TorqueSchedule::getCdrSerializedSize(ping) + 4;  // + encapsulation
  std::vector<double> samples_us;
  samples_us.reserve(static_cast<std::size_t>(options.round_trips));
  const auto timeout = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options.round_trip_timeout_s));

  const int total = options.warmup + options.round_trips;
  for (int i = 0; i < total; ++i) {
    const unsigned long long id = static_cast<unsigned long long>(i) + 1;
    ping.request_id(id);
    ping.stamp_s(dds::WallClockSeconds());
    const auto sent = Clock::now();
    if (!pings.Write(ping)) throw std::runtime_error("RunDdsRoundTrip: DDS refused the ping");
    bool answered = false;
    while (!answered) {
      const auto left = sent + timeout - Clock::now();
      if (left <= Clock::duration::zero()) break;
      auto pong = pongs.WaitFor(left);
      if (pong && pong->request_id() == id) answered = true;  // anything else: a late answer, ignored
    }
    const auto received = Clock::now();
    if (i < options.warmup) continue;
    if (answered) {
      samples_us.push_back(std::chrono::duration<double, std::micro>(received - sent).count());
    } else {
      ++result.lost;
    }
  }
  result.round_trip = Summarize(std::move(samples_us));
  const test::ExitStatus status = echo.Stop(std::chrono::seconds(5));
  if (!status.Succeeded()) {
    std::cerr << "RunDdsRoundTrip: warning: the echo peer ended with " << status.ToString() << "\n";
  }
  return result;
}

std::optional<int> RunEchoPeerIfRequested(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], kEchoFlag) != 0) return std::nullopt;
  int domain_id = -1;
  std::string profiles_file;
  double max_duration_s = 300.0;
  pid_t parent_pid = 0;
  for (int i = 2; i < argc; ++i) {
    const std::string flag = argv[i];
    if (i + 1 >= argc) {
      std::cerr << "dds round-trip echo: " << flag << " needs a value\n";
      return 2;
    }
    const std::string value = argv[++i];
    try {
      if (flag == "--domain-id") {
        domain_id = std::stoi(value);
      } else if (flag == "--profiles") {
        profiles_file = value;
      } else if (flag == "--max-duration-s") {
        max_duration_s = std::stod(value);
      } else if (flag == "--parent-pid") {
        parent_pid = static_cast<pid_t>(std::stol(value));
      } else {
        std::cerr << "dds round-trip echo: unknown option " << flag << "\n";
        return 2;
      }
    } catch (const std::exception&) {
      std::cerr << "dds round-trip echo: bad value '" << value << "' for " << flag << "\n";
      return 2;
    }
  }
  if (domain_id < 0) {
    std::cerr << "dds round-trip echo: --domain-id is required\n";
    return 2;
  }
  try {
    return RunEchoPeer(domain_id, profiles_file, max_duration_s, parent_pid);
  } catch (const std::exception& error) {
    std::cerr << "dds round-trip echo: " << error.what() << "\n";
    return 1;
  }
}

}  // namespace retarget::bench
