// Faults: the simulator killed mid-manoeuvre, the planner restarted with a request pending.
#include "system_fixture.hpp"

namespace retarget::e2e {
namespace {

// The executor's telemetry watchdog, not a timeout elsewhere, ends the manoeuvre. The latency
// a user sees (kill -> abort status, median over many kills) is a figure of
// retarget_bench_e2e_latency --kills N, not asserted here: on a shared two-core machine running
// the other tests, one scheduling stall of the executor or the status path adds tens of ms. The
// bounds below are behavioural: a SIGKILLed plant stays on the bus until its 4 s DDS lease
// expires, so the limit that applies is telemetry_lost_timeout_s (a silence of a plant still on
// the bus), not telemetry_timeout_s; the abort cannot come before it minus one telemetry period
// (the last sample arrived at most one period before the kill), and a watchdog that fires at
// all on its own limit ends it well within a second of it.
TEST(EndToEnd, SimulatorKilledMidManoeuvreAbortsOnTheTelemetryWatchdog) {
  System system(RETARGET_TEST_NAME);
  const std::uint64_t id = system.Send("sc-c", 120.0);
  ASSERT_TRUE(system.WaitState("sc-c", id, msg::RetargetState::EXECUTING, std::chrono::seconds(20)))
      << system.Describe();
  const auto start = system.LatestTelemetry("sc-c");
  ASSERT_TRUE(system.WaitTelemetry("sc-c", start->sim_time() + 0.5, std::chrono::seconds(5)));
  // Telemetry period and watchdog limit in wall seconds, from the config the processes run with.
  const std::string plant_config = test::ReadFile(system.config_dir() + "/plant_sim.yaml");
  ASSERT_NE(plant_config.find("rate_hz: 20"), std::string::npos) << "test assumes 20 Hz telemetry at real time";
  const double period_s = 1.0 / 20.0;
  const std::string executor_config = test::ReadFile(system.config_dir() + "/executor.yaml");
  const std::string key = "\ntelemetry_lost_timeout_s: ";
  const auto at = executor_config.find(key);
  ASSERT_NE(at, std::string::npos);
  const double limit_s = std::stod(executor_config.substr(at + key.size()));
  ASSERT_GT(limit_s, period_s);
  ASSERT_LT(limit_s, 3.5) << "the plant's lease (4 s) would expire first";
  const auto killed_at = std::chrono::steady_clock::now();
  system.plant().Kill();
  const auto final_status = system.WaitFinal("sc-c", id, std::chrono::seconds(5));
  ASSERT_TRUE(final_status) << system.Describe();
  EXPECT_EQ(final_status->state(), msg::RetargetState::ABORTED) << Show(final_status);
  EXPECT_NE(final_status->reason().to_string().find("telemetry lost"), std::string::npos) << Show(final_status);
  const auto aborted_at = system.ArrivalOf("sc-c", id, msg::RetargetState::ABORTED);
  ASSERT_TRUE(aborted_at);
  const double latency = std::chrono::duration<double>(*aborted_at - killed_at).count();
  std::printf("abort seen %.1f ms after the kill (%.2f telemetry periods, watchdog limit %.0f ms)\n", latency * 1e3,
              latency / period_s, limit_s * 1e3);
  EXPECT_GE(latency, limit_s - period_s);
  EXPECT_LE(latency, limit_s + 1.0);
  EXPECT_NE(final_status->reason().to_string().find("while the plant is on the bus"), std::string::npos)
      << Show(final_status);
  EXPECT_TRUE(system.executor().IsRunning());
  EXPECT_TRUE(system.planner().IsRunning());
}

// Commands take longer to reach the plant than the shipped leads (fault injection: the plant
// holds each command 0.4 s, as a slow link would; lead_time 0.2, planning_lead_time 0.3). The
// first command of a plan from rest arrives after its start and is refused as late; the
// executor measured how late (the plant's simulation time on receipt) and sends the same plan
// again with 1.5x that lead: the manoeuvre then flies on its minimum time. The next request
// starts with the measured lead at once. (Before issue 10's adaptive timing: a hold and a re-plan
// with the fixed 0.3 lead, late again, until the re-plan limit aborted the request.)
TEST(EndToEnd, CommandsSlowerThanTheLeadAreSentAgainWithTheMeasuredLead) {
  System system(RETARGET_TEST_NAME, nullptr, {}, {{"RETARGET_FAULT_COMMAND_DELAY_S", "0.4"}});
  const std::uint64_t first = system.Send("sc-c", 90.0);
  const auto first_final = system.WaitFinal("sc-c", first, std::chrono::seconds(30));
  ASSERT_TRUE(first_final) << system.Describe();
  EXPECT_EQ(first_final->state(), msg::RetargetState::COMPLETED) << Show(first_final) << "\n"
                                                                 << ShowHistory(system.History("sc-c", first));
  EXPECT_EQ(first_final->replan_count(), 1u) << ShowHistory(system.History("sc-c", first));
  bool sent_again = false;
  for (const auto& s : system.History("sc-c", first).statuses) {
    sent_again = sent_again || s.reason().to_string().find("sent again") != std::string::npos;
  }
  EXPECT_TRUE(sent_again) << ShowHistory(system.History("sc-c", first));
  // Flown on the minimum time once started: completion seen at the first sample after t_f.
  EXPECT_LE(first_final->achieved_time(), first_final->planned_time() + 0.05 + 1e-9) << Show(first_final);
  EXPECT_LE(std::abs(first_final->pointing_error_rad()), 1e-6) << Show(first_final);
  const std::uint64_t second = system.Send("sc-d", 60.0);
  const auto second_final = system.WaitFinal("sc-d", second, std::chrono::seconds(30));
  ASSERT_TRUE(second_final) << system.Describe();
  EXPECT_EQ(second_final->state(), msg::RetargetState::COMPLETED) << Show(second_final);
  EXPECT_EQ(second_final->replan_count(), 0u) << ShowHistory(system.History("sc-d", second));
  EXPECT_LE(second_final->achieved_time(), second_final->planned_time() + 0.05 + 1e-9) << Show(second_final);
}

TEST(EndToEnd, PlannerRestartedWithARequestPendingStillAnswersIt) {
  System system(RETARGET_TEST_NAME);
  // A first request proves the system works, then the planner goes down.
  const std::uint64_t first = system.Send("sc-d", 45.0);
  const auto first_final = system.WaitFinal("sc-d", first);
  ASSERT_TRUE(first_final && first_final->state() == msg::RetargetState::COMPLETED) << Show(first_final);
  system.planner().Stop();
  const std::uint64_t pending = system.Send("sc-d", 100.0);  // nobody plans it now
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  EXPECT_FALSE(system.WaitState("sc-d", pending, msg::RetargetState::RECEIVED, std::chrono::milliseconds(1)));
  system.StartPlanner();
  const auto final_status = system.WaitFinal("sc-d", pending);
  ASSERT_TRUE(final_status) << system.Describe();
  EXPECT_EQ(final_status->state(), msg::RetargetState::COMPLETED) << Show(final_status);
  EXPECT_LE(std::abs(final_status->pointing_error_rad()), 1e-6) << Show(final_status);
  // The restarted planner did not plan the first (answered) request again.
  int received = 0;
  for (const auto& s : system.History("sc-d", first).statuses) received += s.state() == msg::RetargetState::RECEIVED;
  EXPECT_EQ(received, 1);
}

}  // namespace
}  // namespace retarget::e2e
