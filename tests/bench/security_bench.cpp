// retarget_bench_security (issue 12): what DDS Security costs, off and on in the same run.
//   1. request sent -> schedule received, minus the planner's solve time (planner + plant_sim);
//   2. torque command sent -> first telemetry reflecting it (plant_sim), at the shipped 20 Hz
//      telemetry and at 1000 Hz (which leaves mostly the transport and the cryptography);
//   3. the plant's throughput with 100 vehicles at 100 telemetry samples per time unit, as fast
//      as it can, one subscriber: simulated time per wall second and samples received per second;
//      and at the shipped rate (20 per time unit, real time) with three subscribers: the share of
//      samples each receives and the plant's late samples (does it keep up?);
//   4. the time from a secure process's start to its "ready" and to the first match (discovery
//      plus authentication handshakes).
// Security "on" is the shipped governance (config/security/governance.xml) with a PKI made by
// `retarget security init` in a temp folder; the bench's own participant is the executor
// identity (it publishes requests and commands and reads schedules and telemetry, as the
// executor does). Off and on alternate in rounds (--rounds), each on a DDS domain of its own,
// so a change of the machine's load hits both alike. Processes are children, ended by pid.
//
//   retarget_bench_security [--requests 100] [--commands 100] [--throughput-s 10] [--rounds 2]
//                           [--governance FILE]   (another governance template to compare)
#include "retarget/bench/dds_roundtrip.hpp"  // LatencyStats, Summarize
#include "retarget/dds/participant.hpp"
#include "retarget/dds/process.hpp"
#include "retarget/dds/reader.hpp"
#include "retarget/dds/writer.hpp"
#include "retarget/test/child_process.hpp"
#include "retarget/test/domain_id.hpp"
#include "retarget/test/files.hpp"

#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <thread>

namespace {

using Clock = std::chrono::steady_clock;
using retarget::bench::LatencyStats;
using retarget::bench::Summarize;
namespace msg = retarget::msg;
namespace rdds = retarget::dds;  // Fast DDS declares a global ::dds
namespace fs = std::filesystem;

struct Mode {
  std::string name;          // "off", "on"
  std::string security_dir;  // empty: off
};

std::vector<std::string> SecurityArgs(const Mode& mode) {
  if (mode.security_dir.empty()) return {};
  return {"--security", mode.security_dir};
}

retarget::test::ChildProcess Start(const std::string& name, const std::string& binary, int domain, const Mode& mode,
                                   const std::string& config, std::vector<std::string> extra, double* ready_s = nullptr,
                                   double duration_s = 900) {
  std::vector<std::string> argv = {binary, "--domain-id", std::to_string(domain), "--config", config, "--duration",
                                   std::to_string(duration_s)};
  for (auto& e : SecurityArgs(mode)) argv.push_back(e);
  for (auto& e : extra) argv.push_back(e);
  const auto begin = Clock::now();
  retarget::test::ChildProcess child(argv);
  if (!child.WaitForStdout(name + ": ready", std::chrono::seconds(60))) {
    throw std::runtime_error(name + " did not become ready:\n" + child.Describe());
  }
  if (ready_s != nullptr) *ready_s = std::chrono::duration<double>(Clock::now() - begin).count();
  return child;
}

std::unique_ptr<rdds::Participant> Join(int domain, const Mode& mode, const std::string& config) {
  rdds::ParticipantOptions po;
  po.domain_id = domain;
  po.profiles_file = rdds::ProfilesFileIn(config);
  po.name = "security-bench";
  if (!mode.security_dir.empty()) {
    po.security_dir = mode.security_dir;
    po.security_identity = "executor";
  }
  return std::make_unique<rdds::Participant>(po);
}

// Request -> schedule, minus solve time.
void MeasurePlanner(rdds::Participant& participant, int count, std::vector<double>* latency, std::vector<double>* solve) {
  rdds::Writer<msg::RetargetRequest> requests(participant);
  rdds::ReaderOptions<msg::TorqueSchedule> options;
  std::mutex mutex;
  std::map<std::uint64_t, Clock::time_point> received;
  std::map<std::uint64_t, double> solve_ms;
  options.receive_durable_history = false;
  options.on_sample = [&](const msg::TorqueSchedule& s) {
    const auto now = Clock::now();
    std::lock_guard<std::mutex> lock(mutex);
    received.emplace(s.request_id(), now);
    solve_ms[s.request_id()] = s.solve_time_ms();
  };
  rdds::Reader<msg::TorqueSchedule> schedules(participant, options);
  if (!requests.WaitForReaders(1, std::chrono::seconds(30)) || !schedules.WaitForWriters(1, std::chrono::seconds(30))) {
    throw std::runtime_error("the planner did not match");
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // the planner's startup settle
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
          latency->push_back(total_us - solve_ms[r.request_id()] * 1e3);
          solve->push_back(solve_ms[r.request_id()] * 1e3);
        }
      }
      if (!got) std::this_thread::sleep_for(std::chrono::microseconds(50));
    }
    if (!got) std::fprintf(stderr, "request %d: no schedule within 10 s\n", i + 1);
  }
}

