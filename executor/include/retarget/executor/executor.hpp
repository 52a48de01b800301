// The executor's algorithm, with no DDS in it (PX4 shape: the node in executor/node adapts
// it to topics). It turns torque schedules into time-tagged torque commands anchored to the
// plant's simulation clock, follows telemetry against the predicted trajectory (propagated
// with the shared dynamics core), asks for re-plans from the measured state when it drifts,
// and reports every request's lifecycle with a reason.
//
// Every input carries the time it happened: simulation time inside telemetry, and the
// caller's wall clock (seconds, any epoch) as an argument, so the class never reads a clock
// and is tested deterministically. It never compares its clock with another process's.
//
// Lifecycle (docs/PROTOCOL.md): the executor owns every request the planner has handed over
// (PLANNED) and ends each with exactly one final state, completed or aborted, journaled
// before it is published. Per vehicle only the newest admitted request (the planner's
// admission_seq) is flown: an older schedule is closed as superseded, never started.
#pragma once

#include "retarget/common/journal.hpp"
#include "retarget/common/lifecycle.hpp"
#include "retarget/core/dynamics.hpp"
#include "retarget/core/identification.hpp"
#include "retarget/core/propagate.hpp"

#include <cstdint>
#include <deque>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace retarget::executor {

/// Lifecycle states the executor reports (a subset of msg::RetargetState).
enum class RequestState { kExecuting, kCompleted, kAborted };

/// "executing", "completed", "aborted".
const char* RequestStateName(RequestState state);

/// What the executor needs of a planner's TorqueSchedule.
struct Schedule {
  std::string vehicle_id;
  std::uint64_t request_id = 0;
  std::uint64_t admission_seq = 0;     ///< planner's per-vehicle admission order
  bool optimal = false;
  std::string reason;                  ///< planner's explanation (shown on failure)
  core::Target target;
  core::State initial_state = core::State::Zero();
  double plan_start_sim_time = -1.0;   ///< sim time of plan time 0; < 0: start when convenient
  double final_time = 0.0;             ///< t_f, time unit
  std::vector<core::TorqueSegment> segments;  ///< plan time, contiguous from 0 to t_f
  /// kStop: the schedule brings the vehicle to rest, angles free (no target; completion asks
  /// rest only). A stop already at rest has t_f = 0 and no segments: a hold is sent.
  core::Manoeuvre manoeuvre = core::Manoeuvre::kPoint;
  bool singular_arc = false;           ///< the planner's status was singular_arc
  bool feasible = false;               ///< the planner's status was feasible (not proven minimal)

  /// To be flown: optimal, or a plan the planner could not prove minimal (singular arc,
  /// feasible) that still meets its end conditions: a stop, or a pointing plan with segments
  /// (planner::PlanSummary::IsFlyable).
  bool Flyable() const {
    return optimal ||
           ((singular_arc || feasible) && (manoeuvre == core::Manoeuvre::kStop || !segments.empty()));
  }
};

/// One telemetry sample.
struct TelemetrySample {
  std::string vehicle_id;
  double sim_time = 0.0;
  core::State state = core::State::Zero();
};

/// A torque command to send to the plant.
struct Command {
  std::string vehicle_id;
  std::uint64_t command_id = 0;
  std::uint64_t request_id = 0;
  core::Target target;
  bool hold = false;                          ///< zero torque now, cancel pending segments
  std::vector<core::TorqueSegment> segments;  ///< simulation time
};

/// A lifecycle report for one operator request.
struct StatusUpdate {
  std::string vehicle_id;
  std::uint64_t request_id = 0;
  std::uint64_t command_id = 0;
  std::uint64_t admission_seq = 0;
  std::uint64_t superseded_by = 0;  ///< aborted because this newer request was admitted
  RequestState state = RequestState::kExecuting;
  std::string reason;
  double planned_time = 0.0;        ///< t_f of the first plan, time unit
  /// Measured: simulation time of the telemetry sample that showed rest and alignment minus
  /// the simulation time the first torque took effect, time unit (0 unless completed).
  double achieved_time = 0.0;
  double pointing_error_rad = 0.0;  ///< latest measured pointing error
  std::uint32_t replan_count = 0;
  /// The vehicle identified in flight so far (confident estimates only).
  std::optional<core::VehicleEstimate> identified;
};

