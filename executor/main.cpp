// executor: turns torque schedules into time-tagged commands and follows them in closed loop.
// Parses options, builds the node, wires SIGINT/SIGTERM, runs until told to stop.
#include "retarget/dds/process.hpp"
#include "retarget/executor_node/executor_node.hpp"

#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <iostream>

int main(int argc, char** argv) {
  retarget::dds::InstallShutdownHandlers();
  CLI::App app{"executor: executes torque schedules against telemetry, re-plans on drift, reports each request"};
  int domain_id = 0;
  std::string config_dir = retarget::dds::DefaultConfigDir();
  double duration_s = 0.0;
  app.add_option("--domain-id", domain_id, "DDS domain id")->check(CLI::Range(0, retarget::dds::kMaxDomainId));
  app.add_option("--config", config_dir, "config folder (vehicles.yaml, executor.yaml, dds_profiles.xml)")
      ->check(CLI::ExistingDirectory);
  app.add_option("--duration", duration_s, "exit by itself after S wall seconds (0: run until SIGINT/SIGTERM)");
  CLI11_PARSE(app, argc, argv);
  try {
    using retarget::config::ConfigPath;
    const retarget::config::Fleet fleet = retarget::config::LoadFleet(ConfigPath(config_dir, "vehicles.yaml"));
    const retarget::executor_node::NodeOptions options = retarget::executor_node::LoadNodeOptions(
        retarget::config::Settings::Load(ConfigPath(config_dir, "executor.yaml")));
    retarget::dds::ParticipantOptions participant_options;
    participant_options.domain_id = domain_id;
    participant_options.profiles_file = retarget::dds::ProfilesFileIn(config_dir);
    participant_options.name = "executor";
    retarget::dds::Participant participant(participant_options);
    retarget::executor_node::ExecutorNode node(participant, fleet, options);
    const auto stop_at = std::chrono::steady_clock::now() + std::chrono::duration<double>(duration_s);
    node.Run([&] {
      return !retarget::dds::ShutdownRequested() &&
             (duration_s <= 0 || std::chrono::steady_clock::now() < stop_at);
    });
  } catch (const std::exception& e) {
    std::cerr << "executor: " << e.what() << std::endl;
    return 1;
  }
  std::printf("executor: stopped\n");
  return 0;
}
