// plant_sim: the plant simulator process (issue 2). Parses options, builds the node, wires
// SIGINT/SIGTERM, waits, stops. Everything else is in retarget_plant_sim_node / retarget_sim.
//
//   plant_sim [--domain-id N] [--config DIR] [--duration S] [--real-time-factor X]
//             [--telemetry-rate-hz F] [--as-fast-as-possible] [--security DIR]
#include "retarget/common/config.hpp"
#include "retarget/common/log.hpp"
#include "retarget/dds/node_main.hpp"  // DiscoveryServerValidator
#include "retarget/dds/participant.hpp"
#include "retarget/dds/process.hpp"
#include "retarget/plant_sim_node/plant_sim_node.hpp"
#include "retarget/sim/settings.hpp"

#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>

namespace retarget {
namespace {

// Inside namespace retarget, `dds::` is retarget::dds (Fast DDS also declares a global ::dds).
int Main(int argc, char** argv) {
  dds::InstallShutdownHandlers();  // before any thread starts

  CLI::App app{"plant_sim: simulates every vehicle of the fleet under time-tagged torque commands "
               "(SUNDIALS CVODE) and publishes their telemetry over DDS"};
  int domain_id = 0;
  std::string config_dir = dds::DefaultConfigDir();
  double duration_s = -1.0;
  double real_time_factor = 0.0;
  double telemetry_rate_hz = 0.0;
  bool as_fast_as_possible = false;
  app.add_option("--domain-id", domain_id, "DDS domain id")->check(CLI::Range(0, dds::kMaxDomainId));
  app.add_option("--config", config_dir, "config folder (plant_sim.yaml, vehicles.yaml, dds_profiles.xml)")
      ->capture_default_str();
  app.add_option("--duration", duration_s, "exit by itself after S wall seconds (default: run.duration_s, 0 = until signalled)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--real-time-factor", real_time_factor,
                 "simulation time units per wall second (default: real_time_factor in plant_sim.yaml)")
      ->check(CLI::PositiveNumber);
  app.add_option("--telemetry-rate-hz", telemetry_rate_hz,
                 "telemetry samples per simulation time unit (default: telemetry.rate_hz)")
      ->check(CLI::PositiveNumber);
  app.add_flag("--as-fast-as-possible", as_fast_as_possible,
               "never sleep (benchmarks; clients cannot time-tag commands against telemetry)");
  std::string security_dir;
  app.add_option("--security", security_dir,
                 "DDS Security: the folder made by `retarget security init`; the plant authenticates as its "
                 "'plant_sim' identity (docs/SECURITY.md). Default: security_dir in plant_sim.yaml, else no security");
  std::string discovery_servers;
  app.add_option("--discovery-server", discovery_servers,
                 "Fast DDS Discovery Server instead of multicast: HOST:PORT[,HOST:PORT] (the i-th runs `fastdds discovery -i i`; several for redundancy)")
      ->check(dds::DiscoveryServerValidator());
  std::string log_level = "info";
  dds::AddLogLevelOption(app, log_level);
  CLI11_PARSE(app, argc, argv);
  log::Init("plant_sim", log_level);

  try {
    const std::string settings_file = config::ConfigPath(config_dir, "plant_sim.yaml");
    sim::PlantSimSettings settings = sim::LoadPlantSimSettings(config::Settings::Load(settings_file));
    if (app.count("--real-time-factor") > 0) settings.real_time_factor = real_time_factor;
    if (app.count("--telemetry-rate-hz") > 0) settings.telemetry_rate_hz = telemetry_rate_hz;
    if (as_fast_as_possible) settings.as_fast_as_possible = true;
    if (app.count("--duration") > 0) settings.duration_s = duration_s;
    const config::Fleet fleet = config::LoadFleet(config::ConfigPath(config_dir, settings.fleet_file));

    dds::ParticipantOptions participant_options;
    participant_options.domain_id = domain_id;
    participant_options.profiles_file = dds::ProfilesFileIn(config_dir);
    participant_options.name = "plant_sim";
    participant_options.discovery_servers = discovery_servers;
    if (const auto dir =
            dds::SecurityDirFor(app.count("--security") > 0, security_dir, settings.security_dir, config_dir)) {
      participant_options.security_dir = *dir;
      participant_options.security_identity = "plant_sim";
    }
    dds::Participant participant(participant_options);
    plant_sim_node::PlantSimNode node(participant, fleet, settings);

    node.Start();
    if (settings.duration_s > 0.0) {
      dds::WaitForShutdownFor(std::chrono::duration<double>(settings.duration_s));
    } else {
      dds::WaitForShutdown();
    }
    node.Stop();

    const plant_sim_node::NodeCounters c = node.counters();
    log::Info("stopped at simulation time {:.6f}: {} telemetry samples, {} commands accepted, {} refused, {} late "
              "samples (largest lag behind real time {:.3f} s), {} vehicle faults",
              node.sim_time(), c.telemetry_samples, c.commands_accepted, c.commands_refused, c.late_samples,
              c.max_lag_s, c.vehicle_faults);
    return node.failed() ? 1 : 0;
  } catch (const std::exception& e) {
    log::Error("{}", e.what());
    return 1;
  }
}

}  // namespace
}  // namespace retarget

int main(int argc, char** argv) { return retarget::Main(argc, argv); }
