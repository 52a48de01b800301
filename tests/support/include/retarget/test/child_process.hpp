#pragma once

/// @file
/// ChildProcess: a process started by a multi-process test, which the test owns and always
/// ends by its pid (SIGTERM, then SIGKILL) and reaps, never by process name.
///
/// @code
///   retarget::test::ChildProcess sim({RETARGET_PROCESS_PLANT_SIM, "--domain-id", std::to_string(domain),
///                                     "--duration", "60"});
///   ASSERT_TRUE(sim.WaitForStdout("ready", std::chrono::seconds(10))) << sim.Describe();
///   ...
///   const retarget::test::ExitStatus status = sim.Stop();   // SIGTERM, up to 5 s, then SIGKILL
///   EXPECT_TRUE(status.Succeeded()) << sim.Describe();
/// @endcode

#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace retarget::test {

/// How a child process ended.
struct ExitStatus {
  bool exited = false;  ///< it returned from main / called exit()
  int exit_code = -1;   ///< exit code, when `exited`
  int signal = 0;       ///< the signal that killed it, when not `exited`
  /// True for exit code 0.
  bool Succeeded() const { return exited && exit_code == 0; }
  /// "exit code 3", "killed by signal 9 (Killed)".
  std::string ToString() const;
};

/// Optional settings of a ChildProcess.
struct ChildProcessOptions {
  /// Variables added to (or overriding) the parent's environment.
  std::vector<std::pair<std::string, std::string>> environment;
  /// Folder for `<name>.stdout` and `<name>.stderr`; empty: a new folder under $TMPDIR or /tmp.
  std::string output_dir;
  /// Label used in file names and messages; empty: the file name of argv[0].
  std::string name;
};

/// A child process started with posix_spawn, stdout and stderr captured to files, stdin
/// from /dev/null, default signal dispositions and an empty signal mask (whatever the test's
/// own are). Move-only. The destructor stops it (Stop()) if still running and always reaps it,
/// so a failing test leaves no process behind.
class ChildProcess {
 public:
  /// Starts argv[0] (a path, or a name looked up in PATH) with arguments argv[1..].
  /// @throws std::runtime_error naming the program if argv is empty or it cannot be started.
  explicit ChildProcess(std::vector<std::string> argv, ChildProcessOptions options = {});
  ~ChildProcess();

  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ChildProcess(ChildProcess&& other) noexcept;
  ChildProcess& operator=(ChildProcess&& other) noexcept;

  /// The child's pid (valid until reaped; kept for messages afterwards).
  pid_t pid() const { return pid_; }
  /// The label of this process.
  const std::string& name() const { return name_; }

  /// True while the child has not exited. Reaps it (without blocking) once it has.
  bool IsRunning();

  /// Waits up to `timeout` for the child to exit by itself; its status, or nothing if still running.
  std::optional<ExitStatus> WaitForExit(std::chrono::milliseconds timeout);

  /// SIGTERM by pid, wait up to `grace` for it to exit, then SIGKILL by pid; always reaps.
  /// Returns how it ended (also if it had already exited). Idempotent.
  ExitStatus Stop(std::chrono::milliseconds grace = std::chrono::seconds(5));

  /// SIGKILL by pid now and reap (a crash, as in "the simulator killed mid-manoeuvre").
  ExitStatus Kill();

  /// Sends `signal_number` by pid if the child is still running; false if it is not.
  bool SendSignal(int signal_number);

  /// How it ended, once reaped.
  const std::optional<ExitStatus>& exit_status() const { return exit_status_; }

  /// Paths of the captured output files.
  const std::string& stdout_path() const { return stdout_path_; }
  const std::string& stderr_path() const { return stderr_path_; }
  /// Everything the child wrote so far.
  std::string ReadStdout() const;
  std::string ReadStderr() const;

  /// Polls stdout every 10 ms until it contains `text`; false on timeout or if the child
  /// exits without having written it.
  bool WaitForStdout(std::string_view text, std::chrono::milliseconds timeout);

  /// One paragraph for a failing assertion: name, pid, state, command line, and the last
  /// lines of stdout and stderr.
  std::string Describe() const;

 private:
  bool Reap(bool block);

  std::vector<std::string> argv_;
  std::string name_;
  std::string stdout_path_;
  std::string stderr_path_;
  pid_t pid_ = -1;
  std::optional<ExitStatus> exit_status_;
};

}  // namespace retarget::test
