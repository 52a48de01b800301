// The latency a user sees, measured in one run beside a bare DDS round trip:
//   1. request sent -> schedule received, minus the planner's solve time (planner process);
//   2. torque command sent -> first telemetry that reflects it (plant_sim process), at the
//      shipped telemetry rate and at a high rate that leaves mostly the transport;
//   3. a bare DDS round trip of a schedule-sized message between two processes;
//   4. plant_sim killed (SIGKILL) mid-manoeuvre -> the executor's `aborted` status received
//      (its telemetry watchdog, telemetry_timeout_s in executor.yaml), over --kills manoeuvres.
// Processes are started as children on a domain of their own and stopped by pid.
//
//   retarget_bench_e2e_latency [--requests 200] [--commands 200] [--round-trips 1000] [--kills 15]
#include "retarget/bench/dds_roundtrip.hpp"
#include "retarget/dds/participant.hpp"
#include "retarget/dds/process.hpp"
#include "retarget/dds/reader.hpp"
#include "retarget/dds/writer.hpp"
#include "retarget/test/child_process.hpp"
#include "retarget/test/domain_id.hpp"
#include "retarget/test/files.hpp"

#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>
#include <thread>

namespace {

using Clock = std::chrono::steady_clock;
using retarget::bench::LatencyStats;
using retarget::bench::Summarize;
namespace msg = retarget::msg;
namespace rdds = retarget::dds;  // Fast DDS declares a global ::dds

void Print(const char* what, const LatencyStats& s) {
  std::printf("%-58s n=%4d  median %9.1f us  p99 %9.1f us  (min %.1f, max %.1f)\n", what, s.count, s.median_us,
              s.p99_us, s.min_us, s.max_us);
}

retarget::test::ChildProcess Start(const std::string& name, const std::string& binary, int domain,
                                   std::vector<std::string> extra = {}) {
  std::vector<std::string> argv = {binary, "--domain-id", std::to_string(domain), "--duration", "600"};
  for (auto& e : extra) argv.push_back(e);
  retarget::test::ChildProcess child(argv);
  if (!child.WaitForStdout(name + ": ready", std::chrono::seconds(30))) {
    throw std::runtime_error(name + " did not become ready:\n" + child.Describe());
  }
  return child;
}

// Request -> schedule, minus solve time, for `count` requests from rest to varied targets.
void MeasurePlanner(rdds::Participant& participant, int count, LatencyStats* latency, LatencyStats* solve) {
  rdds::Writer<msg::RetargetRequest> requests(participant);
  rdds::ReaderOptions<msg::TorqueSchedule> options;
  std::mutex mutex;
  std::map<std::uint64_t, Clock::time_point> received;
  std::map<std::uint64_t, double> solve_ms;
  options.receive_durable_history = false;
  options.on_sample = [&](const msg::TorqueSchedule& s) {
    const auto now = Clock::now();
    std::lock_guard<std::mutex> lock(mutex);
    received[s.request_id()] = now;
    solve_ms[s.request_id()] = s.solve_time_ms();
  };
  rdds::Reader<msg::TorqueSchedule> schedules(participant, options);
  requests.WaitForReaders(1, std::chrono::seconds(20));
  schedules.WaitForWriters(1, std::chrono::seconds(20));
  std::vector<double> latencies, solves;
  const char* vehicles[] = {"sc-c", "sc-d"};
  for (int i = 0; i < count; ++i) {
    msg::RetargetRequest r;
    r.vehicle_id(vehicles[i % 2]);
    r.request_id(static_cast<std::uint64_t>(i + 1));
    r.stamp_s(rdds::WallClockSeconds());
    r.target_angle_rad((10.0 + (i * 37) % 170) * 3.14159265358979323846 / 180.0);
    r.target_distance(100.0);
    r.initial_state(msg::InitialState::FROM_REST);
    const auto sent = Clock::now();
    requests.Write(r);
    const auto until = sent + std::chrono::seconds(10);
    bool got = false;
    while (!got && Clock::now() < until) {
      {
        std::lock_guard<std::mutex> lock(mutex);
        const auto it = received.find(r.request_id());
        if (it != received.end()) {
          got = true;
          const double total_us = std::chrono::duration<double, std::micro>(it->second - sent).count();
          latencies.push_back(total_us - solve_ms[r.request_id()] * 1e3);
          solves.push_back(solve_ms[r.request_id()] * 1e3);
        }
      }
      if (!got) std::this_thread::sleep_for(std::chrono::microseconds(50));
    }
    if (!got) std::fprintf(stderr, "request %d: no schedule within 10 s\n", i + 1);
  }
  *latency = Summarize(latencies);
  *solve = Summarize(solves);
}

// Command -> first telemetry showing it as the active command.
LatencyStats MeasurePlant(rdds::Participant& participant, int count, std::uint64_t first_id) {
  rdds::Writer<msg::TorqueCommand> commands(participant);
  std::mutex mutex;
  std::map<std::uint64_t, Clock::time_point> first_seen;
  rdds::ReaderOptions<msg::Telemetry> options;
  options.vehicle_ids = {"sc-a"};
  options.on_sample = [&](const msg::Telemetry& t) {
    const auto now = Clock::now();
    std::lock_guard<std::mutex> lock(mutex);
    first_seen.emplace(t.active_command_id(), now);
  };
  rdds::Reader<msg::Telemetry> telemetry(participant, options);
  commands.WaitForReaders(1, std::chrono::seconds(20));
  telemetry.WaitForWriters(1, std::chrono::seconds(20));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  std::vector<double> latencies;
  for (int i = 0; i < count; ++i) {
    msg::TorqueCommand c;
    c.vehicle_id("sc-a");
    c.command_id(first_id + static_cast<std::uint64_t>(i));
    c.stamp_s(rdds::WallClockSeconds());
    c.hold(true);  // zero torque now: the vehicle stays at rest, the command is still applied
    const auto sent = Clock::now();
    commands.Write(c);
    const auto until = sent + std::chrono::seconds(5);
    bool got = false;
    while (!got && Clock::now() < until) {
      {
        std::lock_guard<std::mutex> lock(mutex);
        const auto it = first_seen.find(c.command_id());
        if (it != first_seen.end()) {
          got = true;
          latencies.push_back(std::chrono::duration<double, std::micro>(it->second - sent).count());
        }
      }
      if (!got) std::this_thread::sleep_for(std::chrono::microseconds(50));
    }
    if (!got) std::fprintf(stderr, "command %llu: not reflected within 5 s\n", static_cast<unsigned long long>(c.command_id()));
    // Decorrelate from the telemetry phase.
    std::this_thread::sleep_for(std::chrono::microseconds(3000 + (i * 7919) % 20000));
  }
  return Summarize(latencies);
}

// Kill -> abort: each round starts a plant, retargets sc-c to 120 deg, kills the plant 0.5 s
// into the manoeuvre and times the executor's `aborted` status from the kill.
LatencyStats MeasureWatchdog(rdds::Participant& participant, int domain, int kills, const std::string& state_dir,
                             int* unexpected) {
  rdds::Writer<msg::RetargetRequest> requests(participant);
  std::mutex mutex;
  std::map<std::uint64_t, std::map<msg::RetargetState, Clock::time_point>> seen;
  std::map<std::uint64_t, std::string> abort_reason, last_status;
  rdds::ReaderOptions<msg::RetargetStatus> options;
  options.receive_durable_history = false;
  options.vehicle_ids = {"sc-c"};
  options.on_sample = [&](const msg::RetargetStatus& s) {
    const auto now = Clock::now();
    std::lock_guard<std::mutex> lock(mutex);
    seen[s.request_id()].emplace(s.state(), now);
    last_status[s.request_id()] = std::to_string(static_cast<int>(s.state())) + " " + s.reason().to_string();
    if (s.state() == msg::RetargetState::ABORTED) abort_reason[s.request_id()] = s.reason().to_string();
  };
  rdds::Reader<msg::RetargetStatus> statuses(participant, options);
  int telemetry_samples = 0;
  rdds::ReaderOptions<msg::Telemetry> telemetry_options;
  telemetry_options.vehicle_ids = {"sc-c"};
  telemetry_options.on_sample = [&](const msg::Telemetry&) {
    std::lock_guard<std::mutex> lock(mutex);
    ++telemetry_samples;
  };
  rdds::Reader<msg::Telemetry> telemetry(participant, telemetry_options);
  auto planner = Start("planner", RETARGET_PROCESS_PLANNER, domain, {"--state-dir", state_dir + "/planner"});
  auto executor = Start("executor", RETARGET_PROCESS_EXECUTOR, domain, {"--state-dir", state_dir + "/executor"});
  requests.WaitForReaders(1, std::chrono::seconds(20));
  auto wait_for = [&](std::uint64_t id, msg::RetargetState state, std::chrono::seconds limit) {
    const auto until = Clock::now() + limit;
    while (Clock::now() < until) {
      {
        std::lock_guard<std::mutex> lock(mutex);
        const auto it = seen.find(id);
        if (it != seen.end() && it->second.count(state)) return std::optional<Clock::time_point>(it->second[state]);
      }
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    return std::optional<Clock::time_point>();
  };
  std::vector<double> latencies;
  const std::uint64_t base = static_cast<std::uint64_t>(rdds::WallClockSeconds()) * 1000;
  for (int i = 0; i < kills; ++i) {
    auto plant = Start("plant_sim", RETARGET_PROCESS_PLANT_SIM, domain);
    // A request only once the new plant's telemetry flows (here, so most likely to the planner
    // and the executor too): the planner would otherwise judge "from rest" on the killed
    // plant's last sample, and the executor would wait for its first sample.
    {
      std::unique_lock<std::mutex> lock(mutex);
      const int before = telemetry_samples;
      lock.unlock();
      const auto until = Clock::now() + std::chrono::seconds(10);
      while (Clock::now() < until) {
        lock.lock();
        const bool flowing = telemetry_samples >= before + 10;
        lock.unlock();
        if (flowing) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    }
    msg::RetargetRequest r;
    r.vehicle_id("sc-c");
    r.request_id(base + static_cast<std::uint64_t>(i));
    r.stamp_s(rdds::WallClockSeconds());
    r.target_angle_rad(120.0 * 3.14159265358979323846 / 180.0);
    r.target_distance(100.0);
    r.initial_state(msg::InitialState::FROM_REST);
    requests.Write(r);
    if (!wait_for(r.request_id(), msg::RetargetState::EXECUTING, std::chrono::seconds(20))) {
      std::lock_guard<std::mutex> lock(mutex);
      std::fprintf(stderr, "kill round %d: request not executing within 20 s (last status: %s)\n", i + 1,
                   last_status[r.request_id()].c_str());
      ++*unexpected;
      continue;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    const auto killed = Clock::now();
    plant.Kill();
    const auto aborted = wait_for(r.request_id(), msg::RetargetState::ABORTED, std::chrono::seconds(5));
    std::string reason;
    {
      std::lock_guard<std::mutex> lock(mutex);
      reason = abort_reason[r.request_id()];
    }
    if (!aborted || reason.find("telemetry lost") == std::string::npos) {
      std::fprintf(stderr, "kill round %d: no telemetry-lost abort within 5 s (%s)\n", i + 1, reason.c_str());
      ++*unexpected;
      continue;
    }
    latencies.push_back(std::chrono::duration<double, std::micro>(*aborted - killed).count());
  }
  return Summarize(latencies);
}

}  // namespace

int main(int argc, char** argv) {
  if (auto code = retarget::bench::RunEchoPeerIfRequested(argc, argv)) return *code;
  CLI::App app{"end-to-end latency a user sees, beside a bare DDS round trip"};
  int requests = 200, commands = 200, round_trips = 1000, kills = 15;
  app.add_option("--requests", requests, "retarget requests to time")->check(CLI::PositiveNumber);
  app.add_option("--commands", commands, "torque commands to time (per telemetry rate)")->check(CLI::PositiveNumber);
  app.add_option("--round-trips", round_trips, "bare DDS round trips")->check(CLI::PositiveNumber);
  app.add_option("--kills", kills, "manoeuvres ended by killing plant_sim (0: skip)")->check(CLI::NonNegativeNumber);
  CLI11_PARSE(app, argc, argv);
  try {
    const int domain = retarget::test::UniqueDomainId("e2e_latency_bench");
    rdds::ParticipantOptions po;
    po.domain_id = domain;
    po.name = "latency-bench";
    rdds::Participant participant(po);
    std::printf("end-to-end latency, DDS domain %d, shipped config (%s)\n", domain, rdds::DefaultConfigDir().c_str());

    LatencyStats planner_latency, solve;
    {
      auto planner = Start("planner", RETARGET_PROCESS_PLANNER, domain);
      auto plant = Start("plant_sim", RETARGET_PROCESS_PLANT_SIM, domain);  // telemetry for the planner
      MeasurePlanner(participant, requests, &planner_latency, &solve);
    }
    LatencyStats plant_default, plant_fast;
    {
      auto plant = Start("plant_sim", RETARGET_PROCESS_PLANT_SIM, domain);
      plant_default = MeasurePlant(participant, commands, 1000);
    }
    {
      auto plant = Start("plant_sim", RETARGET_PROCESS_PLANT_SIM, domain, {"--telemetry-rate-hz", "1000"});
      plant_fast = MeasurePlant(participant, commands, 100000);
    }
    LatencyStats watchdog;
    int unexpected = 0;
    if (kills > 0) {
      const std::string state_dir = retarget::test::MakeTempDir("retarget-latency-bench");
      watchdog = MeasureWatchdog(participant, domain, kills, state_dir, &unexpected);
      std::error_code ignored;
      std::filesystem::remove_all(state_dir, ignored);
    }
    retarget::bench::RoundTripOptions ro;
    ro.domain_id = domain;
    ro.round_trips = round_trips;
    const retarget::bench::RoundTripResult bare = retarget::bench::RunDdsRoundTrip(ro);

    Print("request sent -> schedule received, minus solve time", planner_latency);
    Print("  (planner solve time of those requests)", solve);
    Print("command sent -> first telemetry reflecting it, 20 Hz telemetry", plant_default);
    Print("command sent -> first telemetry reflecting it, 1000 Hz telemetry", plant_fast);
    Print("bare DDS round trip, schedule-sized message, two processes", bare.round_trip);
    if (kills > 0) {
      Print("plant_sim killed -> executor's aborted status received", watchdog);
      std::printf("kill -> abort: %d of %d rounds without a telemetry-lost abort; median %.2f telemetry periods "
                  "(20 Hz)\n",
                  unexpected, kills, watchdog.median_us / 50000.0);
    }
    std::printf("bare round trip: %zu-byte message, %d segments, %d lost\n", bare.message_bytes, bare.segments, bare.lost);
    std::printf("ratios of medians to the bare round trip: request->schedule %.2f, command->telemetry %.2f (20 Hz), "
                "%.2f (1000 Hz)\n",
                planner_latency.median_us / bare.round_trip.median_us, plant_default.median_us / bare.round_trip.median_us,
                plant_fast.median_us / bare.round_trip.median_us);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "retarget_bench_e2e_latency: %s\n", e.what());
    return 1;
  }
  return 0;
}
