// The executor process on the bus: adapts executor::Executor to DDS.
//
// Reads:  retarget/schedule (TorqueSchedule, only those stamped after this executor
//         started: it compares the planner's wall-clock stamp with its own), retarget/telemetry (Telemetry, with a requested deadline),
//         retarget/status (RetargetStatus: the planner's acceptance of a new operator
//         request, which preempts the vehicle's running one; its failures of re-plans; the
//         plant's refusals of commands).
// Writes: retarget/command (TorqueCommand), retarget/status (source "executor": executing,
//         completed, aborted), retarget/request (re-plans from the current state).
#pragma once

#include "retarget/common/config.hpp"
#include "retarget/dds/participant.hpp"
#include "retarget/dds/reader.hpp"
#include "retarget/dds/writer.hpp"
#include "retarget/executor/executor.hpp"

#include <functional>

namespace retarget::executor_node {

/// Settings of the executor process (config/executor.yaml).
struct NodeOptions {
  executor::ExecutorOptions executor;
  /// Period of the node's loop (drain topics, check deadlines), wall seconds.
  double loop_period_s = 0.002;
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

  NodeOptions options_;
  double started_wall_;  // wall clock at construction, s since the epoch
  executor::Executor executor_;
  dds::Reader<msg::TorqueSchedule> schedules_;
  dds::Reader<msg::Telemetry> telemetry_;
  dds::Reader<msg::RetargetStatus> statuses_;
  dds::Writer<msg::TorqueCommand> commands_;
  dds::Writer<msg::RetargetStatus> status_;
  dds::Writer<msg::RetargetRequest> replans_;
};

}  // namespace retarget::executor_node