/// A request for a new plan from the vehicle's current state (closed loop, preemption).
struct ReplanRequest {
  std::string vehicle_id;
  std::uint64_t request_id = 0;           ///< fresh id, see Executor::IsReplanId
  std::uint64_t replaces_request_id = 0;  ///< the operator request it serves
  core::Target target;
  core::Manoeuvre manoeuvre = core::Manoeuvre::kPoint;  ///< the operator request's
  /// Simulation time from the latest telemetry to the plan's start that the executor asks of
  /// the planner: its measured re-plan latency (LeadEstimator), at least replan_lead_time.
  double planning_lead_time = 0.0;
  /// Plan for this vehicle (identified in flight) instead of the fleet file's.
  std::optional<core::VehicleEstimate> vehicle;
};

/// A status the planner published (source planner).
struct PlannerStatus {
  std::string vehicle_id;
  std::uint64_t request_id = 0;
  std::uint64_t admission_seq = 0;
  std::uint64_t superseded_by = 0;
  lifecycle::State state = lifecycle::State::kReceived;
  std::string reason;
};

/// What one input produced: messages to publish, in order.
struct Outputs {
  std::vector<Command> commands;
  std::vector<StatusUpdate> statuses;
  std::vector<ReplanRequest> replans;
  /// Appends `other`'s messages after this one's.
  void Append(Outputs other);
};

/// The lead a command needs, measured (docs/TIMING.md): each observation is the simulation
/// time a command's way used up, from the telemetry sample it was made from to its arrival at
/// the plant (the plant reports its simulation time on receipt, so only the plant's clock is
/// read). The lead is kSafetyFactor times the largest of the last kWindow observations, never
/// below the configured floor nor above the ceiling. A spike raises the lead at once; it
/// leaves the window after kWindow commands.
class LeadEstimator {
 public:
  static constexpr int kWindow = 16;
  static constexpr double kSafetyFactor = 1.5;
  LeadEstimator(double floor, double ceiling) : floor_(floor), ceiling_(ceiling) {}
  /// `used`: simulation time the command's way used; ignored unless finite and >= 0.
  void Observe(double used);
  /// The lead to give the next command, time unit.
  double Lead() const;
  /// Observations kept (<= kWindow).
  std::size_t size() const { return recent_.size(); }

 private:
  double floor_;
  double ceiling_;
  std::deque<double> recent_;
};

