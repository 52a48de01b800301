// executor.yaml -> NodeOptions. Every setting, its default and its bounds are declared in
// common/src/declared_settings.cpp (ExecutorScheme); this only maps them to the fields.
#include "retarget/common/declared_settings.hpp"
#include "retarget/executor_node/executor_node.hpp"

namespace retarget::executor_node {

NodeOptions NodeOptionsFrom(const config::SettingValues& v) {
  NodeOptions o;
  executor::ExecutorOptions& e = o.executor;
  e.lead_time = v.Number("lead_time");
  e.replan_lead_time = v.Number("replan_lead_time");
  e.max_lead_time = v.Number("max_lead_time");
  e.drift_angle_tolerance_rad = v.Number("drift.angle_tolerance_rad");
  e.drift_rate_tolerance = v.Number("drift.rate_tolerance");
  e.max_replans = v.Integer("max_replans");
  const std::string abort_action = v.String("abort_action");
  e.abort_action = abort_action == "zero_torque" ? executor::ExecutorOptions::AbortAction::kZeroTorque
                   : abort_action == "brake"     ? executor::ExecutorOptions::AbortAction::kBrake
                                                 : executor::ExecutorOptions::AbortAction::kFinishSegments;
  e.completion_pointing_tolerance_rad = v.Number("completion.pointing_tolerance_rad");
  e.completion_rate_tolerance = v.Number("completion.rate_tolerance");
  e.settle_time = v.Number("completion.settle_time");
  e.telemetry_angle_noise_std_rad = v.Number("telemetry_noise.angle_std_rad");
  e.telemetry_rate_noise_std = v.Number("telemetry_noise.rate_std");
  e.identification = v.Bool("identification.enabled");
  e.identification_max_relative_std = v.Number("identification.max_relative_std");
  e.identification_min_relative_change = v.Number("identification.min_relative_change");
  e.identification_drift_allowance = v.Number("identification.drift_allowance");
  e.telemetry_timeout_s = v.Number("telemetry_timeout_s");
  e.telemetry_lost_timeout_s = v.Number("telemetry_lost_timeout_s");
  e.replan_timeout_s = v.Number("replan_timeout_s");
  e.first_telemetry_timeout_s = v.Number("first_telemetry_timeout_s");
  e.prediction_step = v.Number("prediction_step");
  o.loop_period_s = v.Number("loop_period_s");
  o.startup_settle_s = v.Number("startup_settle_s");
  e.schedule_timeout_s = v.Number("schedule_timeout_s");
  o.state_dir = v.String("state_dir");
  o.fleet_file = v.String("fleet_file");
  o.security_dir = v.String("security_dir");
  e.records_per_vehicle = v.Integer("retention.max_records");
  std::string error;
  if (!e.IsValid(&error)) throw config::ConfigError(v.origin() + ": " + error);
  return o;
}

NodeOptions LoadNodeOptions(const config::Settings& s) {
  return NodeOptionsFrom(config::ExecutorScheme().Apply(s));
}

}  // namespace retarget::executor_node
