// Soak benchmark (issue 7, "Must show: a soak benchmark"): N sequential retargets on two
// vehicles of the default fleet, the memory of each process sampled along the way.
//
//   - plant_sim, planner and executor are started as child processes on a DDS domain of their
//     own, with a private copy of the config folder and a state folder per process (as in
//     tests/end_to_end/system_fixture.hpp); each is bounded by --duration and ended by pid;
//   - the plant runs --real-time-factor times faster than real time (default 5); the
//     simulation-time lead times (executor lead_time, planner planning_lead_time) are
//     multiplied by the factor so they cover the same wall latency as the shipped values at
//     real time (0.2 s and 0.3 s; --lead-wall-s, --planning-lead-wall-s). Why 5 and not more:
//     the lead time is also flown in simulation time, and sequential from-rest retargets of
//     sc-c (model C) are not neutral to it. Measured (100 requests each): lead_time 1.0 (factor
//     5, or factor 15 with --lead-wall-s 0.0667) keeps every completion error under 1e-9 rad;
//     lead_time 2.0 (factor 10) and 3.0 (factor 15) make sc-c's completion error grow by about
//     1.4x and 3x per request (1e-10 -> 3e-6 rad within 30 requests, 3e-11 -> 5e-6 within 12),
//     until re-plans (and, at 15, a refused re-plan) follow. That is a finding about the product at
//     those lead times, not a measure of the soak: see the report of issue 7;
//   - sc-c and sc-d (models C and D, the numerically solved ones) each fly N/2 requests, one
//     after the other (send, wait for that request's final state, next), both vehicles at
//     once; every request is from rest, Psi alternating between --psi-a and --psi-b;
//   - VmRSS of the three processes is read from /proc/<pid>/status every --sample-every
//     requests (both vehicles counted) and printed as a table, then each process's RSS after
//     the warm-up and at the end and the growth in between (goal: under 1 MB);
//   - every request's final state is checked: completed / total, the largest |pointing error|
//     of the completed ones (goal 1e-6 rad), and each request that ended otherwise, with its
//     reason.
// Exit code 0: every request completed within --pointing-goal-rad, no request had two kinds
// of final state, and every process ran to the end and stopped cleanly on SIGTERM; 1: not so
// (listed, with the processes' logs); 2: the system could not be started or the options are
// wrong. The memory figures are printed with a verdict against the goal; they do not change
// the exit code (a figure, not a timed test).
// --no-warm-start (planner solver.use_warm_start false) is a diagnosis switch: it tells growth
// of the planner's warm-start cache from other growth (cold solves of these chained problems
// may then fail, which the run reports like any other failure).
//
//   retarget_bench_soak [--requests 1000] [--quick] [--real-time-factor 5] [--warmup 200]
//                       [--sample-every 50] [--request-timeout-s 60] [--no-warm-start]
#include "retarget/dds/participant.hpp"
#include "retarget/dds/process.hpp"
#include "retarget/dds/reader.hpp"
#include "retarget/dds/writer.hpp"
#include "retarget/test/child_process.hpp"
#include "retarget/test/domain_id.hpp"
#include "retarget/test/files.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;
namespace msg = retarget::msg;
namespace rdds = retarget::dds;  // Fast DDS declares a global ::dds
namespace fs = std::filesystem;

constexpr double kPi = 3.14159265358979323846;
constexpr const char* kVehicles[] = {"sc-c", "sc-d"};
constexpr int kVehicleCount = 2;

struct Options {
  int requests = 1000;
  bool quick = false;
  double real_time_factor = 5.0;
  double lead_wall_s = 0.2;           // executor lead_time = this * factor (shipped: 0.2 at factor 1)
  double planning_lead_wall_s = 0.3;  // planner planning_lead_time = this * factor (shipped: 0.3)
  int warmup = 200;
  int sample_every = 50;
  double psi_a_deg = 60.0;
  double psi_b_deg = 30.0;
  double request_timeout_s = 60.0;
  double pointing_goal_rad = 1e-6;
  double growth_goal_kb = 1024.0;
  int max_failures = 20;
  bool no_warm_start = false;  // diagnosis: planner solver.use_warm_start false
};

// ---- config copy -------------------------------------------------------------------------

std::string FormatNumber(double value) {
  std::ostringstream out;
  out.precision(12);
  out << value;
  return out.str();
}

