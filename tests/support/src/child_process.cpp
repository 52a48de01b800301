#include "retarget/test/child_process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <map>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "retarget/test/files.hpp"

extern char** environ;

namespace retarget::test {

namespace {

constexpr std::chrono::milliseconds kPollPeriod(10);

std::string BaseName(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

ExitStatus FromWaitStatus(int status) {
  ExitStatus result;
  if (WIFEXITED(status)) {
    result.exited = true;
    result.exit_code = WEXITSTATUS(status);
  } else if (WIFSIGNALED(status)) {
    result.signal = WTERMSIG(status);
  }
  return result;
}

// RAII for the posix_spawn attribute objects.
struct SpawnSetup {
  posix_spawn_file_actions_t actions;
  posix_spawnattr_t attributes;
  SpawnSetup() {
    posix_spawn_file_actions_init(&actions);
    posix_spawnattr_init(&attributes);
  }
  ~SpawnSetup() {
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attributes);
  }
};

}  // namespace

std::string ExitStatus::ToString() const {
  std::ostringstream text;
  if (exited) {
    text << "exit code " << exit_code;
  } else if (signal != 0) {
    text << "killed by signal " << signal << " (" << ::strsignal(signal) << ")";
  } else {
    text << "unknown end";
  }
  return text.str();
}

ChildProcess::ChildProcess(std::vector<std::string> argv, ChildProcessOptions options) : argv_(std::move(argv)) {
  if (argv_.empty() || argv_.front().empty()) {
    throw std::runtime_error("ChildProcess: empty command line");
  }
  name_ = options.name.empty() ? BaseName(argv_.front()) : options.name;
  const std::string folder = options.output_dir.empty() ? MakeTempDir("retarget-" + name_) : options.output_dir;
  stdout_path_ = folder + "/" + name_ + ".stdout";
  stderr_path_ = folder + "/" + name_ + ".stderr";

  // Environment: the parent's, with the overrides replacing or adding variables.
  std::map<std::string, std::string> overrides(options.environment.begin(), options.environment.end());
  std::vector<std::string> environment;
  for (char** entry = environ; entry != nullptr && *entry != nullptr; ++entry) {
    const std::string variable(*entry);
    const std::string key = variable.substr(0, variable.find('='));
    if (overrides.count(key) == 0) environment.push_back(variable);
  }
  for (const auto& [key, value] : overrides) environment.push_back(key + "=" + value);

  std::vector<char*> argv_pointers;
  for (std::string& argument : argv_) argv_pointers.push_back(argument.data());
  argv_pointers.push_back(nullptr);
  std::vector<char*> env_pointers;
  for (std::string& variable : environment) env_pointers.push_back(variable.data());
  env_pointers.push_back(nullptr);

  SpawnSetup setup;
  posix_spawn_file_actions_addopen(&setup.actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&setup.actions, STDOUT_FILENO, stdout_path_.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&setup.actions, STDERR_FILENO, stderr_path_.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  // The child starts with an empty signal mask and default handlers, whatever the test's are
  // (gtest, or a process that blocked signals for a sigwait thread).
  sigset_t empty_mask;
  sigemptyset(&empty_mask);
  posix_spawnattr_setsigmask(&setup.attributes, &empty_mask);
  sigset_t defaults;
  sigemptyset(&defaults);
  for (int signal_number : {SIGINT, SIGTERM, SIGPIPE, SIGCHLD, SIGHUP}) sigaddset(&defaults, signal_number);
  posix_spawnattr_setsigdefault(&setup.attributes, &defaults);
  // Same process group as the test: if ctest kills the test's group on timeout, children go too.
  posix_spawnattr_setflags(&setup.attributes, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);

  const bool has_slash = argv_.front().find('/') != std::string::npos;
  const int error = has_slash ? ::posix_spawn(&pid_, argv_.front().c_str(), &setup.actions, &setup.attributes,
                                              argv_pointers.data(), env_pointers.data())
                              : ::posix_spawnp(&pid_, argv_.front().c_str(), &setup.actions, &setup.attributes,
                                               argv_pointers.data(), env_pointers.data());
  if (error != 0) {
    pid_ = -1;
    throw std::runtime_error("ChildProcess: cannot start '" + argv_.front() + "': " + std::strerror(error));
  }
}

ChildProcess::~ChildProcess() {
  if (pid_ > 0 && !exit_status_) Stop();
}

ChildProcess::ChildProcess(ChildProcess&& other) noexcept
    : argv_(std::move(other.argv_)),
      name_(std::move(other.name_)),
      stdout_path_(std::move(other.stdout_path_)),
      stderr_path_(std::move(other.stderr_path_)),
      pid_(other.pid_),
      exit_status_(std::move(other.exit_status_)) {
  other.pid_ = -1;
  other.exit_status_.reset();
}

ChildProcess& ChildProcess::operator=(ChildProcess&& other) noexcept {
  if (this != &other) {
    if (pid_ > 0 && !exit_status_) Stop();
    argv_ = std::move(other.argv_);
    name_ = std::move(other.name_);
    stdout_path_ = std::move(other.stdout_path_);
    stderr_path_ = std::move(other.stderr_path_);
    pid_ = other.pid_;
    exit_status_ = std::move(other.exit_status_);
    other.pid_ = -1;
    other.exit_status_.reset();
  }
  return *this;
}

bool ChildProcess::Reap(bool block) {
  if (exit_status_) return true;
  if (pid_ <= 0) return true;
  int status = 0;
  for (;;) {
    const pid_t result = ::waitpid(pid_, &status, block ? 0 : WNOHANG);
    if (result == pid_) {
      exit_status_ = FromWaitStatus(status);
      return true;
    }
    if (result == 0) return false;       // still running
    if (errno == EINTR) continue;
    // ECHILD: someone else reaped it (should not happen); record an unknown end.
    exit_status_ = ExitStatus{};
    return true;
  }
}

bool ChildProcess::IsRunning() { return !Reap(false); }

std::optional<ExitStatus> ChildProcess::WaitForExit(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!Reap(false)) {
    if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
    std::this_thread::sleep_for(kPollPeriod);
  }
  return exit_status_;
}

ExitStatus ChildProcess::Stop(std::chrono::milliseconds grace) {
  if (pid_ <= 0) return exit_status_.value_or(ExitStatus{});
  if (!Reap(false)) {
    ::kill(pid_, SIGTERM);  // by pid; the pid is ours until we reap it
    if (!WaitForExit(grace)) {
      ::kill(pid_, SIGKILL);
      Reap(true);
    }
  }
  return *exit_status_;
}

ExitStatus ChildProcess::Kill() {
  if (pid_ <= 0) return exit_status_.value_or(ExitStatus{});
  if (!Reap(false)) {
    ::kill(pid_, SIGKILL);
    Reap(true);
  }
  return *exit_status_;
}

bool ChildProcess::SendSignal(int signal_number) {
  if (pid_ <= 0 || Reap(false)) return false;
  return ::kill(pid_, signal_number) == 0;
}

std::string ChildProcess::ReadStdout() const { return ReadFile(stdout_path_); }

std::string ChildProcess::ReadStderr() const { return ReadFile(stderr_path_); }

bool ChildProcess::WaitForStdout(std::string_view text, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (ReadStdout().find(text) != std::string::npos) return true;
    if (!IsRunning()) return ReadStdout().find(text) != std::string::npos;  // it may have flushed at exit
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(kPollPeriod);
  }
}

std::string ChildProcess::Describe() const {
  std::ostringstream text;
  text << name_ << " (pid " << pid_ << "): "
       << (exit_status_ ? exit_status_->ToString() : std::string(pid_ > 0 ? "running" : "not started"))
       << "\n  command:";
  for (const std::string& argument : argv_) text << ' ' << argument;
  text << "\n  stdout (" << stdout_path_ << "), last lines:\n" << LastLines(ReadStdout(), 15)
       << "\n  stderr (" << stderr_path_ << "), last lines:\n" << LastLines(ReadStderr(), 15);
  return text.str();
}

}  // namespace retarget::test