/// Tuning of the executor. Every field has a default and a trade-off.
struct ExecutorOptions {
  /// Simulation time between the latest telemetry and the first torque of a schedule that
  /// may start whenever (from rest), at least: the lead actually given is the measured one
  /// (LeadEstimator) when that is larger. Larger wastes time before the manoeuvre.
  double lead_time = 0.2;
  /// The least lead a re-plan asks of the planner (RetargetRequest.planning_lead_time): it
  /// covers the telemetry's age, the solve and the schedule's and command's transit. The
  /// measured re-plan latency raises it. Keep it >= the planner's planning_lead_time.
  double replan_lead_time = 0.3;
  /// Ceiling of both measured leads, time unit: latencies beyond it are not chased.
  double max_lead_time = 5.0;
  /// Re-plan when a measured joint angle strays this far from the prediction, rad. Smaller
  /// re-plans more often (each costs one solve and a lead time); larger ends less accurately.
  double drift_angle_tolerance_rad = 1e-3;
  /// Re-plan when a measured joint rate strays this far from the prediction, rad/time.
  double drift_rate_tolerance = 1e-2;
  /// Re-plans allowed per operator request before the request is aborted.
  int max_replans = 8;
  /// What an abort does to a vehicle mid-manoeuvre. kFinishSegments (the default) commands
  /// nothing: the plant runs the time-tagged segments it was last sent to their end, which
  /// brings the vehicle to rest near the target open loop, and then applies zero torque by
  /// itself, so the state it ends in does not depend on a link that may be down. kZeroTorque
  /// sends a hold: the torque stops at once and the vehicle coasts at the rates it has.
  /// kBrake (the default): where the vehicle still moves and the abort leaves the planner and
  /// the vehicle's telemetry usable (re-plan limit reached, command refused), the executor asks
  /// the planner for the minimum-time stop (a re-plan of the aborted request with manoeuvre
  /// kStop) and flies it; until its command, and for every other abort, as kFinishSegments.
  /// The brake has no lifecycle of its own: the aborted request's final state says it was
  /// asked for, and the telemetry shows it.
  enum class AbortAction { kFinishSegments, kZeroTorque, kBrake };
  AbortAction abort_action = AbortAction::kBrake;
  /// What the executor assumes of the telemetry's noise: the standard deviation of each
  /// measured joint angle (rad) and rate (rad/time). The drift tolerances are raised to at
  /// least 5 sqrt(2) sigma (no re-plan storm on noise alone), the completion tolerances to
  /// 3 sqrt(2) sigma (pointing) and 3 sigma (rates), and a predicted miss must exceed the
  /// noise of its prediction 5 times. 0: noise-free telemetry.
  double telemetry_angle_noise_std_rad = 0.0;
  double telemetry_rate_noise_std = 0.0;
  /// Completed when |pointing error| and both joint rates are below these after the last torque.
  double completion_pointing_tolerance_rad = 1e-4;
  double completion_rate_tolerance = 1e-4;
  /// Simulation time allowed after the last torque for telemetry to show rest and alignment
  /// before re-planning (or aborting when no re-plans are left).
  double settle_time = 0.05;
  /// Identify the vehicle in flight (core::InertiaIdentifier) and re-plan for the identified
  /// vehicle once a confident estimate differs from the plan's: every parameter's relative
  /// standard deviation below identification_max_relative_std, and some parameter different
  /// by more than identification_min_relative_change (and 3 standard deviations). Drift
  /// re-plans also carry the latest confident estimate, and the prediction follows the
  /// vehicle the plan was made for. With an estimate, the executor also re-plans when the
  /// latest command, flown from the measured state by the identified vehicle, is predicted to
  /// end outside half the completion tolerances (while a re-plan can still take over). A
  /// driven joint whose motion shows under a quarter of the torque commanded
  /// (core::InertiaIdentifier::UnresponsiveJoint) aborts the request with that reason.
  bool identification = true;
  double identification_max_relative_std = 2e-3;
  double identification_min_relative_change = 5e-3;
  /// While identifying (no confident estimate yet), a drift re-plan waits until the drift
  /// exceeds this many times drift_angle_tolerance_rad / drift_rate_tolerance. 1 = never waits.
  double identification_drift_allowance = 10.0;
  /// Wall seconds without telemetry from an executing vehicle before aborting when no plant is
  /// on the bus (no telemetry writer matched: its DDS lease expired or it left). Set to about
  /// three telemetry periods: shorter aborts on jitter, longer leaves a dead plant unnoticed.
  double telemetry_timeout_s = 0.125;
  /// Wall seconds without telemetry before aborting while the plant is still on the bus (a
  /// slow plant host or a lossy link: the plant runs the time-tagged segments it has, so the
  /// wait costs only observation). A SIGKILLed plant stays on the bus until its DDS lease (4 s)
  /// expires, so this is also how soon its death is reported: a slow plant and a dead one look
  /// the same until then. 0.5 s: 2x the longest silence of a CPU-starved plant seen here (0.24 s).
  double telemetry_lost_timeout_s = 0.5;
  /// Wall seconds to wait for a re-plan before aborting.
  double replan_timeout_s = 5.0;
  /// Wall seconds a schedule may wait for the vehicle's first telemetry (a plant that has
  /// just started, not yet discovered) before the request is aborted.
  double first_telemetry_timeout_s = 5.0;
  /// RK4 step of the predicted trajectory, time unit (core::Propagate).
  double prediction_step = 1e-3;
  /// Wall seconds a request the planner reported planned may wait for its schedule before
  /// it is aborted (a schedule lost with a crashed planner).
  double schedule_timeout_s = 5.0;
  /// Finished requests remembered per vehicle (repeats, retransmissions, the journal). Must
  /// exceed the schedule topic's durable depth (8).
  int records_per_vehicle = 64;

  /// True when every field is in range; otherwise false with a message naming the field.
  bool IsValid(std::string* error) const;
};

/// Executes schedules for a fleet. Not thread-safe: the node calls it from one thread.
class Executor {
 public:
  /// `vehicles` maps vehicle id to its dynamics (the planner's model). `journal` may be
  /// null (nothing survives a crash: tests only). Throws std::invalid_argument when the
  /// options are invalid.
  Executor(std::map<std::string, core::Vehicle> vehicles, ExecutorOptions options,
           journal::Journal* journal = nullptr);