/// Replaces `from` by `to` in a copied config file; throws when `from` is absent, so an edit
/// (or an assumption about a shipped value) can never silently do nothing.
void EditConfig(const std::string& dir, const std::string& file, const std::string& from, const std::string& to) {
  const std::string path = dir + "/" + file;
  std::string text = retarget::test::ReadFile(path);
  const auto at = text.find(from);
  if (at == std::string::npos) throw std::runtime_error("'" + from + "' not found in " + path);
  if (text.find(from, at + 1) != std::string::npos) throw std::runtime_error("'" + from + "' found twice in " + path);
  text.replace(at, from.size(), to);
  std::ofstream out(path);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + path);
}

/// A private copy of the source tree's config folder, sped up by `factor`. Returns the lines
/// describing each edit for the report.
std::vector<std::string> PrepareConfig(const std::string& dir, const Options& options) {
  const double factor = options.real_time_factor;
  for (const char* file : {"vehicles.yaml", "plant_sim.yaml", "planner.yaml", "executor.yaml", "dds_profiles.xml"}) {
    const std::string source = std::string(RETARGET_TEST_CONFIG_DIR) + "/" + file;
    const std::string text = retarget::test::ReadFile(source);
    if (text.empty()) throw std::runtime_error("cannot read " + source);
    std::ofstream(dir + "/" + file) << text;
  }
  std::vector<std::string> edits;
  auto edit = [&](const std::string& file, const std::string& key, double shipped, double value, const char* why) {
    // Whole lines ("\n<key>: <value>\n") so e.g. lead_time never matches planning_lead_time.
    EditConfig(dir, file, "\n" + key + ": " + FormatNumber(shipped) + "\n", "\n" + key + ": " + FormatNumber(value) + "\n");
    edits.push_back(file + ": " + key + " " + FormatNumber(shipped) + " -> " + FormatNumber(value) + " (" + why + ")");
  };
  auto keep = [&](const std::string& file, const std::string& key, const std::string& shipped, const char* why) {
    EditConfig(dir, file, "\n" + key + ": " + shipped + "\n", "\n" + key + ": " + shipped + "\n");  // present, as assumed
    edits.push_back(file + ": " + key + " " + shipped + " kept (" + why + ")");
  };
  // The shipped files write 1.0 for the factor; FormatNumber(1.0) is "1".
  EditConfig(dir, "plant_sim.yaml", "\nreal_time_factor: 1.0\n", "\nreal_time_factor: " + FormatNumber(factor) + "\n");
  edits.push_back("plant_sim.yaml: real_time_factor 1.0 -> " + FormatNumber(factor));
  const std::string lead_why = "simulation time: " + FormatNumber(options.lead_wall_s) + " s of wall time";
  const std::string planning_why = "simulation time: " + FormatNumber(options.planning_lead_wall_s) + " s of wall time";
  edit("executor.yaml", "lead_time", 0.2, options.lead_wall_s * factor, lead_why.c_str());
  edit("planner.yaml", "planning_lead_time", 0.3, options.planning_lead_wall_s * factor, planning_why.c_str());
  // Wall-clock limits measure wall latencies, which the factor does not change. Telemetry
  // comes `factor` times more often in wall time, so the shipped silence limit is already
  // 2.5 * factor telemetry periods; dividing it by the factor (8 ms at 15) would put it within
  // scheduling jitter on a loaded machine and measure that instead of the soak.
  keep("executor.yaml", "telemetry_timeout_s", "0.125", "wall s; >= 2.5 telemetry periods at any factor >= 1");
  keep("executor.yaml", "first_telemetry_timeout_s", "5.0", "wall s");
  keep("executor.yaml", "replan_timeout_s", "5.0", "wall s");
  keep("executor.yaml", "loop_period_s", "0.002", "wall s");
  if (options.no_warm_start) {
    EditConfig(dir, "planner.yaml", "\n  use_warm_start: true\n", "\n  use_warm_start: false\n");
    edits.push_back("planner.yaml: solver.use_warm_start true -> false (--no-warm-start)");
  }
  // completion.settle_time, telemetry.rate_hz and the drift tolerances are simulation-time /
  // physical quantities: unchanged.
  return edits;
}

// ---- memory of a process -------------------------------------------------------------------

