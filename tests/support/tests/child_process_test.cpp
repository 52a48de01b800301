// Unit tests of retarget_test_support: ChildProcess, UniqueDomainId, file helpers.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "retarget/test/child_process.hpp"
#include "retarget/test/domain_id.hpp"
#include "retarget/test/files.hpp"

namespace retarget::test {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

bool PidExists(pid_t pid) { return ::kill(pid, 0) == 0 || errno != ESRCH; }

TEST(ChildProcess, CapturesOutputAndExitCode) {
  ChildProcess child({"/bin/sh", "-c", "echo hello; echo oops >&2; exit 3"});
  const auto status = child.WaitForExit(seconds(10));
  ASSERT_TRUE(status.has_value()) << child.Describe();
  EXPECT_TRUE(status->exited);
  EXPECT_EQ(status->exit_code, 3);
  EXPECT_FALSE(status->Succeeded());
  EXPECT_EQ(status->ToString(), "exit code 3");
  EXPECT_EQ(child.ReadStdout(), "hello\n");
  EXPECT_EQ(child.ReadStderr(), "oops\n");
  EXPECT_FALSE(child.IsRunning());
}

TEST(ChildProcess, LooksUpNamesInPathAndPassesEnvironment) {
  ChildProcessOptions options;
  options.environment = {{"RETARGET_CHILD_TEST_VALUE", "42"}, {"HOME", "/nowhere"}};
  ChildProcess child({"sh", "-c", "echo $RETARGET_CHILD_TEST_VALUE $HOME"}, options);
  ASSERT_TRUE(child.WaitForExit(seconds(10)).has_value());
  EXPECT_EQ(child.ReadStdout(), "42 /nowhere\n");
  EXPECT_EQ(child.name(), "sh");
}

TEST(ChildProcess, StopSendsSigtermFirst) {
  ChildProcess child({"/bin/sleep", "30"});
  EXPECT_TRUE(child.IsRunning());
  const auto started = std::chrono::steady_clock::now();
  const ExitStatus status = child.Stop(seconds(5));
  EXPECT_LT(std::chrono::steady_clock::now() - started, seconds(4));
  EXPECT_FALSE(status.exited);
  EXPECT_EQ(status.signal, SIGTERM) << status.ToString();
  EXPECT_FALSE(PidExists(child.pid()));
  // Idempotent: stopping again reports the same end and signals nothing.
  EXPECT_EQ(child.Stop().signal, SIGTERM);
  EXPECT_FALSE(child.SendSignal(SIGTERM));
}

TEST(ChildProcess, StopEscalatesToSigkillWhenSigtermIsIgnored) {
  ChildProcess child({"/bin/sh", "-c", "trap '' TERM; echo ready; while :; do sleep 0.05; done"});
  ASSERT_TRUE(child.WaitForStdout("ready", seconds(10))) << child.Describe();
  const ExitStatus status = child.Stop(milliseconds(300));
  EXPECT_EQ(status.signal, SIGKILL) << status.ToString();
  EXPECT_FALSE(PidExists(child.pid()));
}

TEST(ChildProcess, KillIsImmediate) {
  ChildProcess child({"/bin/sleep", "30"});
  const ExitStatus status = child.Kill();
  EXPECT_EQ(status.signal, SIGKILL);
  ASSERT_TRUE(child.exit_status().has_value());
  EXPECT_EQ(child.exit_status()->signal, SIGKILL);
}

TEST(ChildProcess, ChildStartsWithEmptySignalMaskWhateverTheParentBlocks) {
  sigset_t block, previous;
  sigemptyset(&block);
  sigaddset(&block, SIGTERM);
  ASSERT_EQ(::pthread_sigmask(SIG_BLOCK, &block, &previous), 0);
  ChildProcess child({"/bin/sleep", "30"});
  ::pthread_sigmask(SIG_SETMASK, &previous, nullptr);
  // Had the child inherited the blocked SIGTERM, Stop would have to escalate to SIGKILL.
  EXPECT_EQ(child.Stop(seconds(5)).signal, SIGTERM);
}

TEST(ChildProcess, DestructorStopsAndReaps) {
  pid_t pid = -1;
  {
    ChildProcess child({"/bin/sleep", "30"});
    pid = child.pid();
    ASSERT_TRUE(PidExists(pid));
  }
  // Reaped: not even a zombie is left, so waitpid has nothing to report.
  EXPECT_FALSE(PidExists(pid));
  EXPECT_EQ(::waitpid(pid, nullptr, WNOHANG), -1);
}

TEST(ChildProcess, MovedProcessIsStoppedOnce) {
  ChildProcess first({"/bin/sleep", "30"});
  const pid_t pid = first.pid();
  ChildProcess second(std::move(first));
  EXPECT_EQ(second.pid(), pid);
  EXPECT_TRUE(second.IsRunning());
  EXPECT_EQ(second.Stop().signal, SIGTERM);
}

TEST(ChildProcess, WaitForStdoutGivesUpWhenTheChildExits) {
  ChildProcess child({"/bin/sh", "-c", "echo something-else"});
  const auto started = std::chrono::steady_clock::now();
  EXPECT_FALSE(child.WaitForStdout("never printed", seconds(20)));
  EXPECT_LT(std::chrono::steady_clock::now() - started, seconds(10));
  EXPECT_NE(child.Describe().find("exit code 0"), std::string::npos) << child.Describe();
  EXPECT_NE(child.Describe().find("something-else"), std::string::npos) << child.Describe();
}

TEST(ChildProcess, UnknownProgramThrowsNamingIt) {
  try {
    ChildProcess child({"/nonexistent/retarget_no_such_program"});
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("/nonexistent/retarget_no_such_program"), std::string::npos)
        << error.what();
    EXPECT_NE(std::string(error.what()).find("No such file"), std::string::npos) << error.what();
  }
  EXPECT_THROW(ChildProcess(std::vector<std::string>{}), std::runtime_error);
}

