// `retarget plan` / `retarget sweep` driven in-process: JSON fields, exit codes, messages.
#include "exit_codes.hpp"
#include "offline_commands.hpp"
#include "offline_common.hpp"

#include "retarget/common/config.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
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
  std::vector<std::string> argv_storage{"retarget"};
  argv_storage.insert(argv_storage.end(), args.begin(), args.end());
  std::vector<const char*> argv;
  for (const std::string& a : argv_storage) argv.push_back(a.c_str());
  std::ostringstream out, err;
  std::streambuf* old_out = std::cout.rdbuf(out.rdbuf());
  std::streambuf* old_err = std::cerr.rdbuf(err.rdbuf());
  int subcommand_exit_code = -1;
  AddOfflineCommands(app, subcommand_exit_code);
  retarget::tools::AddExitCodeTable(app);
  // As retarget_main.cpp: the one exit-code table, parse errors included.
  run.exit_code = retarget::tools::ParseAndRun(app, static_cast<int>(argv.size()), argv.data(),
                                               subcommand_exit_code, out, err);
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

// Exit codes (exit_codes.hpp): 0 success, 1 negative outcome, 2 usage error, 3 environment.
TEST(OfflinePlan, BadInputIsAUsageErrorWithReason) {
  CliRun r = RunCli({"plan", "--model", "C", "--psi-deg", "45", "--distance", "0.5"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--distance must be > 1"), std::string::npos) << r.err;
  r = RunCli({"plan", "--model", "X", "--psi-deg", "45", "--json"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("unknown model 'X'"), std::string::npos) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["status"], "invalid_problem");
  r = RunCli({"plan", "--model", "A", "--psi-deg", "45", "--initial-state", "0,0,0,1"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("model A locks the elbow"), std::string::npos) << r.err;
  // Psi = 1e300 deg used to be flown as 29.1 deg.
  r = RunCli({"plan", "--model", "C", "--psi-deg", "1e300"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("too large to wrap meaningfully"), std::string::npos) << r.err;
}

TEST(OfflinePlan, ParseErrorsAreUsageErrorsNotCli11Codes) {
  CliRun r = RunCli({"plan", "--model", "C"});  // --psi-deg is required (CLI11: 106)
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--psi-deg is required"), std::string::npos) << r.err;
  r = RunCli({"plan", "--model", "C", "--psi-deg", "45", "--no-such-option"});  // CLI11: 109
  EXPECT_EQ(r.exit_code, 2);
  r = RunCli({"plan", "--model", "C", "--psi-deg", "forty-five"});  // CLI11: 105
  EXPECT_EQ(r.exit_code, 2);
  r = RunCli({"frobnicate"});
  EXPECT_EQ(r.exit_code, 2);
  r = RunCli({});  // a subcommand is required
  EXPECT_EQ(r.exit_code, 2);
}

TEST(OfflinePlan, NotOptimalIsANegativeOutcome) {
  const CliRun r = RunCli({"plan", "--model", "C", "--psi-deg", "45", "--max-time-ms", "0.000001", "--json"});
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_FALSE(nlohmann::json::parse(r.out)["optimal"].get<bool>());
}

TEST(OfflineCli, HelpShowsTheExitCodeTableAndExitsZero) {
  for (const char* command : {"plan", "sweep"}) {
    const CliRun r = RunCli({command, "--help"});
    EXPECT_EQ(r.exit_code, 0) << command;
    EXPECT_NE(r.out.find("Exit status (every subcommand)"), std::string::npos) << command << ": " << r.out;
    EXPECT_NE(r.out.find("2  usage error"), std::string::npos) << command;
  }
  const CliRun r = RunCli({"--help"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("3  environment"), std::string::npos) << r.out;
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

TEST(OfflineSweep, BadRangeIsAUsageError) {
  CliRun r = RunCli({"sweep", "--psi-deg", "30:10:5"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("FROM must be <= TO"), std::string::npos) << r.err;
  r = RunCli({"sweep", "--psi-deg", "1:10:0"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("STEP must be > 0"), std::string::npos) << r.err;
  r = RunCli({"sweep", "--psi-deg", "1:10", "--model", "C"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("FROM:TO:STEP"), std::string::npos) << r.err;
  r = RunCli({"sweep", "--psi-deg", "-1e300:1e300:1e299", "--model", "C"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("|Psi| <= 1e6 rad"), std::string::npos) << r.err;
  r = RunCli({"sweep", "--psi-deg", "1:2:1", "--samples", "1"});
  EXPECT_EQ(r.exit_code, 2);
  r = RunCli({"sweep"});  // --psi-deg is required
  EXPECT_EQ(r.exit_code, 2);
}

TEST(OfflineSweep, OutputThatCannotBeWrittenIsAnEnvironmentError) {
  const CliRun r = RunCli({"sweep", "--model", "B", "--psi-deg", "10:10:1", "--csv", "/nonexistent-dir/sweep.csv"});
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("cannot write /nonexistent-dir/sweep.csv"), std::string::npos) << r.err;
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

// `retarget fleet generate`: the file it writes loads with the fleet loader every process uses.
std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(FleetGenerate, WritesAFleetTheLoaderAccepts) {
  const std::string path = testing::TempDir() + "/retarget_fleet_test.yaml";
  const CliRun r = RunCli({"fleet", "generate", "--count", "12", "--output", path});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const retarget::config::Fleet fleet = retarget::config::LoadFleet(path);
  ASSERT_EQ(fleet.vehicles.size(), 12u);
  EXPECT_EQ(fleet.vehicles.front().id, "v0001");
  EXPECT_EQ(fleet.vehicles.back().id, "v0012");
  std::set<std::string> ids;
  for (std::size_t i = 0; i < fleet.vehicles.size(); ++i) {
    const auto& v = fleet.vehicles[i];
    ids.insert(v.id);
    EXPECT_EQ(v.vehicle.model, static_cast<retarget::core::Model>(i % 4)) << v.id;  // A, B, C, D in turn
    EXPECT_EQ(v.vehicle.mass.I4, 0.375) << v.id;  // no --vary: the paper's constants
    EXPECT_EQ(v.vehicle.torque_limit_1, 1.0) << v.id;
  }
  EXPECT_EQ(ids.size(), 12u);
  std::remove(path.c_str());
}

TEST(FleetGenerate, ModelsPrefixAndStdout) {
  const CliRun r = RunCli({"fleet", "generate", "--count", "3", "--models", "d,C", "--id-prefix", "sat-"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const retarget::config::Fleet fleet = retarget::config::ParseFleet(r.out, "stdout");
  ASSERT_EQ(fleet.vehicles.size(), 3u);
  EXPECT_EQ(fleet.vehicles[0].id, "sat-0001");
  EXPECT_EQ(fleet.vehicles[0].vehicle.model, retarget::core::Model::D);
  EXPECT_EQ(fleet.vehicles[1].vehicle.model, retarget::core::Model::C);
  EXPECT_EQ(fleet.vehicles[2].vehicle.model, retarget::core::Model::D);
  // Wider fleets get wider ids, still in order.
  const CliRun wide = RunCli({"fleet", "generate", "--count", "10001"});
  ASSERT_EQ(wide.exit_code, 0) << wide.err;
  EXPECT_NE(wide.out.find("id: v00001\n"), std::string::npos);
  EXPECT_NE(wide.out.find("id: v10001\n"), std::string::npos);
  EXPECT_NE(wide.err.find("exceed max_instances"), std::string::npos) << wide.err;
}

TEST(FleetGenerate, VariedMassPropertiesArePositiveDefiniteAndReproducible) {
  const std::string dir = testing::TempDir();
  const std::string a = dir + "/retarget_fleet_a.yaml", b = dir + "/retarget_fleet_b.yaml", c = dir + "/retarget_fleet_c.yaml";
  ASSERT_EQ(RunCli({"fleet", "generate", "--count", "200", "--vary", "0.5", "--seed", "7", "--output", a}).exit_code, 0);
  ASSERT_EQ(RunCli({"fleet", "generate", "--count", "200", "--vary", "0.5", "--seed", "7", "--output", b}).exit_code, 0);
  ASSERT_EQ(RunCli({"fleet", "generate", "--count", "200", "--vary", "0.5", "--seed", "8", "--output", c}).exit_code, 0);
  EXPECT_EQ(ReadAll(a), ReadAll(b));  // same seed, same fleet
  EXPECT_NE(ReadAll(a), ReadAll(c));
  const retarget::config::Fleet fleet = retarget::config::LoadFleet(a);
  ASSERT_EQ(fleet.vehicles.size(), 200u);
  std::set<double> i2s;
  for (const auto& v : fleet.vehicles) {
    const auto& m = v.vehicle.mass;
    EXPECT_NO_THROW(v.vehicle.Validate()) << v.id;
    EXPECT_GT(m.I2 * m.I3 - m.I4 * m.I4, 0.0) << v.id;  // det M > 0 at every elbow angle
    EXPECT_GE(m.I1, 0.125 - 1e-12) << v.id;
    EXPECT_LE(m.I1, 0.375 + 1e-12) << v.id;
    EXPECT_GE(v.vehicle.torque_limit_1, 0.5 - 1e-12) << v.id;
    EXPECT_LE(v.vehicle.torque_limit_2, 1.5 + 1e-12) << v.id;
    i2s.insert(m.I2);
  }
  EXPECT_GT(i2s.size(), 150u);  // varied, not one value
  for (const std::string& p : {a, b, c}) std::remove(p.c_str());
}

TEST(FleetGenerate, BadOptionsAreUsageErrorsNamingTheOption) {
  CliRun r = RunCli({"fleet", "generate", "--count", "0"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--count must be between 1 and 100000, got 0"), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  r = RunCli({"fleet", "generate", "--count", "-5"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--count must be between 1 and 100000, got -5"), std::string::npos) << r.err;
  r = RunCli({"fleet", "generate", "--count", "12x"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--count: '12x' is not a whole number"), std::string::npos) << r.err;
  r = RunCli({"fleet", "generate", "--count", "100001"});
  EXPECT_EQ(r.exit_code, 2);
  r = RunCli({"fleet", "generate"});  // --count is required
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--count is required"), std::string::npos) << r.err;
  r = RunCli({"fleet", "generate", "--count", "4", "--models", "A,E"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--models: unknown model 'E'"), std::string::npos) << r.err;
  r = RunCli({"fleet", "generate", "--count", "4", "--vary", "0.9"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--vary must be between 0 and 0.5, got 0.9"), std::string::npos) << r.err;
  r = RunCli({"fleet", "generate", "--count", "4", "--id-prefix", "a b"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--id-prefix"), std::string::npos) << r.err;
  r = RunCli({"fleet"});  // an action is required
  EXPECT_EQ(r.exit_code, 2);
}

TEST(FleetGenerate, AFileThatCannotBeWrittenIsAnEnvironmentError) {
  const CliRun r = RunCli({"fleet", "generate", "--count", "4", "--output", "/nonexistent-dir/fleet.yaml"});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("cannot write /nonexistent-dir/fleet.yaml"), std::string::npos) << r.err;
}

}  // namespace
