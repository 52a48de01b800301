// planner.yaml -> NodeOptions. Every setting, its default and its bounds are declared in
// common/src/declared_settings.cpp (PlannerScheme); this only maps them to the fields.
#include "retarget/common/declared_settings.hpp"
#include "retarget/planner_node/planner_node.hpp"

#include <unistd.h>

#include <cstdio>
#include <string>

namespace retarget::planner_node {

NodeOptions NodeOptionsFrom(const config::SettingValues& v) {
  NodeOptions o;
  o.worker_threads = v.Integer("worker_threads");
  o.startup_settle_s = v.Number("startup_settle_s");
  o.service.retransmit_interval_s = v.Number("retransmit_interval_s");
  o.service.planning_lead_time = v.Number("planning_lead_time");
  o.service.rest_rate_tolerance = v.Number("rest_rate_tolerance");
  o.state_dir = v.String("state_dir");
  o.fleet_file = v.String("fleet_file");
  o.security_dir = v.String("security_dir");
  o.service.records_per_vehicle = v.Integer("retention.max_records");
  o.service.planner_id = v.String("planner_id").empty() ? DefaultPlannerId() : v.String("planner_id");
  o.presence_period_s = v.Number("failover.presence_period_s");
  o.service.member_lease_s = v.Number("failover.lease_s");
  o.service.takeover_delay_s = v.Number("failover.takeover_delay_s");
  if (o.service.member_lease_s < 2 * o.presence_period_s) {
    v.Fail("failover.lease_s", "must be at least 2 presence periods (failover.presence_period_s)");
  }
  o.planner.max_solve_time_ms = v.Number("solver.max_solve_time_ms");
  o.planner.boundary_tolerance = v.Number("solver.boundary_tolerance");
  o.planner.use_warm_start = v.Bool("solver.use_warm_start");
  o.planner.cache_capacity = static_cast<std::size_t>(v.Integer("solver.cache_capacity"));
  o.planner.check_analytic_numerically = v.Bool("solver.check_analytic_numerically");
  o.planner.compare_moving_solves = v.Bool("solver.compare_moving_solves");
  std::string error;
  if (!o.planner.IsValid(&error)) v.Fail("solver", error);
  if (!o.service.IsValid(&error)) throw config::ConfigError(v.origin() + ": " + error);
  return o;
}

std::string DefaultPlannerId() {
  char host[256] = {0};
  if (gethostname(host, sizeof host - 1) != 0 || host[0] == 0) std::snprintf(host, sizeof host, "planner");
  std::string id;
  for (const char* c = host; *c && id.size() < 40; ++c) id += (*c > ' ' && *c < 127) ? *c : '_';
  return id + "-" + std::to_string(getpid());
}

NodeOptions LoadNodeOptions(const config::Settings& s) {
  return NodeOptionsFrom(config::PlannerScheme().Apply(s));
}

}  // namespace retarget::planner_node
