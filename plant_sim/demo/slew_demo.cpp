// plant_sim_demo: drives one model A (or B) vehicle of a running plant_sim through the analytic
// minimum-time bang-bang slew over DDS (paper Eqs. (27)-(28), (30)-(31)), prints telemetry
// while it turns, then the final angles against the analytic answer.
//
//   plant_sim &                      # or scripts/demo-issue2.sh, which starts both
//   plant_sim_demo [--domain-id N] [--config DIR] [--vehicle sc-a] [--psi-deg 90]
//
// Reads retarget/telemetry and retarget/status, writes one retarget/command. Exit status 0
// when the vehicle came to rest at the analytic final state within --tolerance.
#include "retarget/common/config.hpp"
#include "retarget/dds/participant.hpp"
#include "retarget/dds/process.hpp"
#include "retarget/dds/reader.hpp"
#include "retarget/dds/writer.hpp"
#include "retarget/plant_sim_node/plant_sim_node.hpp"
#include "retarget/sim/analytic_slew.hpp"

#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>

namespace retarget {
namespace {

constexpr double kPi = 3.14159265358979323846;
using Clock = std::chrono::steady_clock;

struct DemoOptions {
  int domain_id = 0;
  std::string config_dir = dds::DefaultConfigDir();
  std::string vehicle_id = "sc-a";
  double psi_deg = 90.0;
  double lead_time = 0.5;      // simulation time between the latest telemetry and the first torque
  double print_every = 0.25;   // simulation time between printed telemetry lines
  double tolerance = 1e-6;     // rad and rad/time on the final state
  double timeout_s = 60.0;     // wall seconds for the whole demo
};

int RunDemo(const DemoOptions& o) {
  const config::Fleet fleet = config::LoadFleet(config::ConfigPath(o.config_dir, "vehicles.yaml"));
  const config::VehicleConfig* vehicle = fleet.Find(o.vehicle_id);
  if (vehicle == nullptr) {
    std::fprintf(stderr, "plant_sim_demo: vehicle '%s' is not in the fleet\n", o.vehicle_id.c_str());
    return 2;
  }
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.timeout_s));
  auto time_left = [&] {
    return std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
  };

  dds::ParticipantOptions po;
  po.domain_id = o.domain_id;
  po.profiles_file = dds::ProfilesFileIn(o.config_dir);
  po.name = "plant_sim_demo";
  dds::Participant participant(po);
  dds::ReaderOptions<msg::Telemetry> telemetry_options;
  telemetry_options.vehicle_ids = {o.vehicle_id};
  dds::Reader<msg::Telemetry> telemetry(participant, telemetry_options);
  dds::ReaderOptions<msg::RetargetStatus> status_options;
  status_options.vehicle_ids = {o.vehicle_id};
  status_options.receive_durable_history = false;  // only answers to this demo's command
  dds::Reader<msg::RetargetStatus> statuses(participant, status_options);
  dds::Writer<msg::TorqueCommand> commands(participant);

  std::printf("plant_sim_demo: waiting for telemetry of %s on DDS domain %d ...\n", o.vehicle_id.c_str(), o.domain_id);
  std::fflush(stdout);
  std::optional<msg::Telemetry> latest = telemetry.WaitFor(time_left());
  if (!latest) {
    std::fprintf(stderr, "plant_sim_demo: no telemetry of %s (is plant_sim running on domain %d?)\n",
                 o.vehicle_id.c_str(), o.domain_id);
    return 1;
  }
  if (!commands.WaitForReaders(1, time_left())) {
    std::fprintf(stderr, "plant_sim_demo: no reader matched the command topic\n");
    return 1;
  }
  for (const msg::Telemetry& t : telemetry.TakeAll()) latest = t;  // newest sample

  const core::State x0(latest->state()[0], latest->state()[1], latest->state()[2], latest->state()[3]);
  const double psi = o.psi_deg * kPi / 180.0;
  const double start = latest->sim_time() + o.lead_time;
  const sim::AnalyticSlew slew = sim::BangBangSlew(vehicle->vehicle, x0, psi, start);
  const core::State final_state = slew.FinalState();
  const double end = start + slew.final_time;

  sim::Command command;
  command.vehicle_id = o.vehicle_id;
  command.command_id = static_cast<std::uint64_t>(dds::WallClockSeconds() * 1e3);  // increasing across runs
  command.request_id = 0;
  // Link 2's direction after the slew, a pure direction (R = infinity): pointing error 0 at the end.
  command.target = core::Target{final_state(0) + final_state(2), std::numeric_limits<double>::infinity()};
  command.segments = slew.segments;

  std::printf("plant_sim_demo: %s (model %s) at t = %.4f, theta1 = %.6f rad, theta2 = %.6f rad\n",
              o.vehicle_id.c_str(), std::string(core::ModelName(vehicle->vehicle.model)).c_str(),
              latest->sim_time(), x0(0), x0(2));
  std::printf("plant_sim_demo: bang-bang slew of Psi = %.1f deg: torque %+g on [%.6f, %.6f), %+g on [%.6f, %.6f)\n",
              o.psi_deg, slew.direction * 1.0, start, start + slew.final_time / 2, -slew.direction * 1.0,
              start + slew.final_time / 2, end);
  std::printf("plant_sim_demo: analytic t_f = 2 sqrt(inertia Psi / torque limit) = %.9f\n", slew.final_time);
  if (!commands.Write(plant_sim_node::ToMessage(command, dds::WallClockSeconds()))) {
    std::fprintf(stderr, "plant_sim_demo: the command could not be written\n");
    return 1;
  }

