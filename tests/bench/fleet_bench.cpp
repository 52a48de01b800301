// Fleet benchmark (issue 10, "Must show: a fleet benchmark"): fleets of --sizes vehicles, each
// requested at once through the operator CLI, on this machine.
//
// For each size N:
//   - `retarget fleet generate --count N` writes the fleet (ids v0001.., models A-D in turn)
//     into a private copy of the source tree's config folder (every other file as shipped);
//   - plant_sim, planner and executor are started as child processes with that folder, on a
//     DDS domain of their own (one per size), each bounded by --duration and ended by pid;
//   - once the last vehicle's telemetry arrives (`retarget echo telemetry --count 1`), the
//     processes' CPU is measured over --idle-s seconds with no request (the fleet at rest);
//   - one `retarget request --all --wait --json` sends every vehicle's request at once and
//     follows each to its end; its JSON lines give, per vehicle, the state, the reason and
//     the times request -> planned and request -> final (the CLI's wall clock, send to
//     arrival of the status);
//   - printed: completed / total, first send -> last completion, p50/p99 of request ->
//     planned and request -> completed, the CPU share of each process (utime + stime from
//     /proc/<pid>/stat over the wall time of the burst, 100 % = one core; the CLI's from its
//     last sample before it exited) and its peak RSS (VmHWM of /proc/<pid>/status), and for
//     the requests that did not complete their final states and reasons, grouped (digits
//     replaced by '#') with a count and one example each.
// A figure program, not a test: the exit code is 0 when every size ran (whatever completed),
// 2 when the options are wrong or a system could not be started.
//
//   retarget_bench_fleet [--sizes 100,300,1000] [--psi-deg 30] [--timeout-s 120] [--idle-s 3]
//                        [--rate 0] [--vary 0] [--keep]
#include "retarget/test/child_process.hpp"
#include "retarget/test/domain_id.hpp"
#include "retarget/test/files.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;
using retarget::test::ChildProcess;

struct Options {
  std::vector<int> sizes{100, 300, 1000};
  double psi_deg = 30.0;
  double timeout_s = 120.0;
  double idle_s = 3.0;
  double rate = 0.0;
  double vary = 0.0;
  bool keep = false;
};

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

// ---- /proc -----------------------------------------------------------------------------------

/// utime + stime of a process in seconds, or nothing (gone).
std::optional<double> CpuSeconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto paren = text.rfind(')');
  if (paren == std::string::npos) return std::nullopt;
  std::istringstream fields(text.substr(paren + 2));  // from field 3 (state) on
  std::vector<std::string> f;
  std::string word;
  while (fields >> word) f.push_back(word);
  if (f.size() < 13) return std::nullopt;
  // Fields 14 (utime) and 15 (stime) of proc(5) are f[11] and f[12] here.
  const double ticks = static_cast<double>(sysconf(_SC_CLK_TCK));
  return (std::stod(f[11]) + std::stod(f[12])) / ticks;
}

/// A "<key>: N kB" field of /proc/<pid>/status in kB, or -1.
long StatusKb(pid_t pid, const std::string& key) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.compare(0, key.size() + 1, key + ":") == 0) return std::stol(line.substr(key.size() + 1));
  }
  return -1;
}

// ---- helpers ---------------------------------------------------------------------------------

struct Run {
  int exit_code = -1;
  std::string out, err, description;
};

Run RunRetarget(std::vector<std::string> args, std::chrono::seconds timeout) {
  args.insert(args.begin(), RETARGET_PROCESS_RETARGET);
  ChildProcess p(args);
  const auto status = p.WaitForExit(timeout);
  const retarget::test::ExitStatus s = status ? *status : p.Stop();
  return {s.exited ? s.exit_code : -1, p.ReadStdout(), p.ReadStderr(), p.Describe()};
}

/// The first line of /proc/loadavg (the other users of this machine are part of the figures).
std::string LoadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string line;
  std::getline(in, line);
  return line;
}

/// The simulation time of one telemetry sample of `vehicle` (`retarget echo telemetry
/// --count 1 --json`) and the moment it was printed; NaN if none came.
std::pair<double, Clock::time_point> SimTimeOf(int domain, const std::string& config, const std::string& vehicle) {
  const Run echo = RunRetarget({"echo", "telemetry", "--domain-id", std::to_string(domain), "--config", config,
                                "--vehicle", vehicle, "--count", "1", "--json", "--duration", "60"},
                               std::chrono::seconds(70));
  const auto now = Clock::now();
  try {
    return {nlohmann::json::parse(echo.out.substr(0, echo.out.find('\n')))["sim_time"].get<double>(), now};
  } catch (const std::exception&) {
    return {std::nan(""), now};
  }
}

