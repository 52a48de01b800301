// The plant simulator on the bus: adapts sim::PlantSimulation to DDS (PX4 shape: this is the
// shell, retarget_sim the algorithm).
//
// Reads:  retarget/command (TorqueCommand), VOLATILE: only commands written after the
//         reader matched their writer. A restarted plant starts again at simulation time 0,
//         so the newest command of a previous run (which the writer keeps for durable
//         readers) is in another time base and must never be executed.
// Writes: retarget/telemetry (Telemetry of every vehicle at each sample time, a fixed rate in
//         simulation time; its state and pointing error are the measured ones, with the
//         configured sensor noise and bias (plant_sim.yaml sensor.*), in batches: one TelemetryBatch and one writer per group of
//         telemetry.group_size vehicles, see telemetry_; written by a publisher
//         thread of the node, in parallel with the simulation of the next instant: see
//         publisher_),
//         retarget/status (RetargetStatus, source "plant_sim"): REJECTED
//         with the reason for every refused command (unknown vehicle, torque beyond the
//         limit, NaN, overlapping or non-increasing segments, start already past, ...),
//         EXECUTING for every accepted command or hold, ABORTED when a vehicle's
//         integration fails (that vehicle then stops). A status's pointing_error_rad is
//         of the true (simulated) state, without sensor noise: no noise is drawn for it,
//         so the telemetry's noise stream does not depend on when commands arrive.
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
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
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
  std::uint64_t telemetry_samples = 0;  ///< Telemetry samples written (one per vehicle and instant)
  std::uint64_t telemetry_batches = 0;  ///< DDS samples they took (one per group and instant)
  std::uint64_t commands_accepted = 0;  ///< commands and holds applied
  std::uint64_t commands_refused = 0;   ///< commands refused (REJECTED status published)
  std::uint64_t late_samples = 0;       ///< samples published more than one period late (wall)
  std::uint64_t vehicle_faults = 0;     ///< vehicles whose integration failed
  /// Paced loop: how far behind real time the latest sample instant was published, wall
  /// seconds (0 when on time), and the largest such lag so far.
  double lag_s = 0.0;
  double max_lag_s = 0.0;
};

/// Where the loop's time went, wall seconds since construction (readable from any thread).
/// One step = one sample instant: advance every vehicle, then publish every sample.
struct NodeTimings {
  double integrate_s = 0.0;  ///< PlantSimulation::AdvanceTo: CVODE, every vehicle
  double fill_s = 0.0;       ///< PlantSimulation::Sample and ToMessage, every vehicle
  /// Writer::Write of every sample (serialisation and transport), on the publisher thread,
  /// in parallel with the simulation thread's next instant.
  double write_s = 0.0;
  double commands_s = 0.0;   ///< commands taken, applied or refused, their status written
  /// Simulation thread waiting for the publisher thread to take an instant's samples (the
  /// previous instant's were still being written): > 0 when the writes are the bottleneck.
  double publish_wait_s = 0.0;
  std::uint64_t steps = 0;   ///< sample instants published
};

/// The plant_sim node: one PlantSimulation, one command reader, a telemetry writer per group of
/// telemetry.group_size vehicles and a status writer.
class PlantSimNode {
 public:
  /// Builds every vehicle of `fleet` at its initial state and the DDS entities. Each
  /// telemetry writer offers a deadline of 1.5 telemetry periods in wall time, at most the
  /// 0.25 s the telemetry_reader profile requests (else no reader would match; a warning is
  /// printed when telemetry is that slow); the profile's when running as fast as possible. Throws std::invalid_argument for a bad
  /// vehicle or settings, dds::DdsError when DDS cannot be set up.
  PlantSimNode(dds::Participant& participant, const config::Fleet& fleet,
               const sim::PlantSimSettings& settings);
  /// Stops the loop thread if Start() started one, writes the samples handed off and stops
  /// the publisher thread.
  ~PlantSimNode();

  PlantSimNode(const PlantSimNode&) = delete;
  PlantSimNode& operator=(const PlantSimNode&) = delete;

  /// Runs the paced loop on the calling thread until `keep_running` returns false: publishes
  /// the sample at t = 0, prints "plant_sim: ready", then for each sample k advances every
  /// vehicle to k / rate and publishes, sleeping until that sample's wall time and applying
  /// commands as they arrive in between. Checks keep_running at least every 50 ms.
  /// Behind real time (the previous step took longer than a period) it does not sleep: it
  /// takes the queued commands, computes the next sample at once, counts a sample more than
  /// a period late in late_samples and its lag in lag_s / max_lag_s, and logs a warning when
  /// it falls behind (then at most every 10 s while behind) and a line when it has caught up.
  void Run(const std::function<bool()>& keep_running);

  /// Runs Run() on a thread of its own until Stop(). If the loop throws, the error is
  /// printed, dds::RequestShutdown() is called and failed() becomes true.
  void Start();
  /// Ends the loop started by Start() and joins it. Idempotent.
  void Stop();
  /// True when the loop thread ended on an error.
  bool failed() const { return failed_.load(); }

  /// One unpaced step (benchmarks; never mix with Run()): applies every queued command at the
  /// current simulation time, advances every vehicle to the next sample time and hands its
  /// telemetry to the publisher thread (FlushTelemetry() waits until it is written). Returns
  /// the new simulation time.
  double Step();

