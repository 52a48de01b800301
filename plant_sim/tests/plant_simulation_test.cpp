// Tests of the fleet: command routing and refusals by vehicle, target bookkeeping for the
// pointing error, telemetry samples, faults.
#include "retarget/sim/plant_simulation.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace retarget::sim {
namespace {

using ::testing::HasSubstr;

constexpr double kPi = 3.14159265358979323846;

core::Vehicle PaperVehicle(core::Model model) {
  core::Vehicle v;
  v.model = model;
  return v;
}

PlantSimulation PaperFleet() {
  PlantSimulation plant;
  plant.AddVehicle("sc-a", PaperVehicle(core::Model::A), core::State::Zero());
  plant.AddVehicle("sc-b", PaperVehicle(core::Model::B), core::State::Zero());
  plant.AddVehicle("sc-c", PaperVehicle(core::Model::C), core::State::Zero());
  plant.AddVehicle("sc-d", PaperVehicle(core::Model::D), core::State::Zero());
  return plant;
}

Command SlewA(double start) {
  const double psi = kPi / 2.0;
  const double tf = 2.0 * std::sqrt(2.0 * psi);
  Command c;
  c.vehicle_id = "sc-a";
  c.command_id = 11;
  c.request_id = 4;
  c.target = core::Target{psi, std::numeric_limits<double>::infinity()};
  c.segments = {{start, start + tf / 2, 1.0, 0.0}, {start + tf / 2, start + tf, -1.0, 0.0}};
  return c;
}

TEST(PlantSimulationTest, RefusesUnknownVehicleAndDuplicateIds) {
  PlantSimulation plant = PaperFleet();
  Command c = SlewA(0.0);
  c.vehicle_id = "sc-z";
  const CommandOutcome outcome = plant.HandleCommand(c, 0.0);
  EXPECT_EQ(outcome.refusal, CommandRefusal::kUnknownVehicle);
  EXPECT_EQ(outcome.reason, "unknown vehicle 'sc-z'");
  EXPECT_THROW(plant.AddVehicle("sc-a", PaperVehicle(core::Model::C), core::State::Zero()),
               std::invalid_argument);
  EXPECT_EQ(plant.size(), 4u);
}

TEST(PlantSimulationTest, RefusesBadTarget) {
  PlantSimulation plant = PaperFleet();
  Command c = SlewA(0.0);
  c.target.distance = 0.5;
  const CommandOutcome outcome = plant.HandleCommand(c, 0.0);
  EXPECT_EQ(outcome.refusal, CommandRefusal::kBadTarget);
  EXPECT_THAT(outcome.reason, HasSubstr("target: target distance R must be > 1"));
  EXPECT_TRUE(plant.vehicle(0).pending_segments().empty());
}

// The command is applied at the vehicle's state at the given time; the slew then lands on
// the target and the sample reports zero pointing error.
TEST(PlantSimulationTest, SlewSampledLikeTelemetry) {
  PlantSimulation plant = PaperFleet();
  const double t0 = 0.5;
  const double tf = 2.0 * std::sqrt(2.0 * kPi / 2.0);
  TelemetrySample before = plant.Sample(0);
  EXPECT_TRUE(std::isnan(before.pointing_error_rad));
  EXPECT_TRUE(std::isnan(before.target.angle_rad));
  EXPECT_EQ(before.active_command_id, 0u);

  ASSERT_TRUE(plant.HandleCommand(SlewA(t0), 0.2).accepted());
  EXPECT_EQ(plant.vehicle(0).time(), 0.2);  // advanced to the command's arrival time
  EXPECT_EQ(plant.vehicle(1).time(), 0.0);  // the others untouched
  for (int k = 1; k * 0.01 <= t0 + tf + 1.0; ++k) {
    EXPECT_TRUE(plant.AdvanceTo(k * 0.01).empty());
  }
  plant.AdvanceTo(t0 + tf + 1.0);
  const TelemetrySample s = plant.Sample(0);
  EXPECT_EQ(s.vehicle_id, "sc-a");
  EXPECT_EQ(s.model, core::Model::A);
  EXPECT_DOUBLE_EQ(s.sim_time, t0 + tf + 1.0);
  EXPECT_NEAR(s.state(0), kPi / 2, 1e-9);
  EXPECT_NEAR(s.state(1), 0.0, 1e-9);
  EXPECT_NEAR(s.pointing_error_rad, 0.0, 1e-9);
  EXPECT_EQ(s.active_command_id, 11u);
  EXPECT_EQ(s.active_request_id, 4u);
  EXPECT_EQ(s.target.angle_rad, kPi / 2);
  EXPECT_FALSE(s.holding_torque_exceeds_limit);
  // Every vehicle at the same time.
  for (std::size_t i = 0; i < plant.size(); ++i) EXPECT_DOUBLE_EQ(plant.vehicle(i).time(), t0 + tf + 1.0);
}

// Model B's shoulder lock exceeds its limit only at the start (2.5 at t = 0+) and around
// the switch: a sample taken later still reports it, once.
TEST(PlantSimulationTest, HoldingTorqueBreachBetweenSamplesIsReportedOnce) {
  PlantSimulation plant = PaperFleet();
  Command c;
  c.vehicle_id = "sc-b";
  c.command_id = 1;
  c.target = core::Target{0.2, 100.0};
  c.segments = {{0.0, 0.1, 0.0, 1.0}};
  ASSERT_TRUE(plant.HandleCommand(c, 0.0).accepted());
  plant.AdvanceTo(0.5);  // long after the segment: the lock now holds nothing
  const std::size_t b = plant.IndexOf("sc-b");
  EXPECT_FALSE(plant.vehicle(b).holding_torque_exceeds_limit());
  TelemetrySample first = plant.Sample(b);
  EXPECT_TRUE(first.holding_torque_exceeds_limit);
  EXPECT_EQ(first.holding_torque[1], 0.0);
  plant.AdvanceTo(0.6);
  TelemetrySample second = plant.Sample(b);
  EXPECT_FALSE(second.holding_torque_exceeds_limit);
  // After the segment the rate is constant, so the lock only holds the centripetal term.
  const double x3 = second.state(2), x4 = second.state(3);
  EXPECT_NEAR(second.holding_torque[0], -0.375 * std::sin(x3) * x4 * x4, 1e-12);
}

// A hold for sc-a (command `command_id`), nothing else set.
Command HoldA(std::uint64_t command_id) {
  Command hold;
  hold.vehicle_id = "sc-a";
  hold.command_id = command_id;
  hold.hold = true;
  return hold;
}

TEST(PlantSimulationTest, HoldKeepsThePreviousTargetWhenItCarriesNone) {
  PlantSimulation plant = PaperFleet();
  ASSERT_TRUE(plant.HandleCommand(SlewA(0.0), 0.0).accepted());
  plant.AdvanceTo(1.0);
  Command hold = HoldA(12);
  hold.target = core::Target{std::numeric_limits<double>::quiet_NaN(), 0.0};
  const CommandOutcome outcome = plant.HandleCommand(hold, 1.0);
  EXPECT_TRUE(outcome.accepted()) << outcome.reason;
  const TelemetrySample s = plant.Sample(0);
  EXPECT_EQ(s.active_command_id, 12u);
  EXPECT_EQ(s.active_request_id, 0u);
  EXPECT_EQ(s.target.angle_rad, kPi / 2);
  EXPECT_EQ(s.applied_u, core::Control::Zero());
}

TEST(PlantSimulationTest, HoldIgnoresTheSegmentsItCarriesAndSaysSo) {
  PlantSimulation plant = PaperFleet();
  ASSERT_TRUE(plant.HandleCommand(SlewA(0.0), 0.0).accepted());
  plant.AdvanceTo(0.5);
  Command hold = HoldA(13);
  hold.segments = {Segment{0.6, 0.9, 1.0, 0.0}, Segment{0.7, 1.2, 3.0, 0.0}};  // overlapping, beyond the limit
  const CommandOutcome outcome = plant.HandleCommand(hold, 0.5);
  EXPECT_TRUE(outcome.accepted()) << outcome.reason;
  EXPECT_THAT(outcome.reason, HasSubstr("2 segments ignored"));
  plant.AdvanceTo(1.0);
  EXPECT_EQ(plant.Sample(0).applied_u, core::Control::Zero());
}

TEST(PlantSimulationTest, IntegrationFailureFaultsOnlyThatVehicle) {
  IntegratorOptions o;
  o.max_steps_per_advance = 20;
  PlantSimulation plant(o);
  plant.AddVehicle("calm", PaperVehicle(core::Model::C), core::State::Zero());
  plant.AddVehicle("wild", PaperVehicle(core::Model::C), core::State(0, 5, 1, -5));
  const std::vector<VehicleFault> faults = plant.AdvanceTo(100.0);
  ASSERT_EQ(faults.size(), 1u);
  EXPECT_EQ(faults[0].vehicle_id, "wild");
  EXPECT_THAT(faults[0].reason, HasSubstr("more than 20 integrator steps"));
  EXPECT_TRUE(plant.faulted(1));
  EXPECT_FALSE(plant.faulted(0));
  EXPECT_EQ(plant.vehicle(0).time(), 100.0);
  Command c;
  c.vehicle_id = "wild";
  c.hold = true;
  EXPECT_EQ(plant.HandleCommand(c, 100.0).refusal, CommandRefusal::kVehicleFaulted);
  EXPECT_TRUE(plant.AdvanceTo(200.0).empty());  // faulted vehicles are no longer advanced
}

}  // namespace
}  // namespace retarget::sim