/// Nearest-rank percentile of sorted values; NaN when empty.
double Percentile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return std::nan("");
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(sorted.size())));
  return sorted[std::min(sorted.size(), std::max<std::size_t>(rank, 1)) - 1];
}

std::string Stats(std::vector<double> v) {
  if (v.empty()) return "none";
  std::sort(v.begin(), v.end());
  char line[160];
  std::snprintf(line, sizeof line, "p50 %7.3f s   p99 %7.3f s   max %7.3f s   (n = %zu)", Percentile(v, 0.5),
                Percentile(v, 0.99), v.back(), v.size());
  return line;
}

/// A reason with every run of digits (and a decimal point inside one) replaced by '#', so
/// "telemetry lost for 0.241 s" and "... 0.19 s" fall in one group.
std::string Pattern(const std::string& reason) {
  std::string out;
  for (std::size_t i = 0; i < reason.size();) {
    if (std::isdigit(static_cast<unsigned char>(reason[i]))) {
      while (i < reason.size() && (std::isdigit(static_cast<unsigned char>(reason[i])) || reason[i] == '.' ||
                                   reason[i] == 'e' || reason[i] == '-')) {
        ++i;
      }
      out += '#';
    } else {
      out += reason[i++];
    }
  }
  if (out.size() > 200) out = out.substr(0, 200) + "...";
  return out;
}

struct ProcessFigures {
  std::string name;
  double idle_cpu = std::nan("");   // share of one core with the fleet at rest
  double burst_cpu = std::nan("");  // share of one core during the burst
  long hwm_kb = -1;
  std::string end;  // how it ended
};

struct SizeFigures {
  int size = 0;
  int completed = 0;
  int lines = 0;
  double last_completion_s = std::nan("");
  double last_final_s = std::nan("");
  std::vector<double> to_planned, to_completed;
  std::vector<ProcessFigures> processes;
  std::map<std::string, int> states;
  std::string failure;  // the size did not run
};

// ---- one size --------------------------------------------------------------------------------