  std::printf("%10s %13s %13s %13s %13s %6s %6s %9s %11s %10s\n", "t", "theta1", "theta1'", "theta2", "theta2'",
              "u1", "u2", "hold", "point_err", "|x-x_an|");
  double next_print = latest->sim_time();
  std::optional<msg::Telemetry> final_sample;
  double worst_deviation = 0.0;
  bool accepted = false;
  while (!final_sample && time_left().count() > 0 && !dds::ShutdownRequested()) {
    for (const msg::RetargetStatus& s : statuses.TakeAll()) {
      if (s.source() != msg::StatusSource::SOURCE_PLANT_SIM || s.command_id() != command.command_id) continue;
      std::printf("plant_sim_demo: plant_sim %s: %s\n", std::string(dds::ToString(s.state())).c_str(),
                  s.reason().to_string().c_str());
      if (s.state() == msg::RetargetState::COMMAND_ACCEPTED) accepted = true;
      if (s.state() == msg::RetargetState::COMMAND_REFUSED) return 1;
    }
    std::optional<msg::Telemetry> t = telemetry.WaitFor(std::min(time_left(), std::chrono::milliseconds(100)));
    if (!t) continue;
    const core::State x(t->state()[0], t->state()[1], t->state()[2], t->state()[3]);
    const double deviation = (x - slew.StateAt(t->sim_time())).cwiseAbs().maxCoeff();
    if (t->sim_time() >= start) worst_deviation = std::max(worst_deviation, deviation);
    if (t->sim_time() >= next_print || t->sim_time() >= end) {
      std::printf("%10.4f %13.9f %13.9f %13.9f %13.9f %+6.2f %+6.2f %+9.4f %+11.3e %10.2e%s\n", t->sim_time(), x(0),
                  x(1), x(2), x(3), t->applied_u()[0], t->applied_u()[1],
                  t->holding_torque()[0] + t->holding_torque()[1], t->pointing_error_rad(), deviation,
                  t->holding_torque_exceeds_limit() ? "  lock torque beyond limit" : "");
      next_print = t->sim_time() + o.print_every;
    }
    if (t->sim_time() >= end + 0.1) final_sample = t;
  }
  if (!final_sample) {
    std::fprintf(stderr, "plant_sim_demo: timed out before t = %.4f (the slew's end)\n", end + 0.1);
    return 1;
  }
  if (!accepted) std::printf("plant_sim_demo: (the plant's EXECUTING status was not seen)\n");

  const core::State x(final_sample->state()[0], final_sample->state()[1], final_sample->state()[2],
                      final_sample->state()[3]);
  const double angle_error = std::max(std::abs(x(0) - final_state(0)), std::abs(x(2) - final_state(2)));
  const double rate_error = std::max(std::abs(x(1)), std::abs(x(3)));
  std::printf("\nplant_sim_demo: final state at t = %.4f (slew ended at t = %.6f):\n", final_sample->sim_time(), end);
  std::printf("  %-8s %18s %18s %12s\n", "", "simulated", "analytic", "difference");
  std::printf("  %-8s %18.12f %18.12f %12.3e\n", "theta1", x(0), final_state(0), x(0) - final_state(0));
  std::printf("  %-8s %18.12f %18.12f %12.3e\n", "theta1'", x(1), 0.0, x(1));
  std::printf("  %-8s %18.12f %18.12f %12.3e\n", "theta2", x(2), final_state(2), x(2) - final_state(2));
  std::printf("  %-8s %18.12f %18.12f %12.3e\n", "theta2'", x(3), 0.0, x(3));
  std::printf("  pointing error %.3e rad; largest deviation from the closed form along the slew %.3e\n",
              final_sample->pointing_error_rad(), worst_deviation);
  const bool ok = angle_error <= o.tolerance && rate_error <= o.tolerance && worst_deviation <= o.tolerance;
  std::printf("plant_sim_demo: %s (tolerance %.1e)\n", ok ? "PASS: at rest on the analytic final state" : "FAIL",
              o.tolerance);
  return ok ? 0 : 1;
}

int Main(int argc, char** argv) {
  dds::InstallShutdownHandlers();
  DemoOptions o;
  CLI::App app{"plant_sim_demo: the analytic bang-bang slew of a model A/B vehicle, sent to plant_sim over DDS"};
  app.add_option("--domain-id", o.domain_id, "DDS domain id of plant_sim")->check(CLI::Range(0, dds::kMaxDomainId));
  app.add_option("--config", o.config_dir, "config folder (vehicles.yaml, dds_profiles.xml)")->capture_default_str();
  app.add_option("--vehicle", o.vehicle_id, "vehicle id (model A or B)")->capture_default_str();
  app.add_option("--psi-deg", o.psi_deg, "slew angle, deg")->capture_default_str();
  app.add_option("--lead-time", o.lead_time, "simulation time from the latest telemetry to the first torque")
      ->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--print-every", o.print_every, "simulation time between printed telemetry lines")
      ->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--tolerance", o.tolerance, "pass when the final state is within this, rad and rad/time")
      ->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--timeout", o.timeout_s, "give up after S wall seconds")->check(CLI::PositiveNumber)->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    return RunDemo(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "plant_sim_demo: %s\n", e.what());
    return 2;
  }
}

}  // namespace
}  // namespace retarget

int main(int argc, char** argv) { return retarget::Main(argc, argv); }
