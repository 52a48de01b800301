#include "online_common.hpp"

#include "retarget/common/config.hpp"
#include "retarget/core/dynamics.hpp"
#include "retarget/dds/node_main.hpp"  // DiscoveryServerValidator
#include "retarget/dds/process.hpp"

#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace retarget::tools {
namespace {

std::string Fixed(double v, int digits) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", digits, v);
  return buffer;
}

}  // namespace

void BusOptions::AddTo(CLI::App* command) {
  if (const char* env = std::getenv("RETARGET_DOMAIN_ID")) domain_id = std::atoi(env);
  config_dir = dds::DefaultConfigDir();
  command->add_option("--domain-id", domain_id, "DDS domain id (default $RETARGET_DOMAIN_ID or 0)")
      ->check(CLI::Range(0, dds::kMaxDomainId));
  command->add_option("--config", config_dir, "config folder holding dds_profiles.xml and vehicles.yaml")
      ->check(CLI::ExistingDirectory);
  command
      ->add_option("--security", security_dir,
                   "DDS Security: the folder made by `retarget security init` (docs/SECURITY.md); default: no security")
      ->each([this](const std::string&) { secure = true; });
  command
      ->add_option("--discovery-server", discovery_servers,
                   "Fast DDS Discovery Server instead of multicast: HOST:PORT[,HOST:PORT] (the i-th runs `fastdds discovery -i i`; several for redundancy)")
      ->check(dds::DiscoveryServerValidator());
  command->add_option("--identity", identity,
                      "with --security: the identity folder to authenticate as (default operator)");
}

CLI::Validator VehicleIdValidator() {
  return CLI::Validator(
      [](std::string& id) {
        const std::string problem = config::VehicleIdProblem(id);
        return problem.empty() ? std::string() : "vehicle id " + problem;
      },
      "ID (1-" + std::to_string(config::kMaxVehicleIdLength) + " printable characters)", "vehicle id");
}

CLI::Validator TargetAngleDegValidator() {
  return CLI::Validator(
      [](std::string& text) {
        double deg = 0.0;
        try {
          std::size_t used = 0;
          deg = std::stod(text, &used);
          if (used != text.size()) return "'" + text + "' is not a number";
        } catch (const std::exception&) {
          return "'" + text + "' is not a number";
        }
        const double max_deg = core::kMaxTargetAngleMagnitudeRad * 180.0 / 3.14159265358979323846;
        if (!std::isfinite(deg) || std::abs(deg) > max_deg) {
          return "|Psi| must be finite and at most " + std::to_string(max_deg) +
                 " deg (1e6 rad: wrapping a larger angle is meaningless), got " + text;
        }
        return std::string();
      },
      "DEG", "target angle");
}

std::unique_ptr<dds::Participant> BusOptions::Connect(const std::string& name) const {
  dds::ParticipantOptions options;
  options.domain_id = domain_id;
  options.profiles_file = dds::ProfilesFileIn(config_dir);
  options.name = name;
  options.discovery_servers = discovery_servers;
  options.lease_duration_s = dds::kCliLeaseDurationS;  // README "Many CLIs at once"
  if (secure) {
    options.security_dir = security_dir;
    options.security_identity = identity;
  }
  return std::make_unique<dds::Participant>(options);
}

nlohmann::json JsonNumber(double v) {
  if (std::isfinite(v)) return v;
  if (std::isnan(v)) return "nan";
  return v > 0 ? "inf" : "-inf";
}

const char* StateName(msg::RetargetState state) { return dds::ToString(state).data(); }

std::string Describe(const msg::Telemetry& t) {
  std::ostringstream out;
  out << t.vehicle_id() << " t=" << Fixed(t.sim_time(), 3) << " x=[" << Fixed(t.state()[0], 5) << ", "
      << Fixed(t.state()[1], 5) << ", " << Fixed(t.state()[2], 5) << ", " << Fixed(t.state()[3], 5) << "] u=["
      << Fixed(t.applied_u()[0], 2) << ", " << Fixed(t.applied_u()[1], 2) << "] err=" << t.pointing_error_rad()
      << " rad";
  if (t.holding_torque_exceeds_limit()) out << " HOLDING TORQUE OVER LIMIT";
  return out.str();
}

