// retarget up: start planner, executor and plant_sim on one domain, show their readiness,
// forward their output with a prefix, and stop all of them (by pid) on Ctrl-C or SIGTERM.
#include "dds_commands.hpp"
#include "exit_codes.hpp"
#include "online_common.hpp"
#include "online_commands.hpp"

#include "retarget/common/install_paths.hpp"
#include "retarget/dds/security.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace retarget::tools {
namespace {

struct UpArgs {
  BusOptions bus;
  double real_time_factor = 0.0;  // 0: the plant's configured value
  double duration_s = 0.0;
  double ready_timeout_s = 20.0;
  /// The roles to start (`--only`); all three by default.
  std::vector<std::string> only = {"plant_sim", "planner", "executor"};
};

std::mutex g_print_mutex;

struct Child {
  std::string name;
  std::vector<std::string> argv;
  pid_t pid = -1;
  int output_fd = -1;
  std::thread reader;
  std::atomic<bool> ready{false};
  std::atomic<bool> exited{false};
  int status = 0;

  bool Start() {
    int fds[2];
    if (pipe(fds) != 0) return false;
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDERR_FILENO);
    posix_spawn_file_actions_addclose(&actions, fds[0]);
    std::vector<char*> args;
    for (std::string& a : argv) args.push_back(a.data());
    args.push_back(nullptr);
    const int rc = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    close(fds[1]);
    if (rc != 0) {
      close(fds[0]);
      std::fprintf(stderr, "[up] cannot start %s (%s): %s\n", name.c_str(), argv[0].c_str(), std::strerror(rc));
      return false;
    }
    output_fd = fds[0];
    reader = std::thread([this] { Forward(); });
    return true;
  }

  // Prefixes each line of the child's output; notes its "<name>: ready" line.
  void Forward() {
    std::string line;
    char buffer[4096];
    ssize_t n;
    while ((n = read(output_fd, buffer, sizeof buffer)) > 0) {
      for (ssize_t i = 0; i < n; ++i) {
        if (buffer[i] != '\n') {
          line += buffer[i];
          continue;
        }
        if (line.find(name + ": ready") != std::string::npos) ready = true;
        std::lock_guard<std::mutex> lock(g_print_mutex);
        std::printf("[%s] %s\n", name.c_str(), line.c_str());
        std::fflush(stdout);
        line.clear();
      }
    }
    close(output_fd);
  }

  bool Poll() {
    if (exited || pid <= 0) return exited;
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) exited = true;
    return exited;
  }

  // SIGTERM by pid, then SIGKILL by pid after `grace_s`; always reaped.
  void Stop(double grace_s) {
    if (pid <= 0) return;
    if (!Poll()) {
      kill(pid, SIGTERM);
      const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(grace_s);
      while (!Poll() && std::chrono::steady_clock::now() < until) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      if (!Poll()) {
        std::fprintf(stderr, "[up] %s did not stop within %.1f s; killing pid %d\n", name.c_str(), grace_s, pid);
        kill(pid, SIGKILL);
        waitpid(pid, &status, 0);
        exited = true;
      }
    }
    if (reader.joinable()) reader.join();
  }

  std::string Outcome() const {
    if (WIFEXITED(status)) return "exited with status " + std::to_string(WEXITSTATUS(status));
    if (WIFSIGNALED(status)) return std::string("killed by signal ") + strsignal(WTERMSIG(status));
    return "ended";
  }
};

// A process binary next to this `retarget`: installed (<prefix>/bin/retarget and
// <prefix>/libexec/retarget/<name>), beside it, or in the build tree. Empty when none exists.
std::string FindProcess(const std::string& name, const char* build_tree_relative) {
  return config::FindProgramNearSelf({"../libexec/retarget/" + name, name, build_tree_relative});
}

