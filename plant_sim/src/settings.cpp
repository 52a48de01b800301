#include "retarget/sim/settings.hpp"

#include <limits>
#include <stdexcept>

namespace retarget::sim {
namespace {

[[noreturn]] void Fail(const config::Settings& s, const std::string& key, const std::string& what) {
  throw config::ConfigError(s.origin() + ": " + key + ": " + what);
}

}  // namespace

PlantSimSettings LoadPlantSimSettings(const config::Settings& s) {
  PlantSimSettings out;
  constexpr double kMax = std::numeric_limits<double>::max();
  out.real_time_factor = s.GetDoubleInRange("real_time_factor", out.real_time_factor, 1e-6, 1e6);
  out.as_fast_as_possible = s.GetBool("as_fast_as_possible", out.as_fast_as_possible);
  out.telemetry_rate_hz = s.GetDoubleInRange("telemetry.rate_hz", out.telemetry_rate_hz, 1e-3, 1e4);

  IntegratorOptions& integ = out.integrator;
  const std::string method = s.GetString("integrator.method", std::string(MethodName(integ.method)));
  try {
    integ.method = ParseMethod(method);
  } catch (const std::invalid_argument& e) {
    Fail(s, "integrator.method", e.what());
  }
  integ.relative_tolerance =
      s.GetDoubleInRange("integrator.relative_tolerance", integ.relative_tolerance, 1e-15, 1e-2);
  integ.absolute_tolerance =
      s.GetDoubleInRange("integrator.absolute_tolerance", integ.absolute_tolerance, 1e-300, 1.0);
  const int max_steps = s.GetInt("integrator.max_steps_per_advance",
                                 static_cast<int>(integ.max_steps_per_advance));
  if (max_steps < 1) Fail(s, "integrator.max_steps_per_advance", "must be >= 1, got " + std::to_string(max_steps));
  integ.max_steps_per_advance = max_steps;
  integ.max_step_size = s.GetDoubleInRange("integrator.max_step_size", integ.max_step_size, 0.0, kMax);

  const int max_segments = s.GetInt("commands.max_segments", static_cast<int>(out.limits.max_segments));
  if (max_segments < 1) Fail(s, "commands.max_segments", "must be >= 1, got " + std::to_string(max_segments));
  out.limits.max_segments = static_cast<std::size_t>(max_segments);
  out.limits.max_horizon = s.GetDoubleInRange("commands.max_horizon", out.limits.max_horizon, 1e-9, kMax);

  out.duration_s = s.GetDoubleInRange("run.duration_s", out.duration_s, 0.0, kMax);
  out.fleet_file = s.GetString("fleet_file", out.fleet_file);
  if (out.fleet_file.empty()) Fail(s, "fleet_file", "must not be empty");

  // Whatever the ranges above let through must also satisfy the simulator itself.
  std::string error;
  if (!integ.IsValid(&error)) Fail(s, "integrator", error);
  if (!out.limits.IsValid(&error)) Fail(s, "commands", error);
  return out;
}

}  // namespace retarget::sim