SizeFigures RunSize(int size, const Options& options) {
  SizeFigures figures;
  figures.size = size;
  const int domain = retarget::test::UniqueDomainId("retarget_bench_fleet_" + std::to_string(size));
  const std::string dir = retarget::test::MakeTempDir("retarget-bench-fleet");
  const std::string config = dir + "/config";
  std::filesystem::create_directories(config);
  for (const char* file : {"plant_sim.yaml", "planner.yaml", "executor.yaml", "dds_profiles.xml"}) {
    std::ofstream(config + "/" + file) << retarget::test::ReadFile(std::string(RETARGET_TEST_CONFIG_DIR) + "/" + file);
  }
  std::vector<std::string> generate{"fleet", "generate", "--count", std::to_string(size), "--output",
                                    config + "/vehicles.yaml"};
  if (options.vary > 0) generate.insert(generate.end(), {"--vary", std::to_string(options.vary)});
  const Run fleet = RunRetarget(generate, std::chrono::seconds(60));
  if (fleet.exit_code != 0) throw std::runtime_error("fleet generate failed:\n" + fleet.description);

  std::printf("\n=== fleet of %d vehicles (models A,B,C,D in turn), DDS domain %d, config %s ===\n", size, domain,
              config.c_str());
  std::fflush(stdout);
  const std::string duration = std::to_string(static_cast<int>(options.timeout_s + options.idle_s + 300));
  std::vector<std::unique_ptr<ChildProcess>> processes;
  const std::vector<std::pair<std::string, std::string>> binaries{{"plant_sim", RETARGET_PROCESS_PLANT_SIM},
                                                                  {"planner", RETARGET_PROCESS_PLANNER},
                                                                  {"executor", RETARGET_PROCESS_EXECUTOR}};
  const auto started = Clock::now();
  Clock::time_point plant_ready = started;  // its "ready" is printed at simulation time 0
  for (const auto& [name, binary] : binaries) {
    std::vector<std::string> argv{binary, "--domain-id", std::to_string(domain), "--config", config, "--duration", duration};
    if (name != "plant_sim") argv.insert(argv.end(), {"--state-dir", dir + "/state-" + name});
    processes.push_back(std::make_unique<ChildProcess>(argv));
    if (!processes.back()->WaitForStdout(name + ": ready", std::chrono::seconds(120))) {
      throw std::runtime_error(name + " did not become ready:\n" + processes.back()->Describe());
    }
    if (name == "plant_sim") plant_ready = Clock::now();
  }
  char last_id[16];
  std::snprintf(last_id, sizeof last_id, "v%04d", size);
  const auto first_sample = SimTimeOf(domain, config, last_id);
  if (!std::isfinite(first_sample.first)) throw std::runtime_error(std::string("no telemetry of ") + last_id);
  std::printf("  start -> ready and telemetry of %s   %.2f s (load average %s)\n", last_id,
              Seconds(Clock::now() - started), LoadAverage().c_str());

  // Idle: the fleet at rest.
  std::vector<double> cpu0, cpu1, cpu2;
  for (auto& p : processes) cpu0.push_back(CpuSeconds(p->pid()).value_or(std::nan("")));
  const auto idle_start = Clock::now();
  std::this_thread::sleep_for(std::chrono::duration<double>(options.idle_s));
  const double idle_wall = Seconds(Clock::now() - idle_start);
  for (auto& p : processes) cpu1.push_back(CpuSeconds(p->pid()).value_or(std::nan("")));
  // Whether the plant keeps real time with the fleet at rest (the shipped factor is 1).
  const auto idle_sample = SimTimeOf(domain, config, last_id);
  std::printf("  plant at rest               %.2f s simulated in %.2f s of wall time (telemetry of %s)\n",
              idle_sample.first - first_sample.first, Seconds(idle_sample.second - first_sample.second), last_id);

  // The burst: one CLI for the whole fleet.
  std::vector<std::string> request{RETARGET_PROCESS_RETARGET, "request", "--domain-id", std::to_string(domain), "--config",
                                   config, "--all", "--psi-deg", std::to_string(options.psi_deg), "--wait", "--json",
                                   "--timeout", std::to_string(options.timeout_s)};
  if (options.rate > 0) request.insert(request.end(), {"--rate", std::to_string(options.rate)});
  const auto burst_start = Clock::now();
  ChildProcess cli(request);
  double cli_cpu = std::nan("");
  long cli_hwm = -1;
  std::optional<retarget::test::ExitStatus> cli_status;
  const auto cli_deadline = burst_start + std::chrono::duration<double>(options.timeout_s + 120);
  while (!cli_status && Clock::now() < cli_deadline) {
    if (const auto c = CpuSeconds(cli.pid())) cli_cpu = *c;
    if (const long h = StatusKb(cli.pid(), "VmHWM"); h > 0) cli_hwm = h;
    cli_status = cli.WaitForExit(std::chrono::milliseconds(50));
  }
  if (!cli_status) cli_status = cli.Stop();
  const double burst_wall = Seconds(Clock::now() - burst_start);
  for (auto& p : processes) cpu2.push_back(CpuSeconds(p->pid()).value_or(std::nan("")));

  for (std::size_t i = 0; i < processes.size(); ++i) {
    ProcessFigures f;
    f.name = binaries[i].first;
    f.idle_cpu = (cpu1[i] - cpu0[i]) / idle_wall;
    f.burst_cpu = (cpu2[i] - cpu1[i]) / burst_wall;
    f.hwm_kb = StatusKb(processes[i]->pid(), "VmHWM");
    figures.processes.push_back(f);
  }
  figures.processes.push_back({"retarget request", std::nan(""), cli_cpu / burst_wall, cli_hwm, cli_status->ToString()});

  // The CLI's lines.
  std::map<std::string, std::pair<int, std::string>> reasons;  // "state: pattern" -> count, example
  std::istringstream lines(cli.ReadStdout());
  std::string line;
  nlohmann::json summary;
  while (std::getline(lines, line)) {
    if (line.empty() || line[0] != '{') continue;
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(line);
    } catch (const std::exception&) {
      continue;
    }
    if (j.contains("summary")) {
      summary = j["summary"];
      continue;
    }
    ++figures.lines;
    const std::string state = j.value("state", "?");
    ++figures.states[state];
    if (j["request_to_planned_s"].is_number()) figures.to_planned.push_back(j["request_to_planned_s"].get<double>());
    if (j["request_to_final_s"].is_number()) {
      const double end = j["sent_after_s"].get<double>() + j["request_to_final_s"].get<double>();
      if (!(end <= figures.last_final_s)) figures.last_final_s = end;
      if (state == "completed") {
        ++figures.completed;
        figures.to_completed.push_back(j["request_to_final_s"].get<double>());
        if (!(end <= figures.last_completion_s)) figures.last_completion_s = end;
      }
    }
    if (state != "completed") {
      const std::string reason = j.value("reason", "");
      auto& group = reasons[state + ": " + Pattern(reason)];
      if (group.first++ == 0) group.second = j.value("vehicle", "?") + ": " + reason;
    }
  }

  std::printf("  requests                    %d vehicles, one `retarget request --all --wait --json`%s (CLI: %s)\n", size,
              options.rate > 0 ? (" --rate " + std::to_string(options.rate)).c_str() : "",
              cli_status->ToString().c_str());
  if (summary.is_object()) std::printf("  sending took                %.3f s\n", summary.value("send_duration_s", std::nan("")));
  std::string states;
  for (const auto& [state, count] : figures.states) states += (states.empty() ? "" : ", ") + state + " " + std::to_string(count);
  std::printf("  completed / total           %d/%d (%s)\n", figures.completed, size, states.c_str());
  if (figures.lines != size) std::printf("  (the CLI printed %d vehicle lines of %d)\n", figures.lines, size);
  std::printf("  first send -> last completion  %.3f s   (-> last final state %.3f s)\n", figures.last_completion_s,
              figures.last_final_s);
  std::printf("  request -> planned          %s\n", Stats(figures.to_planned).c_str());
  std::printf("  request -> completed        %s\n", Stats(figures.to_completed).c_str());
  std::printf("  %-18s %12s %12s %14s\n", "process", "CPU at rest", "CPU burst", "peak RSS");
  for (const ProcessFigures& f : figures.processes) {
    char idle[32] = "-";
    if (std::isfinite(f.idle_cpu)) std::snprintf(idle, sizeof idle, "%.1f %%", 100 * f.idle_cpu);
    std::printf("  %-18s %12s %10.1f %% %11.1f MB\n", f.name.c_str(), idle, 100 * f.burst_cpu, f.hwm_kb / 1024.0);
  }
  std::printf("  (CPU: utime + stime over wall time, 100 %% = one core; at rest over %.1f s, burst over %.1f s)\n",
              idle_wall, burst_wall);
  if (!reasons.empty()) {
    std::vector<std::pair<int, std::string>> ordered;
    for (const auto& [group, value] : reasons) ordered.emplace_back(value.first, group);
    std::sort(ordered.rbegin(), ordered.rend());
    std::printf("  not completed, by final state and reason (digits as #):\n");
    for (std::size_t i = 0; i < ordered.size() && i < 15; ++i) {
      std::printf("    %5d x %s\n          e.g. %s\n", ordered[i].first, ordered[i].second.c_str(),
                  reasons[ordered[i].second].second.substr(0, 400).c_str());
    }
    if (ordered.size() > 15) std::printf("    ... %zu more groups\n", ordered.size() - 15);
  }
  if (cli_status->exited && cli_status->exit_code > 1) {
    std::printf("  the CLI failed:\n%s\n", cli.Describe().c_str());
  }

  std::printf("  load average after the burst %s\n", LoadAverage().c_str());
  // Stop by pid; how each ended, and what they logged as warnings.
  const auto stop_at = Clock::now();
  for (std::size_t i = processes.size(); i-- > 0;) {
    const bool was_running = processes[i]->IsRunning();
    const retarget::test::ExitStatus s = processes[i]->Stop(std::chrono::seconds(20));
    figures.processes[i].end = (was_running ? "ran to the end; stop: " : "DIED before the end: ") + s.ToString();
  }
  for (std::size_t i = 0; i < processes.size(); ++i) {
    const std::string err = processes[i]->ReadStderr();
    int warnings = 0;
    std::istringstream in(err);
    while (std::getline(in, line)) ++warnings;
    std::printf("  %-10s %s; %d stderr lines%s\n", binaries[i].first.c_str(), figures.processes[i].end.c_str(), warnings,
                warnings ? ", last:" : "");
    if (warnings) std::printf("%s", retarget::test::LastLines(err, 4).c_str());
    // The plant's refusals by kind ("command 7 refused (start_in_past): ...").
    std::map<std::string, int> refusals;
    std::istringstream err_lines(err);
    while (std::getline(err_lines, line)) {
      const auto at = line.find(" refused (");
      if (at == std::string::npos) continue;
      const auto open = at + std::strlen(" refused (");
      ++refusals[line.substr(open, line.find(')', open) - open)];
    }
    for (const auto& [kind, count] : refusals) std::printf("    %d commands refused (%s)\n", count, kind.c_str());
    const std::string out = processes[i]->ReadStdout();
    const auto stopped = out.rfind("stopped at");
    if (stopped != std::string::npos) {
      const std::string summary_line = out.substr(stopped, out.find('\n', stopped) - stopped);
      std::printf("    %s\n", summary_line.c_str());
      if (binaries[i].first == "plant_sim") {
        // "stopped at simulation time X: ..." against the wall time since it was started.
        const double sim_end = std::atof(summary_line.c_str() + std::strlen("stopped at simulation time "));
        const double wall = Seconds(stop_at - plant_ready);
        std::printf("    plant_sim simulated %.2f s in %.2f s of wall time from start to stop (real-time factor 1: %.2f s behind)\n",
                    sim_end, wall, wall - sim_end);
      }
    }
  }
  std::fflush(stdout);
  if (!options.keep) {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
  return figures;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"retarget_bench_fleet: fleets of N vehicles, all requested at once through the operator CLI"};
  Options options;
  app.add_option("--sizes", options.sizes, "fleet sizes, comma-separated (each 1..1024, the profiles' max_instances)")
      ->delimiter(',')
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  app.add_option("--psi-deg", options.psi_deg, "target angle of every request, degrees")->capture_default_str();
  app.add_option("--timeout-s", options.timeout_s, "the CLI's --timeout (after the last send)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--idle-s", options.idle_s, "seconds of CPU measured with the fleet at rest before the burst")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--rate", options.rate, "the CLI's --rate (requests per second; 0: all at once)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--vary", options.vary, "fleet generate --vary (0..0.5)")->check(CLI::Range(0.0, 0.5));
  app.add_flag("--keep", options.keep, "keep each size's config and state folder");
  CLI11_PARSE(app, argc, argv);

  std::printf("retarget_bench_fleet: sizes");
  for (int s : options.sizes) std::printf(" %d", s);
  std::printf("; Psi = %g deg from rest; shipped settings; %ld cores\n", options.psi_deg, sysconf(_SC_NPROCESSORS_ONLN));
  std::vector<SizeFigures> all;
  for (int size : options.sizes) {
    try {
      all.push_back(RunSize(size, options));
    } catch (const std::exception& e) {
      std::printf("\n=== fleet of %d vehicles: could not run ===\n%s\n", size, e.what());
      SizeFigures f;
      f.size = size;
      f.failure = e.what();
      all.push_back(f);
    }
  }
  std::printf("\n=== summary ===\n%-6s %-11s %-15s %-23s %-23s %s\n", "size", "completed", "send->last done",
              "req->planned p50/p99", "req->completed p50/p99", "CPU burst plant/planner/executor/CLI");
  bool ran_all = true;
  for (SizeFigures& f : all) {
    if (!f.failure.empty()) {
      std::printf("%-6d could not run\n", f.size);
      ran_all = false;
      continue;
    }
    std::sort(f.to_planned.begin(), f.to_planned.end());
    std::sort(f.to_completed.begin(), f.to_completed.end());
    char completed[32], planned[48], done[48], cpu[96] = "";
    std::snprintf(completed, sizeof completed, "%d/%d", f.completed, f.size);
    std::snprintf(planned, sizeof planned, "%.3f/%.3f s", Percentile(f.to_planned, 0.5), Percentile(f.to_planned, 0.99));
    std::snprintf(done, sizeof done, "%.3f/%.3f s", Percentile(f.to_completed, 0.5), Percentile(f.to_completed, 0.99));
    for (const ProcessFigures& p : f.processes) {
      char part[24];
      std::snprintf(part, sizeof part, "%s%.0f%%", cpu[0] ? "/" : "", 100 * p.burst_cpu);
      std::strncat(cpu, part, sizeof cpu - std::strlen(cpu) - 1);
    }
    std::printf("%-6d %-11s %-15.3f %-23s %-23s %s\n", f.size, completed, f.last_completion_s, planned, done, cpu);
  }
  return ran_all ? 0 : 2;
}
