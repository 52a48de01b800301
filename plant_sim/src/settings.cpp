#include "retarget/sim/settings.hpp"

#include "retarget/common/declared_settings.hpp"

#include <cstdint>
#include <stdexcept>

namespace retarget::sim {

// Every setting, its default and its bounds are declared in common/src/declared_settings.cpp
// (PlantSimScheme); this only maps them to the fields.
PlantSimSettings LoadPlantSimSettings(const config::SettingValues& v) {
  PlantSimSettings out;
  out.real_time_factor = v.Number("real_time_factor");
  out.as_fast_as_possible = v.Bool("as_fast_as_possible");
  out.telemetry_rate_hz = v.Number("telemetry.rate_hz");
  out.telemetry_group_size = static_cast<std::size_t>(v.Integer("telemetry.group_size"));

  IntegratorOptions& integ = out.integrator;
  try {
    integ.method = ParseMethod(v.String("integrator.method"));
  } catch (const std::invalid_argument& e) {
    v.Fail("integrator.method", e.what());
  }
  integ.relative_tolerance = v.Number("integrator.relative_tolerance");
  integ.absolute_tolerance = v.Number("integrator.absolute_tolerance");
  integ.max_steps_per_advance = v.Integer("integrator.max_steps_per_advance");
  integ.max_step_size = v.Number("integrator.max_step_size");

  out.limits.max_segments = static_cast<std::size_t>(v.Integer("commands.max_segments"));
  out.limits.max_horizon = v.Number("commands.max_horizon");

  SensorNoise& sensor = out.faults.sensor;
  sensor.angle_std_rad = v.Number("sensor.angle_noise_std_rad");
  sensor.rate_std = v.Number("sensor.rate_noise_std");
  sensor.angle_bias_rad = v.Number("sensor.angle_bias_rad");
  sensor.rate_bias = v.Number("sensor.rate_bias");
  sensor.seed = static_cast<std::uint64_t>(v.Integer("sensor.seed"));
  ActuatorFaults& actuators = out.faults.actuators;
  actuators.torque_scale[0] = v.Number("actuators.joint1_torque_scale");
  actuators.torque_scale[1] = v.Number("actuators.joint2_torque_scale");
  try {
    actuators.stuck_joint = ParseJoint(v.String("actuators.stuck_joint"));
  } catch (const std::invalid_argument& e) {
    v.Fail("actuators.stuck_joint", e.what());
  }

  out.duration_s = v.Number("run.duration_s");
  out.fleet_file = v.String("fleet_file");
  out.security_dir = v.String("security_dir");

  // Whatever the declared bounds let through must also satisfy the simulator itself.
  std::string error;
  if (!integ.IsValid(&error)) v.Fail("integrator", error);
  if (!out.limits.IsValid(&error)) v.Fail("commands", error);
  if (!out.faults.sensor.IsValid(&error)) v.Fail("sensor", error);
  if (!out.faults.actuators.IsValid(&error)) v.Fail("actuators", error);
  return out;
}

PlantSimSettings LoadPlantSimSettings(const config::Settings& s) {
  return LoadPlantSimSettings(config::PlantSimScheme().Apply(s));
}

}  // namespace retarget::sim
