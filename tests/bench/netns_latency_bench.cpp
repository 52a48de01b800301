// retarget_bench_netns_latency (issue 11): request -> completed over the namespace network of
// netns.multihost (planner, executor, plant_sim and this program, the operator, each in its own
// network namespace on a bridge: retarget/test/netns_lab.hpp), without and with the impairment
// (each host drops 10 % of what it sends, every link delays 20 ms +- 5 ms uniformly: tc netem,
// or the userspace delay hub where the kernel has no sch_netem), beside the bare DDS round trip
// between two of those hosts (operator -> executor's host, tests/bench/dds_roundtrip.hpp), in one
// run. The two settings alternate in rounds so a change of the machine's load hits both alike.
// Per setting: request written -> `completed` status received (sequential requests, the four
// models in turn, 40 deg and back), the same minus the manoeuvre's achieved time (what is not
// the flight: discovery is done, so planning, hand-over, commanding and completion detection),
// the share of each vehicle's telemetry this host received, and the bare round trip. The
// config is the shipped one with telemetry_timeout_s 0.6 s, as in the test.
// Needs root; without it (or without network namespaces) prints why and exits 0.
//
//   retarget_bench_netns_latency [--requests 8] [--rounds 2] [--round-trips 200]
//                                [--delay-ms 20] [--jitter-ms 5] [--loss-percent 10]
//                                [--delay-with auto|hub|netem] [--plant-sim PATH]
#include "retarget/bench/dds_roundtrip.hpp"  // LatencyStats, Summarize, RunDdsRoundTrip
#include "retarget/dds/participant.hpp"
#include "retarget/dds/process.hpp"
#include "retarget/dds/reader.hpp"
#include "retarget/dds/writer.hpp"
#include "retarget/test/child_process.hpp"
#include "retarget/test/domain_id.hpp"
#include "retarget/test/files.hpp"
#include "retarget/test/netns_lab.hpp"

#include <CLI/CLI.hpp>
#include <fcntl.h>
#include <sched.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <thread>

