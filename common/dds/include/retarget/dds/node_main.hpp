#pragma once

/// @file
/// The main() of a node process that reads the fleet and one settings file: options
/// --domain-id, --config, --duration, --state-dir, --security (DDS Security, the role's identity
/// = `name`); SIGINT/SIGTERM; a clear message and exit status 1 on a bad config (naming file
/// and key) or DDS failure. Used by the planner and the executor:
///
/// @code
///   int main(int argc, char** argv) {
///     return retarget::dds::NodeMain<PlannerNode>(argc, argv, "planner", "solves ...", "planner.yaml",
///                                                 LoadNodeOptions);
///   }
/// @endcode

#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <exception>
#include <optional>
#include <string>

#include "retarget/common/config.hpp"
#include "retarget/common/journal.hpp"
#include "retarget/common/log.hpp"
#include "retarget/dds/participant.hpp"
#include "retarget/dds/process.hpp"

namespace retarget::dds {

/// Adds `--log-level LEVEL` (retarget/common/log.hpp) to a process's options.
inline void AddLogLevelOption(CLI::App& app, std::string& level) {
  app.add_option("--log-level", level, "log level: trace, debug, info, warn, error, off")
      ->check(CLI::IsMember(log::LevelNames()))
      ->capture_default_str();
}

/// CLI11 check of a `--discovery-server` value (ParseDiscoveryServers): a usage error naming it.
inline CLI::Validator DiscoveryServerValidator() {
  return CLI::Validator(
      [](std::string& list) {
        try {
          ParseDiscoveryServers(list);
        } catch (const std::exception& e) {
          return std::string(e.what());
        }
        return std::string();
      },
      "HOST:PORT[,HOST:PORT]", "discovery server list");
}

/// The DDS Security folder a process runs with: `--security DIR` when given (also when given
/// empty: the participant then fails with a clear error, never falls back to no security),
/// else the settings' security_dir (relative to the config folder); nullopt: no security.
inline std::optional<std::string> SecurityDirFor(bool flag_given, const std::string& flag_value,
                                                 const std::string& setting, const std::string& config_dir) {
  if (flag_given) return flag_value;
  if (setting.empty()) return std::nullopt;
  if (setting.front() == '/') return setting;
  return config_dir + "/" + setting;
}

/// Runs `Node` (constructed as Node(participant, fleet, options), then Run(keep_running))
/// until SIGINT/SIGTERM or --duration. `load_options` turns the settings file into the
/// node's options. Returns the process exit status.
template <class Node, class LoadOptions>
int NodeMain(int argc, char** argv, const std::string& name, const std::string& description,
             const std::string& settings_file, LoadOptions load_options) {
  InstallShutdownHandlers();  // before any thread starts
  CLI::App app{name + ": " + description};
  int domain_id = 0;
  std::string config_dir = DefaultConfigDir();
  double duration_s = 0.0;
  app.add_option("--domain-id", domain_id, "DDS domain id")->check(CLI::Range(0, kMaxDomainId));
  app.add_option("--config", config_dir, "config folder (vehicles.yaml, " + settings_file + ", dds_profiles.xml)")
      ->check(CLI::ExistingDirectory);
  std::string state_dir;
  app.add_option("--state-dir", state_dir,
                 "folder of the process's journal (default: the settings' state_dir, else "
                 "$RETARGET_STATE_DIR or ~/.local/state/retarget, then domain-<id>/" + name + ")");
  app.add_option("--duration", duration_s, "exit by itself after S wall seconds (0: run until SIGINT/SIGTERM)")
      ->check(CLI::NonNegativeNumber);
  std::string security_dir;
  app.add_option("--security", security_dir,
                 "DDS Security: the folder made by `retarget security init`; this process authenticates as its '" +
                     name + "' identity (docs/SECURITY.md). Default: the settings' security_dir, else no security");
  std::string discovery_servers;
  app.add_option("--discovery-server", discovery_servers,
                 "Fast DDS Discovery Server instead of multicast: HOST:PORT[,HOST:PORT] (the i-th runs `fastdds discovery -i i`; several for redundancy)")
      ->check(DiscoveryServerValidator());
  std::string log_level = "info";
  AddLogLevelOption(app, log_level);
  CLI11_PARSE(app, argc, argv);
  log::Init(name, log_level);
  try {
    auto options = load_options(config::Settings::Load(config::ConfigPath(config_dir, settings_file)));
    // The fleet as every process loads it (fleet_file of its settings; plant_sim/main.cpp too).
    const config::Fleet fleet = config::LoadFleet(config::ConfigPath(config_dir, options.fleet_file));
    if (!state_dir.empty()) {
      options.state_dir = state_dir;
    } else if (options.state_dir.empty()) {
      options.state_dir = journal::DefaultStateDir(domain_id, name);
    }
    ParticipantOptions participant_options;
    participant_options.domain_id = domain_id;
    participant_options.profiles_file = ProfilesFileIn(config_dir);
    participant_options.name = name;
    participant_options.discovery_servers = discovery_servers;
    if (const auto dir = SecurityDirFor(app.count("--security") > 0, security_dir, options.security_dir, config_dir)) {
      participant_options.security_dir = *dir;
      participant_options.security_identity = name;  // the role: planner, executor
    }
    Participant participant(participant_options);
    Node node(participant, fleet, options);
    const auto stop_at = std::chrono::steady_clock::now() + std::chrono::duration<double>(duration_s);
    node.Run([&] {
      return !ShutdownRequested() && (duration_s <= 0 || std::chrono::steady_clock::now() < stop_at);
    });
  } catch (const std::exception& e) {
    log::Error("{}", e.what());
    return 1;
  }
  log::Info("stopped");
  return 0;
}

}  // namespace retarget::dds