  /// Replays the journal after a restart: finished requests are remembered (and their final
  /// states published again, a crash may have lost them between journal and wire), and a
  /// manoeuvre that was in flight is adopted: followed from its last command, re-planned or
  /// completed as if nothing had happened. Call once, before any other input.
  Outputs Recover(double wall_time);

  /// Raises the vehicle's newest known admission (a RECEIVED status or a schedule seen in
  /// the same batch), before the batch is processed: so that a batch holding an older and a
  /// newer schedule never starts the older one.
  void NoteAdmission(const std::string& vehicle_id, std::uint64_t admission_seq, std::uint64_t request_id);

  /// A status of the planner: "received" of a newer operator request preempts the running
  /// one (the old torques run on until the new schedule takes over); "planned" hands a
  /// request over (closed at once if superseded, else awaited); a failure of the pending
  /// re-plan is asked again within max_replans (a superseded re-plan preempts).
  Outputs OnPlannerStatus(const PlannerStatus& status, double wall_time);

  /// A schedule from the planner: executes it (operator request) or continues with it
  /// (re-plan); closes it when superseded; answers a repeat of a finished one with its
  /// final state again.
  Outputs OnSchedule(const Schedule& schedule, double wall_time);

  /// The plant refused a command: aborts the request it served, with the plant's reason.
  /// A command that only arrived too late (`late`: its start time had passed at the plant,
  /// a slow host or link, not a malformed command) is re-planned from the current state
  /// instead, within max_replans.
  /// `plant_sim_time`: the plant's simulation time when it handled the command (0: unknown).
  /// A late command that started a plan from rest is sent again with the larger lead
  /// measured (the vehicle is still at rest: nothing of it was applied), within max_replans.
  Outputs OnPlantRefusal(const std::string& vehicle_id, std::uint64_t command_id, const std::string& reason,
                         double wall_time, bool late = false, double plant_sim_time = 0.0);
  /// The plant accepted a command at its simulation time `plant_sim_time`: measures the lead
  /// the command used (nothing else changes).
  void OnPlantAcceptance(const std::string& vehicle_id, std::uint64_t command_id, double plant_sim_time);
  /// Whether a plant is on the bus (the telemetry reader has a matched writer); see
  /// telemetry_lost_timeout_s.
  void SetPlantPresent(bool present) { plant_present_ = present; }
  /// The leads the next commands get, time unit (measured, within the configured bounds).
  double StartLead() const { return start_lead_.Lead(); }
  double ReplanLead() const { return replan_lead_.Lead(); }

  /// A telemetry sample: drift check, re-plan, completion.
  Outputs OnTelemetry(const TelemetrySample& sample, double wall_time);

  /// Periodic check of deadlines (telemetry lost, re-plan overdue). Call a few times per
  /// telemetry period.
  Outputs Tick(double wall_time);

  /// Ids the executor gives its own re-plan requests have the top bit set.
  static bool IsReplanId(std::uint64_t request_id) { return lifecycle::IsReplanId(request_id); }

  /// True while the vehicle has a request in execution.
  bool IsExecuting(const std::string& vehicle_id) const;
  /// The operator request the vehicle is executing (0: none).
  std::uint64_t ExecutingRequest(const std::string& vehicle_id) const;
  /// Finished requests remembered (all vehicles), for tests and the soak benchmark.
  std::size_t RecordCount() const;

