// retarget record: write telemetry, torque commands, schedules and status to one CSV file.
//
// Columns: kind, vehicle, sim_time, x1, x2, x3, x4, u1, u2, pointing_error_rad,
//          request_id, command_id, detail
//   kind = telemetry: one measured sample
//   kind = segment:   one commanded torque segment: sim_time = start, detail = end time, u1, u2
//   kind = schedule:  the plan: sim_time = t_f, detail = "u1 switches ...; u2 switches ..."
//   kind = status:    a lifecycle report: detail = "state: reason"
// Columns added for issue 13 (after detail, so older readers and older CSVs still work; empty
// except on status rows):
//   source               planner, executor, plant_sim (dds::ToString of the status source)
//   replan_count         re-plans the executor has made for this request
//   seen_sim_time        sim time of the newest telemetry sample of the vehicle the recorder had
//                        taken when it took this status: the status's sim time as the recorder
//                        saw it (the executor's statuses carry none); off by up to one telemetry
//                        period plus the 20 ms poll (times the plant's real-time factor); empty
//                        before any telemetry
//   identified           1: the executor's status carries an identified vehicle; 0: none
//   id_I1..id_I4, id_T1, id_T2, id_relative_std, id_windows: that vehicle (empty when none)
#include "dds_commands.hpp"
#include "exit_codes.hpp"
#include "online_common.hpp"
#include "online_commands.hpp"

#include "retarget/dds/process.hpp"
#include "retarget/dds/reader.hpp"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <thread>

