// retarget_security_probe: a participant of the security tests (tests/security/), run as its own
// process so that it meets the system only over the network, as an intruder would. With or
// without credentials (--security DIR --identity NAME, any folder in the layout of
// retarget/dds/security.hpp, including forged ones), it
//   - subscribes to telemetry, status and schedules and counts what it receives,
//   - optionally publishes a retarget request (--request VEHICLE,ID) and a forged TorqueCommand
//     (--command VEHICLE,ID,START: full torque on both joints from simulation time START),
//     again every 0.5 s while it listens,
//   - after --listen S seconds prints one line of counts and exits 0.
// A participant Fast DDS (or the security check) refuses exits 3 with the reason; a writer the
// permissions refuse is reported ("command writer refused: ...") and the probe carries on.
//
//   probe: participant created (secure: operator)
//   probe: command writer created
//   probe: ready
//   probe: counts telemetry=0 status=0 schedule=0 request_readers=0 command_readers=0
#include "retarget/dds/participant.hpp"
#include "retarget/dds/process.hpp"
#include "retarget/dds/reader.hpp"
#include "retarget/dds/writer.hpp"

#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace msg = retarget::msg;
namespace rdds = retarget::dds;  // Fast DDS declares a global ::dds

std::vector<std::string> Split(const std::string& text) {
  std::vector<std::string> parts;
  std::stringstream in(text);
  std::string part;
  while (std::getline(in, part, ',')) parts.push_back(part);
  return parts;
}

int Main(int argc, char** argv) {
  rdds::InstallShutdownHandlers();
  CLI::App app{"retarget_security_probe: a (possibly unauthorised) participant for the security tests"};
  int domain_id = 0;
  std::string config_dir = rdds::DefaultConfigDir();
  std::string security_dir;
  std::string identity = "operator";
  double listen_s = 4.0;
  std::string request;
  std::string command;
  app.add_option("--domain-id", domain_id)->check(CLI::Range(0, rdds::kMaxDomainId));
  app.add_option("--config", config_dir);
  app.add_option("--security", security_dir, "security folder (default: no security)");
  app.add_option("--identity", identity, "identity folder inside --security");
  app.add_option("--listen", listen_s, "seconds to listen after ready")->check(CLI::NonNegativeNumber);
  app.add_option("--request", request, "VEHICLE,ID: publish a retarget request to 45 deg from rest");
  app.add_option("--command", command, "VEHICLE,ID,START: publish a forged full-torque command");
  CLI11_PARSE(app, argc, argv);

  rdds::ParticipantOptions options;
  options.domain_id = domain_id;
  options.profiles_file = rdds::ProfilesFileIn(config_dir);
  options.name = "security-probe";
  if (app.count("--security") > 0) {
    options.security_dir = security_dir;
    options.security_identity = identity;
  }
  std::unique_ptr<rdds::Participant> participant;
  try {
    participant = std::make_unique<rdds::Participant>(options);
  } catch (const std::exception& e) {
    std::printf("probe: participant refused: %s\n", e.what());
    return 3;
  }
  std::printf("probe: participant created (%s)\n", participant->secure() ? ("secure: " + identity).c_str() : "no security");

  std::atomic<int> telemetry{0}, status{0}, schedule{0};
  rdds::ReaderOptions<msg::Telemetry> to;
  to.on_sample = [&](const msg::Telemetry&) { ++telemetry; };
  rdds::ReaderOptions<msg::RetargetStatus> so;
  so.on_sample = [&](const msg::RetargetStatus&) { ++status; };
  rdds::ReaderOptions<msg::TorqueSchedule> sc;
  sc.on_sample = [&](const msg::TorqueSchedule&) { ++schedule; };
  std::optional<rdds::Reader<msg::Telemetry>> telemetry_reader;
  std::optional<rdds::Reader<msg::RetargetStatus>> status_reader;
  std::optional<rdds::Reader<msg::TorqueSchedule>> schedule_reader;
  try {
    telemetry_reader.emplace(*participant, to);
    status_reader.emplace(*participant, so);
    schedule_reader.emplace(*participant, sc);
  } catch (const std::exception& e) {
    std::printf("probe: reader refused: %s\n", e.what());
    return 3;
  }

  std::optional<rdds::Writer<msg::RetargetRequest>> request_writer;
  std::optional<msg::RetargetRequest> request_sample;
  if (!request.empty()) {
    const auto p = Split(request);
    if (p.size() != 2) {
      std::fprintf(stderr, "probe: --request VEHICLE,ID\n");
      return 2;
    }
    try {
      request_writer.emplace(*participant);
      std::printf("probe: request writer created\n");
      msg::RetargetRequest r;
      r.vehicle_id(p[0]);
      r.request_id(std::stoull(p[1]));
      r.stamp_s(rdds::WallClockSeconds());
      r.target_angle_rad(45.0 * 3.14159265358979323846 / 180.0);
      r.target_distance(100.0);
      r.initial_state(msg::InitialState::FROM_REST);
      request_sample = r;
    } catch (const std::exception& e) {
      std::printf("probe: request writer refused: %s\n", e.what());
    }
  }
  std::optional<rdds::Writer<msg::TorqueCommand>> command_writer;
  std::optional<msg::TorqueCommand> command_sample;
  if (!command.empty()) {
    const auto p = Split(command);
    if (p.size() != 3) {
      std::fprintf(stderr, "probe: --command VEHICLE,ID,START\n");
      return 2;
    }
    try {
      command_writer.emplace(*participant);
      std::printf("probe: command writer created\n");
      msg::TorqueCommand c;
      c.vehicle_id(p[0]);
      c.command_id(std::stoull(p[1]));
      c.request_id(0);
      c.stamp_s(rdds::WallClockSeconds());
      c.target_angle_rad(0.0);
      c.target_distance(100.0);
      c.hold(false);
      msg::TorqueSegment segment;
      segment.start_time(std::stod(p[2]));
      segment.end_time(std::stod(p[2]) + 2.0);
      segment.u1(1.0);
      segment.u2(1.0);
      c.segments().push_back(segment);
      command_sample = c;
    } catch (const std::exception& e) {
      std::printf("probe: command writer refused: %s\n", e.what());
    }
  }
  std::printf("probe: ready\n");
  std::fflush(stdout);

  // Published again every 0.5 s, as an intruder would: the plant's command reader is VOLATILE
  // (a sample written before a match is never delivered), and matching may take a while.
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(listen_s);
  auto next_write = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() < until && !rdds::ShutdownRequested()) {
    if (std::chrono::steady_clock::now() >= next_write) {
      if (request_sample) request_writer->Write(*request_sample);
      if (command_sample) command_writer->Write(*command_sample);
      next_write += std::chrono::milliseconds(500);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::printf("probe: counts telemetry=%d status=%d schedule=%d request_readers=%d command_readers=%d\n",
              telemetry.load(), status.load(), schedule.load(), request_writer ? request_writer->MatchedReaders() : -1,
              command_writer ? command_writer->MatchedReaders() : -1);
  std::fflush(stdout);
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return Main(argc, argv); }
