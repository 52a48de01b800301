// The plant simulator on the bus: adapts sim::PlantSimulation to DDS (PX4 shape: this is the
// shell, retarget_sim the algorithm).
//
// Reads:  retarget/command (TorqueCommand), VOLATILE: only commands written after the
//         reader matched their writer. A restarted plant starts again at simulation time 0,
//         so the newest command of a previous run (which the writer keeps for durable
//         readers) is in another time base and must never be executed.
// Writes: retarget/telemetry (Telemetry of every vehicle at each sample time, a fixed rate in
//         simulation time, one writer per vehicle: see telemetry_),
//         retarget/status (RetargetStatus, source "plant_sim"): REJECTED
//         with the reason for every refused command (unknown vehicle, torque beyond the
//         limit, NaN, overlapping or non-increasing segments, start already past, ...),
//         EXECUTING for every accepted command or hold, ABORTED when a vehicle's
//         integration fails (that vehicle then stops).
//
// Time: simulation time 0 is the start of Run(); it then advances at real_time_factor x wall
// time (or as fast as possible). A command is applied at the simulation time it is taken
// from the queue (wall-clock mapped), so its first segment must start at or after that.
#pragma once

#include "retarget/common/config.hpp"
#include "retarget/dds/participant.hpp"
#include "retarget/dds/reader.hpp"
#include "retarget/dds/writer.hpp"
#include "retarget/sim/plant_simulation.hpp"
#include "retarget/sim/settings.hpp"

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <thread>
#include <vector>

namespace retarget::plant_sim_node {

/// A TorqueCommand's content for the simulator (segments, target, ids).
sim::Command FromMessage(const msg::TorqueCommand& command);

/// A command as a message (clients: demo, tests, benchmark), stamped `stamp_s`.
msg::TorqueCommand ToMessage(const sim::Command& command, double stamp_s);

/// A telemetry sample as a message, stamped `stamp_s` (wall clock, s since the Unix epoch).
msg::Telemetry ToMessage(const sim::TelemetrySample& sample, double stamp_s);

/// What the node has done so far (readable from any thread).
struct NodeCounters {
  std::uint64_t telemetry_samples = 0;  ///< Telemetry messages written
  std::uint64_t commands_accepted = 0;  ///< commands and holds applied
  std::uint64_t commands_refused = 0;   ///< commands refused (REJECTED status published)
  std::uint64_t late_samples = 0;       ///< samples published more than one period late (wall)
  std::uint64_t vehicle_faults = 0;     ///< vehicles whose integration failed
};

/// The plant_sim node: one PlantSimulation, one command reader, a telemetry writer per vehicle
/// and a status writer.
class PlantSimNode {
 public:
  /// Builds every vehicle of `fleet` at its initial state and the DDS entities. Each
  /// telemetry writer offers a deadline of 1.5 telemetry periods in wall time, at most the
  /// 0.25 s the telemetry_reader profile requests (else no reader would match; a warning is
  /// printed when telemetry is that slow); the profile's when running as fast as possible. Throws std::invalid_argument for a bad
  /// vehicle or settings, dds::DdsError when DDS cannot be set up.
  PlantSimNode(dds::Participant& participant, const config::Fleet& fleet,
               const sim::PlantSimSettings& settings);
  /// Stops the loop thread if Start() started one.
  ~PlantSimNode();

  PlantSimNode(const PlantSimNode&) = delete;
  PlantSimNode& operator=(const PlantSimNode&) = delete;

  /// Runs the paced loop on the calling thread until `keep_running` returns false: publishes
  /// the sample at t = 0, prints "plant_sim: ready", then for each sample k advances every
  /// vehicle to k / rate and publishes, sleeping until that sample's wall time and applying
  /// commands as they arrive in between. Checks keep_running at least every 50 ms.
  void Run(const std::function<bool()>& keep_running);

  /// Runs Run() on a thread of its own until Stop(). If the loop throws, the error is
  /// printed, dds::RequestShutdown() is called and failed() becomes true.
  void Start();
  /// Ends the loop started by Start() and joins it. Idempotent.
  void Stop();
  /// True when the loop thread ended on an error.
  bool failed() const { return failed_.load(); }

  /// One unpaced step (benchmarks; never mix with Run()): applies every queued command at the
  /// current simulation time, advances every vehicle to the next sample time and publishes
  /// its telemetry. Returns the new simulation time.
  double Step();

  /// Simulation time of the latest published sample, time unit.
  double sim_time() const { return sim_time_.load(); }
  NodeCounters counters() const;
  /// The simulation (read it only while no loop runs).
  const sim::PlantSimulation& plant() const { return plant_; }

 private:
  void ApplyCommand(const msg::TorqueCommand& command, double sim_now);
  // Answers each command that failed the reader's validation with COMMAND_REFUSED.
  void RefuseInvalidCommands();
  void AdvanceAndPublish(double time);
  void PublishStatus(const std::string& vehicle_id, std::uint64_t request_id,
                     std::uint64_t command_id, msg::RetargetState state, const std::string& reason,
                     double pointing_error_rad, msg::CommandRefusal refusal = msg::CommandRefusal::REFUSAL_NONE,
                     double sim_time = 0.0);

  sim::PlantSimSettings settings_;
  sim::PlantSimulation plant_;
  std::uint64_t sample_index_ = 0;
  std::atomic<double> sim_time_{0.0};

  // Commands that failed the reader's validation, with the reason (filled on the DDS thread);
  // declared before the reader that fills it.
  struct InvalidCommand {
    msg::TorqueCommand command;
    std::string problem;
  };
  dds::BlockingQueue<InvalidCommand> invalid_commands_;
  dds::Reader<msg::TorqueCommand> commands_;
  // One telemetry writer per vehicle (index as in plant_). A best-effort reader drops a sample
  // whose sequence number is below the last it received from the same writer, so with one
  // writer for the fleet a link that reorders datagrams (jitter) loses every vehicle's samples
  // overtaken by another vehicle's of the same instant (seen: 1 in 5 delivered, gaps of 0.8 s,
  // the executor's watchdog aborting). Per vehicle, only an older sample of the same vehicle is
  // dropped, which is what KEEP_LAST 1 wants anyway (samples of one vehicle are a period apart).
  std::vector<dds::Writer<msg::Telemetry>> telemetry_;
  dds::Writer<msg::RetargetStatus> status_;

  std::atomic<std::uint64_t> telemetry_samples_{0};
  std::atomic<std::uint64_t> commands_accepted_{0};
  std::atomic<std::uint64_t> commands_refused_{0};
  std::atomic<std::uint64_t> late_samples_{0};
  std::atomic<std::uint64_t> vehicle_faults_{0};

  std::atomic<bool> stop_requested_{false};
  std::atomic<bool> failed_{false};
  std::thread thread_;
};

}  // namespace retarget::plant_sim_node