namespace retarget::tools {
namespace {

struct RecordArgs {
  BusOptions bus;
  std::string out;
  std::string vehicle;
  double duration_s = 0.0;
  bool until_final = false;
};

// The columns after detail on every row but status.
constexpr const char* kNoStatusColumns = ",,,,,,,,,,,,";

std::string Quote(const std::string& s) {
  std::string q = "\"";
  for (char c : s) q += (c == '"') ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

int RunRecord(const RecordArgs& args) {
  dds::InstallShutdownHandlers();
  std::ofstream out(args.out);
  if (!out) {
    std::cerr << "retarget record: cannot write " << args.out << "\n";
    return kExitEnvironment;
  }
  std::unique_ptr<dds::Participant> participant;
  try {
    participant = args.bus.Connect("retarget-record");
  } catch (const std::exception& e) {
    std::cerr << "retarget record: cannot join DDS domain " << args.bus.domain_id << ": " << e.what() << "\n";
    return kExitEnvironment;
  }
  auto filter = [&](auto& options) {
    if (!args.vehicle.empty()) options.vehicle_ids = {args.vehicle};
    options.receive_durable_history = false;
  };
  dds::ReaderOptions<msg::Telemetry> to;
  filter(to);
  dds::ReaderOptions<msg::TorqueCommand> co;
  filter(co);
  dds::ReaderOptions<msg::TorqueSchedule> so;
  filter(so);
  dds::ReaderOptions<msg::RetargetStatus> sto;
  filter(sto);
  dds::Reader<msg::Telemetry> telemetry(*participant, to);
  dds::Reader<msg::TorqueCommand> commands(*participant, co);
  dds::Reader<msg::TorqueSchedule> schedules(*participant, so);
  dds::Reader<msg::RetargetStatus> statuses(*participant, sto);

  out << "kind,vehicle,sim_time,x1,x2,x3,x4,u1,u2,pointing_error_rad,request_id,command_id,detail,"
         "source,replan_count,seen_sim_time,identified,id_I1,id_I2,id_I3,id_I4,id_T1,id_T2,id_relative_std,"
         "id_windows\n";
  std::map<std::string, double> latest_sim_time;  // per vehicle, of the telemetry taken so far
  out.precision(17);
  std::fprintf(stderr, "recording to %s (Ctrl-C to stop)\n", args.out.c_str());
  const auto start = std::chrono::steady_clock::now();
  long rows = 0;
  bool finished = false;
  while (!dds::ShutdownRequested() && !finished) {
    if (args.duration_s > 0 &&
        std::chrono::steady_clock::now() - start > std::chrono::duration<double>(args.duration_s)) {
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    for (const auto& t : telemetry.TakeAll()) {
      out << "telemetry," << t.vehicle_id() << "," << t.sim_time() << "," << t.state()[0] << "," << t.state()[1]
          << "," << t.state()[2] << "," << t.state()[3] << "," << t.applied_u()[0] << "," << t.applied_u()[1] << ","
          << t.pointing_error_rad() << "," << t.active_request_id() << "," << t.active_command_id() << ","
          << kNoStatusColumns << "\n";
      latest_sim_time[t.vehicle_id().c_str()] = t.sim_time();  // the last taken (a restarted plant starts over)
      ++rows;
    }
    for (const auto& c : commands.TakeAll()) {
      if (c.hold()) {
        out << "segment," << c.vehicle_id() << ",,,,,,0,0,," << c.request_id() << "," << c.command_id()
            << ",hold" << kNoStatusColumns << "\n";
      }
      for (const auto& s : c.segments()) {
        out << "segment," << c.vehicle_id() << "," << s.start_time() << ",,,,," << s.u1() << "," << s.u2() << ",,"
            << c.request_id() << "," << c.command_id() << "," << s.end_time() << kNoStatusColumns << "\n";
      }
      ++rows;
    }
    for (const auto& s : schedules.TakeAll()) {
      std::ostringstream d;
      d << "u1 switches";
      for (double t : s.u1_switch_times()) d << " " << t;
      d << "; u2 switches";
      for (double t : s.u2_switch_times()) d << " " << t;
      out << "schedule," << s.vehicle_id() << "," << s.final_time() << ",,,,,,,," << s.request_id() << ",,"
          << Quote(d.str()) << kNoStatusColumns << "\n";
      ++rows;
    }
    for (const auto& s : statuses.TakeAll()) {
      out << "status," << s.vehicle_id() << ",,,,,,,," << s.pointing_error_rad() << "," << s.request_id() << ","
          << s.command_id() << "," << Quote(std::string(StateName(s.state())) + ": " + s.reason().to_string())
          << "," << dds::ToString(s.source()) << "," << s.replan_count() << ",";
      if (auto seen = latest_sim_time.find(s.vehicle_id().c_str()); seen != latest_sim_time.end()) {
        out << seen->second;
      }
      const msg::VehicleParameters& v = s.identified_vehicle();
      if (v.identified()) {
        out << ",1";
        for (double i : v.inertias()) out << "," << i;
        for (double t : v.torque_limits()) out << "," << t;
        out << "," << v.relative_std() << "," << v.windows() << "\n";
      } else {
        out << ",0,,,,,,,,\n";
      }
      ++rows;
      if (args.until_final && s.source() == msg::StatusSource::SOURCE_EXECUTOR && dds::IsFinal(s.state())) finished = true;
    }
    out.flush();
  }
  std::fprintf(stderr, "recorded %ld rows to %s\n", rows, args.out.c_str());
  return rows > 0 ? kExitSuccess : kExitNegative;
}

}  // namespace

void AddRecordCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<RecordArgs>();
  CLI::App* cmd = app.add_subcommand("record", retarget::tools::DdsCommandDescription("record"));
  args->bus.AddTo(cmd);
  cmd->add_option("--out", args->out, "CSV file to write")->required();
  cmd->add_option("--vehicle", args->vehicle, "only this vehicle")->check(VehicleIdValidator());
  cmd->add_option("--duration", args->duration_s, "stop after S seconds (exit 1 if nothing was recorded)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--until-final", args->until_final, "stop when the executor reports completed or aborted");
  cmd->callback([args, &exit_code] { exit_code = RunRecord(*args); });
}

}  // namespace retarget::tools
