// Nominal retargets of each model, two vehicles at once, and a preempting request.
#include "system_fixture.hpp"

#include <map>

namespace retarget::e2e {
namespace {

// All four vehicles at once: each request is planned and executed independently, completes on
// its planned minimum time (one telemetry period to see it), at rest on target.
void ExpectEachModelCompletesOnTheMinimumTime(System& system) {
  std::map<std::string, std::uint64_t> ids;
  for (const char* vehicle : {"sc-a", "sc-b", "sc-c", "sc-d"}) ids[vehicle] = system.Send(vehicle, 90.0);
  for (const auto& [vehicle, id] : ids) {
    const auto final_status = system.WaitFinal(vehicle, id);
    ASSERT_TRUE(final_status) << vehicle << "\n" << ShowHistory(system.History(vehicle, id)) << system.Describe();
    EXPECT_EQ(final_status->state(), msg::RetargetState::COMPLETED) << vehicle << ": " << Show(final_status);
    EXPECT_LE(std::abs(final_status->pointing_error_rad()), 1e-6) << vehicle << ": " << Show(final_status);
    // Measured on telemetry (20 Hz): completion is seen at the first sample after t_f.
    EXPECT_GT(final_status->achieved_time(), final_status->planned_time()) << vehicle;
    EXPECT_LE(final_status->achieved_time(), final_status->planned_time() + 0.05 + 1e-9) << vehicle;
    const RequestHistory h = system.History(vehicle, id);
    ASSERT_TRUE(h.schedule) << vehicle;
    EXPECT_TRUE(h.schedule->optimal());
    EXPECT_NEAR(h.schedule->final_time(), final_status->planned_time(), 1e-12);
    // The lifecycle: the planner reported received then planned, the executor executing then
    // completed (the plant also reports each command it accepts). Each writer's reports arrive
    // in the order it wrote them; the planner's and the executor's may interleave differently
    // at this reader (two writers, DDS orders neither against the other: seen once under load,
    // the executor's "executing" before the planner's "planned").
    std::map<msg::StatusSource, std::vector<msg::RetargetState>> seen;
    for (const auto& s : h.statuses) {
      std::vector<msg::RetargetState>& of = seen[s.source()];
      if (s.source() != msg::StatusSource::SOURCE_PLANT_SIM && (of.empty() || of.back() != s.state())) {
        of.push_back(s.state());
      }
    }
    const std::vector<msg::RetargetState> planner = {msg::RetargetState::RECEIVED, msg::RetargetState::PLANNED};
    const std::vector<msg::RetargetState> executor = {msg::RetargetState::EXECUTING, msg::RetargetState::COMPLETED};
    EXPECT_EQ(seen[msg::StatusSource::SOURCE_PLANNER], planner) << vehicle << "\n" << ShowHistory(h);
    EXPECT_EQ(seen[msg::StatusSource::SOURCE_EXECUTOR], executor) << vehicle << "\n" << ShowHistory(h);
  }
  // Closed forms of the one-axis models (Eqs. (27), (30)): A 2 sqrt(2 Psi), B ~ sqrt(Psi).
  EXPECT_NEAR(system.History("sc-a", ids["sc-a"]).schedule->final_time(), 2 * std::sqrt(2 * kPi / 2), 1e-9);
  // The vehicles are at rest at the end, pointing at the target.
  for (const char* vehicle : {"sc-c", "sc-d"}) {
    const auto t = system.WaitTelemetry(vehicle, 0.0, std::chrono::seconds(2));
    ASSERT_TRUE(t);
    EXPECT_LT(std::abs(t->state()[1]), 1e-6);
    EXPECT_LT(std::abs(t->state()[3]), 1e-6);
    EXPECT_LT(std::abs(t->pointing_error_rad()), 1e-6);
  }
}

TEST(EndToEnd, NominalRetargetOfEachModelCompletesOnTheMinimumTime) {
  System system(RETARGET_TEST_NAME);
  ExpectEachModelCompletesOnTheMinimumTime(system);
}

// The same, while two CPU-bound processes run beside the system on this 2-core machine (issue
// 10: aborts on telemetry silences, commands arriving after their start time, manoeuvres taking
// 1.8-2.2x t_f). Its own CTest (e2e.under_load), run serially: the burners would slow the tests
// running beside it.
TEST(EndToEnd, UnderCpuLoadNominalRetargetOfEachModelCompletesOnTheMinimumTime) {
  std::vector<std::unique_ptr<test::ChildProcess>> burners;
  for (int i = 0; i < 2; ++i) {
    test::ChildProcessOptions options;
    options.name = "cpu-burner-" + std::to_string(i);
    // A shell's busy loop, bounded by coreutils' timeout too (5 min), in case this test is
    // killed before it ends them by pid (Stop: SIGTERM, which timeout passes on to the loop).
    burners.push_back(std::make_unique<test::ChildProcess>(
        std::vector<std::string>{"timeout", "300", "/bin/sh", "-c", "while :; do :; done"}, options));
  }
  System system(RETARGET_TEST_NAME);
  ExpectEachModelCompletesOnTheMinimumTime(system);
  for (auto& burner : burners) {
    EXPECT_TRUE(burner->IsRunning()) << "the load ended before the test: " << burner->Describe();
    burner->Stop();
  }
}

TEST(EndToEnd, APreemptingRequestReplansFromTheMovingState) {
  System system(RETARGET_TEST_NAME);
  const std::uint64_t first = system.Send("sc-c", 150.0);
  ASSERT_TRUE(system.WaitState("sc-c", first, msg::RetargetState::EXECUTING, std::chrono::seconds(20)))
      << system.Describe();
  // Let it get well under way (t_f ~ 3), then send it elsewhere from where it is.
  const auto moving = system.WaitTelemetry("sc-c", system.LatestTelemetry("sc-c")->sim_time() + 1.0,
                                           std::chrono::seconds(5));
  ASSERT_TRUE(moving);
  ASSERT_GT(std::abs(moving->state()[1]) + std::abs(moving->state()[3]), 0.1) << "not moving";
  const std::uint64_t second = system.Send("sc-c", -30.0, 100.0, /*from_current=*/true);
  const auto first_final = system.WaitFinal("sc-c", first);
  ASSERT_TRUE(first_final);
  EXPECT_EQ(first_final->state(), msg::RetargetState::ABORTED);
  EXPECT_EQ(first_final->reason().to_string(), "preempted by request " + std::to_string(second));
  const auto second_final = system.WaitFinal("sc-c", second);
  EXPECT_EQ(second_final ? second_final->state() : msg::RetargetState::ABORTED, msg::RetargetState::COMPLETED)
      << Show(second_final) << "\n" << system.Describe();
  EXPECT_LE(std::abs(second_final->pointing_error_rad()), 1e-4) << Show(second_final);
}

}  // namespace
}  // namespace retarget::e2e
