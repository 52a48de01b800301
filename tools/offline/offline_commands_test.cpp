// `retarget plan` / `retarget sweep` driven in-process: JSON fields, exit codes, messages.
#include "offline_commands.hpp"
#include "offline_common.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct CliRun {
  int exit_code = -1;
  std::string out, err;
};

CliRun RunCli(std::vector<std::string> args) {
  CLI::App app{"retarget"};
  app.require_subcommand(1);
  CliRun run;
  AddOfflineCommands(app, run.exit_code);
  std::vector<std::string> argv_storage{"retarget"};
  argv_storage.insert(argv_storage.end(), args.begin(), args.end());
  std::vector<const char*> argv;
  for (const std::string& a : argv_storage) argv.push_back(a.c_str());
  std::ostringstream out, err;
  std::streambuf* old_out = std::cout.rdbuf(out.rdbuf());
  std::streambuf* old_err = std::cerr.rdbuf(err.rdbuf());
  try {
    app.parse(static_cast<int>(argv.size()), argv.data());
  } catch (const CLI::ParseError& e) {
    run.exit_code = app.exit(e, out, err);
  }
  std::cout.rdbuf(old_out);
  std::cerr.rdbuf(old_err);
  run.out = out.str();
  run.err = err.str();
  return run;
}

TEST(OfflinePlan, JsonHasTheRequiredFields) {
  const CliRun r = RunCli({"plan", "--model", "C", "--psi-deg", "45", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["status"], "optimal");
  EXPECT_NEAR(j["tf"].get<double>(), 0.5812475798, 1e-9);
  EXPECT_EQ(j["u1_switch_times"].size(), 1u);
  EXPECT_EQ(j["u2_switch_times"].size(), 1u);
  EXPECT_EQ(j["u1_initial"], -1.0);
  EXPECT_EQ(j["u2_initial"], 1.0);
  EXPECT_EQ(j["final_state"].size(), 4u);
  EXPECT_LE(j["boundary_residual"].get<double>(), 1e-8);
  EXPECT_LE(j["hamiltonian_max_abs"].get<double>(), 1e-7);
  EXPECT_GT(j["solve_time_ms"].get<double>(), 0.0);
  EXPECT_TRUE(j["points_at_target"].get<bool>());
}

TEST(OfflinePlan, OneAxisModelsListOnlyTheDrivenJoint) {
  const CliRun r = RunCli({"plan", "--model", "B", "--psi-deg", "-30", "--distance", "inf", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["status"], "optimal");
  EXPECT_TRUE(j["u1_switch_times"].empty());
  EXPECT_EQ(j["u2_switch_times"].size(), 1u);
  EXPECT_NEAR(j["tf"].get<double>(), std::sqrt(30.0 * M_PI / 180.0), 1e-9);  // Eq. (30), R = inf
  EXPECT_TRUE(j["distance"].is_null());
  EXPECT_TRUE(j["distance_is_infinite"].get<bool>());
}

TEST(OfflinePlan, ReadableReport) {
  const CliRun r = RunCli({"plan", "--model", "D", "--psi-deg", "90"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("optimal"), std::string::npos);
  EXPECT_NE(r.out.find("lambda(0)"), std::string::npos);
}

TEST(OfflinePlan, BadInputExitsNonZeroWithReason) {
  CliRun r = RunCli({"plan", "--model", "C", "--psi-deg", "45", "--distance", "0.5"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--distance must be > 1"), std::string::npos) << r.err;
  r = RunCli({"plan", "--model", "X", "--psi-deg", "45", "--json"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("unknown model 'X'"), std::string::npos) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["status"], "invalid_problem");
  r = RunCli({"plan", "--model", "A", "--psi-deg", "45", "--initial-state", "0,0,0,1"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("model A locks the elbow"), std::string::npos) << r.err;
  r = RunCli({"plan", "--model", "C"});  // --psi-deg is required
  EXPECT_NE(r.exit_code, 0);
}

TEST(OfflineSweep, TableAndCsv) {
  const std::string csv = testing::TempDir() + "/retarget_sweep_test.csv";
  const CliRun r = RunCli({"sweep", "--model", "C,D", "--psi-deg", "10:30:10", "--csv", csv});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(csv);
  std::string line;
  int lines = 0;
  while (std::getline(in, line)) ++lines;
  EXPECT_EQ(lines, 1 + 6);  // header + 2 models x 3 angles
  EXPECT_NE(r.out.find("optimal"), std::string::npos);
  std::remove(csv.c_str());
}

TEST(OfflineSweep, BadRangeIsRejected) {
  CliRun r = RunCli({"sweep", "--psi-deg", "30:10:5"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("FROM must be <= TO"), std::string::npos) << r.err;
  r = RunCli({"sweep", "--psi-deg", "1:10:0"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("STEP must be > 0"), std::string::npos) << r.err;
  r = RunCli({"sweep", "--psi-deg", "1:10", "--model", "C"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("FROM:TO:STEP"), std::string::npos) << r.err;
}

TEST(OfflineCommon, Parsers) {
  using namespace retarget::tools::offline;
  EXPECT_TRUE(std::isinf(ParseDistance("inf")));
  EXPECT_EQ(ParseDistance("2.5"), 2.5);
  EXPECT_THROW(ParseDistance("abc"), std::invalid_argument);
  EXPECT_EQ(ParseAngleRange("1:180:1").size(), 180u);
  EXPECT_EQ(ParseAngleRange("0:1:0.1").size(), 11u);
  EXPECT_EQ(ParseModels("a,B,c,D").size(), 4u);
  EXPECT_THROW(ParseModels("A,E"), std::invalid_argument);
  EXPECT_THROW(ParseState("1,2,3"), std::invalid_argument);
  EXPECT_THROW(ParseState("1,2,3,nan"), std::invalid_argument);
}

}  // namespace