 private:
  struct Execution {
    std::uint64_t request_id = 0;        // operator request served
    std::uint64_t seq = 0;               // its admission sequence
    core::Target target;
    core::Manoeuvre manoeuvre = core::Manoeuvre::kPoint;  // kStop: done at rest, angles free
    // Sim time from which the torques the plant applies are this execution's (identification
    // uses no sample before it): -inf from rest, the first segment's start from the current state.
    double torques_known_from = -std::numeric_limits<double>::infinity();
    double planned_time = 0.0;           // t_f of the first plan
    double first_torque_time = -1.0;     // sim time the first command started
    std::uint64_t command_id = 0;        // latest command sent
    std::vector<core::TorqueSegment> segments;  // latest command, sim time
    double command_end_time = 0.0;       // end of the latest command's last segment
    core::State predicted_state = core::State::Zero();  // prediction at predicted_time
    double predicted_time = 0.0;
    bool anchored = false;               // prediction re-based on the first sample of this plan
    double anchored_at = 0.0;            // sim time of that sample
    std::uint32_t replans = 0;
    std::optional<std::uint64_t> pending_replan;  // re-plan id awaited
    double pending_since_wall = 0.0;
    double last_telemetry_wall = 0.0;
    // false for a manoeuvre adopted after a restart until this incarnation hears the vehicle:
    // until then its silence is judged by first_telemetry_timeout_s (discovery of the plant,
    // slow under load), not by the telemetry-loss limits.
    bool heard = true;
    double last_pointing_error = 0.0;
    std::optional<Schedule> awaiting_telemetry;  // schedule held until the vehicle's first telemetry
    double awaiting_since_wall = 0.0;
    // The latest command's timing, to measure its lead when the plant reports on it.
    double command_made_from = 0.0;      // sim time of the telemetry it was made from
    bool command_is_replan = false;      // its start was set by the planner (re-plan)
    std::optional<Schedule> from_rest;   // a from-rest schedule whose first command is unconfirmed
    double pending_replan_lead = 0.0;    // lead the pending re-plan asked for
    double replan_made_from = 0.0;       // sim time of the telemetry when it was asked
    // The command a re-plan's command replaced, and the prediction that followed it: what the
    // plant flies on when the re-plan's command is refused as late.
    struct Flown {
      std::vector<core::TorqueSegment> segments;
      double command_end_time = 0.0;
      core::State predicted_state = core::State::Zero();
      double predicted_time = 0.0;
      bool anchored = false;
      double anchored_at = 0.0;
    };
    std::optional<Flown> replaced;
    bool restoring = false;              // the latest command repeats the torques the plant flies
    // The plant accepted the latest command: only then is a stray from its prediction a drift
    // (a command on its way, or one refused as late, has not moved the vehicle).
    bool confirmed = false;
    // Identification in flight. `applied` holds the torques the plant is known to fly (sim
    // time): the commands it accepted, each from its first start on; windows are added only
    // while the latest command sent is the one `applied` last took in (applied_command).
    std::optional<core::InertiaIdentifier> identifier;
    std::vector<core::TorqueSegment> applied;
    std::uint64_t applied_command = 0;
    std::optional<core::VehicleEstimate> estimate;  // latest confident estimate
    std::optional<core::Vehicle> planned_for;       // the current plan's vehicle, when not the fleet's
    double miss_checked_at = -1e300;                // sim time of the last predicted-miss check
    bool pending_is_refinement = false;  // the pending re-plan was asked for a predicted miss
    bool refinement_refused = false;     // a refinement of the latest command ended later: no more
  };
  // Recent commands' timing, for the lead they used whenever the plant reports on them (a
  // report may come after the next command was sent).
  struct SentCommand {
    std::uint64_t command_id = 0;
    double made_from = 0.0;   // sim time of the telemetry it was made from
    bool is_replan = false;   // its start was set by the planner
  };
  struct VehicleTrack {
    core::Vehicle vehicle;
    std::optional<TelemetrySample> latest;
    double latest_wall = 0.0;
    std::optional<Execution> execution;
    std::uint64_t next_command_id = 1;
    std::uint64_t newest_seq = 0;            // newest admission seen
    std::uint64_t newest_request_id = 0;
    std::map<std::uint64_t, StatusUpdate> finished;  // final state of each finished request
    std::deque<std::uint64_t> finished_order;        // oldest first, bounded
    std::map<std::uint64_t, std::pair<std::uint64_t, double>> awaiting_schedule;  // id -> (seq, since)
    std::deque<SentCommand> sent;  // the last few commands, newest last
    // A brake asked for after an abort (AbortAction::kBrake), until its schedule arrives.
    struct Brake {
      std::uint64_t replan_id = 0;         // the stop's re-plan id
      std::uint64_t aborted_request_id = 0;
      std::uint64_t seq = 0;               // the aborted request's admission
      double asked_wall = 0.0;
    };
    std::optional<Brake> brake;
  };
  // Notes a command's timing (bounded per vehicle) and measures the lead a reported one used.
  void NoteSent(VehicleTrack& track, std::uint64_t command_id, double made_from, bool is_replan);
  void MeasureLead(const VehicleTrack& track, std::uint64_t command_id, double plant_sim_time);

