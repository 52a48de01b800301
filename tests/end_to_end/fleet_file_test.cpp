// fleet_file (issue 9): one declared setting, read by planner, executor and plant_sim alike.
// With every process's settings naming another fleet file, a vehicle only that file holds is
// planned, flown and completed (a process still loading vehicles.yaml would not know it).
#include "system_fixture.hpp"

namespace retarget::e2e {
namespace {

void UseOtherFleet(const std::string& config_dir) {
  const std::string fleet = test::ReadFile(config_dir + "/vehicles.yaml");
  std::ofstream(config_dir + "/other-fleet.yaml")
      << fleet << "  - id: sc-z\n    model: C\n    mass_properties: {I1: 0.25, I2: 0.25, I3: 1.0, I4: 0.375}\n"
      << "    torque_limits: {shoulder: 1.0, elbow: 1.0}\n    initial_state: [0, 0, 0, 0]\n";
  for (const char* file : {"planner.yaml", "executor.yaml", "plant_sim.yaml"}) {
    EditConfig(config_dir, file, "fleet_file: vehicles.yaml", "fleet_file: other-fleet.yaml");
  }
}

TEST(EndToEnd, EveryProcessLoadsTheFleetNamedByFleetFile) {
  System system(RETARGET_TEST_NAME, UseOtherFleet);
  ASSERT_TRUE(system.WaitTelemetry("sc-z", -1.0, std::chrono::seconds(10))) << system.Describe();
  const std::uint64_t id = system.Send("sc-z", 40.0);
  const auto final = system.WaitFinal("sc-z", id, std::chrono::seconds(60));
  ASSERT_TRUE(final) << system.Describe();
  EXPECT_EQ(final->state(), msg::RetargetState::COMPLETED) << Show(final);
}

}  // namespace
}  // namespace retarget::e2e
