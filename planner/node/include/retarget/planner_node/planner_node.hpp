// The planner process on the bus: adapts PlannerService to DDS.
//
// Reads:  retarget/request (RetargetRequest), retarget/telemetry (Telemetry, for the current
//         state), retarget/command (TorqueCommand, the torques a vehicle will apply next),
//         retarget/schedule (TorqueSchedule) and retarget/status (RetargetStatus from the
//         executor), durable, to know which requests were answered before a restart.
// Writes: retarget/schedule (TorqueSchedule), retarget/status (RetargetStatus, source "planner":
//         received, rejected, planned, plan_failed).
//
// Requests are admitted on the node's own thread and solved on worker threads; nothing is
// solved inside a DDS callback.
#pragma once

#include "retarget/dds/participant.hpp"
#include "retarget/dds/reader.hpp"
#include "retarget/dds/writer.hpp"
#include "retarget/planner_node/planner_service.hpp"

#include <atomic>
#include <functional>
#include <memory>
#include <thread>
#include <vector>

namespace retarget::planner_node {

/// Settings of the planner process (config/planner.yaml).
struct NodeOptions {
  int worker_threads = 2;          ///< concurrent solves (requests for different vehicles)
  double startup_settle_s = 1.0;   ///< wall time to collect earlier answers before serving
  ServiceOptions service;
  planner::PlannerOptions planner;
};

/// Reads NodeOptions from planner.yaml, checked against config::PlannerScheme() (unknown
/// keys, types, bounds; absent keys take the declared defaults); throws config::ConfigError
/// naming file, line and key. Defined in planner_settings.cpp.
NodeOptions LoadNodeOptions(const config::Settings& settings);
/// The same from values already checked (tests: SettingValues::Unread()).
NodeOptions NodeOptionsFrom(const config::SettingValues& values);

class PlannerNode {
 public:
  /// Creates the DDS entities. Throws dds::DdsError or std::invalid_argument.
  PlannerNode(dds::Participant& participant, config::Fleet fleet, NodeOptions options);
  ~PlannerNode();

  /// Serves requests until `keep_running` returns false (checked every 50 ms).
  void Run(const std::function<bool()>& keep_running);

 private:
  void Publish(const Request& request, const Answer& answer);
  void PublishStatus(const Request& request, int state, const std::string& reason, double planned_time);
  void Worker();

  NodeOptions options_;
  PlannerService service_;
  dds::Reader<msg::RetargetRequest> requests_;
  dds::Reader<msg::Telemetry> telemetry_;
  dds::Reader<msg::TorqueCommand> commands_;
  dds::Reader<msg::TorqueSchedule> earlier_schedules_;
  dds::Reader<msg::RetargetStatus> earlier_statuses_;
  dds::Writer<msg::TorqueSchedule> schedules_;
  dds::Writer<msg::RetargetStatus> status_;
  dds::BlockingQueue<Request> work_;
  std::vector<std::thread> workers_;
  std::atomic<bool> stopping_{false};
};

}  // namespace retarget::planner_node