  Outputs Start(VehicleTrack& track, const Schedule& schedule, double wall_time);
  Outputs FollowTelemetry(const TelemetrySample& sample, double wall_time);
  Outputs FollowPlannerStatus(const PlannerStatus& status, double wall_time);
  // Ends a request: remembers and journals its final state, clears the execution if it
  // was the one executing. The only way a final state is made.
  StatusUpdate Finish(const std::string& vehicle_id, VehicleTrack& track, StatusUpdate final_status);
  // Ends a request older than the newest admission of its vehicle before it flew: aborted,
  // superseded_by the newest.
  StatusUpdate NotFlown(const std::string& vehicle_id, VehicleTrack& track, std::uint64_t request_id,
                        std::uint64_t admission_seq, double planned_time);
  Outputs Preempt(const std::string& vehicle_id, VehicleTrack& track, std::uint64_t by_request_id);
  void JournalExecution(const std::string& vehicle_id, const VehicleTrack& track);
  void JournalOwnership(const std::string& vehicle_id, std::uint64_t request_id, std::uint64_t seq);
  void SyncJournal();
  std::uint64_t NextReplanId();
  Outputs Continue(VehicleTrack& track, const Schedule& schedule, double wall_time);
  // Ends the execution (aborted, with reason). may_brake: the abort leaves the planner and the
  // telemetry usable, so AbortAction::kBrake asks for a stop (see ExecutorOptions).
  Outputs Abort(const std::string& vehicle_id, VehicleTrack& track, const std::string& reason, bool may_brake = false,
                double wall_time = 0.0);
  // Flies the stop a brake asked for, unless a newer request took the vehicle meanwhile or
  // the stop came too late or is not flyable (then the plant finishes what it has).
  Outputs FlyBrake(VehicleTrack& track, const Schedule& schedule);
  Outputs RequestReplan(const std::string& vehicle_id, VehicleTrack& track, const std::string& why,
                        double wall_time);
  // Adds the sample to the execution's identifier when the torques since the previous one are
  // known; true when a confident estimate now asks for a re-plan for the identified vehicle.
  bool Identify(const VehicleTrack& track, Execution& e, const TelemetrySample& sample);
  // With a confident estimate, a few times per time unit while a re-plan can still take over:
  // the state the latest command ends in under the identified vehicle, propagated from the
  // sample. Why to re-plan when it misses the completion tolerances by more than half.
  std::optional<std::string> PredictedMiss(const VehicleTrack& track, Execution& e, const TelemetrySample& sample);
  // The identified vehicle, when a confident estimate differs from the fleet file's by more
  // than 3 of its standard deviations and by more than identification_min_relative_change;
  // nullopt otherwise (plan and predict with the model).
  std::optional<core::Vehicle> Identified(const VehicleTrack& track, const Execution& e) const;
  // The configured tolerances, raised to what the telemetry noise allows.
  double DriftAngleTolerance(double since_anchor) const;  // time since the prediction's anchor
  double DriftRateTolerance() const;
  // The vehicle is at rest where `schedule` begins (both at rest, angles within the drift
  // tolerance): a schedule that arrives after its start time can start later unchanged.
  bool AtRestAtItsStart(const TelemetrySample& now, const Schedule& schedule) const;
  double CompletionPointingTolerance() const;
  double CompletionRateTolerance() const;
  // The pointing error at x of the execution's target; 0 for a stop (it has none).
  static double PointingErrorOf(const Execution& e, const core::State& x);
  StatusUpdate MakeStatus(const std::string& vehicle_id, const Execution& e, RequestState state,
                          std::string reason) const;
  // Builds the command that executes `schedule` from `start_sim_time` and makes it the
  // one the track's execution follows (prediction restarted from the plan's initial state).
  Command MakeCommand(const std::string& vehicle_id, VehicleTrack& track, const Schedule& schedule,
                      double start_sim_time);

  std::map<std::string, VehicleTrack> tracks_;
  ExecutorOptions options_;
  journal::Journal* journal_;
  bool dirty_ = false;
  std::uint64_t journal_appends_ = 0;
  std::uint64_t incarnation_ = 0;     // counts restarts (journal), part of every re-plan id
  std::uint64_t next_replan_serial_ = 1;
  LeadEstimator start_lead_;
  LeadEstimator replan_lead_;
  bool plant_present_ = true;
};

}  // namespace retarget::executor