/// A "<key>:  1234 kB" field of /proc/<pid>/status in kB, or -1 (process gone or a zombie).
long ReadStatusKb(pid_t pid, const std::string& key) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.compare(0, key.size() + 1, key + ":") == 0) {
      try {
        return std::stol(line.substr(key.size() + 1));
      } catch (const std::exception&) {
        return -1;
      }
    }
  }
  return -1;
}

std::uintmax_t FolderBytes(const std::string& dir) {
  std::uintmax_t total = 0;
  std::error_code ec;
  for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->is_regular_file(ec)) total += it->file_size(ec);
  }
  return total;
}

// ---- the run ---------------------------------------------------------------------------------

struct Outcome {
  std::string vehicle;
  std::uint64_t id = 0;
  double psi_deg = 0;
  bool from_current = false;
  std::optional<msg::RetargetStatus> final_status;  // the first final state received
  double latency_s = 0;                             // sent -> first final state, wall s
  bool interrupted = false;                         // the run stopped while waiting for it
};

class Soak {
 public:
  Soak(const Options& options, int domain) : options_(options) {
    rdds::ParticipantOptions po;
    po.domain_id = domain;
    // The source tree's profiles (identical to the copy): Fast DDS refuses a second file
    // defining the same transport id in one process.
    po.profiles_file = rdds::ProfilesFileIn(RETARGET_TEST_CONFIG_DIR);
    po.name = "soak-bench";
    participant_ = std::make_unique<rdds::Participant>(po);
    requests_ = std::make_unique<rdds::Writer<msg::RetargetRequest>>(*participant_);
    rdds::ReaderOptions<msg::RetargetStatus> so;
    so.on_sample = [this](const msg::RetargetStatus& s) {
      if (!rdds::IsFinal(s.state())) return;
      const auto now = Clock::now();
      std::lock_guard<std::mutex> lock(mutex_);
      auto& finals = finals_[{s.vehicle_id().to_string(), s.request_id()}];
      finals.push_back(s);
      if (finals.size() == 1) final_arrival_[{s.vehicle_id().to_string(), s.request_id()}] = now;
      changed_.notify_all();
    };
    status_ = std::make_unique<rdds::Reader<msg::RetargetStatus>>(*participant_, so);
    rdds::ReaderOptions<msg::Telemetry> to;
    to.vehicle_ids = {kVehicles[0], kVehicles[1]};
    to.on_sample = [this](const msg::Telemetry& t) {
      std::lock_guard<std::mutex> lock(mutex_);
      latest_telemetry_[t.vehicle_id()] = t;
      changed_.notify_all();
    };
    telemetry_ = std::make_unique<rdds::Reader<msg::Telemetry>>(*participant_, to);
  }

  /// Waits until the planner reads requests and both vehicles' telemetry arrives.
  void WaitReady(std::chrono::seconds timeout) {
    if (!requests_->WaitForReaders(1, timeout)) throw std::runtime_error("no planner matched the request writer");
    std::unique_lock<std::mutex> lock(mutex_);
    const bool seen = changed_.wait_for(lock, timeout, [this] { return latest_telemetry_.size() == kVehicleCount; });
    if (!seen) throw std::runtime_error("no telemetry from sc-c and sc-d");
  }

  /// Called after each finished request (any thread), with the number finished so far.
  std::function<void(int done)> on_request_done;

