// executor.yaml -> NodeOptions (executor_settings.cpp): every declared setting reaches the
// options, the defaults are the declared ones, and bad files are refused naming file, line and key.
#include "retarget/common/declared_settings.hpp"
#include "retarget/executor_node/executor_node.hpp"

#include <gtest/gtest.h>

#include <string>

namespace retarget::executor_node {
namespace {

std::string ErrorOf(const std::string& yaml) {
  try {
    LoadNodeOptions(config::Settings::Parse(yaml, "executor.yaml"));
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(ExecutorSettings, EveryDeclaredSettingIsRead) {
  const config::SettingValues values = config::ExecutorScheme().Apply(config::Settings());
  NodeOptionsFrom(values);
  EXPECT_EQ(values.Unread(), std::vector<std::string>{});
}

// The issue's disagreements: an absent key now takes the declared value (that of the shipped
// file), not the library's default.
TEST(ExecutorSettings, AbsentKeysTakeTheDeclaredDefaults) {
  const NodeOptions o = LoadNodeOptions(config::Settings());
  EXPECT_EQ(o.executor.drift_rate_tolerance, 1e-2);
  EXPECT_EQ(o.executor.telemetry_timeout_s, 0.125);
  const NodeOptions shipped = LoadNodeOptions(
      config::Settings::Load(config::ConfigPath(RETARGET_SOURCE_CONFIG_DIR, "executor.yaml")));
  EXPECT_EQ(shipped.executor.drift_rate_tolerance, o.executor.drift_rate_tolerance);
  EXPECT_EQ(shipped.executor.telemetry_timeout_s, o.executor.telemetry_timeout_s);
  EXPECT_EQ(shipped.loop_period_s, o.loop_period_s);
}

TEST(ExecutorSettings, EveryKeyReachesItsField) {
  const NodeOptions o = LoadNodeOptions(config::Settings::Parse(R"(
lead_time: 0.4
drift: {angle_tolerance_rad: 0.002, rate_tolerance: 0.03}
max_replans: 2
completion: {pointing_tolerance_rad: 0.0002, rate_tolerance: 0.0003, settle_time: 0.1}
telemetry_timeout_s: 0.5
first_telemetry_timeout_s: 7
replan_timeout_s: 6
prediction_step: 0.002
loop_period_s: 0.004
state_dir: /var/lib/retarget
retention: {max_records: 9}
fleet_file: other-fleet.yaml
)", "executor.yaml"));
  const executor::ExecutorOptions& e = o.executor;
  EXPECT_EQ(e.lead_time, 0.4);
  EXPECT_EQ(e.drift_angle_tolerance_rad, 0.002);
  EXPECT_EQ(e.drift_rate_tolerance, 0.03);
  EXPECT_EQ(e.max_replans, 2);
  EXPECT_EQ(e.completion_pointing_tolerance_rad, 0.0002);
  EXPECT_EQ(e.completion_rate_tolerance, 0.0003);
  EXPECT_EQ(e.settle_time, 0.1);
  EXPECT_EQ(e.telemetry_timeout_s, 0.5);
  EXPECT_EQ(e.first_telemetry_timeout_s, 7.0);
  EXPECT_EQ(e.replan_timeout_s, 6.0);
  EXPECT_EQ(e.prediction_step, 0.002);
  EXPECT_EQ(o.loop_period_s, 0.004);
  EXPECT_EQ(o.state_dir, "/var/lib/retarget");
  EXPECT_EQ(e.records_per_vehicle, 9);
  EXPECT_EQ(o.fleet_file, "other-fleet.yaml");
  EXPECT_EQ(LoadNodeOptions(config::Settings()).fleet_file, "vehicles.yaml");
}

TEST(ExecutorSettings, TyposAndBoundsAreErrors) {
  EXPECT_EQ(ErrorOf("drift:\n  rate_tolerence: 0.01\n"),
            "executor.yaml:2: drift.rate_tolerence: unknown setting (did you mean 'drift.rate_tolerance'?); the "
            "settings of executor.yaml are listed in docs/SETTINGS.md");
  EXPECT_EQ(ErrorOf("telemetry_timeout_s: 0"),
            "executor.yaml:1: telemetry_timeout_s: must be > 0, got 0 (declared range (0, 3600])");
  EXPECT_EQ(ErrorOf("max_replans: many"), "executor.yaml:1: max_replans: expected an integer, got 'many'");
}

}  // namespace
}  // namespace retarget::executor_node
