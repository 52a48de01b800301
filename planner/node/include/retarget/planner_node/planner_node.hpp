// The planner process on the bus: adapts PlannerService to DDS.
//
// Reads:  retarget/request (RetargetRequest), retarget/telemetry (Telemetry, for the current
//         state), retarget/command (TorqueCommand, the torques a vehicle will apply next),
//         retarget/status (RetargetStatus: the executor's reports acknowledge hand-overs;
//         every admission_seq seen before serving is a floor for new ones; the other
//         planners' statuses are what a takeover continues from),
//         retarget/planner_presence (RetargetStatus keyed by planner id: the live planners).
// Writes: retarget/schedule (TorqueSchedule), retarget/status (RetargetStatus, source planner:
//         received, rejected, planned, plan_failed, aborted when superseded before planning).
//         retarget/planner_presence (this planner's presence, every failover.presence_period_s).
// Keeps:  <state_dir>/journal.log (docs/PROTOCOL.md), replayed on start.
//
// Requests are admitted in batches on the node's own thread (one journal sync per batch,
// before the batch is acknowledged) and solved on worker threads, one solve per vehicle at a
// time; nothing is solved inside a DDS callback.
//
// Fault injection for tests: RETARGET_FAULT_SOLVE_DELAY_S=S (or MIN:MAX, uniform) makes every
// solve wait that long first: solves that end out of order, a planner killed while it
// still holds acknowledged requests.
#pragma once

#include "retarget/dds/participant.hpp"
#include "retarget/dds/reader.hpp"
#include "retarget/dds/writer.hpp"
#include "retarget/planner_node/planner_service.hpp"

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <random>
#include <string>
#include <functional>
#include <memory>
#include <thread>
#include <vector>

namespace retarget::planner_node {

/// Settings of the planner process (config/planner.yaml).
struct NodeOptions {
  int worker_threads = 2;          ///< concurrent solves (requests for different vehicles)
  double startup_settle_s = 1.0;   ///< wall time to collect earlier reports before serving
  std::string state_dir;           ///< folder of journal.log; empty: journal::DefaultStateDir
  std::string fleet_file = "vehicles.yaml";  ///< in the config folder (key fleet_file, as every process)
  std::string security_dir;        ///< DDS Security folder (key security_dir); empty: none
  double presence_period_s = 0.25; ///< presence samples this often (failover.presence_period_s)
  ServiceOptions service;
  planner::PlannerOptions planner;
};

/// Reads NodeOptions from planner.yaml, checked against config::PlannerScheme() (unknown
/// keys, types, bounds; absent keys take the declared defaults); throws config::ConfigError
/// naming file, line and key. Defined in planner_settings.cpp.
NodeOptions LoadNodeOptions(const config::Settings& settings);
/// The same from values already checked (tests: SettingValues::Unread()).
NodeOptions NodeOptionsFrom(const config::SettingValues& values);
/// The planner id when the key planner_id is empty: "<host name>-<pid>", at most 64
/// printable characters.
std::string DefaultPlannerId();

/// The topic of the planners' presence samples (type RetargetStatus: vehicle_id holds the
/// planner id, request_id its incarnation nonce; docs/PROTOCOL.md, "Several planners").
inline constexpr const char* kPresenceTopic = "retarget/planner_presence";

class PlannerNode {
 public:
  /// Creates the DDS entities. Throws dds::DdsError or std::invalid_argument.
  PlannerNode(dds::Participant& participant, config::Fleet fleet, NodeOptions options);
  ~PlannerNode();

  /// Serves requests until `keep_running` returns false (checked every 50 ms).
  void Run(const std::function<bool()>& keep_running);

 private:
  void Publish(const std::vector<Publication>& publications);
  /// `leaving`: the goodbye of a clean stop (state ABORTED), so the others take over at once.
  void PublishPresence(bool leaving = false);
  void Worker();
  void WakeWorkers();

  NodeOptions options_;
  journal::FileJournal journal_;
  PlannerService service_;
  std::atomic<bool> serving_{false};
  // Requests that failed the reader's validation, with the reason (filled on the DDS thread,
  // answered as rejected by Run); declared before the reader that fills it.
  dds::BlockingQueue<Request> invalid_requests_;
  dds::Reader<msg::RetargetRequest> requests_;
  dds::Reader<msg::Telemetry> telemetry_;
  dds::Reader<msg::TorqueCommand> commands_;
  dds::Reader<msg::RetargetStatus> statuses_;
  std::atomic<bool> duplicate_id_{false};  // another planner runs with this planner's id
  std::uint64_t nonce_ = 0;
  std::chrono::steady_clock::time_point started_at_ = std::chrono::steady_clock::now();
  dds::Reader<msg::RetargetStatus> presence_in_;
  dds::Writer<msg::RetargetStatus> presence_out_;
  dds::Writer<msg::TorqueSchedule> schedules_;
  dds::Writer<msg::RetargetStatus> status_;
  std::mutex publish_mutex_;
  std::mutex wake_mutex_;
  std::condition_variable wake_;
  std::vector<std::thread> workers_;
  std::atomic<bool> stopping_{false};
  // $RETARGET_FAULT_SOLVE_DELAY_S = "S" or "MIN:MAX" (tests only).
  double fault_solve_delay_min_s_ = 0.0;
  double fault_solve_delay_max_s_ = 0.0;
  std::mutex fault_mutex_;
  std::mt19937_64 fault_random_{12345};
};

}  // namespace retarget::planner_node
