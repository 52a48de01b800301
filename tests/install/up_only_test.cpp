// up.only (issue 11): one role per host. `retarget up --only planner,executor` starts those two
// and no plant_sim; a second `retarget up --only plant_sim` (the simulator's host) completes
// the system, and a request through it completes.
#include "retarget/test/child_process.hpp"
#include "retarget/test/domain_id.hpp"
#include "retarget/test/files.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <string>

namespace {

using retarget::test::ChildProcess;
using retarget::test::ChildProcessOptions;
using std::chrono::seconds;

TEST(UpOnly, StartsASubsetAndTwoSubsetsMakeTheSystem) {
  const std::string home = retarget::test::MakeTempDir("retarget-up-only-");
  const std::string d = std::to_string(retarget::test::UniqueDomainId(RETARGET_TEST_NAME));
  ChildProcessOptions options;
  options.environment = {{"RETARGET_STATE_DIR", home + "/state"}};
  options.name = "up-control";
  ChildProcess control({RETARGET_PROCESS_RETARGET, "up", "--only", "planner,executor", "--domain-id", d, "--duration",
                        "60"},
                       options);
  ASSERT_TRUE(control.WaitForStdout("[up] all ready", seconds(30))) << control.Describe();
  const std::string out = control.ReadStdout();
  EXPECT_NE(out.find("[up] starting planner, executor on DDS domain"), std::string::npos) << control.Describe();
  EXPECT_EQ(out.find("[plant_sim]"), std::string::npos) << "plant_sim was started:\n" << control.Describe();
  EXPECT_EQ(out.find("plant_sim (pid"), std::string::npos) << control.Describe();

  options.name = "up-plant";
  ChildProcess plant({RETARGET_PROCESS_RETARGET, "up", "--only", "plant_sim", "--domain-id", d, "--duration", "60",
                      "--real-time-factor", "4"},
                     options);
  ASSERT_TRUE(plant.WaitForStdout("[up] all ready", seconds(30))) << plant.Describe();
  EXPECT_EQ(plant.ReadStdout().find("[planner]"), std::string::npos) << plant.Describe();

  options.name = "request";
  ChildProcess request({RETARGET_PROCESS_RETARGET, "request", "--domain-id", d, "--vehicle", "sc-b", "--psi-deg", "20",
                        "--wait"},
                       options);
  const auto status = request.WaitForExit(seconds(60));
  ASSERT_TRUE(status.has_value()) << request.Describe();
  EXPECT_TRUE(status->Succeeded()) << request.Describe() << control.Describe() << plant.Describe();

  // A role that does not exist is a usage error (exit 2).
  options.name = "up-bad";
  ChildProcess bad({RETARGET_PROCESS_RETARGET, "up", "--only", "planner,simulator", "--domain-id", d}, options);
  const auto bad_status = bad.WaitForExit(seconds(20));
  ASSERT_TRUE(bad_status.has_value()) << bad.Describe();
  EXPECT_EQ(bad_status->exit_code, 2) << bad.Describe();

  EXPECT_TRUE(plant.Stop().Succeeded()) << plant.Describe();
  EXPECT_TRUE(control.Stop().Succeeded()) << control.Describe();
}

}  // namespace