std::string Describe(const msg::RetargetStatus& s) {
  std::ostringstream out;
  out << s.vehicle_id() << " request " << s.request_id() << " [" << dds::ToString(s.source()) << "] " << StateName(s.state())
      << ": " << s.reason().c_str();
  return out.str();
}

std::string Describe(const msg::TorqueSchedule& s) {
  std::ostringstream out;
  out << s.vehicle_id() << " request " << s.request_id() << " model " << dds::ToString(s.model()) << " "
      << dds::ToString(s.status())
      << " t_f=" << Fixed(s.final_time(), 6) << " u1 switches " << s.u1_switch_times().size() << ", u2 switches "
      << s.u2_switch_times().size() << ", residual " << s.boundary_residual() << ", solved in "
      << Fixed(s.solve_time_ms(), 2) << " ms";
  return out.str();
}

std::string ToJson(const msg::Telemetry& t) {
  nlohmann::json j;
  j["vehicle"] = t.vehicle_id();
  j["sim_time"] = t.sim_time();
  j["model"] = std::string(dds::ToString(t.model()));
  j["state"] = {t.state()[0], t.state()[1], t.state()[2], t.state()[3]};
  j["applied_u"] = {t.applied_u()[0], t.applied_u()[1]};
  j["holding_torque"] = {t.holding_torque()[0], t.holding_torque()[1]};
  j["holding_torque_exceeds_limit"] = t.holding_torque_exceeds_limit();
  j["active_request_id"] = t.active_request_id();
  j["pointing_error_rad"] = t.pointing_error_rad();
  return j.dump();
}

nlohmann::json ToJsonValue(const msg::VehicleParameters& v) {
  if (!v.identified()) return nullptr;
  nlohmann::json j;
  j["I"] = {v.inertias()[0], v.inertias()[1], v.inertias()[2], v.inertias()[3]};
  j["T"] = {v.torque_limits()[0], v.torque_limits()[1]};
  j["relative_std"] = v.relative_std();
  j["windows"] = v.windows();
  return j;
}

std::string Describe(const msg::VehicleParameters& v) {
  if (!v.identified()) return "none";
  char text[256];
  std::snprintf(text, sizeof text, "I = (%.6g, %.6g, %.6g, %.6g), T = (%.6g, %.6g), relative std <= %.2g, %u windows",
                v.inertias()[0], v.inertias()[1], v.inertias()[2], v.inertias()[3], v.torque_limits()[0],
                v.torque_limits()[1], v.relative_std(), v.windows());
  return text;
}

std::string ToJson(const msg::RetargetStatus& s) {
  nlohmann::json j;
  j["vehicle"] = s.vehicle_id();
  j["request_id"] = s.request_id();
  j["source"] = std::string(dds::ToString(s.source()));
  j["state"] = StateName(s.state());
  j["reason"] = s.reason().to_string();
  j["planned_time"] = s.planned_time();
  j["achieved_time"] = s.achieved_time();
  j["pointing_error_rad"] = s.pointing_error_rad();
  j["replan_count"] = s.replan_count();
  j["identified_vehicle"] = ToJsonValue(s.identified_vehicle());
  return j.dump();
}

std::string ToJson(const msg::TorqueSchedule& s) {
  nlohmann::json j;
  j["vehicle"] = s.vehicle_id();
  j["request_id"] = s.request_id();
  j["optimal"] = s.optimal();
  j["status"] = std::string(dds::ToString(s.status()));
  j["model"] = std::string(dds::ToString(s.model()));
  j["target_angle_rad"] = s.target_angle_rad();
  j["target_distance"] = JsonNumber(s.target_distance());
  j["tf"] = s.final_time();
  j["plan_start_sim_time"] = s.plan_start_sim_time();
  j["u1_switch_times"] = s.u1_switch_times();
  j["u2_switch_times"] = s.u2_switch_times();
  nlohmann::json segments = nlohmann::json::array();
  for (const auto& seg : s.segments()) segments.push_back({seg.start_time(), seg.end_time(), seg.u1(), seg.u2()});
  j["segments"] = segments;
  j["boundary_residual"] = s.boundary_residual();
  j["hamiltonian_max_abs"] = s.hamiltonian_max_abs();
  j["solve_time_ms"] = s.solve_time_ms();
  return j.dump();
}

}  // namespace retarget::tools