// Command -> first telemetry showing it as the active command.
void MeasurePlant(rdds::Participant& participant, int count, std::uint64_t first_id, std::vector<double>* latencies) {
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
  if (!commands.WaitForReaders(1, std::chrono::seconds(30)) || !telemetry.WaitForWriters(1, std::chrono::seconds(30))) {
    throw std::runtime_error("the plant did not match");
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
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
          latencies->push_back(std::chrono::duration<double, std::micro>(it->second - sent).count());
        }
      }
      if (!got) std::this_thread::sleep_for(std::chrono::microseconds(50));
    }
    if (!got) std::fprintf(stderr, "command %llu: not reflected within 5 s\n", static_cast<unsigned long long>(c.command_id()));
    std::this_thread::sleep_for(std::chrono::microseconds(3000 + (i * 7919) % 20000));  // decorrelate from telemetry
  }
}

struct Throughput {
  double sim_per_wall = 0.0;       // simulated time units per wall second (from telemetry)
  double received_per_s = 0.0;     // telemetry samples received per wall second, all vehicles
  double published_per_s = 0.0;    // the plant's own count / its run time
};

// 100 vehicles at 100 samples per time unit, as fast as possible, one subscriber.
Throughput MeasureThroughput(int domain, const Mode& mode, const std::string& fleet_config, double seconds) {
  auto participant = Join(domain, mode, fleet_config);
  std::mutex mutex;
  long long received = 0;
  double first_sim = -1.0, last_sim = -1.0;
  Clock::time_point first_wall, last_wall;
  bool counting = false;
  rdds::ReaderOptions<msg::Telemetry> options;
  options.on_sample = [&](const msg::Telemetry& t) {
    const auto now = Clock::now();
    std::lock_guard<std::mutex> lock(mutex);
    if (!counting) return;
    ++received;
    if (t.vehicle_id() == "v000") {
      if (first_sim < 0) {
        first_sim = t.sim_time();
        first_wall = now;
      }
      last_sim = t.sim_time();
      last_wall = now;
    }
  };
  rdds::Reader<msg::Telemetry> telemetry(*participant, options);
  const double run_s = seconds + 8.0;
  auto plant = Start("plant_sim", RETARGET_PROCESS_PLANT_SIM, domain, mode, fleet_config,
                     {"--as-fast-as-possible", "--telemetry-rate-hz", "100"}, nullptr, run_s);
  if (!telemetry.WaitForWriters(1, std::chrono::seconds(30))) throw std::runtime_error("the 100-vehicle plant did not match");
  std::this_thread::sleep_for(std::chrono::seconds(2));  // warm-up
  {
    std::lock_guard<std::mutex> lock(mutex);
    counting = true;
  }
  const auto begin = Clock::now();
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  Throughput result;
  {
    std::lock_guard<std::mutex> lock(mutex);
    counting = false;
    const double wall = std::chrono::duration<double>(Clock::now() - begin).count();
    result.received_per_s = static_cast<double>(received) / wall;
    const double span = std::chrono::duration<double>(last_wall - first_wall).count();
    if (span > 0) result.sim_per_wall = (last_sim - first_sim) / span;
  }
  const auto status = plant.WaitForExit(std::chrono::seconds(static_cast<int>(run_s) + 30));
  if (!status) plant.Stop();
  // "plant_sim: stopped at simulation time T: N telemetry samples, ..."
  const std::string out = plant.ReadStdout();
  const auto at = out.find("stopped at simulation time ");
  if (at != std::string::npos) {
    double t = 0;
    unsigned long long n = 0;
    if (std::sscanf(out.c_str() + at, "stopped at simulation time %lf: %llu telemetry samples", &t, &n) == 2) {
      result.published_per_s = static_cast<double>(n) / run_s;
    }
  }
  return result;
}

