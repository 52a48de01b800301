// retarget request: send one retarget request and (with --wait) follow it to the end; with a
// list of vehicles or --all, one request per vehicle from one process (request_fleet.cpp).
#include "dds_commands.hpp"
#include "exit_codes.hpp"
#include "online_common.hpp"
#include "online_commands.hpp"
#include "request_command.hpp"

#include "retarget/dds/reader.hpp"
#include "retarget/dds/writer.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <optional>
#include <thread>

namespace retarget::tools {

constexpr double kPi = 3.14159265358979323846;

std::unique_ptr<dds::Participant> JoinForRequest(const RequestArgs& args) {
  dds::InstallShutdownHandlers();
  try {
    return args.bus.Connect("retarget-request");
  } catch (const std::exception& e) {
    std::cerr << "retarget request: cannot join DDS domain " << args.bus.domain_id << ": " << e.what() << "\n";
    return nullptr;
  }
}

bool WaitForPlanner(const RequestArgs& args, const dds::Writer<msg::RetargetRequest>& writer,
                    const dds::Reader<msg::RetargetStatus>& statuses, const dds::Reader<msg::TorqueSchedule>& schedules) {
  if (!writer.WaitForReaders(1, std::chrono::duration<double>(args.discovery_timeout_s))) {
    std::cerr << "retarget request: no planner found on DDS domain " << args.bus.domain_id << " within "
              << args.discovery_timeout_s << " s; start the system with `retarget up --domain-id "
              << args.bus.domain_id << "` (or pass the domain it runs on)\n";
    return false;
  }
  // Matched to the planner's writers before the request goes out (the durable history
  // covers any writer matched later).
  statuses.WaitForWriters(1, std::chrono::duration<double>(args.discovery_timeout_s));
  schedules.WaitForWriters(1, std::chrono::duration<double>(args.discovery_timeout_s));
  return true;
}

std::uint64_t RequestIdFor(const RequestArgs& args) {
  return args.request_id != 0 ? args.request_id
                              : static_cast<std::uint64_t>(dds::WallClockSeconds() * 1e6);  // unique per vehicle in practice
}

msg::RetargetRequest MakeRequest(const RequestArgs& args, const std::string& vehicle, std::uint64_t request_id) {
  msg::RetargetRequest request;
  request.vehicle_id(vehicle);
  request.request_id(request_id);
  request.stamp_s(dds::WallClockSeconds());
  request.replaces_request_id(0);
  if (args.stop) {
    // No target: sent as a direction of 0 (valid, ignored). From the current state: a stop
    // of a vehicle at rest is planned too (t_f = 0) and completes at once.
    request.manoeuvre(msg::Manoeuvre::MANOEUVRE_STOP);
    request.target_angle_rad(0.0);
    request.target_distance(std::numeric_limits<double>::infinity());
    request.initial_state(msg::InitialState::FROM_CURRENT);
    return request;
  }
  request.target_angle_rad(args.psi_deg * kPi / 180.0);
  request.target_distance(args.distance);
  request.initial_state(args.from_current ? msg::InitialState::FROM_CURRENT : msg::InitialState::FROM_REST);
  return request;
}

namespace {

int RunRequest(const RequestArgs& args) {
  std::unique_ptr<dds::Participant> participant = JoinForRequest(args);
  if (!participant) return kExitEnvironment;
  dds::Writer<msg::RetargetRequest> writer(*participant);
  // Durable: a status published before this reader matched its writer (the executor's,
  // typically, which is discovered after the planner's) is still delivered, so no final
  // state that was published can be missed. Request ids are unique per vehicle, so the
  // history of other requests is simply skipped.
  dds::ReaderOptions<msg::RetargetStatus> status_options;
  status_options.vehicle_ids = {args.vehicle};
  status_options.receive_durable_history = true;
  dds::Reader<msg::RetargetStatus> statuses(*participant, status_options);
  dds::ReaderOptions<msg::TorqueSchedule> schedule_options;
  schedule_options.vehicle_ids = {args.vehicle};
  schedule_options.receive_durable_history = true;  // the plan of this request, whenever it was published
  dds::Reader<msg::TorqueSchedule> schedules(*participant, schedule_options);
  if (!WaitForPlanner(args, writer, statuses, schedules)) return kExitEnvironment;

  const std::uint64_t request_id = RequestIdFor(args);
  if (!writer.Write(MakeRequest(args, args.vehicle, request_id))) {
    std::cerr << "retarget request: DDS refused to publish the request\n";
    return kExitEnvironment;
  }
  if (!args.json && args.stop) {
    std::fprintf(stderr, "request %llu sent to %s: stop (brake to rest)\n", static_cast<unsigned long long>(request_id),
                 args.vehicle.c_str());
  } else if (!args.json) {
    std::fprintf(stderr, "request %llu sent to %s: Psi = %g deg, R = %g\n",
                 static_cast<unsigned long long>(request_id), args.vehicle.c_str(), args.psi_deg, args.distance);
  }

  std::optional<msg::TorqueSchedule> schedule;
  std::optional<msg::RetargetStatus> last;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(args.timeout_s);
  bool done = false;
  while (!done && !dds::ShutdownRequested() && std::chrono::steady_clock::now() < deadline) {
    for (const msg::TorqueSchedule& s : schedules.TakeAll()) {
      if (s.request_id() == request_id) schedule = s;
    }
    std::optional<msg::RetargetStatus> s = statuses.WaitFor(std::chrono::milliseconds(20));
    if (!s || s->request_id() != request_id) continue;
    // The plant's reports concern commands, not the request's lifecycle.
    if (s->source() == msg::StatusSource::SOURCE_PLANT_SIM) continue;
    last = *s;
    if (!args.json) std::fprintf(stderr, "  %-11s %s\n", StateName(s->state()), s->reason().c_str());
    // Without --wait, the planner's acknowledgement ends the command.
    const bool acknowledged = s->state() == msg::RetargetState::RECEIVED;
    done = dds::IsFinal(s->state()) || (!args.wait && acknowledged);
  }
  for (const msg::TorqueSchedule& s : schedules.TakeAll()) {
    if (s.request_id() == request_id) schedule = s;
  }

  std::string state = last ? StateName(last->state()) : "no_answer";
  std::string reason;
  if (!last) {
    reason = dds::ShutdownRequested() ? "interrupted" : "no status within " + std::to_string(args.timeout_s) + " s";
  } else {
    reason = last->reason().to_string();
  }
  if (!done && last && !dds::ShutdownRequested()) {
    state = "timeout";
    reason = "request still " + std::string(StateName(last->state())) + " after " +
             std::to_string(args.timeout_s) + " s: " + reason;
  }
  const double tf_planned = schedule ? schedule->final_time() : (last ? last->planned_time() : 0.0);
  const double executed = last ? last->achieved_time() : 0.0;
  const double error = last ? last->pointing_error_rad() : std::numeric_limits<double>::quiet_NaN();
  if (args.json) {
    nlohmann::json j;
    j["vehicle"] = args.vehicle;
    j["request_id"] = request_id;
    j["manoeuvre"] = args.stop ? "stop" : "point";
    j["state"] = state;
    j["reason"] = reason;
    j["tf_planned"] = tf_planned;
    j["time_executed"] = executed;
    j["pointing_error_rad"] = JsonNumber(error);
    j["replan_count"] = last ? last->replan_count() : 0;
    j["identified_vehicle"] = last ? ToJsonValue(last->identified_vehicle()) : nlohmann::json(nullptr);
    if (schedule) {
      j["u1_switch_times"] = schedule->u1_switch_times();
      j["u2_switch_times"] = schedule->u2_switch_times();
      j["solve_time_ms"] = schedule->solve_time_ms();
      j["boundary_residual"] = schedule->boundary_residual();
    }
    std::cout << j.dump() << std::endl;
  } else if (args.wait) {
    if (args.stop) {
      std::printf("\nStop of %s (brake to rest), request %llu\n", args.vehicle.c_str(),
                  static_cast<unsigned long long>(request_id));
    } else {
      std::printf("\nRetarget of %s to Psi = %g deg (R = %g), request %llu\n", args.vehicle.c_str(), args.psi_deg,
                  args.distance, static_cast<unsigned long long>(request_id));
    }
    std::printf("  outcome            %s: %s\n", state.c_str(), reason.c_str());
    if (schedule) {
      std::printf("  planned t_f        %.9f (model %s, solved in %.2f ms, residual %.1e)\n", schedule->final_time(),
                  std::string(dds::ToString(schedule->model())).c_str(), schedule->solve_time_ms(), schedule->boundary_residual());
      auto list = [](const std::vector<double>& v) {
        std::string s;
        for (double t : v) s += (s.empty() ? "" : ", ") + std::to_string(t);
        return s.empty() ? std::string("none") : s;
      };
      std::printf("  u1 switch times    %s\n", list(schedule->u1_switch_times()).c_str());
      std::printf("  u2 switch times    %s\n", list(schedule->u2_switch_times()).c_str());
    }
    if (state == "completed") {
      std::printf("  time executed      %.9f\n", executed);
      if (!args.stop) std::printf("  pointing error     %.3e rad\n", error);
      std::printf("  re-plans           %u\n", last->replan_count());
    }
    if (last && last->identified_vehicle().identified()) {
      std::printf("  identified vehicle %s\n", Describe(last->identified_vehicle()).c_str());
    }
  }
  if (args.wait) return state == "completed" ? kExitSuccess : kExitNegative;
  return (state == "received") ? kExitSuccess : kExitNegative;
}

}  // namespace

void AddRequestCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<RequestArgs>();
  CLI::App* cmd = app.add_subcommand("request", retarget::tools::DdsCommandDescription("request"));
  args->bus.AddTo(cmd);
  CLI::Option* vehicle =
      cmd->add_option("--vehicle", args->vehicles,
                      "vehicle id, e.g. sc-c; or a comma-separated list (v0001,v0002,...): one request each, "
                      "one line per vehicle and a summary")
          ->delimiter(',')
          ->check(VehicleIdValidator());
  CLI::Option* all = cmd->add_flag("--all", args->all,
                                   "one request to every vehicle of the fleet file (--fleet, default: the config "
                                   "folder's, key fleet_file of planner.yaml)");
  all->excludes(vehicle);
  cmd->add_option("--fleet", args->fleet_file, "with --all: the fleet file (the format of vehicles.yaml)")
      ->check(CLI::ExistingFile)
      ->needs(all);
  cmd->add_option("--rate", args->rate_per_s, "several vehicles: requests per second (0: all at once)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--psi-deg", args->psi_deg,
                  "target angle Psi, degrees (|Psi| <= 5.7e7; the shorter turn is taken)")
      ->required()
      ->check(TargetAngleDegValidator());
  cmd->add_option("--distance", args->distance, "target distance R in units of L1 (> 1; 'inf' for a direction)");
  cmd->add_flag("--from-current", args->from_current,
                "plan from the vehicle's current (possibly moving) state instead of from rest");
  cmd->add_option("--request-id", args->request_id, "request id (default: from the clock; unique per vehicle)");
  cmd->add_flag("--wait", args->wait, "follow the request to completion and print a report; exit 0 only on completed");
  cmd->add_flag("--json", args->json,
                "print one JSON object on stdout (several vehicles: one per vehicle, then a summary)");
  cmd->add_option("--timeout", args->timeout_s,
                  "seconds to wait for the outcome (several vehicles: counted from the last send)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--discovery-timeout", args->discovery_timeout_s,
                  "seconds to wait for a planner on the domain (exit 3 if none)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->callback([args, &exit_code] {
    if (!args->all && args->vehicles.empty()) throw CLI::RequiredError("--vehicle or --all");
    if (!args->all && args->vehicles.size() == 1) {  // one vehicle: the report of old
      args->vehicle = args->vehicles.front();
      exit_code = RunRequest(*args);
      return;
    }
    exit_code = RunFleetRequest(*args);
  });
}

void AddStopCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<RequestArgs>();
  args->stop = true;
  CLI::App* cmd = app.add_subcommand(
      "stop", retarget::tools::DdsCommandDescription("stop"));
  args->bus.AddTo(cmd);
  cmd->add_option("--vehicle", args->vehicles, "vehicle id, e.g. sc-c; or a comma-separated list")
      ->delimiter(',')
      ->required()
      ->check(VehicleIdValidator());
  cmd->add_option("--request-id", args->request_id, "request id (default: from the clock; unique per vehicle)");
  cmd->add_flag("--wait", args->wait, "follow the stop to the end and print a report; exit 0 only on completed");
  cmd->add_flag("--json", args->json, "print one JSON object on stdout (several vehicles: one per vehicle, then a summary)");
  cmd->add_option("--timeout", args->timeout_s, "seconds to wait for the outcome")->check(CLI::PositiveNumber);
  cmd->add_option("--discovery-timeout", args->discovery_timeout_s,
                  "seconds to wait for a planner on the domain (exit 3 if none)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->callback([args, &exit_code] {
    if (args->vehicles.size() == 1) {
      args->vehicle = args->vehicles.front();
      exit_code = RunRequest(*args);
      return;
    }
    exit_code = RunFleetRequest(*args);
  });
}

}  // namespace retarget::tools
