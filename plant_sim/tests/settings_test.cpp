// Tests of config/plant_sim.yaml loading: the shipped file and the shipped fleet are
// usable as they are; bad values are refused naming the file and the key.
#include "retarget/sim/plant_simulation.hpp"
#include "retarget/sim/settings.hpp"
#include "retarget/common/declared_settings.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

namespace retarget::sim {
namespace {

using ::testing::HasSubstr;

// The shipped file loads and is usable (its values are the operators' choice, not pinned here).
TEST(PlantSimSettingsTest, ShippedFileAndFleetLoad) {
  const std::string dir = RETARGET_SOURCE_CONFIG_DIR;
  const PlantSimSettings s =
      LoadPlantSimSettings(config::Settings::Load(config::ConfigPath(dir, "plant_sim.yaml")));
  std::string error;
  EXPECT_TRUE(s.integrator.IsValid(&error)) << error;
  EXPECT_TRUE(s.limits.IsValid(&error)) << error;
  EXPECT_GT(s.telemetry_rate_hz, 0.0);
  EXPECT_GT(s.real_time_factor, 0.0);

  const config::Fleet fleet = config::LoadFleet(config::ConfigPath(dir, s.fleet_file));
  PlantSimulation plant(s.integrator, s.limits);
  for (const config::VehicleConfig& v : fleet.vehicles) {
    plant.AddVehicle(v.id, v.vehicle, v.initial_state);
  }
  ASSERT_EQ(plant.size(), 4u);
  EXPECT_EQ(plant.vehicle(plant.IndexOf("sc-a")).vehicle().model, core::Model::A);
  EXPECT_EQ(plant.vehicle(plant.IndexOf("sc-b")).vehicle().model, core::Model::B);
  EXPECT_EQ(plant.vehicle(plant.IndexOf("sc-c")).vehicle().model, core::Model::C);
  EXPECT_EQ(plant.vehicle(plant.IndexOf("sc-d")).vehicle().model, core::Model::D);
}

TEST(PlantSimSettingsTest, EveryKeyReachesItsField) {
  const PlantSimSettings s = LoadPlantSimSettings(config::Settings::Parse(R"(
real_time_factor: 7.5
as_fast_as_possible: true
telemetry: {rate_hz: 40}
integrator:
  method: bdf
  relative_tolerance: 1.0e-9
  absolute_tolerance: 1.0e-10
  max_steps_per_advance: 5000
  max_step_size: 0.25
commands: {max_segments: 12, max_horizon: 300}
run: {duration_s: 42}
fleet_file: other.yaml
sensor: {angle_noise_std_rad: 1.0e-5, rate_noise_std: 1.0e-4, angle_bias_rad: -2.0e-5, rate_bias: 3.0e-4, seed: 77}
actuators: {joint1_torque_scale: 0.9, joint2_torque_scale: 0.5, stuck_joint: 2}
)", "test.yaml"));
  EXPECT_EQ(s.real_time_factor, 7.5);
  EXPECT_TRUE(s.as_fast_as_possible);
  EXPECT_EQ(s.telemetry_rate_hz, 40.0);
  EXPECT_EQ(s.integrator.method, IntegratorOptions::Method::kBdf);
  EXPECT_EQ(s.integrator.relative_tolerance, 1e-9);
  EXPECT_EQ(s.integrator.absolute_tolerance, 1e-10);
  EXPECT_EQ(s.integrator.max_steps_per_advance, 5000);
  EXPECT_EQ(s.integrator.max_step_size, 0.25);
  EXPECT_EQ(s.limits.max_segments, 12u);
  EXPECT_EQ(s.limits.max_horizon, 300.0);
  EXPECT_EQ(s.duration_s, 42.0);
  EXPECT_EQ(s.fleet_file, "other.yaml");
  EXPECT_EQ(s.faults.sensor.angle_std_rad, 1e-5);
  EXPECT_EQ(s.faults.sensor.rate_std, 1e-4);
  EXPECT_EQ(s.faults.sensor.angle_bias_rad, -2e-5);
  EXPECT_EQ(s.faults.sensor.rate_bias, 3e-4);
  EXPECT_EQ(s.faults.sensor.seed, 77u);
  EXPECT_EQ(s.faults.actuators.torque_scale[0], 0.9);
  EXPECT_EQ(s.faults.actuators.torque_scale[1], 0.5);
  EXPECT_EQ(s.faults.actuators.stuck_joint, Joint::kElbow);
  EXPECT_EQ(LoadPlantSimSettings(config::Settings::Parse("actuators: {stuck_joint: 1}", "t.yaml")).faults.actuators.stuck_joint,
            Joint::kShoulder);
}

TEST(PlantSimSettingsTest, EmptyFileGivesDefaults) {
  const PlantSimSettings s = LoadPlantSimSettings(config::Settings::Parse("", "empty.yaml"));
  EXPECT_EQ(s.real_time_factor, 1.0);
  EXPECT_EQ(s.fleet_file, "vehicles.yaml");
}

std::string ErrorOf(const std::string& yaml) {
  try {
    LoadPlantSimSettings(config::Settings::Parse(yaml, "plant_sim.yaml"));
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(PlantSimSettingsTest, BadValuesNameFileLineAndKey) {
  EXPECT_EQ(ErrorOf("real_time_factor: -1"),
            "plant_sim.yaml:1: real_time_factor: must be >= 1e-06, got -1 (declared range [1e-06, 1000000])");
  EXPECT_THAT(ErrorOf("telemetry: {rate_hz: fast}"),
              HasSubstr("plant_sim.yaml:1: telemetry.rate_hz: expected a number, got 'fast'"));
  EXPECT_THAT(ErrorOf("integrator: {method: rk4}"),
              HasSubstr("plant_sim.yaml:1: integrator.method: unknown value 'rk4'; expected one of: adams, bdf"));
  EXPECT_THAT(ErrorOf("integrator: {relative_tolerance: 0}"),
              HasSubstr("plant_sim.yaml:1: integrator.relative_tolerance: must be >= 1e-15, got 0"));
  EXPECT_THAT(ErrorOf("integrator: {max_steps_per_advance: 0}"),
              HasSubstr("plant_sim.yaml:1: integrator.max_steps_per_advance: must be >= 1, got 0"));
  EXPECT_THAT(ErrorOf("commands: {max_segments: 0}"), HasSubstr("plant_sim.yaml:1: commands.max_segments: must be >= 1, got 0"));
  // The IDL bounds a command's segments to 64.
  EXPECT_THAT(ErrorOf("commands: {max_segments: 65}"),
              HasSubstr("plant_sim.yaml:1: commands.max_segments: must be <= 64, got 65"));
  EXPECT_THAT(ErrorOf("run: {duration_s: -2}"), HasSubstr("plant_sim.yaml:1: run.duration_s: must be >= 0, got -2"));
  EXPECT_THAT(ErrorOf("as_fast_as_possible: maybe"),
              HasSubstr("plant_sim.yaml:1: as_fast_as_possible: expected true or false"));
  EXPECT_THAT(ErrorOf("fleet_file: ''"), HasSubstr("plant_sim.yaml:1: fleet_file: must not be empty"));
  // Simulated faults (issue 13): a negative std, a scale outside (0, 1], an unknown joint.
  EXPECT_EQ(ErrorOf("sensor: {angle_noise_std_rad: -1.0e-5}"),
            "plant_sim.yaml:1: sensor.angle_noise_std_rad: must be >= 0, got -1.0e-5 (declared range [0, 1])");
  EXPECT_THAT(ErrorOf("sensor:\n  rate_noise_std: -1"),
              HasSubstr("plant_sim.yaml:2: sensor.rate_noise_std: must be >= 0, got -1"));
  EXPECT_THAT(ErrorOf("sensor: {seed: -3}"), HasSubstr("plant_sim.yaml:1: sensor.seed: must be >= 0, got -3"));
  EXPECT_EQ(ErrorOf("actuators: {joint1_torque_scale: 0}"),
            "plant_sim.yaml:1: actuators.joint1_torque_scale: must be > 0, got 0 (declared range (0, 1])");
  EXPECT_THAT(ErrorOf("actuators: {joint2_torque_scale: 1.1}"),
              HasSubstr("plant_sim.yaml:1: actuators.joint2_torque_scale: must be <= 1, got 1.1"));
  EXPECT_THAT(ErrorOf("actuators: {joint2_torque_scale: -0.5}"),
              HasSubstr("plant_sim.yaml:1: actuators.joint2_torque_scale: must be > 0, got -0.5"));
  EXPECT_THAT(ErrorOf("actuators: {stuck_joint: 3}"), HasSubstr("plant_sim.yaml:1: actuators.stuck_joint: unknown value '3'"));
  EXPECT_THAT(ErrorOf("actuators: {stuck_joint: 3}"), HasSubstr("expected one of: none, 1, 2"));
  EXPECT_THAT(ErrorOf("actuators: {stuck_joint: elbow}"),
              HasSubstr("plant_sim.yaml:1: actuators.stuck_joint: unknown value 'elbow'"));
}

TEST(PlantSimSettingsTest, UnknownKeysAreErrorsWithASuggestion) {
  EXPECT_THAT(ErrorOf("real_time_factor: 2\ntelemetry:\n  rate: 20\n"),
              HasSubstr("plant_sim.yaml:3: telemetry.rate: unknown setting (did you mean 'telemetry.rate_hz'?)"));
  EXPECT_THAT(ErrorOf("integrator:\n  relative_tolerence: 1e-9\n"),
              HasSubstr("plant_sim.yaml:2: integrator.relative_tolerence: unknown setting (did you mean "
                        "'integrator.relative_tolerance'?)"));
  EXPECT_THAT(ErrorOf("fleet: vehicles.yaml\n"), HasSubstr("plant_sim.yaml:1: fleet: unknown setting"));
}

// The loader reads every declared setting, and the struct's defaults are the declared ones.
TEST(PlantSimSettingsTest, EveryDeclaredSettingIsReadAndTheDefaultsAgree) {
  const config::SettingValues values = config::PlantSimScheme().Apply(config::Settings());
  const PlantSimSettings loaded = LoadPlantSimSettings(values);
  EXPECT_TRUE(values.Unread().empty()) << values.Unread().front() << " is declared but not read";
  const PlantSimSettings defaults;
  EXPECT_EQ(loaded.real_time_factor, defaults.real_time_factor);
  EXPECT_EQ(loaded.as_fast_as_possible, defaults.as_fast_as_possible);
  EXPECT_EQ(loaded.telemetry_rate_hz, defaults.telemetry_rate_hz);
  EXPECT_EQ(loaded.integrator.method, defaults.integrator.method);
  EXPECT_EQ(loaded.integrator.relative_tolerance, defaults.integrator.relative_tolerance);
  EXPECT_EQ(loaded.integrator.absolute_tolerance, defaults.integrator.absolute_tolerance);
  EXPECT_EQ(loaded.integrator.max_steps_per_advance, defaults.integrator.max_steps_per_advance);
  EXPECT_EQ(loaded.integrator.max_step_size, defaults.integrator.max_step_size);
  EXPECT_EQ(loaded.limits.max_segments, defaults.limits.max_segments);
  EXPECT_EQ(loaded.limits.max_horizon, defaults.limits.max_horizon);
  EXPECT_EQ(loaded.duration_s, defaults.duration_s);
  EXPECT_EQ(loaded.fleet_file, defaults.fleet_file);
  EXPECT_EQ(loaded.faults.sensor.angle_std_rad, defaults.faults.sensor.angle_std_rad);
  EXPECT_EQ(loaded.faults.sensor.rate_std, defaults.faults.sensor.rate_std);
  EXPECT_EQ(loaded.faults.sensor.angle_bias_rad, defaults.faults.sensor.angle_bias_rad);
  EXPECT_EQ(loaded.faults.sensor.rate_bias, defaults.faults.sensor.rate_bias);
  EXPECT_EQ(loaded.faults.sensor.seed, defaults.faults.sensor.seed);
  EXPECT_EQ(loaded.faults.actuators.torque_scale, defaults.faults.actuators.torque_scale);
  EXPECT_EQ(loaded.faults.actuators.stuck_joint, defaults.faults.actuators.stuck_joint);
  EXPECT_FALSE(loaded.faults.any());  // no faults unless configured
}

}  // namespace
}  // namespace retarget::sim