struct RealTime {
  double received_fraction = 0.0;  // samples received / samples expected, mean over subscribers
  long long late_samples = -1;     // the plant's count of samples published late
};

// The shipped rate (20 samples per time unit, real time) with 100 vehicles and three
// subscribers (as executor, planner and operator read telemetry): does the plant keep up?
RealTime MeasureRealTime(int domain, const Mode& mode, const std::string& fleet_config, double seconds) {
  constexpr int kSubscribers = 3;
  std::vector<std::unique_ptr<rdds::Participant>> participants;
  std::vector<std::unique_ptr<rdds::Reader<msg::Telemetry>>> readers;
  std::atomic<bool> counting{false};
  std::vector<std::unique_ptr<std::atomic<long long>>> counts;
  for (int i = 0; i < kSubscribers; ++i) {
    participants.push_back(Join(domain, mode, fleet_config));
    counts.push_back(std::make_unique<std::atomic<long long>>(0));
    rdds::ReaderOptions<msg::Telemetry> options;
    std::atomic<long long>* count = counts.back().get();
    options.on_sample = [count, &counting](const msg::Telemetry&) {
      if (counting) ++*count;
    };
    readers.push_back(std::make_unique<rdds::Reader<msg::Telemetry>>(*participants.back(), options));
  }
  const double run_s = seconds + 8.0;
  auto plant = Start("plant_sim", RETARGET_PROCESS_PLANT_SIM, domain, mode, fleet_config, {}, nullptr, run_s);
  for (auto& r : readers) {
    if (!r->WaitForWriters(1, std::chrono::seconds(30))) throw std::runtime_error("the 100-vehicle plant did not match");
  }
  std::this_thread::sleep_for(std::chrono::seconds(2));
  counting = true;
  const auto begin = Clock::now();
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  counting = false;
  const double wall = std::chrono::duration<double>(Clock::now() - begin).count();
  RealTime result;
  const double expected = 100.0 * 20.0 * wall;  // vehicles x samples per time unit x time units
  for (auto& c : counts) result.received_fraction += static_cast<double>(c->load()) / expected / kSubscribers;
  const auto status = plant.WaitForExit(std::chrono::seconds(static_cast<int>(run_s) + 30));
  if (!status) plant.Stop();
  const std::string out = plant.ReadStdout();
  const auto at = out.find("commands accepted, ");
  if (at != std::string::npos) {
    unsigned long long refused = 0, late = 0;
    if (std::sscanf(out.c_str() + at, "commands accepted, %llu refused, %llu late samples", &refused, &late) == 2) {
      result.late_samples = static_cast<long long>(late);
    }
  }
  return result;
}

struct Figures {
  std::vector<double> planner, solve, plant20, plant1000, ready_s, match_s;
  std::vector<Throughput> throughput;
  std::vector<RealTime> real_time;
};