namespace {

using Clock = std::chrono::steady_clock;
using retarget::bench::LatencyStats;
using retarget::bench::Summarize;
using retarget::test::NetnsLab;
namespace msg = retarget::msg;
namespace rdds = retarget::dds;  // Fast DDS declares a global ::dds

constexpr double kPi = 3.14159265358979323846;

// What one setting measured, over every round.
struct Figures {
  std::vector<double> total_us, overhead_us;
  std::vector<double> round_trip_median_us, round_trip_p99_us;  // per round (the helper returns statistics)
  int requests = 0, completed = 0, lost_round_trips = 0;
  std::map<std::string, std::vector<double>> sim_times;  // telemetry received, per vehicle
  std::vector<retarget::test::TelemetryShare> shares;    // summed over the rounds
  std::string hub_counters;
  std::string mechanism = "kernel bridge";  // what imposed the delay
};

// The outcome of each request, filled on the DDS thread.
struct Outcomes {
  std::mutex mutex;
  std::map<std::uint64_t, std::pair<Clock::time_point, msg::RetargetStatus>> final;
  std::map<std::string, std::vector<double>>* sim_times = nullptr;  // the current setting's
};

bool IsFinal(msg::RetargetState state) {
  return state == msg::RetargetState::COMPLETED || state == msg::RetargetState::ABORTED ||
         state == msg::RetargetState::REJECTED || state == msg::RetargetState::PLAN_FAILED;
}

void Print(const char* what, const LatencyStats& s, double scale, const char* unit) {
  std::printf("  %-52s n=%3d  median %8.2f %s  p99 %8.2f %s  (min %.2f, max %.2f)\n", what, s.count,
              s.median_us / scale, unit, s.p99_us / scale, unit, s.min_us / scale, s.max_us / scale);
}

// Runs `requests` retargets one after another: the four models in turn, each to 40 deg and then
// back to 0 (so every round leaves the fleet where it found it).
void MeasureRequests(rdds::Writer<msg::RetargetRequest>& writer, Outcomes& outcomes, int requests,
                     std::uint64_t* next_id, Figures* figures) {
  const char* vehicles[] = {"sc-a", "sc-b", "sc-c", "sc-d"};
  for (int i = 0; i < requests; ++i) {
    msg::RetargetRequest r;
    r.vehicle_id(vehicles[i % 4]);
    r.request_id((*next_id)++);
    r.stamp_s(rdds::WallClockSeconds());
    r.target_angle_rad((i / 4) % 2 == 0 ? 40.0 * kPi / 180.0 : 0.0);
    r.target_distance(std::numeric_limits<double>::infinity());
    r.initial_state(msg::InitialState::FROM_REST);
    const auto sent = Clock::now();
    writer.Write(r);
    ++figures->requests;
    std::optional<std::pair<Clock::time_point, msg::RetargetStatus>> outcome;
    for (const auto until = sent + std::chrono::seconds(30); !outcome && Clock::now() < until;) {
      {
        std::lock_guard<std::mutex> lock(outcomes.mutex);
        const auto it = outcomes.final.find(r.request_id());
        if (it != outcomes.final.end()) outcome = it->second;
      }
      if (!outcome) std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    if (!outcome) {
      std::fprintf(stderr, "request %llu (%s): no final state within 30 s\n",
                   static_cast<unsigned long long>(r.request_id()), vehicles[i % 4]);
      continue;
    }
    const msg::RetargetStatus& status = outcome->second;
    if (status.state() != msg::RetargetState::COMPLETED) {
      std::fprintf(stderr, "request %llu (%s): not completed: %s\n", static_cast<unsigned long long>(r.request_id()),
                   vehicles[i % 4], status.reason().c_str());
      continue;
    }
    ++figures->completed;
    const double total_us = std::chrono::duration<double, std::micro>(outcome->first - sent).count();
    figures->total_us.push_back(total_us);
    figures->overhead_us.push_back(total_us - status.achieved_time() * 1e6);  // real-time factor 1
  }
}

// Moves this process (every thread it starts from now on) into `role`'s namespace.
void EnterNamespace(const NetnsLab& lab, const std::string& role) {
  const std::string path = "/run/netns/" + lab.Ns(role);
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0 || ::setns(fd, CLONE_NEWNET) != 0) throw std::runtime_error("cannot enter " + path);
  ::close(fd);
}

// A program that runs this bench as the round trip's echo peer in `role`'s namespace.
std::string EchoPeerIn(const NetnsLab& lab, const std::string& role, const std::string& folder) {
  const std::string script = folder + "/echo-in-" + role + ".sh";
  std::ofstream(script) << "#!/bin/sh\nexec ip netns exec " << lab.Ns(role) << " "
                        << std::filesystem::read_symlink("/proc/self/exe").string() << " \"$@\"\n";
  ::chmod(script.c_str(), 0755);
  return script;
}

}  // namespace

