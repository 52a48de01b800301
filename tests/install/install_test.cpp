// install.relocated (issue 11): the system installed into a temporary prefix works from there.
//   1. `cmake --install <this build tree> --prefix <tmp>/prefix --strip` (0.4 s here);
//   2. the installed binaries, stripped of debug information, contain neither the source nor
//      the build tree's path (nothing absolute compiled in);
//   3. the installed config is the one used: its vehicle sc-c is renamed sc-installed, which
//      no other config knows;
//   4. `<prefix>/bin/retarget up` (no --config: found relative to itself, as are its three
//      processes in <prefix>/libexec/retarget/) and `<prefix>/bin/retarget request --wait` for
//      sc-installed complete, run from <tmp> with PATH=/usr/bin:/bin;
//   5. the prefix moved elsewhere (mv) still works: `retarget plan` and `up` there.
#include "retarget/test/child_process.hpp"
#include "retarget/test/domain_id.hpp"
#include "retarget/test/files.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using retarget::test::ChildProcess;
using retarget::test::ChildProcessOptions;
using std::chrono::seconds;

ChildProcessOptions Isolated(const std::string& home, const std::string& name) {
  ChildProcessOptions options;
  options.name = name;
  options.environment = {{"PATH", "/usr/bin:/bin"},
                         {"RETARGET_STATE_DIR", home + "/state"},
                         {"HOME", home},
                         {"LD_LIBRARY_PATH", ""}};
  return options;
}

// Runs argv to completion (bounded by `timeout`); its exit status, with output on failure.
int RunToEnd(std::vector<std::string> argv, const ChildProcessOptions& options, seconds timeout, std::string* describe) {
  ChildProcess child(std::move(argv), options);
  const auto status = child.WaitForExit(timeout);
  if (!status) child.Stop();
  *describe = child.Describe();
  return status && status->exited ? status->exit_code : -1;
}

bool Contains(const std::string& file, const std::string& needle) {
  return retarget::test::ReadFile(file).find(needle) != std::string::npos;
}

// One nominal retarget from `prefix`: up, then request --wait for sc-installed.
void NominalRetargetFrom(const std::string& prefix, const std::string& home, int domain) {
  const std::string cli = prefix + "/bin/retarget";
  const std::string d = std::to_string(domain);
  ChildProcess up({cli, "up", "--domain-id", d, "--duration", "60", "--real-time-factor", "4"},
                  Isolated(home, "up"));
  ASSERT_TRUE(up.WaitForStdout("[up] all ready", seconds(30))) << up.Describe();
  // The processes it started are the installed ones.
  EXPECT_NE(up.ReadStdout().find("config " + prefix + "/share/retarget/config"), std::string::npos) << up.Describe();
  std::string describe;
  const int rc = RunToEnd({cli, "request", "--domain-id", d, "--vehicle", "sc-installed", "--psi-deg", "30", "--wait"},
                     Isolated(home, "request"), seconds(60), &describe);
  EXPECT_EQ(rc, 0) << describe << "\n" << up.Describe();
  EXPECT_NE(describe.find("completed"), std::string::npos) << describe;
  EXPECT_TRUE(up.Stop().Succeeded()) << up.Describe();
}

TEST(Install, RunsFromARelocatedPrefixWithoutTheSourceTree) {
  const std::string home = retarget::test::MakeTempDir("retarget-install-");
  const std::string prefix = home + "/prefix";
  std::string describe;

  const auto begin = std::chrono::steady_clock::now();
  ASSERT_EQ(RunToEnd({RETARGET_CMAKE_COMMAND, "--install", RETARGET_BUILD_DIR, "--prefix", prefix, "--strip"}, Isolated(home, "install"),
                seconds(120), &describe),
            0)
      << describe;
  std::printf("cmake --install took %.1f s\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count());

  const std::vector<std::string> binaries = {prefix + "/bin/retarget", prefix + "/libexec/retarget/plant_sim",
                                             prefix + "/libexec/retarget/planner",
                                             prefix + "/libexec/retarget/executor",
                                             prefix + "/libexec/retarget/retarget-dds"};
  for (const std::string& binary : binaries) {
    ASSERT_TRUE(fs::is_regular_file(binary)) << binary << " not installed";
    const std::string stripped = home + "/" + fs::path(binary).filename().string() + ".stripped";
    ASSERT_EQ(RunToEnd({"/usr/bin/strip", "--strip-all", "-o", stripped, binary}, Isolated(home, "strip"), seconds(30),
                  &describe),
              0)
        << describe;
    // A compiled-in path breaks a package: find data with retarget/common/install_paths.hpp
    // (config::DefaultConfigDir(), config::ShareFile("...")) and install it under share/retarget/.
    EXPECT_FALSE(Contains(stripped, RETARGET_SOURCE_DIR "/"))
        << binary << " has the source tree's path compiled in (`strings " << stripped << " | grep "
        << RETARGET_SOURCE_DIR << "`); use retarget/common/install_paths.hpp";
    EXPECT_FALSE(Contains(stripped, RETARGET_BUILD_DIR "/"))
        << binary << " has the build tree's path compiled in; use retarget/common/install_paths.hpp";
    if (!HasFailure()) fs::remove(stripped);
  }
  for (const char* file : {"/share/retarget/config/vehicles.yaml", "/share/retarget/config/planner.yaml",
                           "/share/retarget/config/executor.yaml", "/share/retarget/config/plant_sim.yaml",
                           "/share/retarget/config/dds_profiles.xml", "/share/retarget/plot/plot_telemetry.py",
                           "/share/retarget/plot/paper_figures.py", "/lib/systemd/system/retarget-planner.service",
                           "/lib/systemd/system/retarget-executor.service",
                           "/lib/systemd/system/retarget-plant_sim.service"}) {
    EXPECT_TRUE(fs::is_regular_file(prefix + file)) << prefix + file << " not installed";
  }
  EXPECT_TRUE(Contains(prefix + "/lib/systemd/system/retarget-planner.service",
                       "ExecStart=" + prefix + "/libexec/retarget/planner "));

  // A vehicle only the installed config knows.
  const std::string vehicles = prefix + "/share/retarget/config/vehicles.yaml";
  const std::string text = std::regex_replace(retarget::test::ReadFile(vehicles), std::regex("id: sc-c\\b"),
                                              "id: sc-installed");
  ASSERT_NE(text.find("id: sc-installed"), std::string::npos);
  std::ofstream(vehicles) << text;

  NominalRetargetFrom(prefix, home, retarget::test::UniqueDomainId(RETARGET_TEST_NAME));
  if (HasFatalFailure()) return;

  // Moved: nothing refers to the prefix it was installed into (the units aside).
  const std::string moved = home + "/moved";
  fs::rename(prefix, moved);
  ASSERT_EQ(RunToEnd({moved + "/bin/retarget", "plan", "--model", "C", "--psi-deg", "30"}, Isolated(home, "plan"),
                seconds(60), &describe),
            0)
      << describe;
  NominalRetargetFrom(moved, home, retarget::test::UniqueDomainId(std::string(RETARGET_TEST_NAME) + ".moved"));
  if (!HasFailure()) fs::remove_all(home);
}

}  // namespace
