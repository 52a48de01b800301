// `retarget plan` / `retarget sweep` driven in-process: JSON fields, exit codes, messages.
#include "exit_codes.hpp"
#include "offline_commands.hpp"
#include "offline_common.hpp"

#include "retarget/common/config.hpp"
#include "retarget/core/propagate.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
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

// --- Any vehicle: --inertias, --torque-limits, --fleet FILE --vehicle ID -------------------

std::string Text(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

nlohmann::json PlanJson(std::vector<std::string> args) {
  args.insert(args.begin(), "plan");
  args.push_back("--json");
  const CliRun r = RunCli(args);
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  return r.exit_code == 0 ? nlohmann::json::parse(r.out) : nlohmann::json::object();
}

double Tf(const nlohmann::json& j) { return j.value("tf", std::nan("")); }

std::string WriteFleet(const std::string& name, const std::string& yaml) {
  const std::string path = testing::TempDir() + "/" + name;
  std::ofstream(path) << yaml;
  return path;
}

// M q'' + N(q, q') = Q: scaling M by k (or Q by 1/k) maps a solution q(t) to q(t / sqrt(k)),
// so from rest t_f and every switching time scale by sqrt(k). An ignored option gives k = 1.
TEST(OfflinePlanVehicle, DoublingTheInertiasScalesTimeBySqrt2) {
  for (const char* model : {"A", "B", "C", "D"}) {
    for (const char* psi : {"45", "-120"}) {
      const nlohmann::json nominal = PlanJson({"--model", model, "--psi-deg", psi});
      const nlohmann::json heavy = PlanJson({"--model", model, "--psi-deg", psi, "--inertias", "0.5,0.5,2,0.75"});
      ASSERT_EQ(heavy.value("status", ""), "optimal") << model << " " << psi;
      EXPECT_NEAR(Tf(heavy), std::sqrt(2.0) * Tf(nominal), 1e-8 * Tf(nominal)) << model << " " << psi;
      ASSERT_EQ(heavy["u2_switch_times"].size(), nominal["u2_switch_times"].size()) << model << " " << psi;
      for (std::size_t i = 0; i < nominal["u2_switch_times"].size(); ++i) {
        EXPECT_NEAR(heavy["u2_switch_times"][i].get<double>(),
                    std::sqrt(2.0) * nominal["u2_switch_times"][i].get<double>(), 1e-7)
            << model << " " << psi;
      }
      EXPECT_EQ(heavy["vehicle"]["I3"], 2.0);
      EXPECT_EQ(heavy["vehicle"]["I4"], 0.75);
      EXPECT_EQ(heavy["vehicle"]["torque_limit_1"], 1.0);
      EXPECT_EQ(nominal["vehicle"]["I1"], 0.25);  // the default: the paper's constants
    }
  }
}

TEST(OfflinePlanVehicle, HalvingTheTorqueLimitsScalesTimeBySqrt2) {
  for (const char* model : {"A", "B", "C", "D"}) {
    const nlohmann::json nominal = PlanJson({"--model", model, "--psi-deg", "75"});
    const nlohmann::json weak = PlanJson({"--model", model, "--psi-deg", "75", "--torque-limits", "0.5,0.5"});
    ASSERT_EQ(weak.value("status", ""), "optimal") << model;
    EXPECT_NEAR(Tf(weak), std::sqrt(2.0) * Tf(nominal), 1e-8 * Tf(nominal)) << model;
    EXPECT_EQ(weak["vehicle"]["torque_limit_1"], 0.5);
    EXPECT_EQ(weak["vehicle"]["torque_limit_2"], 0.5);
  }
}

// Each limit goes to its own joint: A drives only the shoulder (T1), B only the elbow (T2).
TEST(OfflinePlanVehicle, EachTorqueLimitActsOnItsOwnJoint) {
  for (const char* model : {"A", "B"}) {
    const bool shoulder = std::string(model) == "A";
    const nlohmann::json nominal = PlanJson({"--model", model, "--psi-deg", "60"});
    const nlohmann::json t1 = PlanJson({"--model", model, "--psi-deg", "60", "--torque-limits", "0.25,1"});
    const nlohmann::json t2 = PlanJson({"--model", model, "--psi-deg", "60", "--torque-limits", "1,0.25"});
    EXPECT_NEAR(Tf(t1), (shoulder ? 2.0 : 1.0) * Tf(nominal), 1e-8) << model;
    EXPECT_NEAR(Tf(t2), (shoulder ? 1.0 : 2.0) * Tf(nominal), 1e-8) << model;
  }
  // C and D drive both joints: a weaker elbow alone slows them, but less than both weaker.
  // (Limits 1,0.25 at 60 deg: not_converged for C today, a planner limit of issue 8.)
  for (const char* model : {"C", "D"}) {
    const double nominal = Tf(PlanJson({"--model", model, "--psi-deg", "60"}));
    const double elbow = Tf(PlanJson({"--model", model, "--psi-deg", "60", "--torque-limits", "1,0.5"}));
    EXPECT_GT(elbow, nominal * (1.0 + 1e-3)) << model;
    EXPECT_LT(elbow, std::sqrt(2.0) * nominal * (1.0 - 1e-3)) << model;
  }
}

TEST(OfflinePlanVehicle, AFleetVehicleIsSolvedAsTheSameVehicleGivenByOptions) {
  // One vehicle by mass properties, one by SI links (time in seconds), as every process reads them.
  const std::string fleet = WriteFleet("retarget_plan_fleet.yaml",
                                       "vehicles:\n"
                                       "  - id: odd-c\n"
                                       "    model: C\n"
                                       "    mass_properties: {I1: 0.3, I2: 0.2, I3: 1.2, I4: 0.3}\n"
                                       "    torque_limits: {shoulder: 0.7, elbow: 1.3}\n"
                                       "  - id: si-d\n"
                                       "    model: D\n"
                                       "    links: {m1: 40, L1: 1.2, r1: 0.6, Ic1: 4.8, m2: 25, r: 0.9, Ic2: 2.7}\n"
                                       "    torque_limits: {shoulder: 20, elbow: 8}\n");
  const nlohmann::json c = PlanJson({"--fleet", fleet, "--vehicle", "odd-c", "--psi-deg", "70"});
  const nlohmann::json c_options = PlanJson({"--model", "C", "--inertias", "0.3,0.2,1.2,0.3", "--torque-limits",
                                             "0.7,1.3", "--psi-deg", "70"});
  ASSERT_EQ(c.value("status", ""), "optimal") << c.dump();
  EXPECT_NEAR(Tf(c), Tf(c_options), 1e-12);
  EXPECT_GT(std::abs(Tf(c) - Tf(PlanJson({"--model", "C", "--psi-deg", "70"}))), 1e-3);  // not the paper's vehicle
  EXPECT_EQ(c["model"], "C");
  EXPECT_EQ(c["vehicle"]["id"], "odd-c");
  EXPECT_EQ(c["vehicle"]["fleet"], fleet);
  EXPECT_EQ(c["vehicle"]["I2"], 0.2);
  EXPECT_EQ(c["vehicle"]["torque_limit_2"], 1.3);
  EXPECT_TRUE(c_options["vehicle"]["id"].is_null());

  const retarget::core::MassProperties si = retarget::core::MassProperties::FromLinks(40, 1.2, 0.6, 4.8, 25, 0.9, 2.7);
  // --model may be given with --fleet when it agrees with the file.
  const nlohmann::json d = PlanJson({"--fleet", fleet, "--vehicle", "si-d", "--model", "d", "--psi-deg", "40"});
  const nlohmann::json d_options =
      PlanJson({"--model", "D", "--inertias", Text(si.I1) + "," + Text(si.I2) + "," + Text(si.I3) + "," + Text(si.I4),
                "--torque-limits", "20,8", "--psi-deg", "40"});
  ASSERT_EQ(d.value("status", ""), "optimal") << d.dump();
  EXPECT_NEAR(Tf(d), Tf(d_options), 1e-12);
  EXPECT_EQ(d["vehicle"]["I3"].get<double>(), si.I3);
  EXPECT_EQ(d["vehicle"]["torque_limit_1"], 20.0);
  std::remove(fleet.c_str());
}

// A fleet vehicle starts at the file's initial_state (where the simulator starts it);
// --initial-state still overrides it.
TEST(OfflinePlanVehicle, AFleetVehicleStartsAtItsInitialStateUnlessTold) {
  const std::string fleet = WriteFleet("retarget_plan_fleet_state.yaml",
                                       "vehicles:\n"
                                       "  - id: bent\n"
                                       "    model: C\n"
                                       "    mass_properties: {I1: 0.25, I2: 0.25, I3: 1.0, I4: 0.375}\n"
                                       "    torque_limits: {shoulder: 1, elbow: 1}\n"
                                       "    initial_state: [0.2, 0, -0.4, 0]\n");
  const nlohmann::json bent = PlanJson({"--fleet", fleet, "--vehicle", "bent", "--psi-deg", "60"});
  EXPECT_EQ(bent["initial_state"], nlohmann::json({0.2, 0.0, -0.4, 0.0}));
  EXPECT_NEAR(Tf(bent), Tf(PlanJson({"--model", "C", "--psi-deg", "60", "--initial-state", "0.2,0,-0.4,0"})), 1e-12);
  const nlohmann::json told =
      PlanJson({"--fleet", fleet, "--vehicle", "bent", "--psi-deg", "60", "--initial-state", "0,0,0,0"});
  EXPECT_EQ(told["initial_state"], nlohmann::json({0.0, 0.0, 0.0, 0.0}));
  EXPECT_NEAR(Tf(told), Tf(PlanJson({"--model", "C", "--psi-deg", "60"})), 1e-12);
  std::remove(fleet.c_str());
}

// The schedule the planner node publishes (PlanSummary::segments), in plan time: contiguous
// from 0 to t_f, |u| <= 1, one segment per distinct switching time + 1, and flown from x(0)
// it reaches the predicted final state. Checked on a vehicle other than the paper's so that
// segments of the default vehicle would not do.
TEST(OfflinePlanVehicle, JsonSegmentsCoverThePlanAndFlyIt) {
  const std::vector<std::vector<std::string>> cases = {
      {"--model", "A", "--psi-deg", "50"},
      {"--model", "B", "--psi-deg", "-50", "--distance", "inf"},
      {"--model", "C", "--psi-deg", "120"},
      {"--model", "D", "--psi-deg", "90"},
      {"--model", "C", "--psi-deg", "70", "--inertias", "0.3,0.2,1.2,0.3", "--torque-limits", "0.7,1.3"},
      {"--model", "D", "--psi-deg", "150", "--inertias", "0.5,0.5,2,0.75", "--torque-limits", "0.4,2"},
  };
  for (const std::vector<std::string>& args : cases) {
    std::string what;
    for (const std::string& a : args) what += a + " ";
    const nlohmann::json j = PlanJson(args);
    ASSERT_EQ(j.value("status", ""), "optimal") << what;
    const nlohmann::json& segments = j["segments"];
    ASSERT_TRUE(segments.is_array()) << what;
    ASSERT_FALSE(segments.empty()) << what;
    std::set<double> switches;
    for (const char* key : {"u1_switch_times", "u2_switch_times"}) {
      for (const auto& t : j[key]) switches.insert(t.get<double>());
    }
    EXPECT_EQ(segments.size(), switches.size() + 1) << what;
    double sum = 0.0, previous_end = 0.0;
    std::vector<retarget::core::TorqueSegment> flown;
    for (const nlohmann::json& seg : segments) {
      ASSERT_TRUE(seg.is_object()) << what << seg.dump();
      const double start = seg.at("start"), end = seg.at("end"), u1 = seg.at("u1"), u2 = seg.at("u2");
      EXPECT_EQ(start, previous_end) << what;
      EXPECT_GT(end, start) << what;
      EXPECT_LE(std::abs(u1), 1.0) << what;
      EXPECT_LE(std::abs(u2), 1.0) << what;
      sum += end - start;
      previous_end = end;
      flown.push_back({start, end, u1, u2});
    }
    EXPECT_NEAR(sum, Tf(j), 1e-12) << what;
    EXPECT_EQ(previous_end, Tf(j)) << what;
    // Fly it with the vehicle the JSON says was solved.
    const nlohmann::json& v = j["vehicle"];
    retarget::core::Vehicle vehicle;
    vehicle.model = retarget::core::ParseModel(v["model"].get<std::string>());
    vehicle.mass = {v["I1"], v["I2"], v["I3"], v["I4"]};
    vehicle.torque_limit_1 = v["torque_limit_1"];
    vehicle.torque_limit_2 = v["torque_limit_2"];
    retarget::core::State x0;
    for (int i = 0; i < 4; ++i) x0(i) = j["initial_state"][i];
    const retarget::core::State xf = retarget::core::Propagate(vehicle, x0, 0.0, Tf(j), flown, 1e-4);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(xf(i), j["final_state"][i].get<double>(), 1e-6) << what << " x" << i + 1;
    EXPECT_NEAR(xf(1), 0.0, 1e-6) << what;  // at rest at t_f
    EXPECT_NEAR(xf(3), 0.0, 1e-6) << what;
  }
}

TEST(OfflinePlanVehicle, TheReportNamesTheVehicle) {
  CliRun r = RunCli({"plan", "--model", "C", "--psi-deg", "45", "--inertias", "0.5,0.5,2,0.75", "--torque-limits", "2,3"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("vehicle: model C, I1..I4 = 0.5, 0.5, 2, 0.75, torque limits 2, 3\n"), std::string::npos) << r.out;
  const std::string fleet = retarget::config::ConfigPath(RETARGET_SOURCE_CONFIG_DIR, "vehicles.yaml");
  r = RunCli({"plan", "--fleet", fleet, "--vehicle", "sc-d", "--psi-deg", "45"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("vehicle sc-d of " + fleet + ": model D, I1..I4 = 0.25, 0.25, 1, 0.375, torque limits 1, 1\n"),
            std::string::npos)
      << r.out;
}

// Every bad vehicle is a usage error naming the option and why, with --json an invalid_problem object.
TEST(OfflinePlanVehicle, BadVehiclesAreUsageErrorsNamingTheOption) {
  const std::string fleet = WriteFleet("retarget_plan_fleet_bad.yaml",
                                       "vehicles:\n"
                                       "  - id: ok\n"
                                       "    model: B\n"
                                       "    mass_properties: {I1: 0.25, I2: 0.25, I3: 1.0, I4: 0.375}\n"
                                       "    torque_limits: {shoulder: 1, elbow: 1}\n");
  const std::string typo = WriteFleet("retarget_plan_fleet_typo.yaml",
                                      "vehicles:\n"
                                      "  - id: ok\n"
                                      "    model: B\n"
                                      "    mass_properties: {I1: 0.25, I2: 0.25, I3: 1.0, I4: 0.375}\n"
                                      "    torque_limts: {shoulder: 1, elbow: 1}\n");
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"--model", "C", "--inertias", "-0.25,0.25,1,0.375"}, "--inertias: I1 must be > 0, got -0.25"},
      {{"--model", "C", "--inertias", "0.25,0.25,1,0.5"}, "--inertias: mass matrix singular: I2 I3 - I4^2 must be > 0"},
      {{"--model", "C", "--inertias", "0.25,0.25,1,0.6"}, "--inertias: mass matrix singular"},
      {{"--model", "C", "--inertias", "0.5,0.25,0.4,0.1"}, "--inertias: I3 = I1 + m2 L1^2 must be >= I1"},
      {{"--model", "C", "--inertias", "0.25,0.25,1"}, "--inertias must be I1,I2,I3,I4"},
      {{"--model", "C", "--inertias", "0.25,0.25,1,x"}, "--inertias I4: 'x' is not a number"},
      {{"--model", "C", "--inertias", "0.25,0.25,inf,0.375"}, "--inertias: I3 is not finite"},
      {{"--model", "C", "--torque-limits", "1,0"}, "--torque-limits T2 must be finite and > 0, got 0"},
      {{"--model", "C", "--torque-limits", "-1,1"}, "--torque-limits T1 must be finite and > 0, got -1"},
      {{"--model", "C", "--torque-limits", "1,inf"}, "--torque-limits T2 must be finite and > 0, got inf"},
      {{"--model", "C", "--torque-limits", "1"}, "--torque-limits must be T1,T2"},
      {{"--inertias", "0.25,0.25,1,0.375"}, "--model is required (or --fleet FILE --vehicle ID)"},
      {{"--fleet", fleet, "--vehicle", "sc-x"}, "--vehicle: no vehicle 'sc-x' in " + fleet + " (it lists ok)"},
      {{"--fleet", "/nonexistent-dir/fleet.yaml", "--vehicle", "ok"}, "--fleet: /nonexistent-dir/fleet.yaml: cannot open file"},
      {{"--fleet", typo, "--vehicle", "ok"}, "--fleet: " + typo + ":5: vehicles[0].torque_limts: unknown key"},
      {{"--fleet", fleet}, "--fleet needs --vehicle ID"},
      {{"--vehicle", "ok"}, "--vehicle needs --fleet FILE"},
      {{"--model", "B", "--vehicle", "ok"}, "--vehicle needs --fleet FILE"},
      {{"--fleet", fleet, "--vehicle", "ok", "--inertias", "0.5,0.5,2,0.75"}, "--inertias cannot be combined with --fleet"},
      {{"--fleet", fleet, "--vehicle", "ok", "--torque-limits", "1,1"}, "--torque-limits cannot be combined with --fleet"},
      {{"--fleet", fleet, "--vehicle", "ok", "--model", "C"}, "--model C contradicts " + fleet + ": vehicle ok is model B"},
      {{"--fleet", fleet, "--vehicle", "ok", "--model", "Q"}, "--model: unknown model 'Q'"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args = {"plan", "--psi-deg", "30"};
    args.insert(args.end(), c.args.begin(), c.args.end());
    std::string what;
    for (const std::string& a : c.args) what += a + " ";
    CliRun r = RunCli(args);
    EXPECT_EQ(r.exit_code, 2) << what << r.out << r.err;
    EXPECT_NE(r.err.find("retarget plan: " + c.message), std::string::npos) << what << "\n" << r.err;
    args.push_back("--json");
    r = RunCli(args);
    EXPECT_EQ(r.exit_code, 2) << what;
    const nlohmann::json j = nlohmann::json::parse(r.out, nullptr, false);
    EXPECT_EQ(j.value("status", ""), "invalid_problem") << what << r.out;
    EXPECT_NE(j.value("message", "").find(c.message), std::string::npos) << what << r.out;
  }
  std::remove(fleet.c_str());
  std::remove(typo.c_str());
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
  EXPECT_EQ(ParseInertias(" 0.5, 0.5,2,0.75").I3, 2.0);
  EXPECT_THROW(ParseInertias("0.25,0.25,1,0.375,1"), std::invalid_argument);
  EXPECT_EQ(ParseTorqueLimits("0.5,2"), std::make_pair(0.5, 2.0));
  EXPECT_THROW(ParseTorqueLimits("0.5,nan"), std::invalid_argument);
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

// retarget plan --stop: brake to rest in minimum time, angles free.
TEST(OfflinePlanStop, ModelAStopsAtFullTorqueAgainstItsRate) {
  // Elbow locked at 0.5 rad: the one-axis inertia about the shoulder is I3 + I2 + 2 I4 cos 0.5.
  const nlohmann::json j = PlanJson({"--model", "A", "--stop", "--initial-state", "0.2,-1.5,0.5,0", "--torque-limits", "0.5,1"});
  ASSERT_EQ(j.value("status", ""), "optimal") << j.dump();
  EXPECT_EQ(j.value("manoeuvre", ""), "stop");
  const double inertia = 1.0 + 0.25 + 2.0 * 0.375 * std::cos(0.5);
  EXPECT_NEAR(Tf(j), inertia * 1.5 / 0.5, 1e-12);
  ASSERT_EQ(j["segments"].size(), 1u);
  EXPECT_EQ(j["segments"][0]["u1"], 1.0);  // against the negative rate
  EXPECT_LT(std::abs(j["final_state"][1].get<double>()), 1e-10);
}

TEST(OfflinePlanStop, ModelCMeetsTheShoulderMomentumBound) {
  // p1 = dT/dtheta1' = (I3 + I2 + 2 I4 cos x3) x2 + (I2 + I4 cos x3) x4 changes only by T1 u1.
  const double c = std::cos(0.5);
  const double p1 = (1.0 + 0.25 + 2.0 * 0.375 * c) * 1.2 + (0.25 + 0.375 * c) * -0.8;
  const nlohmann::json j = PlanJson({"--model", "C", "--stop", "--initial-state", "0,1.2,0.5,-0.8"});
  ASSERT_EQ(j.value("status", ""), "optimal") << j.dump();
  EXPECT_NEAR(Tf(j), std::abs(p1), 1e-9);
  EXPECT_LT(std::abs(j["final_state"][1].get<double>()), 1e-8);
  EXPECT_LT(std::abs(j["final_state"][3].get<double>()), 1e-8);
}

TEST(OfflinePlanStop, AStopHasNoTargetAndAPointingNeedsOne) {
  const CliRun both = RunCli({"plan", "--model", "C", "--stop", "--psi-deg", "30"});
  EXPECT_EQ(both.exit_code, 2);
  EXPECT_NE(both.err.find("--stop takes no --psi-deg"), std::string::npos) << both.err;
  const CliRun neither = RunCli({"plan", "--model", "C"});
  EXPECT_EQ(neither.exit_code, 2);
  EXPECT_NE(neither.err.find("--psi-deg is required"), std::string::npos) << neither.err;
  const CliRun at_rest = RunCli({"plan", "--model", "D", "--stop", "--initial-state", "1,0,2,0", "--json"});
  EXPECT_EQ(at_rest.exit_code, 0) << at_rest.err;
  EXPECT_EQ(nlohmann::json::parse(at_rest.out).value("tf", -1.0), 0.0);
}

}  // namespace