int main(int argc, char** argv) {
  if (auto code = retarget::bench::RunEchoPeerIfRequested(argc, argv)) return *code;
  CLI::App app{"request -> completed over a namespace network, unimpaired and impaired, beside a bare DDS round trip"};
  int requests = 8, rounds = 2, round_trips = 200, loss_percent = 10;
  retarget::test::DelayOptions delay;
  std::string plant_sim = RETARGET_PROCESS_PLANT_SIM;
  app.add_option("--requests", requests, "sequential requests per setting and round (a multiple of 8)")
      ->check(CLI::PositiveNumber);
  app.add_option("--rounds", rounds, "rounds, each both settings")->check(CLI::PositiveNumber);
  app.add_option("--round-trips", round_trips, "bare DDS round trips per setting and round")->check(CLI::PositiveNumber);
  app.add_option("--delay-ms", delay.delay_ms, "impaired: delay of every link, ms")->check(CLI::Range(0.0, 1000.0));
  app.add_option("--jitter-ms", delay.jitter_ms, "impaired: +- uniform jitter, ms")->check(CLI::Range(0.0, 1000.0));
  app.add_option("--loss-percent", loss_percent, "impaired: share each host drops of what it sends")
      ->check(CLI::Range(0, 100));
  app.add_option("--delay-with", delay.with, "auto (netem if the kernel has it), hub or netem")
      ->check(CLI::IsMember({"auto", "hub", "netem"}));
  app.add_option("--plant-sim", plant_sim, "plant_sim program to run (e.g. an older build, to compare)");
  CLI11_PARSE(app, argc, argv);
  if (requests % 8 != 0) {
    std::fprintf(stderr, "--requests must be a multiple of 8 (each model out and back)\n");
    return 2;
  }
  delay.hub_binary = RETARGET_PROCESS_DELAY_HUB;
  NetnsLab lab("rb");
  if (!lab.unavailable().empty()) {
    std::printf("retarget_bench_netns_latency: skipped: %s\n", lab.unavailable().c_str());
    return 0;
  }
  const std::string home = retarget::test::MakeTempDir("retarget-netns-bench");
  try {
    const int domain = retarget::test::UniqueDomainId("netns_latency_bench");
    const std::string config = retarget::test::MakeLabConfig(RETARGET_TEST_CONFIG_DIR, home);
    retarget::test::ChildProcessOptions child;
    child.environment = {{"RETARGET_STATE_DIR", home + "/state"}, {"ROS_DISCOVERY_SERVER", ""}};
    std::vector<std::unique_ptr<retarget::test::ChildProcess>> processes;
    for (const auto& [role, binary] : std::vector<std::pair<std::string, std::string>>{
             {"ps", plant_sim}, {"pl", RETARGET_PROCESS_PLANNER}, {"ex", RETARGET_PROCESS_EXECUTOR}}) {
      child.name = role;
      processes.push_back(std::make_unique<retarget::test::ChildProcess>(
          lab.InNs(role, {binary, "--domain-id", std::to_string(domain), "--config", config, "--duration", "3600"}),
          child));
    }
    for (auto& p : processes) {
      if (!p->WaitForStdout("ready", std::chrono::seconds(60))) throw std::runtime_error("not ready:\n" + p->Describe());
    }
    EnterNamespace(lab, "op");
    rdds::ParticipantOptions po;
    po.domain_id = domain;
    po.profiles_file = rdds::ProfilesFileIn(config);
    po.name = "netns-latency-bench";
    rdds::Participant participant(po);
    Outcomes outcomes;
    rdds::ReaderOptions<msg::RetargetStatus> status_options;
    status_options.receive_durable_history = false;
    status_options.on_sample = [&](const msg::RetargetStatus& s) {
      if (s.source() != msg::StatusSource::SOURCE_PLANNER && s.source() != msg::StatusSource::SOURCE_EXECUTOR) return;
      if (!IsFinal(s.state())) return;
      const auto now = Clock::now();
      std::lock_guard<std::mutex> lock(outcomes.mutex);
      outcomes.final.emplace(s.request_id(), std::make_pair(now, s));
    };
    rdds::Reader<msg::RetargetStatus> statuses(participant, status_options);
    rdds::ReaderOptions<msg::Telemetry> telemetry_options;
    telemetry_options.on_sample = [&](const msg::Telemetry& t) {
      std::lock_guard<std::mutex> lock(outcomes.mutex);
      if (outcomes.sim_times != nullptr) (*outcomes.sim_times)[t.vehicle_id().c_str()].push_back(t.sim_time());
    };
    rdds::Reader<msg::Telemetry> telemetry(participant, telemetry_options);
    rdds::Writer<msg::RetargetRequest> writer(participant);
    if (!writer.WaitForReaders(1, std::chrono::seconds(30)) || !statuses.WaitForWriters(2, std::chrono::seconds(30))) {
      throw std::runtime_error("the planner and the executor were not discovered within 30 s");
    }
    std::this_thread::sleep_for(std::chrono::seconds(2));  // the planner and executor settle, telemetry flows
    std::printf("request -> completed over network namespaces (netns.multihost's network), DDS domain %d\n", domain);
    std::printf("impaired: each host drops %d %% of what it sends (nftables), every link delays %g ms +- %g ms "
                "(uniform), %d rounds of %d requests per setting\n",
                loss_percent, delay.delay_ms, delay.jitter_ms, rounds, requests);
    std::printf("plant_sim: %s\n", plant_sim.c_str());
    std::fflush(stdout);

    std::map<std::string, Figures> figures;
    std::uint64_t next_id = static_cast<std::uint64_t>(rdds::WallClockSeconds()) * 1000;
    const std::string echo = EchoPeerIn(lab, "ex", home);
    for (int round = 0; round < rounds; ++round) {
      for (const std::string setting : {"unimpaired", "impaired"}) {
        Figures& f = figures[setting];
        if (setting == "impaired") {
          if (loss_percent > 0 && !lab.DropOnEveryHost(loss_percent)) throw std::runtime_error("nftables loss failed");
          const std::string failed = lab.ImposeDelay(delay);
          if (!failed.empty()) throw std::runtime_error(failed);
          f.mechanism = lab.delay_mechanism();
          std::this_thread::sleep_for(std::chrono::milliseconds(500));
        }
        std::map<std::string, std::vector<double>> sim_times;
        {
          std::lock_guard<std::mutex> lock(outcomes.mutex);
          outcomes.sim_times = &sim_times;
        }
        MeasureRequests(writer, outcomes, requests, &next_id, &f);
        {
          std::lock_guard<std::mutex> lock(outcomes.mutex);
          outcomes.sim_times = nullptr;
        }
        for (const auto& share : retarget::test::TelemetrySharesOf(sim_times, 0.05)) {  // 20 Hz (plant_sim.yaml)
          auto same = std::find_if(f.shares.begin(), f.shares.end(), [&](const auto& s) { return s.vehicle == share.vehicle; });
          if (same == f.shares.end()) {
            f.shares.push_back(share);
          } else {
            same->received += share.received, same->expected += share.expected;
            same->max_gap = std::max(same->max_gap, share.max_gap);
          }
        }
        retarget::bench::RoundTripOptions ro;
        ro.domain_id = domain;
        ro.profiles_file = rdds::ProfilesFileIn(config);
        ro.echo_executable = echo;
        ro.round_trips = round_trips;
        ro.warmup = 20;
        const retarget::bench::RoundTripResult bare = retarget::bench::RunDdsRoundTrip(ro);
        f.round_trip_median_us.push_back(bare.round_trip.median_us);
        f.round_trip_p99_us.push_back(bare.round_trip.p99_us);
        f.lost_round_trips += bare.lost;
        if (setting == "impaired") {
          const std::string counters = lab.LiftDelay();
          if (!counters.empty()) f.hub_counters = counters;
          lab.Heal();
        }
        std::printf("round %d %-10s: %d/%d completed, median request -> completed %.1f ms, bare round trip median "
                    "%.2f ms\n",
                    round + 1, setting.c_str(), f.completed, f.requests, Summarize(f.total_us).median_us / 1e3,
                    bare.round_trip.median_us / 1e3);
        std::fflush(stdout);
      }
    }
    processes.clear();  // stops each by pid

    std::printf("\nfigures over every round (the bare round trip: median of the rounds' medians, p99 of the worst "
                "round)\n");
    for (const std::string setting : {"unimpaired", "impaired"}) {
      const Figures& f = figures[setting];
      std::printf("%s (%s): %d of %d requests completed\n", setting.c_str(), f.mechanism.c_str(), f.completed,
                  f.requests);
      Print("request written -> completed received", Summarize(f.total_us), 1e3, "ms");
      Print("  minus the manoeuvre's achieved time", Summarize(f.overhead_us), 1e3, "ms");
      std::printf("  %-52s n=%3d  median %8.2f ms  p99 %8.2f ms  (%d lost)\n", "bare DDS round trip, operator <-> executor host",
                  round_trips * rounds, Summarize(f.round_trip_median_us).median_us / 1e3,
                  *std::max_element(f.round_trip_p99_us.begin(), f.round_trip_p99_us.end()) / 1e3, f.lost_round_trips);
      std::printf("  telemetry received here: %s\n", retarget::test::Describe(f.shares).c_str());
      if (!f.hub_counters.empty()) std::printf("  last %s\n", f.hub_counters.c_str());
    }
    const Figures& clean = figures["unimpaired"];
    const Figures& bad = figures["impaired"];
    const double clean_total = Summarize(clean.total_us).median_us, bad_total = Summarize(bad.total_us).median_us;
    const double clean_over = Summarize(clean.overhead_us).median_us, bad_over = Summarize(bad.overhead_us).median_us;
    const double clean_rt = Summarize(clean.round_trip_median_us).median_us;
    const double bad_rt = Summarize(bad.round_trip_median_us).median_us;
    std::printf("ratios impaired / unimpaired: request -> completed %.3f, minus achieved time %.2f, bare round trip %.1f\n",
                bad_total / clean_total, bad_over / clean_over, bad_rt / clean_rt);
    std::printf("ratios to the bare round trip of the same setting (request -> completed minus achieved time): "
                "unimpaired %.1f, impaired %.1f\n",
                clean_over / clean_rt, bad_over / bad_rt);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "retarget_bench_netns_latency: %s\n", e.what());
    std::error_code ignored;
    std::filesystem::remove_all(home, ignored);
    return 1;
  }
  std::error_code ignored;
  std::filesystem::remove_all(home, ignored);
  return 0;
}
