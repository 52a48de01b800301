// Model mismatch: the simulated vehicle's inertias are 5 % above the planner's. Open loop
// (re-planning off) misses the target; the executor's re-planning brings it home.
#include "system_fixture.hpp"

namespace retarget::e2e {
namespace {

// The plant reads vehicles_true.yaml: sc-c with every inertia 5 % larger.
void HeavierPlant(const std::string& dir) {
  std::string fleet = test::ReadFile(dir + "/vehicles.yaml");
  const std::string paper = "mass_properties: {I1: 0.25, I2: 0.25, I3: 1.0, I4: 0.375}";
  const std::string heavier = "mass_properties: {I1: 0.2625, I2: 0.2625, I3: 1.05, I4: 0.39375}";
  const auto at = fleet.find(paper, fleet.find("id: sc-c"));
  if (at == std::string::npos) throw std::runtime_error("sc-c's mass properties not found in vehicles.yaml");
  fleet.replace(at, paper.size(), heavier);
  std::ofstream(dir + "/vehicles_true.yaml") << fleet;
  EditConfig(dir, "plant_sim.yaml", "fleet_file: vehicles.yaml", "fleet_file: vehicles_true.yaml");
}

TEST(EndToEnd, OpenLoopMissesUnderFivePercentInertiaError) {
  System system(RETARGET_TEST_NAME, [](const std::string& dir) {
    HeavierPlant(dir);
    EditConfig(dir, "executor.yaml", "max_replans: 8", "max_replans: 0");
    EditConfig(dir, "executor.yaml", "drift:\n  angle_tolerance_rad: 1.0e-3\n  rate_tolerance: 1.0e-2",
               "drift:\n  angle_tolerance_rad: 3.0\n  rate_tolerance: 10.0");  // in range, never reached
  });
  const std::uint64_t id = system.Send("sc-c", 90.0);
  const auto final_status = system.WaitFinal("sc-c", id);
  ASSERT_TRUE(final_status) << system.Describe();
  // With no re-plan allowed the executor cannot finish the job: it aborts with the miss.
  EXPECT_EQ(final_status->state(), msg::RetargetState::ABORTED) << Show(final_status);
  EXPECT_GT(std::abs(final_status->pointing_error_rad()), 1e-2) << Show(final_status);
  std::printf("open loop: %s\n", Show(final_status).c_str());
}

TEST(EndToEnd, ClosedLoopReplanningCorrectsFivePercentInertiaError) {
  System system(RETARGET_TEST_NAME, HeavierPlant);
  const std::uint64_t id = system.Send("sc-c", 90.0);
  const auto final_status = system.WaitFinal("sc-c", id, std::chrono::seconds(60));
  ASSERT_TRUE(final_status) << system.Describe();
  EXPECT_EQ(final_status->state(), msg::RetargetState::COMPLETED) << Show(final_status) << "\n" << system.Describe();
  EXPECT_LT(std::abs(final_status->pointing_error_rad()), 1e-3) << Show(final_status);
  EXPECT_GE(final_status->replan_count(), 1u);
  std::printf("closed loop: %s\n", Show(final_status).c_str());
}

}  // namespace
}  // namespace retarget::e2e