  void RunVehicle(int vehicle_index, int count) {
    const std::string vehicle = kVehicles[vehicle_index];
    for (int k = 0; k < count && !stop_.load(); ++k) {
      Outcome o;
      o.vehicle = vehicle;
      o.id = static_cast<std::uint64_t>(k + 1);
      o.psi_deg = (k % 2 == 0) ? options_.psi_a_deg : options_.psi_b_deg;
      // Every request is from rest; only after a request that did not complete (the vehicle
      // may then be drifting: a free spacecraft under zero torque keeps its rates) is the
      // next one sent from the current state, so one failure does not reject all the rest.
      o.from_current = !AtRest(vehicle);
      msg::RetargetRequest r;
      r.vehicle_id(vehicle);
      r.request_id(o.id);
      r.stamp_s(rdds::WallClockSeconds());
      r.target_angle_rad(o.psi_deg * kPi / 180.0);
      r.target_distance(100.0);
      r.initial_state(o.from_current ? msg::InitialState::FROM_CURRENT : msg::InitialState::FROM_REST);
      const auto sent = Clock::now();
      bool written;
      {
        std::lock_guard<std::mutex> lock(write_mutex_);
        written = requests_->Write(r);
      }
      if (written) {
        std::unique_lock<std::mutex> lock(mutex_);
        const auto key = std::make_pair(vehicle, o.id);
        const auto timeout = std::chrono::duration_cast<Clock::duration>(
            std::chrono::duration<double>(options_.request_timeout_s));
        changed_.wait_for(lock, timeout, [&] { return stop_.load() || finals_.count(key) != 0; });
        const auto it = finals_.find(key);
        if (it != finals_.end()) {
          o.final_status = it->second.front();
          o.latency_s = std::chrono::duration<double>(final_arrival_[key] - sent).count();
        } else if (stop_.load()) {
          o.interrupted = true;
        }
      }
      const bool ok = o.final_status && o.final_status->state() == msg::RetargetState::COMPLETED;
      int done;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        outcomes_.push_back(o);
        done = static_cast<int>(outcomes_.size());
        if (!ok && ++failures_ >= options_.max_failures) {
          std::fprintf(stderr, "soak: %d requests failed, stopping early\n", failures_);
          stop_.store(true);
        }
      }
      if (!ok) {
        std::fprintf(stderr, "soak: %s request %llu (Psi %g deg): %s\n", vehicle.c_str(),
                     static_cast<unsigned long long>(o.id), o.psi_deg, Show(o).c_str());
      }
      if (on_request_done) on_request_done(done);
    }
  }

  void Stop() {
    stop_.store(true);
    std::lock_guard<std::mutex> lock(mutex_);
    changed_.notify_all();
  }
  bool stopped() const { return stop_.load(); }

  std::vector<Outcome> Outcomes() {
    std::lock_guard<std::mutex> lock(mutex_);
    return outcomes_;
  }

  /// Requests that received final states of more than one kind (invariant 1 of issue 7:
  /// exactly one final state; a republished identical final is not a second one).
  std::vector<std::string> ConflictingFinals() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<std::string> out;
    for (const auto& [key, finals] : finals_) {
      if (key.second >> 63) continue;  // executor re-plan ids (top bit set) are internal
      std::string kinds;
      std::vector<msg::RetargetState> states;
      for (const auto& s : finals) {
        if (std::find(states.begin(), states.end(), s.state()) != states.end()) continue;
        states.push_back(s.state());
        kinds += (kinds.empty() ? "" : ", ") + std::string(rdds::ToString(s.state())) + " [" +
                 std::string(rdds::ToString(s.source())) + "]: " + s.reason().to_string();
      }
      if (states.size() > 1) out.push_back(key.first + " request " + std::to_string(key.second) + ": " + kinds);
    }
    return out;
  }

  static std::string Show(const Outcome& o) {
    if (!o.final_status) return o.interrupted ? "no final state yet when the run stopped" : "no final state";
    const auto& s = *o.final_status;
    char numbers[200];
    std::snprintf(numbers, sizeof numbers, " (planned %.6f, achieved %.6f, error %.3g rad, replans %u)", s.planned_time(),
                  s.achieved_time(), s.pointing_error_rad(), s.replan_count());
    return std::string(rdds::ToString(s.state())) + " [" + std::string(rdds::ToString(s.source())) +
           "]: " + s.reason().to_string() + numbers;
  }

 private:
  bool AtRest(const std::string& vehicle) {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = latest_telemetry_.find(vehicle);
    if (it == latest_telemetry_.end()) return true;
    // Below the planner's rest_rate_tolerance (1e-3 rad/time unit) by a margin.
    return std::abs(it->second.state()[1]) < 5e-4 && std::abs(it->second.state()[3]) < 5e-4;
  }

  Options options_;
  std::unique_ptr<rdds::Participant> participant_;
  std::unique_ptr<rdds::Writer<msg::RetargetRequest>> requests_;
  std::unique_ptr<rdds::Reader<msg::RetargetStatus>> status_;
  std::unique_ptr<rdds::Reader<msg::Telemetry>> telemetry_;
  std::mutex write_mutex_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::map<std::pair<std::string, std::uint64_t>, std::vector<msg::RetargetStatus>> finals_;
  std::map<std::pair<std::string, std::uint64_t>, Clock::time_point> final_arrival_;
  std::map<std::string, msg::Telemetry> latest_telemetry_;
  std::vector<Outcome> outcomes_;
  int failures_ = 0;
  std::atomic<bool> stop_{false};
};