  /// Waits until every sample handed to the publisher thread so far is written.
  void FlushTelemetry();

  /// Simulation time of the latest published sample, time unit.
  double sim_time() const { return sim_time_.load(); }
  NodeCounters counters() const;
  NodeTimings timings() const;
  /// The simulation (read it only while no loop runs).
  const sim::PlantSimulation& plant() const { return plant_; }

 private:
  void ApplyCommand(const msg::TorqueCommand& command, double sim_now);
  // A command taken from the reader: applied now, or (fault injection, tests only:
  // RETARGET_FAULT_COMMAND_DELAY_S) held that many wall seconds first, as a slow link would.
  void Receive(const msg::TorqueCommand& command, double sim_now);
  // Applies the held commands whose time has come, at sim_now.
  void ApplyDueCommands(double sim_now);
  // Answers the invalid commands and (take_valid) applies every queued command at sim_now; timed.
  void TakeCommands(double sim_now, bool take_valid = true);
  // Share of the latest step spent integrating, percent (for the behind-real-time report).
  double IntegrateShare() const;
  // Answers each command that failed the reader's validation with COMMAND_REFUSED.
  void RefuseInvalidCommands();
  void AdvanceAndPublish(double time);
  void PublishStatus(const std::string& vehicle_id, std::uint64_t request_id,
                     std::uint64_t command_id, msg::RetargetState state, const std::string& reason,
                     double pointing_error_rad, msg::CommandRefusal refusal = msg::CommandRefusal::REFUSAL_NONE,
                     double sim_time = 0.0);

  sim::PlantSimSettings settings_;
  double fault_command_delay_s_ = 0.0;  // RETARGET_FAULT_COMMAND_DELAY_S (tests only)
  std::deque<std::pair<std::chrono::steady_clock::time_point, msg::TorqueCommand>> delayed_commands_;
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
  // One telemetry writer per group of telemetry.group_size vehicles (group g: the vehicles
  // g * size .. (g + 1) * size - 1 of plant_), writing one batch per instant. A best-effort
  // reader drops a sample whose sequence number is below the last it received from the same
  // writer, so with one writer for the fleet a link that reorders datagrams (jitter) loses
  // every batch overtaken by another of the same instant (seen with one writer and one sample
  // per vehicle: 1 in 5 delivered, gaps of 0.8 s, the executor's watchdog aborting). Per
  // group, only an older batch of the same group is dropped, which is what KEEP_LAST 1 wants
  // anyway (a group's batches are a period apart). One write per group instead of per vehicle:
  // the writes were the plant's largest cost at 1,000 vehicles.
  std::vector<dds::Writer<msg::Telemetry>> telemetry_;
  std::vector<std::string> group_ids_;  // the id of each group's first vehicle
  std::size_t group_size_ = 1;

  // The publisher thread writes the telemetry of one sample instant while the simulation
  // thread computes the next: the loop takes max(simulation, writes) per instant, not their
  // sum (each write is a datagram per matched reader: with one per vehicle the largest term at
  // 1,000 vehicles, retarget_bench_plant_sim_scale). The samples are filled on the simulation
  // thread, so their content is that instant's; one thread writes them, in vehicle order, as
  // one batch per group to the group's writer. At most one instant waits while another is written:
  // the simulation thread waits (publish_wait_s) rather than queueing more.
  struct Batch {
    std::vector<msg::Telemetry> messages;
    std::vector<std::size_t> vehicles;  // index in plant_ of each message
  };
  void PublishLoop();
  void HandOff();  // filling_ to queued_, waiting while queued_ is full
  Batch filling_;  // simulation thread
  Batch queued_;   // guarded by publish_mutex_
  bool queued_full_ = false;
  bool publisher_busy_ = false;
  bool publisher_stop_ = false;
  std::mutex publish_mutex_;
  std::condition_variable publish_cv_;
  dds::Writer<msg::RetargetStatus> status_;

  std::atomic<std::uint64_t> telemetry_samples_{0};
  std::atomic<std::uint64_t> telemetry_batches_{0};
  std::atomic<std::uint64_t> commands_accepted_{0};
  std::atomic<std::uint64_t> commands_refused_{0};
  std::atomic<std::uint64_t> late_samples_{0};
  std::atomic<std::uint64_t> vehicle_faults_{0};
  std::atomic<double> lag_s_{0.0};
  std::atomic<double> max_lag_s_{0.0};
  // NodeTimings in nanoseconds.
  std::atomic<std::uint64_t> integrate_ns_{0};
  std::atomic<std::uint64_t> fill_ns_{0};
  std::atomic<std::uint64_t> write_ns_{0};
  std::atomic<std::uint64_t> commands_ns_{0};
  std::atomic<std::uint64_t> publish_wait_ns_{0};
  std::atomic<std::uint64_t> steps_{0};
  std::atomic<double> last_integrate_s_{0.0};
  std::atomic<double> last_step_s_{0.0};

  std::atomic<bool> stop_requested_{false};
  std::atomic<bool> failed_{false};
  std::thread thread_;
  std::thread publisher_;  // started last in the constructor
};

}  // namespace retarget::plant_sim_node
