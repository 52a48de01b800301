#include "retarget/sim/settings.hpp"

#include "retarget/common/declared_settings.hpp"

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

  out.duration_s = v.Number("run.duration_s");
  out.fleet_file = v.String("fleet_file");
  out.security_dir = v.String("security_dir");

  // Whatever the declared bounds let through must also satisfy the simulator itself.
  std::string error;
  if (!integ.IsValid(&error)) v.Fail("integrator", error);
  if (!out.limits.IsValid(&error)) v.Fail("commands", error);
  return out;
}

PlantSimSettings LoadPlantSimSettings(const config::Settings& s) {
  return LoadPlantSimSettings(config::PlantSimScheme().Apply(s));
}

}  // namespace retarget::sim