void Print(const char* what, const LatencyStats& off, const LatencyStats& on) {
  std::printf("%-50s off: median %8.1f us p99 %8.1f | on: median %8.1f us p99 %8.1f | on/off median %.2f p99 %.2f"
              "  (n=%d/%d)\n",
              what, off.median_us, off.p99_us, on.median_us, on.p99_us, off.median_us > 0 ? on.median_us / off.median_us : 0.0,
              off.p99_us > 0 ? on.p99_us / off.p99_us : 0.0, off.count, on.count);
}

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"retarget_bench_security: the cost of DDS Security, off and on in the same run"};
  int requests = 100, commands = 100, rounds = 2;
  double throughput_s = 10.0;
  std::string governance;
  app.add_option("--requests", requests, "requests timed per mode and round")->check(CLI::PositiveNumber);
  app.add_option("--commands", commands, "commands timed per mode, round and telemetry rate")->check(CLI::PositiveNumber);
  app.add_option("--throughput-s", throughput_s, "seconds of the 100-vehicle throughput run per mode and round")
      ->check(CLI::PositiveNumber);
  app.add_option("--rounds", rounds, "off/on alternations")->check(CLI::PositiveNumber);
  app.add_option("--governance", governance, "governance template to use instead of config/security/governance.xml")
      ->check(CLI::ExistingFile);
  CLI11_PARSE(app, argc, argv);
  try {
    const std::string root = retarget::test::MakeTempDir("retarget-security-bench");
    const std::string pki = root + "/pki";
    std::vector<std::string> init = {RETARGET_PROCESS_RETARGET, "security", "init", pki, "--name", "bench"};
    retarget::test::ChildProcess init_process(init);
    const auto init_status = init_process.WaitForExit(std::chrono::seconds(120));
    if (!init_status || !init_status->Succeeded()) throw std::runtime_error("retarget security init failed:\n" + init_process.Describe());
    if (!governance.empty()) {
      // Re-sign the chosen governance into the PKI (the same way init signs the shipped one).
      fs::copy_file(governance, pki + "/governance.xml", fs::copy_options::overwrite_existing);
      retarget::test::ChildProcess sign({"/usr/bin/openssl", "smime", "-sign", "-in", pki + "/governance.xml", "-text", "-out",
                                         pki + "/governance.p7s", "-signer", pki + "/permissions_ca.pem", "-inkey",
                                         pki + "/ca/permissions_ca.key"});
      const auto s = sign.WaitForExit(std::chrono::seconds(60));
      if (!s || !s->Succeeded()) throw std::runtime_error("signing the governance failed:\n" + sign.Describe());
    }
    // The 100-vehicle fleet (25 of each model) in a config copy.
    const std::string config = RETARGET_TEST_CONFIG_DIR;
    const std::string fleet = root + "/fleet100";
    fs::create_directories(fleet);
    for (const char* f : {"plant_sim.yaml", "planner.yaml", "executor.yaml", "dds_profiles.xml"}) {
      fs::copy_file(config + "/" + f, fleet + "/" + f);
    }
    {
      std::ofstream v(fleet + "/vehicles.yaml");
      v << "vehicles:\n";
      const char* models = "ABCD";
      for (int i = 0; i < 100; ++i) {
        char id[8];
        std::snprintf(id, sizeof id, "v%03d", i);
        v << "  - id: " << id << "\n    model: " << models[i % 4]
          << "\n    mass_properties: {I1: 0.25, I2: 0.25, I3: 1.0, I4: 0.375}\n"
             "    torque_limits: {shoulder: 1.0, elbow: 1.0}\n    initial_state: [0, 0, 0, 0]\n";
      }
    }
    const std::string state = root + "/state";
    const std::vector<Mode> modes = {{"off", ""}, {"on", pki}};
    std::map<std::string, Figures> figures;
    std::printf("DDS Security cost: %d round(s) of off/on, %d requests, %d commands per rate, %.0f s throughput; "
                "governance %s\n",
                rounds, requests, commands, throughput_s, governance.empty() ? "config/security/governance.xml" : governance.c_str());
    std::fflush(stdout);
    for (int round = 0; round < rounds; ++round) {
      for (const Mode& mode : modes) {
        Figures& f = figures[mode.name];
        const int domain = retarget::test::UniqueDomainId("security_bench_" + mode.name + std::to_string(round));
        auto participant = Join(domain, mode, config);
        {
          double plant_ready = 0, planner_ready = 0;
          auto plant = Start("plant_sim", RETARGET_PROCESS_PLANT_SIM, domain, mode, config, {}, &plant_ready);
          const auto planner_start = Clock::now();
          auto planner = Start("planner", RETARGET_PROCESS_PLANNER, domain, mode, config,
                               {"--state-dir", state + "/" + mode.name + std::to_string(round)}, &planner_ready);
          // Start -> matched: discovery (plus authentication and key exchange when secure).
          rdds::Writer<msg::RetargetRequest> probe(*participant);
          probe.WaitForReaders(1, std::chrono::seconds(60));
          f.match_s.push_back(std::chrono::duration<double>(Clock::now() - planner_start).count());
          f.ready_s.push_back(planner_ready);
          MeasurePlanner(*participant, requests, &f.planner, &f.solve);
        }
        {
          auto plant = Start("plant_sim", RETARGET_PROCESS_PLANT_SIM, domain, mode, config, {});
          MeasurePlant(*participant, commands, 1000000 * (round + 1), &f.plant20);
        }
        {
          auto plant = Start("plant_sim", RETARGET_PROCESS_PLANT_SIM, domain, mode, config, {"--telemetry-rate-hz", "1000"});
          MeasurePlant(*participant, commands, 1000000 * (round + 1) + 500000, &f.plant1000);
        }
        participant.reset();
        const int fleet_domain = retarget::test::UniqueDomainId("security_bench_fleet_" + mode.name + std::to_string(round));
        f.throughput.push_back(MeasureThroughput(fleet_domain, mode, fleet, throughput_s));
        const int rt_domain = retarget::test::UniqueDomainId("security_bench_rt_" + mode.name + std::to_string(round));
        f.real_time.push_back(MeasureRealTime(rt_domain, mode, fleet, throughput_s));
        std::printf("  round %d, security %s: done\n", round + 1, mode.name.c_str());
        std::fflush(stdout);
      }
    }
    const Figures& off = figures["off"];
    const Figures& on = figures["on"];
    std::printf("\n");
    Print("request -> schedule, minus solve time", Summarize(off.planner), Summarize(on.planner));
    Print("  (planner solve time, for reference)", Summarize(off.solve), Summarize(on.solve));
    Print("command -> first telemetry, 20 Hz telemetry", Summarize(off.plant20), Summarize(on.plant20));
    Print("command -> first telemetry, 1000 Hz telemetry", Summarize(off.plant1000), Summarize(on.plant1000));
    std::vector<double> sim_off, sim_on, rx_off, rx_on, pub_off, pub_on;
    for (const auto& t : off.throughput) sim_off.push_back(t.sim_per_wall), rx_off.push_back(t.received_per_s), pub_off.push_back(t.published_per_s);
    for (const auto& t : on.throughput) sim_on.push_back(t.sim_per_wall), rx_on.push_back(t.received_per_s), pub_on.push_back(t.published_per_s);
    std::printf("%-50s off: %10.1f | on: %10.1f | on/off %.2f  (mean of %zu runs)\n",
                "plant, 100 vehicles: simulated time / wall s", Mean(sim_off), Mean(sim_on),
                Mean(sim_off) > 0 ? Mean(sim_on) / Mean(sim_off) : 0.0, sim_on.size());
    std::printf("%-50s off: %10.0f | on: %10.0f | on/off %.2f\n", "plant, 100 vehicles: samples received / s",
                Mean(rx_off), Mean(rx_on), Mean(rx_off) > 0 ? Mean(rx_on) / Mean(rx_off) : 0.0);
    std::printf("%-50s off: %10.0f | on: %10.0f | on/off %.2f\n", "plant, 100 vehicles: samples published / s",
                Mean(pub_off), Mean(pub_on), Mean(pub_off) > 0 ? Mean(pub_on) / Mean(pub_off) : 0.0);
    std::vector<double> frac_off, frac_on, late_off, late_on;
    for (const auto& r : off.real_time) frac_off.push_back(r.received_fraction), late_off.push_back(static_cast<double>(r.late_samples));
    for (const auto& r : on.real_time) frac_on.push_back(r.received_fraction), late_on.push_back(static_cast<double>(r.late_samples));
    std::printf("%-50s off: %9.1f%% | on: %9.1f%%\n", "shipped rate, 100 vehicles, 3 subscribers: received",
                100 * Mean(frac_off), 100 * Mean(frac_on));
    std::printf("%-50s off: %10.0f | on: %10.0f  (plant's late samples, mean per run)\n",
                "shipped rate, 100 vehicles, 3 subscribers: late", Mean(late_off), Mean(late_on));
    std::printf("%-50s off: %10.2f | on: %10.2f s\n", "planner start -> ready", Mean(off.ready_s), Mean(on.ready_s));
    std::printf("%-50s off: %10.2f | on: %10.2f s\n", "planner start -> matched by a peer", Mean(off.match_s),
                Mean(on.match_s));
    std::error_code ignored;
    fs::remove_all(root, ignored);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "retarget_bench_security: %s\n", e.what());
    return 1;
  }
  return 0;
}
