// retarget echo: print messages of one topic as they arrive (like `ros2 topic echo`).
#include "dds_commands.hpp"
#include "exit_codes.hpp"
#include "online_common.hpp"
#include "online_commands.hpp"

#include "retarget/dds/reader.hpp"

#include <chrono>
#include <cstdio>
#include <iostream>

namespace retarget::tools {
namespace {

struct EchoArgs {
  BusOptions bus;
  std::string topic;
  std::string vehicle;
  int count = 0;
  double duration_s = 0.0;
  bool json = false;
};

template <class Message>
int Echo(const EchoArgs& args) {
  dds::InstallShutdownHandlers();
  std::unique_ptr<dds::Participant> participant;
  try {
    participant = args.bus.Connect("retarget-echo");
  } catch (const std::exception& e) {
    std::cerr << "retarget echo: cannot join DDS domain " << args.bus.domain_id << ": " << e.what() << "\n";
    return kExitEnvironment;
  }
  dds::ReaderOptions<Message> options;
  if (!args.vehicle.empty()) options.vehicle_ids = {args.vehicle};
  dds::Reader<Message> reader(*participant, options);
  const auto start = std::chrono::steady_clock::now();
  int printed = 0;
  while (!dds::ShutdownRequested() && (args.count <= 0 || printed < args.count)) {
    if (args.duration_s > 0 &&
        std::chrono::steady_clock::now() - start > std::chrono::duration<double>(args.duration_s)) {
      break;
    }
    std::optional<Message> m = reader.WaitFor(std::chrono::milliseconds(50));
    if (!m) continue;
    std::cout << (args.json ? ToJson(*m) : Describe(*m)) << std::endl;
    ++printed;
  }
  if (printed == 0 && !args.json) {
    std::cerr << "retarget echo: no " << args.topic << " message received on domain " << args.bus.domain_id
              << (args.vehicle.empty() ? "" : " for " + args.vehicle) << "\n";
  }
  return args.count > 0 && printed < args.count ? kExitNegative : kExitSuccess;
}

}  // namespace

void AddEchoCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<EchoArgs>();
  CLI::App* cmd = app.add_subcommand("echo", retarget::tools::DdsCommandDescription("echo"));
  args->bus.AddTo(cmd);
  cmd->add_option("topic", args->topic, "telemetry, status or schedule")
      ->required()
      ->check(CLI::IsMember({"telemetry", "status", "schedule"}));
  cmd->add_option("--vehicle", args->vehicle, "only this vehicle")->check(VehicleIdValidator());
  cmd->add_option("--count", args->count, "stop after N messages (exit 1 if fewer arrive)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--duration", args->duration_s, "stop after S seconds")->check(CLI::NonNegativeNumber);
  cmd->add_flag("--json", args->json, "one JSON object per line");
  cmd->callback([args, &exit_code] {
    if (args->topic == "telemetry") exit_code = Echo<msg::Telemetry>(*args);
    if (args->topic == "status") exit_code = Echo<msg::RetargetStatus>(*args);
    if (args->topic == "schedule") exit_code = Echo<msg::TorqueSchedule>(*args);
  });
}

}  // namespace retarget::tools
