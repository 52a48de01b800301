// Brake to rest (`retarget stop`, issue 13): a stop request preempts a manoeuvre in flight,
// the planner solves the minimum-time stop from the moving state, the executor flies it and
// completes at rest.
#include "system_fixture.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <map>

namespace retarget::e2e {
namespace {

// The paper's vehicle, as config/vehicles.yaml gives every test vehicle.
constexpr double kI2 = 0.25, kI3 = 1.0, kI4 = 0.375;

// p1 = dT/dtheta1' at x (the shoulder's generalised momentum).
double ShoulderMomentum(const std::array<double, 4>& x) {
  const double c = std::cos(x[2]);
  return (kI3 + kI2 + 2.0 * kI4 * c) * x[1] + (kI2 + kI4 * c) * x[3];
}

TEST(Stop, AStopBrakesAMovingVehicleToRestInThePlannedMinimumTime) {
  System system(RETARGET_TEST_NAME);
  for (const char* vehicle : {"sc-a", "sc-c", "sc-d"}) {
    const std::uint64_t first = system.Send(vehicle, 150.0);
    ASSERT_TRUE(system.WaitState(vehicle, first, msg::RetargetState::EXECUTING, std::chrono::seconds(20)))
        << vehicle << "\n" << system.Describe();
    const RequestHistory planned = system.History(vehicle, first);
    ASSERT_TRUE(planned.schedule) << vehicle;
    // Stop it 40 % of the way through its manoeuvre, at speed.
    std::optional<msg::Telemetry> t;
    double start = 0.0;
    for (double after = 0.0; !(t && t->active_request_id() == first);) {
      t = system.WaitTelemetry(vehicle, after, std::chrono::seconds(10));
      ASSERT_TRUE(t) << vehicle << " no telemetry";
      after = t->sim_time();
      start = t->sim_time();
    }
    t = system.WaitTelemetry(vehicle, start + 0.4 * planned.schedule->final_time(), std::chrono::seconds(10));
    ASSERT_TRUE(t);
    ASSERT_GT(std::abs(t->state()[1]) + std::abs(t->state()[3]), 0.3) << vehicle << " not moving";
    const std::uint64_t id = system.SendStop(vehicle);
    const auto first_final = system.WaitFinal(vehicle, first);
    ASSERT_TRUE(first_final) << vehicle;
    EXPECT_EQ(first_final->state(), msg::RetargetState::ABORTED) << vehicle << ": " << Show(first_final);
    EXPECT_EQ(first_final->reason().to_string(), "preempted by request " + std::to_string(id)) << vehicle;
    const auto final_status = system.WaitFinal(vehicle, id);
    const RequestHistory h = system.History(vehicle, id);
    ASSERT_TRUE(final_status) << vehicle << "\n" << ShowHistory(h) << system.Describe();
    ASSERT_EQ(final_status->state(), msg::RetargetState::COMPLETED) << vehicle << ": " << ShowHistory(h);
    EXPECT_EQ(final_status->reason().to_string().rfind("stopped: at rest", 0), 0u) << Show(final_status);
    ASSERT_TRUE(h.schedule) << vehicle;
    EXPECT_EQ(h.schedule->manoeuvre(), msg::Manoeuvre::MANOEUVRE_STOP);
    const double tf = h.schedule->final_time();
    const std::array<double, 4> x0 = h.schedule->initial_state();
    std::printf("%s: stop from x0 = [%.4f, %.4f, %.4f, %.4f]: schedule %s, planned t_f %.6f, achieved %.6f, "
                "|p1| %.6f, re-plans %u, solved in %.1f ms\n",
                vehicle, x0[0], x0[1], x0[2], x0[3], std::string(dds::ToString(h.schedule->status())).c_str(), tf,
                final_status->achieved_time(), std::abs(ShoulderMomentum(x0)), final_status->replan_count(),
                h.schedule->solve_time_ms());
    EXPECT_EQ(final_status->replan_count(), 0u) << ShowHistory(h);
    // Measured on telemetry (20 Hz): rest is seen within one period after t_f.
    EXPECT_GT(final_status->achieved_time(), tf - 1e-9) << vehicle;
    EXPECT_LE(final_status->achieved_time(), tf + 0.05 + 1e-9) << vehicle;
    const std::string v = vehicle;
    if (v == "sc-a") {
      // Elbow locked: full shoulder torque against the rate, t_f = I |x2| / T1 (closed form).
      EXPECT_NEAR(tf, (kI3 + kI2 + 2.0 * kI4 * std::cos(x0[2])) * std::abs(x0[1]), 1e-9);
    } else {
      // No stop is faster than the shoulder-momentum bound |p1| / (T1 + (1 - alpha) T2).
      EXPECT_GE(tf, std::abs(ShoulderMomentum(x0)) / (v == "sc-c" ? 1.0 : 2.0) - 1e-9) << h.schedule->reason();
    }
    const auto rest = system.WaitTelemetry(vehicle, t->sim_time() + tf + 0.1, std::chrono::seconds(5));
    ASSERT_TRUE(rest);
    EXPECT_LT(std::abs(rest->state()[1]), 1e-6) << vehicle;
    EXPECT_LT(std::abs(rest->state()[3]), 1e-6) << vehicle;
  }
}

// abort_action brake (the default): a request aborted mid-manoeuvre (here: no re-plan allowed,
// and the plant's sc-c 2 % heavier than the planner's, so the first drift re-plan is over the
// limit) is braked to rest by the planner's stop, flown under the stop's re-plan id.
TEST(Stop, TheExecutorBrakesAVehicleWhoseRequestItAborted) {
  System system(RETARGET_TEST_NAME, [](const std::string& dir) {
    std::string fleet = test::ReadFile(dir + "/vehicles.yaml");
    const std::string paper = "mass_properties: {I1: 0.25, I2: 0.25, I3: 1.0, I4: 0.375}";
    const auto at = fleet.find(paper, fleet.find("id: sc-c"));
    ASSERT_NE(at, std::string::npos);
    fleet.replace(at, paper.size(), "mass_properties: {I1: 0.255, I2: 0.255, I3: 1.02, I4: 0.3825}");
    std::ofstream(dir + "/vehicles_true.yaml") << fleet;
    EditConfig(dir, "plant_sim.yaml", "fleet_file: vehicles.yaml", "fleet_file: vehicles_true.yaml");
    EditConfig(dir, "executor.yaml", "max_replans: 8", "max_replans: 0");
  });
  const std::uint64_t id = system.Send("sc-c", 150.0);
  const auto final_status = system.WaitFinal("sc-c", id);
  ASSERT_TRUE(final_status) << system.Describe();
  ASSERT_EQ(final_status->state(), msg::RetargetState::ABORTED) << Show(final_status);
  EXPECT_NE(final_status->reason().to_string().find("re-plan limit reached (0)"), std::string::npos)
      << Show(final_status);
  ASSERT_NE(final_status->reason().to_string().find("braking to rest"), std::string::npos) << Show(final_status);
  const auto at_abort = system.LatestTelemetry("sc-c");
  ASSERT_TRUE(at_abort);
  const double rate_at_abort = std::max(std::abs(at_abort->state()[1]), std::abs(at_abort->state()[3]));
  ASSERT_GT(rate_at_abort, 0.1) << "not moving at the abort";
  const auto rest = system.WaitTelemetry("sc-c", at_abort->sim_time() + 3.0, std::chrono::seconds(10));
  ASSERT_TRUE(rest);
  // The stop was planned (a re-plan of the aborted request) and flown under that re-plan's id,
  // never under the aborted request's.
  int brake_commands = 0;
  for (const msg::TorqueCommand& c : system.AllCommands()) {
    if (c.vehicle_id().to_string() != "sc-c") continue;
    const bool after_abort = c.stamp_s() > final_status->stamp_s();
    EXPECT_FALSE(after_abort && c.request_id() == id) << "a command for the aborted request";
    if (after_abort && (c.request_id() >> 63) != 0 && !c.hold()) ++brake_commands;
  }
  EXPECT_EQ(brake_commands, 1) << system.Describe();
  const double rate_after = std::max(std::abs(rest->state()[1]), std::abs(rest->state()[3]));
  std::printf("brake after the abort: rate %.3g at the abort, %.3g three time units later\n", rate_at_abort, rate_after);
  // Open loop on a 2 % model error: near rest, not exactly (the brake is not itself closed loop).
  EXPECT_LT(rate_after, 0.05 * rate_at_abort);
}

// Through the CLI, as an operator would: `retarget stop --wait --json` on a vehicle at rest.
TEST(Stop, AStopOfAVehicleAtRestCompletesWithoutTorque) {
  System system(RETARGET_TEST_NAME);
  ASSERT_TRUE(system.WaitTelemetry("sc-b", 0.0, std::chrono::seconds(20))) << system.Describe();
  test::ChildProcess cli({RETARGET_PROCESS_RETARGET, "stop", "--domain-id", std::to_string(system.domain()), "--config",
                          system.config_dir(), "--vehicle", "sc-b", "--wait", "--json", "--timeout", "30"});
  const auto exit = cli.WaitForExit(std::chrono::seconds(45));
  ASSERT_TRUE(exit && exit->Succeeded()) << cli.Describe();
  const nlohmann::json report = nlohmann::json::parse(cli.ReadStdout());
  EXPECT_EQ(report.value("state", ""), "completed") << report.dump();
  EXPECT_EQ(report.value("manoeuvre", ""), "stop") << report.dump();
  EXPECT_EQ(report.value("tf_planned", -1.0), 0.0) << report.dump();
  const std::uint64_t id = report.value("request_id", std::uint64_t{0});
  const RequestHistory h = system.History("sc-b", id);
  ASSERT_TRUE(h.schedule);
  EXPECT_TRUE(h.schedule->segments().empty());
  // Then the vehicle takes a retarget as before.
  const std::uint64_t next = system.Send("sc-b", 45.0);
  const auto next_final = system.WaitFinal("sc-b", next);
  ASSERT_TRUE(next_final);
  EXPECT_EQ(next_final->state(), msg::RetargetState::COMPLETED) << Show(next_final);
}

// Usage errors name the option and change nothing (exit 2, no DDS joined).
TEST(Stop, TheCliRefusesAStopWithoutAVehicle) {
  test::ChildProcess cli({RETARGET_PROCESS_RETARGET, "stop", "--wait"});
  const auto exit = cli.WaitForExit(std::chrono::seconds(20));
  ASSERT_TRUE(exit) << cli.Describe();
  EXPECT_EQ(exit->exit_code, 2) << cli.Describe();
  EXPECT_NE(cli.ReadStderr().find("--vehicle"), std::string::npos) << cli.ReadStderr();
}

}  // namespace
}  // namespace retarget::e2e