int RunUp(const UpArgs& args) {
  dds::InstallShutdownHandlers();
  if (args.bus.secure) {
    // Every role's files checked before anything starts: one clear error naming the file.
    try {
      for (const std::string& role : args.only) {  // the roles this `up` starts
        dds::CheckSecurityFiles(dds::SecurityFilesIn(args.bus.security_dir, role));
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "[up] %s\n", e.what());
      return kExitEnvironment;
    }
  }
  const std::string domain = std::to_string(args.bus.domain_id);
  std::vector<std::unique_ptr<Child>> children;
  auto add = [&](const std::string& name, const std::string& binary, std::vector<std::string> extra) {
    auto c = std::make_unique<Child>();
    c->name = name;
    c->argv = {binary, "--domain-id", domain, "--config", args.bus.config_dir};
    // Each process authenticates as its own role's identity of the folder.
    if (args.bus.secure) c->argv.insert(c->argv.end(), {"--security", args.bus.security_dir});
    if (!args.bus.discovery_servers.empty()) {
      c->argv.insert(c->argv.end(), {"--discovery-server", args.bus.discovery_servers});
    }
    for (auto& e : extra) c->argv.push_back(std::move(e));
    children.push_back(std::move(c));
  };
  std::vector<std::string> plant_extra;
  if (args.real_time_factor > 0) plant_extra = {"--real-time-factor", std::to_string(args.real_time_factor)};
  const std::pair<const char*, const char*> processes[] = {{"plant_sim", RETARGET_BUILD_PLANT_SIM_REL},
                                                           {"planner", RETARGET_BUILD_PLANNER_REL},
                                                           {"executor", RETARGET_BUILD_EXECUTOR_REL}};
  for (const auto& [name, build_tree_relative] : processes) {
    if (std::find(args.only.begin(), args.only.end(), name) == args.only.end()) continue;
    const std::string binary = FindProcess(name, build_tree_relative);
    if (binary.empty()) {
      std::fprintf(stderr, "[up] cannot find the %s program near %s (looked in ../libexec/retarget/, beside it and %s)\n",
                   name, config::ExecutableDir().c_str(), build_tree_relative);
      return kExitEnvironment;
    }
    add(name, binary, std::string(name) == "plant_sim" ? plant_extra : std::vector<std::string>{});
  }

  std::string names;
  for (const auto& c : children) names += (names.empty() ? "" : ", ") + c->name;
  std::printf("[up] starting %s on DDS domain %s with config %s%s%s\n", names.c_str(), domain.c_str(),
              args.bus.config_dir.c_str(), args.bus.secure ? ", DDS Security " : "",
              args.bus.secure ? args.bus.security_dir.c_str() : "");
  std::fflush(stdout);
  bool started = true;
  for (auto& c : children) started = c->Start() && started;
  // Anything that keeps the system from coming up or staying up is an environment failure.
  int result = started ? kExitSuccess : kExitEnvironment;

  const auto begin = std::chrono::steady_clock::now();
  bool announced = false;
  while (result == 0 && !dds::ShutdownRequested()) {
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
    for (auto& c : children) {
      if (c->Poll()) {
        std::fprintf(stderr, "[up] %s (pid %d) %s; stopping the others\n", c->name.c_str(), c->pid,
                     c->Outcome().c_str());
        result = kExitEnvironment;
      }
    }
    bool all_ready = true;
    for (auto& c : children) all_ready = all_ready && c->ready;
    if (all_ready && !announced) {
      std::lock_guard<std::mutex> lock(g_print_mutex);
      std::printf("[up] all ready:");
      for (auto& c : children) std::printf(" %s (pid %d)", c->name.c_str(), c->pid);
      std::printf("; Ctrl-C stops them\n");
      std::fflush(stdout);
      announced = true;
    }
    if (!all_ready && elapsed > args.ready_timeout_s) {
      std::fprintf(stderr, "[up] not ready after %.0f s:", args.ready_timeout_s);
      for (auto& c : children) {
        if (!c->ready) std::fprintf(stderr, " %s", c->name.c_str());
      }
      std::fprintf(stderr, "\n");
      result = kExitEnvironment;
    }
    if (args.duration_s > 0 && elapsed > args.duration_s) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  for (auto& c : children) c->Stop(5.0);
  std::printf("[up] stopped:");
  for (auto& c : children) std::printf(" %s %s;", c->name.c_str(), c->Outcome().c_str());
  std::printf("\n");
  return result;
}

}  // namespace

void AddUpCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<UpArgs>();
  CLI::App* cmd = app.add_subcommand("up", retarget::tools::DdsCommandDescription("up"));
  args->bus.AddTo(cmd);
  cmd->add_option("--real-time-factor", args->real_time_factor,
                  "simulation speed over wall time (default: plant_sim.yaml)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--duration", args->duration_s, "stop everything after S seconds (default: until Ctrl-C)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--ready-timeout", args->ready_timeout_s, "seconds allowed for the processes to become ready")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--only", args->only,
                  "start only these roles, e.g. --only planner,executor on one host and --only plant_sim on "
                  "another (default: all three)")
      ->delimiter(',')
      ->check(CLI::IsMember({"plant_sim", "planner", "executor"}));
  cmd->callback([args, &exit_code] { exit_code = RunUp(*args); });
}

}  // namespace retarget::tools
