// planner.yaml -> NodeOptions (planner_settings.cpp): every declared setting reaches the
// options, the shipped file loads, and bad files are refused naming file, line and key.
#include "retarget/common/declared_settings.hpp"
#include "retarget/planner_node/planner_node.hpp"

#include <gtest/gtest.h>

#include <string>

namespace retarget::planner_node {
namespace {

std::string ErrorOf(const std::string& yaml) {
  try {
    LoadNodeOptions(config::Settings::Parse(yaml, "planner.yaml"));
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(PlannerSettings, EveryDeclaredSettingIsRead) {
  const config::SettingValues values = config::PlannerScheme().Apply(config::Settings());
  NodeOptionsFrom(values);
  EXPECT_EQ(values.Unread(), std::vector<std::string>{});
}

TEST(PlannerSettings, TheShippedFileLoadsWithTheDeclaredValues) {
  const NodeOptions o = LoadNodeOptions(
      config::Settings::Load(config::ConfigPath(RETARGET_SOURCE_CONFIG_DIR, "planner.yaml")));
  const NodeOptions d = LoadNodeOptions(config::Settings());
  EXPECT_EQ(o.worker_threads, d.worker_threads);
  EXPECT_EQ(o.planner.check_analytic_numerically, d.planner.check_analytic_numerically);
  EXPECT_FALSE(d.planner.check_analytic_numerically);
  EXPECT_EQ(o.service.records_per_vehicle, d.service.records_per_vehicle);
}

TEST(PlannerSettings, EveryKeyReachesItsField) {
  const NodeOptions o = LoadNodeOptions(config::Settings::Parse(R"(
worker_threads: 3
startup_settle_s: 2.5
planning_lead_time: 0.7
rest_rate_tolerance: 0.01
solver: {max_solve_time_ms: 900, boundary_tolerance: 1.0e-7, use_warm_start: false,
         check_analytic_numerically: true}
state_dir: /var/lib/retarget
retention: {max_records: 5}
fleet_file: other-fleet.yaml
)", "planner.yaml"));
  EXPECT_EQ(o.worker_threads, 3);
  EXPECT_EQ(o.startup_settle_s, 2.5);
  EXPECT_EQ(o.service.planning_lead_time, 0.7);
  EXPECT_EQ(o.service.rest_rate_tolerance, 0.01);
  EXPECT_EQ(o.service.records_per_vehicle, 5);
  EXPECT_EQ(o.planner.max_solve_time_ms, 900.0);
  EXPECT_EQ(o.planner.boundary_tolerance, 1e-7);
  EXPECT_FALSE(o.planner.use_warm_start);
  EXPECT_TRUE(o.planner.check_analytic_numerically);
  EXPECT_EQ(o.state_dir, "/var/lib/retarget");
  EXPECT_EQ(o.fleet_file, "other-fleet.yaml");
  EXPECT_EQ(LoadNodeOptions(config::Settings()).fleet_file, "vehicles.yaml");
}

TEST(PlannerSettings, TyposAndBoundsAreErrors) {
  EXPECT_EQ(ErrorOf("solver:\n  max_solve_tme_ms: 10\n"),
            "planner.yaml:2: solver.max_solve_tme_ms: unknown setting (did you mean 'solver.max_solve_time_ms'?); "
            "the settings of planner.yaml are listed in docs/SETTINGS.md");
  EXPECT_EQ(ErrorOf("worker_threads: 0"),
            "planner.yaml:1: worker_threads: must be >= 1, got 0 (declared range [1, 64])");
  EXPECT_EQ(ErrorOf("solver: {boundary_tolerance: 1.0e-12}"),
            "planner.yaml:1: solver.boundary_tolerance: must be >= 1e-11, got 1.0e-12 (declared range [1e-11, 0.01])");
}

}  // namespace
}  // namespace retarget::planner_node
