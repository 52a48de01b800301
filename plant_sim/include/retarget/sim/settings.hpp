// The plant simulator's settings file, config/plant_sim.yaml, read through the shared
// retarget_config Settings (dotted keys; every error names the file and the key).
#pragma once

#include "retarget/common/config.hpp"
#include "retarget/sim/vehicle_simulator.hpp"

#include <cstddef>
#include <string>

namespace retarget::sim {

/// Everything config/plant_sim.yaml sets. The defaults here are those declared in
/// config::PlantSimScheme() (tested); a key absent from the file takes the declared default.
struct PlantSimSettings {
  /// Simulation time units per wall second (key real_time_factor), in (0, 1e6].
  double real_time_factor = 1.0;
  /// Never sleep: simulation time runs as fast as the CPU allows (key as_fast_as_possible).
  /// For benchmarks; a client cannot then time-tag commands against telemetry.
  bool as_fast_as_possible = false;
  /// Telemetry samples per simulation time unit (key telemetry.rate_hz), in [1e-3, 10000].
  double telemetry_rate_hz = 20.0;
  /// Vehicles per telemetry batch, one DDS sample and writer per group (key
  /// telemetry.group_size), in [1, 64].
  std::size_t telemetry_group_size = 8;
  /// Keys integrator.method ("adams" | "bdf"), integrator.relative_tolerance,
  /// integrator.absolute_tolerance, integrator.max_steps_per_advance,
  /// integrator.max_step_size.
  IntegratorOptions integrator;
  /// Keys commands.max_segments, commands.max_horizon.
  CommandLimits limits{64, 10000.0};
  /// Simulated sensor and actuator faults of every vehicle (faults.hpp): keys
  /// sensor.angle_noise_std_rad, sensor.rate_noise_std, sensor.angle_bias_rad,
  /// sensor.rate_bias, sensor.seed, actuators.joint1_torque_scale,
  /// actuators.joint2_torque_scale, actuators.stuck_joint ("none" | "1" | "2"). Default: none.
  SimulatedFaults faults;
  /// Wall seconds after which the process exits by itself; 0 = until SIGINT/SIGTERM
  /// (key run.duration_s).
  double duration_s = 0.0;
  /// Fleet file name within the config directory (key fleet_file).
  std::string fleet_file = "vehicles.yaml";
  /// DDS Security folder (key security_dir); empty: no security.
  std::string security_dir;
};

/// Reads the settings, checked against config::PlantSimScheme() (unknown keys, types,
/// bounds); absent keys take the declared defaults. Throws config::ConfigError naming file,
/// line and key.
PlantSimSettings LoadPlantSimSettings(const config::Settings& settings);
/// The same from values already checked (tests: SettingValues::Unread()).
PlantSimSettings LoadPlantSimSettings(const config::SettingValues& values);

}  // namespace retarget::sim
