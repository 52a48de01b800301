// The executor process on the bus: adapts executor::Executor to DDS.
//
// Reads:  retarget/schedule (TorqueSchedule, durable: a schedule published while this
//         executor was down or still matching is not lost), retarget/telemetry (Telemetry,
//         with a requested deadline), retarget/status (RetargetStatus, durable: the planner's
//         acceptance of a new operator request, which preempts the vehicle's running one, its
//         hand-overs and failures of re-plans; the plant's refusals of commands).
// Writes: retarget/command (TorqueCommand), retarget/status (source executor: executing,
//         completed, aborted), retarget/request (re-plans from the current state).
// Keeps:  <state_dir>/journal.log (docs/PROTOCOL.md), replayed on start: finished requests
//         and the manoeuvre in flight, which a restarted executor adopts.
//
// No wall-clock stamp of another process is compared with this one's clock. On start the
// node collects the durable history for startup_settle_s before acting on it, so that the
// newest admission of each vehicle is known before any schedule is started.
#pragma once

#include "retarget/common/config.hpp"
#include "retarget/dds/participant.hpp"
#include "retarget/dds/reader.hpp"
#include "retarget/dds/writer.hpp"
#include "retarget/executor/executor.hpp"

#include <functional>
#include <string>
#include <vector>

namespace retarget::executor_node {

/// Settings of the executor process (config/executor.yaml).
struct NodeOptions {
  executor::ExecutorOptions executor;
  /// Period of the node's loop (drain topics, check deadlines), wall seconds.
  double loop_period_s = 0.002;
  /// Wall seconds to collect the durable history before acting on it.
  double startup_settle_s = 0.5;
  /// Folder of journal.log; empty: journal::DefaultStateDir.
  std::string state_dir;
  /// Fleet file within the config folder (key fleet_file, declared once for every process).
  std::string fleet_file = "vehicles.yaml";
  /// DDS Security folder (key security_dir); empty: no security.
  std::string security_dir;
};

/// Reads NodeOptions from executor.yaml, checked against config::ExecutorScheme() (unknown
/// keys, types, bounds; absent keys take the declared defaults); throws config::ConfigError
/// naming file, line and key. Defined in executor_settings.cpp.
NodeOptions LoadNodeOptions(const config::Settings& settings);
/// The same from values already checked (tests: SettingValues::Unread()).
NodeOptions NodeOptionsFrom(const config::SettingValues& values);

class ExecutorNode {
 public:
  /// Creates the DDS entities. Throws dds::DdsError or std::invalid_argument.
  ExecutorNode(dds::Participant& participant, const config::Fleet& fleet, NodeOptions options);

  /// Runs until `keep_running` returns false.
  void Run(const std::function<bool()>& keep_running);

 private:
  void Publish(executor::Outputs outputs);
  void Process(std::vector<msg::TorqueSchedule> schedules, std::vector<msg::RetargetStatus> statuses, double now);

  NodeOptions options_;
  journal::FileJournal journal_;
  executor::Executor executor_;
  dds::Reader<msg::TorqueSchedule> schedules_;
  dds::Reader<msg::Telemetry> telemetry_;
  dds::Reader<msg::RetargetStatus> statuses_;
  dds::Writer<msg::TorqueCommand> commands_;
  dds::Writer<msg::RetargetStatus> status_;
  dds::Writer<msg::RetargetRequest> replans_;
};

}  // namespace retarget::executor_node