struct Process {
  std::string name;
  std::unique_ptr<retarget::test::ChildProcess> child;
};

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size()))) - 1;
  return v[std::min(i, v.size() - 1)];
}

int Run(Options options) {
  const auto started = Clock::now();
  const int domain = retarget::test::UniqueDomainId("soak_bench");
  const std::string config_dir = retarget::test::MakeTempDir("retarget-soak-config");
  const std::string state_dir = retarget::test::MakeTempDir("retarget-soak-state");
  const std::vector<std::string> edits = PrepareConfig(config_dir, options);
  // A generous bound on every child's life, so nothing outlives a crashed bench.
  const int child_duration_s = 300 + 2 * options.requests;

  std::printf("soak: %d sequential retargets, %d on sc-c (model C) and %d on sc-d (model D) in parallel, from rest, "
              "Psi alternating %g / %g deg\n",
              options.requests, (options.requests + 1) / 2, options.requests / 2, options.psi_a_deg, options.psi_b_deg);
  std::printf("DDS domain %d; config copy %s; state %s\n", domain, config_dir.c_str(), state_dir.c_str());
  for (const auto& e : edits) std::printf("  config: %s\n", e.c_str());
  std::fflush(stdout);

  Soak soak(options, domain);
  std::vector<Process> processes;
  const std::pair<const char*, const char*> binaries[] = {
      {"plant_sim", RETARGET_PROCESS_PLANT_SIM}, {"planner", RETARGET_PROCESS_PLANNER}, {"executor", RETARGET_PROCESS_EXECUTOR}};
  for (const auto& [name, binary] : binaries) {
    std::vector<std::string> argv{binary, "--domain-id", std::to_string(domain), "--config", config_dir,
                                  "--duration", std::to_string(child_duration_s)};
    if (std::string(name) != "plant_sim") argv.insert(argv.end(), {"--state-dir", state_dir + "/" + name});
    auto child = std::make_unique<retarget::test::ChildProcess>(argv);
    if (!child->WaitForStdout(std::string(name) + ": ready", std::chrono::seconds(30))) {
      std::fprintf(stderr, "soak: %s did not become ready:\n%s\n", name, child->Describe().c_str());
      return 2;
    }
    processes.push_back({name, std::move(child)});
  }
  auto describe_all = [&] {
    std::string d;
    for (const auto& p : processes) d += p.child->Describe() + "\n";
    return d;
  };
  try {
    soak.WaitReady(std::chrono::seconds(20));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "soak: %s\n%s", e.what(), describe_all().c_str());
    return 2;
  }

  // RSS table: one row at the start and one every sample_every requests.
  std::mutex sample_mutex;
  std::map<int, std::vector<long>> rss;  // requests done -> kB per process
  auto sample = [&](int done) {
    std::vector<long> row;
    for (const auto& p : processes) row.push_back(ReadStatusKb(p.child->pid(), "VmRSS"));
    std::lock_guard<std::mutex> lock(sample_mutex);
    rss[done] = row;
    std::printf("%9d %14ld %14ld %14ld\n", done, row[0], row[1], row[2]);
    std::fflush(stdout);
  };
  std::printf("\n%9s %14s %14s %14s\n", "requests", "plant_sim kB", "planner kB", "executor kB");
  sample(0);
  soak.on_request_done = [&](int done) {
    if (done % options.sample_every == 0 || done == options.requests) sample(done);
  };

  const auto soak_started = Clock::now();
  std::vector<std::thread> vehicles;
  vehicles.emplace_back([&] { soak.RunVehicle(0, (options.requests + 1) / 2); });
  vehicles.emplace_back([&] { soak.RunVehicle(1, options.requests / 2); });
  // Watch the children while the vehicles fly: a process that dies ends the run.
  std::string died;
  {
    std::atomic<int> finished{0};
    std::thread watcher_done([&] {
      for (auto& t : vehicles) t.join();
      finished.store(1);
    });
    while (!finished.load()) {
      for (auto& p : processes) {
        if (died.empty() && !p.child->IsRunning()) {
          died = p.name;
          std::fprintf(stderr, "soak: %s ended during the run:\n%s\n", p.name.c_str(), p.child->Describe().c_str());
          soak.Stop();
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    watcher_done.join();
  }
  const double soak_wall_s = std::chrono::duration<double>(Clock::now() - soak_started).count();
  // Late statuses (e.g. a second final state) have a moment to arrive before the check.
  std::this_thread::sleep_for(std::chrono::seconds(1));
  std::vector<long> peak;
  for (const auto& p : processes) peak.push_back(ReadStatusKb(p.child->pid(), "VmHWM"));
  const std::uintmax_t planner_state = FolderBytes(state_dir + "/planner");
  const std::uintmax_t executor_state = FolderBytes(state_dir + "/executor");
  const std::vector<Outcome> outcomes = soak.Outcomes();
  const std::vector<std::string> conflicts = soak.ConflictingFinals();

  // Stop the children by pid; each should exit cleanly on SIGTERM.
  std::vector<std::string> exits;
  bool clean_exits = true;
  for (auto& p : processes) {
    const retarget::test::ExitStatus status = p.child->Stop();
    exits.push_back(p.name + " " + status.ToString());
    if (!status.Succeeded()) clean_exits = false;
  }

  // ---- figures ----
  const int done = static_cast<int>(outcomes.size());
  int completed = 0, from_current = 0, over_goal = 0, replanned = 0;
  double max_error = 0, max_time_gap = 0;
  std::string max_error_at = "-", max_time_gap_at = "-";
  std::vector<double> latencies;
  std::vector<const Outcome*> failed;
  for (const auto& o : outcomes) {
    if (o.from_current) ++from_current;
    if (o.final_status && o.final_status->state() == msg::RetargetState::COMPLETED) {
      ++completed;
      const double error = std::abs(o.final_status->pointing_error_rad());
      const std::string at = o.vehicle + " request " + std::to_string(o.id);
      if (error >= max_error) {
        max_error = error;
        max_error_at = at;
      }
      if (!(error <= options.pointing_goal_rad)) ++over_goal;
      const double gap = std::abs(o.final_status->achieved_time() - o.final_status->planned_time());
      if (gap >= max_time_gap) {
        max_time_gap = gap;
        max_time_gap_at = at;
      }
      if (o.final_status->replan_count() > 0) ++replanned;
      latencies.push_back(o.latency_s);
    } else {
      failed.push_back(&o);
    }
  }
  std::printf("\nRSS per process, kB (warm-up: the first %d requests; growth = end minus after warm-up)\n",
              options.warmup);
  std::printf("%-10s %14s %10s %10s %12s %16s %10s\n", "process", "at start", "warm-up", "end", "growth kB",
              "growth kB/req", "peak kB");
  const auto warm_it = rss.lower_bound(options.warmup);
  const bool have_warm = warm_it != rss.end() && warm_it->first < rss.rbegin()->first;
  bool memory_goal = have_warm;
  for (std::size_t i = 0; i < processes.size(); ++i) {
    const long start_kb = rss.begin()->second[i];
    const long end_kb = rss.rbegin()->second[i];
    if (!have_warm) {
      std::printf("%-10s %14ld %10s %10ld %12s %16s %10ld\n", processes[i].name.c_str(), start_kb, "-", end_kb, "-", "-",
                  peak[i]);
      continue;
    }
    const long warm_kb = warm_it->second[i];
    const long growth = end_kb - warm_kb;
    const int span = rss.rbegin()->first - warm_it->first;
    if (growth >= options.growth_goal_kb) memory_goal = false;
    std::printf("%-10s %14ld %10ld %10ld %12ld %16.3f %10ld\n", processes[i].name.c_str(), start_kb, warm_kb, end_kb,
                growth, static_cast<double>(growth) / span, peak[i]);
  }
  if (have_warm) {
    std::printf("memory goal (growth < %.0f kB after warm-up, requests %d..%d): %s\n", options.growth_goal_kb,
                warm_it->first, rss.rbegin()->first, memory_goal ? "met" : "NOT met");
  } else {
    std::printf("memory goal: not measured (fewer requests than the warm-up)\n");
  }
  std::printf("durable state at the end: planner %ju bytes, executor %ju bytes\n", planner_state, executor_state);

  std::printf("\nrequests: %d of %d completed (%d finished, %d not run)\n", completed, options.requests, done,
              options.requests - done);
  std::printf("largest |pointing error| of the completed: %.3e rad, %s (goal %.0e rad: %s; %d over it)\n", max_error,
              max_error_at.c_str(), options.pointing_goal_rad, over_goal == 0 && completed > 0 ? "met" : "NOT met",
              over_goal);
  std::printf("largest |achieved - planned time| of the completed: %.3e time units, %s; %d completed after re-planning\n",
              max_time_gap, max_time_gap_at.c_str(), replanned);
  std::printf("request sent -> final state, wall: median %.3f s, p99 %.3f s, max %.3f s\n", Percentile(latencies, 0.5),
              Percentile(latencies, 0.99), Percentile(latencies, 1.0));
  if (from_current > 0) std::printf("requests sent from the current state (vehicle moving after a failure): %d\n", from_current);
  std::printf("requests with more than one kind of final state: %zu\n", conflicts.size());
  for (const auto& c : conflicts) std::printf("  %s\n", c.c_str());
  for (const Outcome* o : failed) {
    std::printf("  NOT COMPLETED: %s request %llu (Psi %g deg%s): %s\n", o->vehicle.c_str(),
                static_cast<unsigned long long>(o->id), o->psi_deg, o->from_current ? ", from current" : "",
                Soak::Show(*o).c_str());
  }
  std::printf("processes: ");
  for (std::size_t i = 0; i < exits.size(); ++i) std::printf("%s%s", i ? "; " : "", exits[i].c_str());
  std::printf("\nsoak wall time %.1f s (%.3f s per request), whole run %.1f s, real-time factor %g\n", soak_wall_s,
              done > 0 ? soak_wall_s / done : 0.0, std::chrono::duration<double>(Clock::now() - started).count(),
              options.real_time_factor);

  const bool ok = completed == options.requests && over_goal == 0 && conflicts.empty() && died.empty() && clean_exits;
  if (!ok) {
    std::printf("\nsoak: FAILED; the processes' logs:\n%s", describe_all().c_str());
    return 1;
  }
  std::printf("soak: every request completed within %.0e rad\n", options.pointing_goal_rad);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"soak: sequential retargets on sc-c and sc-d, RSS of each process sampled, every final state checked"};
  Options o;
  auto* requests = app.add_option("--requests", o.requests, "retargets in all, split between sc-c and sc-d")
                       ->check(CLI::PositiveNumber);
  app.add_flag("--quick", o.quick, "smoke run: 100 requests, warm-up 50 (unless given)");
  app.add_option("--real-time-factor", o.real_time_factor, "plant speed, simulation time units per wall second")
      ->check(CLI::Range(1.0, 100.0));
  app.add_option("--lead-wall-s", o.lead_wall_s,
                 "wall time the executor's lead_time covers (lead_time = this x factor; shipped 0.2 at factor 1)")
      ->check(CLI::PositiveNumber);
  app.add_option("--planning-lead-wall-s", o.planning_lead_wall_s,
                 "wall time the planner's planning_lead_time covers (= this x factor; shipped 0.3 at factor 1)")
      ->check(CLI::PositiveNumber);
  auto* warmup = app.add_option("--warmup", o.warmup,
                                "requests before the memory baseline; the default 200 is past the 2 x 64 records "
                                "the planner and executor retain (retention.max_records)")
                     ->check(CLI::NonNegativeNumber);
  app.add_option("--sample-every", o.sample_every, "requests between two RSS samples")->check(CLI::PositiveNumber);
  app.add_option("--psi-a", o.psi_a_deg, "first target angle, deg");
  app.add_option("--psi-b", o.psi_b_deg, "second target angle, deg");
  app.add_option("--request-timeout-s", o.request_timeout_s, "wall time to wait for one request's final state")
      ->check(CLI::PositiveNumber);
  app.add_option("--pointing-goal-rad", o.pointing_goal_rad, "largest |pointing error| of a completed request")
      ->check(CLI::PositiveNumber);
  app.add_option("--max-failures", o.max_failures, "stop after this many requests that did not complete")
      ->check(CLI::PositiveNumber);
  app.add_flag("--no-warm-start", o.no_warm_start,
               "planner solver.use_warm_start false (to tell the planner's warm-start cache from other growth)");
  CLI11_PARSE(app, argc, argv);
  if (o.quick) {
    if (requests->count() == 0) o.requests = 100;
    if (warmup->count() == 0) o.warmup = 50;
  }
  if (o.warmup >= o.requests) o.warmup = o.requests / 2;
  try {
    return Run(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "retarget_bench_soak: %s\n", e.what());
    return 2;
  }
}