TEST(UniqueDomainId, InRangeStableAndDistinct) {
  ::unsetenv("RETARGET_TEST_DOMAIN_ID");
  const int first = UniqueDomainId("UniqueDomainId.first");
  const int second = UniqueDomainId("UniqueDomainId.second");
  EXPECT_GE(first, 1);
  EXPECT_LE(first, 232);
  EXPECT_GE(second, 1);
  EXPECT_LE(second, 232);
  EXPECT_NE(first, second);
  EXPECT_EQ(UniqueDomainId("UniqueDomainId.first"), first);
}

TEST(UniqueDomainId, ClaimIsVisibleToOtherProcesses) {
  ::unsetenv("RETARGET_TEST_DOMAIN_ID");
  const int id = UniqueDomainId("UniqueDomainId.claim");
  const char* tmpdir = std::getenv("TMPDIR");
  const std::string lock = std::string(tmpdir != nullptr && *tmpdir != '\0' ? tmpdir : "/tmp") +
                           "/retarget-test-domains/" + std::to_string(id) + ".lock";
  // flock(1) -n fails with exit code 1 when another process holds the lock.
  ChildProcess probe({"flock", "-n", lock, "true"});
  const auto status = probe.WaitForExit(seconds(10));
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(status->exit_code, 1) << probe.Describe();
}

TEST(UniqueDomainId, EnvironmentOverrideIsCheckedAndUsed) {
  ::setenv("RETARGET_TEST_DOMAIN_ID", "17", 1);
  EXPECT_EQ(UniqueDomainId("UniqueDomainId.forced"), 17);
  ::setenv("RETARGET_TEST_DOMAIN_ID", "233", 1);
  try {
    UniqueDomainId("UniqueDomainId.forced");
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("RETARGET_TEST_DOMAIN_ID='233'"), std::string::npos) << error.what();
  }
  ::setenv("RETARGET_TEST_DOMAIN_ID", "7x", 1);
  EXPECT_THROW(UniqueDomainId("UniqueDomainId.forced"), std::runtime_error);
  ::unsetenv("RETARGET_TEST_DOMAIN_ID");
}

TEST(Files, LastLinesAndTempDir) {
  EXPECT_EQ(LastLines("a\nb\nc\n", 2), "b\nc\n");
  EXPECT_EQ(LastLines("a\nb\nc", 2), "b\nc");
  EXPECT_EQ(LastLines("a\nb\n", 5), "a\nb\n");
  EXPECT_EQ(LastLines("", 3), "");
  const std::string folder = MakeTempDir("retarget-files-test");
  EXPECT_EQ(::access(folder.c_str(), W_OK), 0);
  EXPECT_EQ(ReadFile(folder + "/missing"), "");
  ::rmdir(folder.c_str());
}

}  // namespace
}  // namespace retarget::test
