// discovery.server (issue 11): every process and the CLI as Fast DDS Discovery Server clients
// (`--discovery-server HOST:PORT,HOST:PORT`) of two redundant servers (ids 0 and 1, Debian's
// fast-discovery-server, i.e. `fastdds discovery -i <id>`):
//   1. a request completes;
//   2. a CLI without the flag (multicast discovery) finds no planner: nothing is discovered by
//      multicast, everything goes through the servers;
//   3. server 0 killed (by pid): a new CLI still discovers the system through server 1 and its
//      request completes; the processes were not restarted;
//   4. a malformed list is a usage error (exit 2).
#include "retarget/test/child_process.hpp"
#include "retarget/test/domain_id.hpp"
#include "retarget/test/files.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace {

using retarget::test::ChildProcess;
using retarget::test::ChildProcessOptions;
using std::chrono::seconds;

struct Outcome {
  int exit_code = -1;
  std::string describe;
};

Outcome RunToEnd(std::vector<std::string> argv, const ChildProcessOptions& options, seconds timeout) {
  ChildProcess child(std::move(argv), options);
  const auto status = child.WaitForExit(timeout);
  if (!status) child.Stop();
  return {status && status->exited ? status->exit_code : -1, child.Describe()};
}

TEST(DiscoveryServer, TheSystemRunsOnRedundantServersWithoutMulticast) {
  const int domain = retarget::test::UniqueDomainId(RETARGET_TEST_NAME);
  const std::string d = std::to_string(domain);
  // Ports between this domain's RTPS ports (7400 + 250 d + 0..~190) and the next domain's.
  const std::string port0 = std::to_string(7400 + 250 * domain + 230);
  const std::string port1 = std::to_string(7400 + 250 * domain + 231);
  const std::string servers = "127.0.0.1:" + port0 + ",127.0.0.1:" + port1;
  const std::string home = retarget::test::MakeTempDir("retarget-discovery-");
  ChildProcessOptions options;
  options.environment = {{"RETARGET_STATE_DIR", home + "/state"}, {"ROS_DISCOVERY_SERVER", ""}};

  options.name = "server0";
  ChildProcess server0({RETARGET_FAST_DISCOVERY_SERVER, "-i", "0", "-l", "127.0.0.1", "-p", port0}, options);
  options.name = "server1";
  ChildProcess server1({RETARGET_FAST_DISCOVERY_SERVER, "-i", "1", "-l", "127.0.0.1", "-p", port1}, options);
  ASSERT_TRUE(server0.WaitForStdout("Server is running", seconds(10))) << server0.Describe();
  ASSERT_TRUE(server1.WaitForStdout("Server is running", seconds(10))) << server1.Describe();

  options.name = "up";
  ChildProcess up({RETARGET_PROCESS_RETARGET, "up", "--domain-id", d, "--duration", "90", "--real-time-factor", "4",
                   "--discovery-server", servers},
                  options);
  ASSERT_TRUE(up.WaitForStdout("[up] all ready", seconds(30))) << up.Describe();

  auto request = [&](const std::string& psi_deg, std::optional<std::string> discovery, const std::string& name) {
    std::vector<std::string> argv = {RETARGET_PROCESS_RETARGET, "request", "--domain-id", d, "--vehicle", "sc-c",
                                     "--psi-deg", psi_deg, "--wait", "--discovery-timeout", "4"};
    if (discovery) argv.insert(argv.end(), {"--discovery-server", *discovery});
    options.name = name;
    return RunToEnd(argv, options, seconds(40));
  };

  const Outcome first = request("30", servers, "request-1");
  EXPECT_EQ(first.exit_code, 0) << first.describe << up.Describe();

  const Outcome multicast = request("40", std::nullopt, "request-multicast");
  EXPECT_EQ(multicast.exit_code, 3) << "a multicast-only CLI discovered the system:\n" << multicast.describe;
  EXPECT_NE(multicast.describe.find("no planner found"), std::string::npos) << multicast.describe;

  // Redundancy: one server gone, discovery of new participants goes on through the other.
  const auto killed = server0.Kill();
  EXPECT_FALSE(killed.exited) << server0.Describe();
  const Outcome after_kill = request("50", servers, "request-after-kill");
  EXPECT_EQ(after_kill.exit_code, 0) << after_kill.describe << up.Describe();
  EXPECT_TRUE(up.IsRunning()) << up.Describe();

  const Outcome bad = request("60", std::string("127.0.0.1"), "request-bad-list");
  EXPECT_EQ(bad.exit_code, 2) << bad.describe;

  EXPECT_TRUE(up.Stop().Succeeded()) << up.Describe();
  server1.Stop();
  if (!HasFailure()) std::filesystem::remove_all(home);
}

}  // namespace
