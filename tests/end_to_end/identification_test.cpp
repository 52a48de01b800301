// Closed loop on a vehicle that is not the planner's (issue 13): the plant flies a fleet file
// whose inertias are off by up to 10 % (signs mixed) and whose shoulder is 10 % weak. The
// executor identifies the vehicle in flight and re-plans for it; the manoeuvre must take
// nearly the minimum time of the *true* vehicle, computed here by the planner library with
// the true fleet file's vehicle.
#include "system_fixture.hpp"

#include "retarget/planner/planner.hpp"
#include "retarget/test/child_process.hpp"
#include "retarget/test/files.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <regex>
#include <thread>
#include <set>
#include <vector>

namespace retarget::e2e {
namespace {

struct TrueVehicle {
  core::MassProperties mass;
  double torque_limit_1 = 1.0;
  double torque_limit_2 = 1.0;
};

// The paper's vehicle, every inertia moved by up to 10 % (signs mixed), the shoulder 10 % weak.
TrueVehicle Perturbed() {
  TrueVehicle v;
  v.mass = core::MassProperties::Paper();
  v.mass.I1 *= 1.10;
  v.mass.I2 *= 0.90;
  v.mass.I3 *= 1.08;
  v.mass.I4 *= 0.92;
  v.torque_limit_1 = 0.9;
  v.torque_limit_2 = 1.0;
  return v;
}

// Writes vehicles_true.yaml (the plant's fleet): `vehicle`'s mass properties and torque limits
// replaced by `truth`. The planner and the executor keep vehicles.yaml.
void TruePlant(const std::string& dir, const std::string& vehicle, const TrueVehicle& truth) {
  std::string fleet = test::ReadFile(dir + "/vehicles.yaml");
  const auto at = fleet.find("id: " + vehicle);
  if (at == std::string::npos) throw std::runtime_error(vehicle + " not found in vehicles.yaml");
  auto replace_line = [&](const std::string& key, const std::string& value) {
    const auto from = fleet.find(key, at);
    const auto to = fleet.find('\n', from);
    if (from == std::string::npos || to == std::string::npos) throw std::runtime_error(key + " of " + vehicle);
    fleet.replace(from, to - from, key + " " + value);
  };
  char mass[256], limits[128];
  std::snprintf(mass, sizeof mass, "{I1: %.17g, I2: %.17g, I3: %.17g, I4: %.17g}", truth.mass.I1, truth.mass.I2,
                truth.mass.I3, truth.mass.I4);
  std::snprintf(limits, sizeof limits, "{shoulder: %.17g, elbow: %.17g}", truth.torque_limit_1, truth.torque_limit_2);
  replace_line("mass_properties:", mass);
  replace_line("torque_limits:", limits);
  std::ofstream(dir + "/vehicles_true.yaml") << fleet;
  EditConfig(dir, "plant_sim.yaml", "fleet_file: vehicles.yaml", "fleet_file: vehicles_true.yaml");
  // 100 samples per time unit: the achieved time is measured on telemetry, so its resolution
  // is one period (0.01, under 1 % of these manoeuvres; the default 0.05 is 4 %).
  EditConfig(dir, "plant_sim.yaml", "rate_hz: 20", "rate_hz: 100");
  EditConfig(dir, "executor.yaml", "pointing_tolerance_rad: 1.0e-4", "pointing_tolerance_rad: 1.0e-6");
}

double TrueMinimumTime(core::Model model, const TrueVehicle& truth, double psi_deg) {
  planner::PlanningProblem problem;
  problem.vehicle.model = model;
  problem.vehicle.mass = truth.mass;
  problem.vehicle.torque_limit_1 = truth.torque_limit_1;
  problem.vehicle.torque_limit_2 = truth.torque_limit_2;
  problem.target = core::Target{psi_deg * kPi / 180.0, 100.0};
  const planner::PlanSummary s = planner::Solve(problem);
  EXPECT_TRUE(s.IsOptimal()) << s.FullReport();
  return s.final_time;
}

struct Case {
  const char* vehicle;
  core::Model model;
  double psi_deg;
};

class Identification : public ::testing::TestWithParam<Case> {};

TEST_P(Identification, ReachesNearlyTheTrueVehiclesMinimumTime) {
  const Case c = GetParam();
  const TrueVehicle truth = Perturbed();
  const double t_true = TrueMinimumTime(c.model, truth, c.psi_deg);
  System system(RETARGET_TEST_NAME, [&](const std::string& dir) { TruePlant(dir, c.vehicle, truth); });
  const std::uint64_t id = system.Send(c.vehicle, c.psi_deg);
  const auto final_status = system.WaitFinal(c.vehicle, id, std::chrono::seconds(60));
  ASSERT_TRUE(final_status) << system.Describe();
  ASSERT_EQ(final_status->state(), msg::RetargetState::COMPLETED) << Show(final_status) << "\n" << system.Describe();
  EXPECT_LE(std::abs(final_status->pointing_error_rad()), 1e-6) << Show(final_status);
  const double ratio = final_status->achieved_time() / t_true;
  EXPECT_LE(ratio, 1.03) << "achieved " << final_status->achieved_time() << ", true minimum " << t_true;
  EXPECT_GE(ratio, 1.0 - 1e-9) << "faster than the true minimum: the achieved time is not measured";
  // The identified vehicle is the true one in what motion shows: inertias and T2 over T1.
  const msg::VehicleParameters& id_vehicle = final_status->identified_vehicle();
  ASSERT_TRUE(id_vehicle.identified()) << Show(final_status);
  const double t1 = id_vehicle.torque_limits()[0];
  if (c.model == core::Model::C || c.model == core::Model::D) {
    EXPECT_NEAR(id_vehicle.inertias()[1] / t1 / (truth.mass.I2 / truth.torque_limit_1), 1.0, 2e-3);
    EXPECT_NEAR(id_vehicle.inertias()[2] / t1 / (truth.mass.I3 / truth.torque_limit_1), 1.0, 2e-3);
    EXPECT_NEAR(id_vehicle.inertias()[3] / t1 / (truth.mass.I4 / truth.torque_limit_1), 1.0, 2e-3);
    EXPECT_NEAR(id_vehicle.torque_limits()[1] / t1 / (truth.torque_limit_2 / truth.torque_limit_1), 1.0, 2e-3);
  }
  std::printf("| %s | %u | %.4f / %.4f = %.4f | %.2e | I = (%.5g, %.5g, %.5g, %.5g), T = (%.5g, %.5g) |\n",
              c.vehicle, final_status->replan_count(), final_status->achieved_time(), t_true, ratio,
              final_status->pointing_error_rad(), id_vehicle.inertias()[0], id_vehicle.inertias()[1],
              id_vehicle.inertias()[2], id_vehicle.inertias()[3], id_vehicle.torque_limits()[0],
              id_vehicle.torque_limits()[1]);
  for (const auto& s : system.AllStatuses()) {
    if (s.vehicle_id() == c.vehicle && s.source() != msg::StatusSource::SOURCE_PLANT_SIM) {
      std::printf("    %s\n", s.reason().c_str());
    }
  }
}

// The same loop with the telemetry noise on top of the model error: 1e-5 rad on the
// angles and 1e-4 rad/time on the rates, Gaussian, told to the executor (telemetry_noise), so
// that its drift and completion tolerances allow for it. Must complete, within 5x the angle
// noise of the target. The achieved time over the true minimum is printed, not asserted: issue
// 13's 3 % is NOT met under noise (1.001 to 1.98 in 10 runs of C and D; docs/CLOSED_LOOP.md).
class IdentificationUnderNoise : public ::testing::TestWithParam<Case> {};

TEST_P(IdentificationUnderNoise, CompletesWithinFiveTimesTheNoise) {
  const Case c = GetParam();
  constexpr double kAngleNoise = 1e-5, kRateNoise = 1e-4;
  const TrueVehicle truth = Perturbed();
  const double t_true = TrueMinimumTime(c.model, truth, c.psi_deg);
  System system(RETARGET_TEST_NAME, [&](const std::string& dir) {
    TruePlant(dir, c.vehicle, truth);
    EditConfig(dir, "plant_sim.yaml", "angle_noise_std_rad: 0", "angle_noise_std_rad: 1.0e-5");
    EditConfig(dir, "plant_sim.yaml", "rate_noise_std: 0", "rate_noise_std: 1.0e-4");
    EditConfig(dir, "executor.yaml", "angle_std_rad: 0", "angle_std_rad: 1.0e-5");
    EditConfig(dir, "executor.yaml", "rate_std: 0", "rate_std: 1.0e-4");
  });
  const std::uint64_t id = system.Send(c.vehicle, c.psi_deg);
  const auto final_status = system.WaitFinal(c.vehicle, id, std::chrono::seconds(60));
  ASSERT_TRUE(final_status) << system.Describe();
  for (const auto& s : system.AllStatuses()) {
    if (s.vehicle_id() == c.vehicle && s.source() != msg::StatusSource::SOURCE_PLANT_SIM) {
      std::printf("    %s\n", s.reason().c_str());
    }
  }
  ASSERT_EQ(final_status->state(), msg::RetargetState::COMPLETED) << Show(final_status) << "\n" << system.Describe();
  EXPECT_LE(std::abs(final_status->pointing_error_rad()), 5.0 * kAngleNoise) << Show(final_status);
  const double ratio = final_status->achieved_time() / t_true;
  std::printf("| %s, noise %.0e rad, %.0e rad/time | %u | %.4f / %.4f = %.4f | %.2e |\n", c.vehicle, kAngleNoise,
              kRateNoise, final_status->replan_count(), final_status->achieved_time(), t_true, ratio,
              final_status->pointing_error_rad());
  EXPECT_GE(ratio, 1.0 - 1e-9) << "faster than the true minimum: the achieved time is not measured";
}

INSTANTIATE_TEST_SUITE_P(TwoAxisModels, IdentificationUnderNoise,
                         ::testing::Values(Case{"sc-c", core::Model::C, 90.0}, Case{"sc-d", core::Model::D, 120.0}),
                         [](const auto& info) { return std::string(core::ModelName(info.param.model)); });

// `retarget record` and `retarget plot` of this closed loop (issue 13): the recording carries
// the executor's identified vehicle and its statuses' sim times, so the plot marks the
// identification update and every flown re-plan, on a log-scale pointing-error panel too.
TEST(IdentificationRecorded, ThePlotMarksTheIdentificationAndEveryFlownReplan) {
  System system(RETARGET_TEST_NAME, [&](const std::string& dir) { TruePlant(dir, "sc-c", Perturbed()); });
  const std::string dir = test::MakeTempDir("retarget-e2e-plot");
  const std::string csv = dir + "/run.csv";
  test::ChildProcess record({RETARGET_PROCESS_RETARGET, "record", "--domain-id", std::to_string(system.domain()),
                             "--config", system.config_dir(), "--vehicle", "sc-c", "--out", csv, "--duration", "90"});
  // The recorder takes no history: the request waits until its readers have telemetry.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(15);
  while (test::ReadFile(csv).find("\ntelemetry,") == std::string::npos && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_NE(test::ReadFile(csv).find("\ntelemetry,"), std::string::npos) << record.Describe();
  // Nor has it matched every status writer yet (the executor's may be discovered seconds later
  // under load: seen missing the first re-plan's statuses). A stop of the resting vehicle is
  // answered at once by the planner and the executor: once the recorder has the executor's
  // "completed: stopped", it hears both.
  const std::uint64_t warm_up = system.SendStop("sc-c");
  ASSERT_TRUE(system.WaitFinal("sc-c", warm_up)) << system.Describe();
  while (test::ReadFile(csv).find("completed: stopped") == std::string::npos &&
         std::chrono::steady_clock::now() < deadline + std::chrono::seconds(15)) {
    system.SendStop("sc-c");  // the recorder takes no history: ask again until it hears one
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
  }
  ASSERT_NE(test::ReadFile(csv).find("completed: stopped"), std::string::npos) << record.Describe();
  const std::uint64_t id = system.Send("sc-c", 90.0);
  const auto final_status = system.WaitFinal("sc-c", id, std::chrono::seconds(60));
  ASSERT_TRUE(final_status) << system.Describe();
  ASSERT_EQ(final_status->state(), msg::RetargetState::COMPLETED) << Show(final_status);
  // The final status reached the recorder too (it hears the executor): then stop it (SIGTERM).
  while (test::ReadFile(csv).find("completed: at rest and aligned") == std::string::npos &&
         std::chrono::steady_clock::now() < deadline + std::chrono::seconds(60)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  const test::ExitStatus recorded = record.Stop();
  ASSERT_TRUE(recorded.Succeeded()) << record.Describe();

  // Flown re-plans: the executor's "executing re-plan N" statuses, as the test saw them, each
  // once (the test's reader takes the durable history, so a status can arrive twice).
  std::set<std::string> flown;
  for (const auto& s : system.AllStatuses()) {
    if (s.vehicle_id() == "sc-c" && s.source() == msg::StatusSource::SOURCE_EXECUTOR &&
        s.reason().to_string().rfind("executing re-plan ", 0) == 0) {
      flown.insert(s.reason().to_string());
    }
  }
  ASSERT_GE(flown.size(), 1u) << "no re-plan was flown: nothing to mark";

  const std::string summary = dir + "/summary.json";
  test::ChildProcess plot({RETARGET_PROCESS_RETARGET, "plot", csv, "--out", dir + "/run.png", "--summary-json",
                           summary});
  const auto plotted = plot.WaitForExit(std::chrono::seconds(60));
  ASSERT_TRUE(plotted && plotted->Succeeded()) << plot.Describe();
  const nlohmann::json panels = nlohmann::json::parse(test::ReadFile(summary)).at("panels");
  ASSERT_EQ(panels.size(), 4u) << panels.dump();
  const nlohmann::json& pointing = panels.back();
  EXPECT_EQ(pointing.at("name"), "pointing_error");
  EXPECT_EQ(pointing.at("yscale"), "log");
  for (const nlohmann::json& panel : panels) {
    const auto replans = panel.at("replan_marks").get<std::vector<double>>();
    const auto identified = panel.at("identification_marks").get<std::vector<double>>();
    EXPECT_EQ(replans.size(), flown.size()) << panel.dump() << "\nflown: " << ::testing::PrintToString(flown);
    ASSERT_GE(identified.size(), 1u) << panel.dump();
    // The vehicle is identified before the re-plan made for it takes effect.
    if (!replans.empty()) {
      EXPECT_LT(identified.front(), replans.front()) << panel.dump();
    }
  }
  EXPECT_GE(pointing.at("replan_request_marks").size(), flown.size()) << pointing.dump();
  std::printf("plot of the recorded loop: %s\n", pointing.dump().c_str());
}

// A stuck elbow (the plant's actuators.stuck_joint: 2): the executor sees joint 2 not respond
// and aborts with that reason, instead of re-planning until its limit.
TEST(IdentificationOfFaults, AStuckJointAbortsTheRequestNamingTheJoint) {
  System system(RETARGET_TEST_NAME, [&](const std::string& dir) {
    EditConfig(dir, "plant_sim.yaml", "stuck_joint: none", "stuck_joint: 2");
  });
  const std::uint64_t id = system.Send("sc-c", 90.0);
  const auto final_status = system.WaitFinal("sc-c", id, std::chrono::seconds(60));
  ASSERT_TRUE(final_status) << system.Describe();
  EXPECT_EQ(final_status->state(), msg::RetargetState::ABORTED) << Show(final_status);
  EXPECT_NE(final_status->reason().to_string().find("joint 2 does not respond"), std::string::npos)
      << Show(final_status);
  std::printf("stuck elbow: %s\n", Show(final_status).c_str());
}

INSTANTIATE_TEST_SUITE_P(EveryModel, Identification,
                         ::testing::Values(Case{"sc-c", core::Model::C, 90.0}, Case{"sc-d", core::Model::D, 120.0},
                                           Case{"sc-a", core::Model::A, 60.0}, Case{"sc-b", core::Model::B, 45.0}),
                         [](const auto& info) { return std::string(core::ModelName(info.param.model)); });

}  // namespace
}  // namespace retarget::e2e
