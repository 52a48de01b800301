// The `retarget` binary's exit-code table (tools/exit_codes.hpp), per subcommand, run as a
// child process: 0 success, 1 negative outcome, 2 usage error (CLI11's parse errors
// included), 3 environment. The offline subcommands' outcomes are also tested in-process
// (tools/offline/offline_commands_test.cpp); here every subcommand's usage errors and the
// online ones' environment errors and negative outcomes, on a DDS domain of this test's own.
#include "retarget/test/child_process.hpp"
#include "retarget/test/domain_id.hpp"
#include "retarget/test/files.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <string>
#include <vector>

namespace {

using retarget::test::ChildProcess;

struct CliResult {
  int exit_code = -1;
  int signal = 0;
  std::string out, err, description;
};

CliResult Retarget(std::vector<std::string> args, std::chrono::seconds timeout = std::chrono::seconds(60)) {
  args.insert(args.begin(), RETARGET_PROCESS_RETARGET);
  // The processes `up` starts keep their journals here, not in the user's state folder.
  static const std::string state_dir = retarget::test::MakeTempDir("retarget-cli-state");
  retarget::test::ChildProcessOptions options;
  options.environment = {{"RETARGET_STATE_DIR", state_dir}};
  ChildProcess p(args, options);
  CliResult run;
  const auto status = p.WaitForExit(timeout);
  const retarget::test::ExitStatus final_status = status ? *status : p.Stop();
  run.exit_code = final_status.exited ? final_status.exit_code : -1;
  run.signal = final_status.signal;
  run.out = p.ReadStdout();
  run.err = p.ReadStderr();
  run.description = p.Describe();
  return run;
}

std::string Domain() {
  static const int domain = retarget::test::UniqueDomainId(RETARGET_TEST_NAME);
  return std::to_string(domain);
}

bool Has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

const std::vector<std::string> kSubcommands = {"plan", "sweep", "fleet", "up", "request", "echo", "record", "plot", "security"};

TEST(CliExitCodes, HelpOfEverySubcommandShowsTheTableAndExitsZero) {
  for (const std::string& sub : kSubcommands) {
    const CliResult r = Retarget({sub, "--help"});
    EXPECT_EQ(r.exit_code, 0) << r.description;
    EXPECT_TRUE(Has(r.out, "Exit status (every subcommand)")) << sub << ":\n" << r.out;
    EXPECT_TRUE(Has(r.out, "3  environment")) << sub;
  }
  const CliResult r = Retarget({"--help"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_TRUE(Has(r.out, "2  usage error")) << r.out;
}

TEST(CliExitCodes, ParseErrorsOfEverySubcommandAreUsageErrors) {
  // CLI11 alone would exit 109 (extras), 106 (required) or 105 (conversion).
  for (const std::string& sub : kSubcommands) {
    const CliResult r = Retarget({sub, "--no-such-option"});
    EXPECT_EQ(r.exit_code, 2) << sub << ": " << r.description;
  }
  EXPECT_EQ(Retarget({}).exit_code, 2);
  EXPECT_EQ(Retarget({"frobnicate"}).exit_code, 2);
  EXPECT_EQ(Retarget({"request", "--vehicle", "sc-c"}).exit_code, 2);                       // --psi-deg missing
  EXPECT_EQ(Retarget({"request", "--vehicle", "sc-c", "--psi-deg", "ninety"}).exit_code, 2);  // not a number
  EXPECT_EQ(Retarget({"echo", "velocity"}).exit_code, 2);
  EXPECT_EQ(Retarget({"echo", "telemetry", "--count", "-1"}).exit_code, 2);
  EXPECT_EQ(Retarget({"plot", "/nonexistent-dir/run.csv", "--out", "x.png"}).exit_code, 2);
  EXPECT_EQ(Retarget({"up", "--config", "/nonexistent-config-dir"}).exit_code, 2);
  EXPECT_EQ(Retarget({"plan", "--model", "C", "--psi-deg", "45", "--distance", "0.5"}).exit_code, 2);
  EXPECT_EQ(Retarget({"sweep", "--psi-deg", "30:10:5"}).exit_code, 2);
  EXPECT_EQ(Retarget({"security"}).exit_code, 2);                                   // no action
  EXPECT_EQ(Retarget({"security", "init"}).exit_code, 2);                           // DIR missing
  EXPECT_EQ(Retarget({"security", "check", "/nonexistent-security-dir"}).exit_code, 2);
  EXPECT_EQ(Retarget({"security", "add-operator", "/nonexistent-security-dir", "bob"}).exit_code, 2);
}

// The case: a 300-character vehicle id aborted `request` with SIGABRT in fastcdr.
TEST(CliExitCodes, AVehicleIdBeyondTheBoundIsAUsageErrorNotACrash) {
  const std::string long_id(300, 'v');
  const CliResult r = Retarget({"request", "--domain-id", Domain(), "--vehicle", long_id, "--psi-deg", "10"});
  EXPECT_EQ(r.signal, 0) << r.description;
  EXPECT_EQ(r.exit_code, 2) << r.description;
  EXPECT_TRUE(Has(r.err, "vehicle id is 300 characters long; at most 64 are allowed")) << r.err;
  for (const char* sub : {"echo", "record"}) {
    std::vector<std::string> args = {sub, "--domain-id", Domain(), "--vehicle", long_id};
    if (std::string(sub) == "echo") args.push_back("telemetry");
    if (std::string(sub) == "record") args.insert(args.end(), {"--out", "/dev/null"});
    const CliResult e = Retarget(args);
    EXPECT_EQ(e.exit_code, 2) << e.description;
  }
  EXPECT_EQ(Retarget({"request", "--vehicle", "sc c", "--psi-deg", "10"}).exit_code, 2);
}

TEST(CliExitCodes, AnAngleTooLargeToWrapIsAUsageError) {
  const CliResult r = Retarget({"request", "--domain-id", Domain(), "--vehicle", "sc-c", "--psi-deg", "1e300"});
  EXPECT_EQ(r.exit_code, 2) << r.description;
  EXPECT_TRUE(Has(r.err, "wrapping a larger angle is meaningless")) << r.err;
  EXPECT_EQ(Retarget({"plan", "--model", "C", "--psi-deg", "1e300"}).exit_code, 2);
}

TEST(CliExitCodes, NoPlannerIsAnEnvironmentErrorWithinTheDiscoveryTimeout) {
  const auto start = std::chrono::steady_clock::now();
  const CliResult r = Retarget({"request", "--domain-id", Domain(), "--vehicle", "sc-c", "--psi-deg", "10",
                          "--discovery-timeout", "0.5"});
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(r.exit_code, 3) << r.description;
  EXPECT_TRUE(Has(r.err, "no planner found on DDS domain " + Domain() + " within 0.5 s")) << r.err;
  EXPECT_LT(elapsed, 4.5) << "--discovery-timeout 0.5 not applied (the fixed wait was 5 s)";
}

TEST(CliExitCodes, FewerMessagesOrRowsThanAskedForIsANegativeOutcome) {
  const CliResult echo = Retarget({"echo", "telemetry", "--domain-id", Domain(), "--count", "1", "--duration", "0.5"});
  EXPECT_EQ(echo.exit_code, 1) << echo.description;
  const std::string csv = retarget::test::MakeTempDir("retarget-cli") + "/run.csv";
  const CliResult record = Retarget({"record", "--domain-id", Domain(), "--out", csv, "--duration", "0.5"});
  EXPECT_EQ(record.exit_code, 1) << record.description;
}

TEST(CliExitCodes, FilesThatCannotBeWrittenOrDrawnAreEnvironmentErrors) {
  const CliResult record = Retarget({"record", "--domain-id", Domain(), "--out", "/nonexistent-dir/run.csv", "--duration", "0.5"});
  EXPECT_EQ(record.exit_code, 3) << record.description;
  const CliResult sweep = Retarget({"sweep", "--model", "B", "--psi-deg", "10:10:1", "--csv", "/nonexistent-dir/s.csv"});
  EXPECT_EQ(sweep.exit_code, 3) << sweep.description;
  const std::string dir = retarget::test::MakeTempDir("retarget-cli");
  std::ofstream(dir + "/garbage.csv") << "this is not a recording\n";
  const CliResult plot = Retarget({"plot", dir + "/garbage.csv", "--out", dir + "/x.png"});
  EXPECT_EQ(plot.exit_code, 3) << plot.description;
}

TEST(CliExitCodes, PlanOutcomes) {
  EXPECT_EQ(Retarget({"plan", "--model", "B", "--psi-deg", "30"}).exit_code, 0);
  EXPECT_EQ(Retarget({"plan", "--model", "C", "--psi-deg", "45", "--max-time-ms", "0.000001"}).exit_code, 1);
}

// `security`: an unusable folder is a negative outcome of `check`; a folder init must not
// overwrite is an environment error.
TEST(CliExitCodes, SecurityOutcomes) {
  const std::string dir = retarget::test::MakeTempDir("retarget-cli-security");
  const CliResult check = Retarget({"security", "check", dir});  // empty: no identity in it
  EXPECT_EQ(check.exit_code, 1) << check.description;
  std::ofstream(dir + "/notes.txt") << "not a security folder\n";
  const CliResult init = Retarget({"security", "init", dir});
  EXPECT_EQ(init.exit_code, 3) << init.description;
  EXPECT_TRUE(Has(init.err, dir)) << init.err;
}

// A config with a typo: the planner refuses to start, naming file, line and key, and `up`
// reports that it cannot bring the system up.
TEST(CliExitCodes, UpWithAConfigTypoIsAnEnvironmentError) {
  const std::string dir = retarget::test::MakeTempDir("retarget-cli-config");
  for (const char* file : {"vehicles.yaml", "plant_sim.yaml", "planner.yaml", "executor.yaml", "dds_profiles.xml"}) {
    std::ofstream(dir + "/" + file) << retarget::test::ReadFile(std::string(RETARGET_TEST_CONFIG_DIR) + "/" + file);
  }
  std::ofstream(dir + "/planner.yaml", std::ios::app) << "worker_thread: 4\n";
  const CliResult r = Retarget({"up", "--domain-id", Domain(), "--config", dir, "--duration", "30"});
  EXPECT_EQ(r.exit_code, 3) << r.description;
  EXPECT_TRUE(Has(r.out + r.err, "unknown setting (did you mean 'worker_threads'?)")) << r.out << r.err;
}

}  // namespace
