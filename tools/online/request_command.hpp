// `retarget request`: the options, shared by the one-vehicle path (request_command.cpp) and
// the fleet path (request_fleet.cpp: several vehicles, or every vehicle of a fleet file, from
// one participant).
#pragma once

#include "online_common.hpp"

#include "retarget/dds/reader.hpp"
#include "retarget/dds/writer.hpp"

#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace retarget::tools {

struct RequestArgs {
  BusOptions bus;
  std::string vehicle;                ///< the one vehicle of the one-vehicle path
  std::vector<std::string> vehicles;  ///< --vehicle A[,B,...]
  bool all = false;                   ///< --all: every vehicle of the fleet file
  std::string fleet_file;             ///< --fleet FILE (with --all); default: the config folder's
  double rate_per_s = 0.0;            ///< --rate: requests per second; 0 = all at once
  double psi_deg = std::numeric_limits<double>::quiet_NaN();
  double distance = 100.0;
  bool from_current = false;
  bool stop = false;                  ///< `retarget stop`: brake to rest from the current state
  std::uint64_t request_id = 0;
  bool wait = false;
  bool json = false;
  double timeout_s = 60.0;
  double discovery_timeout_s = 5.0;
};

/// Installs the signal handlers and joins the domain; nullptr (the reason printed) if it cannot.
std::unique_ptr<dds::Participant> JoinForRequest(const RequestArgs& args);

/// Waits (--discovery-timeout) for the planner to read requests, then for the status and
/// schedule writers; false, with the message printed, when no planner is found (exit 3).
bool WaitForPlanner(const RequestArgs& args, const dds::Writer<msg::RetargetRequest>& writer,
                    const dds::Reader<msg::RetargetStatus>& statuses, const dds::Reader<msg::TorqueSchedule>& schedules);

/// --request-id, or one from the clock (microseconds: unique per vehicle in practice).
std::uint64_t RequestIdFor(const RequestArgs& args);

/// The request of `vehicle` the options describe, stamped now.
msg::RetargetRequest MakeRequest(const RequestArgs& args, const std::string& vehicle, std::uint64_t request_id);

/// Several vehicles (args.vehicles, or with args.all every vehicle of the fleet file): one
/// participant, one request writer, one status reader; one line (or JSON object) per vehicle
/// and a summary. Returns the exit status (exit_codes.hpp).
int RunFleetRequest(const RequestArgs& args);

}  // namespace retarget::tools
