// The planner process's request handling, with no DDS and no threads in it (docs/PROTOCOL.md):
// admission (validation, duplicates, the per-vehicle admission sequence, the journal),
// per-vehicle ordering of the work (only the newest request of a vehicle is solved; a
// superseded one is closed with a reason), the initial state of each plan (from rest, or
// predicted from the latest telemetry under the last command), the call to the planner
// library, the hand-over of planned requests to the executor, and bounded memory.
//
// The DDS node (planner_node.hpp) feeds it and publishes the Publications it returns, in
// order; worker threads call TakeJob / Solve / Finish. The simulation test
// (tests/simulation/) drives it the same way, single-threaded, with a MemoryJournal.
#pragma once

#include "retarget/common/config.hpp"
#include "retarget/common/journal.hpp"
#include "retarget/common/lifecycle.hpp"
#include "retarget/core/propagate.hpp"
#include "retarget/planner/planner.hpp"

#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace retarget::planner_node {

/// A retarget request as the service sees it (msg::RetargetRequest without DDS).
struct Request {
  std::string vehicle_id;
  std::uint64_t request_id = 0;
  double target_angle_rad = 0.0;
  double target_distance = 100.0;
  bool from_current_state = false;   ///< else from rest at the current angles
  /// kStop (`retarget stop`): brake to rest in minimum time, angles free; the target is
  /// ignored (neither validated nor compared for duplicate ids).
  core::Manoeuvre manoeuvre = core::Manoeuvre::kPoint;
  std::uint64_t replaces_request_id = 0;  ///< != 0: the executor's re-plan of that operator request
  /// From the current state: the lead the sender asks for (its measured latency), time unit;
  /// the plan starts max(this, ServiceOptions::planning_lead_time) after the latest telemetry.
  /// Not journaled: a request recovered after a restart is planned with the planner's own.
  double planning_lead_time = 0.0;
  double stamp_s = 0.0;              ///< sender's wall clock (latency measurement only)
  /// The vehicle the executor identified in flight (RetargetRequest.vehicle): planned for, and
  /// the lead propagated with, instead of the fleet file's mass properties and torque limits
  /// (the model stays the fleet file's). Not journaled: a request recovered after a restart is
  /// planned for the fleet file's vehicle, and the executor's drift check re-plans if need be.
  struct Parameters {
    core::MassProperties mass;
    double torque_limit_1 = 1.0;
    double torque_limit_2 = 1.0;
  };
  std::optional<Parameters> vehicle;
  /// Set by the node when the received sample failed the reader's validation (bounds.hpp):
  /// the request is rejected with it at admission, before anything else is looked at.
  std::string invalid_reason;
};

/// The planner's answer to one solved request.
struct Answer {
  enum class Kind { kRejected, kPlanned, kPlanFailed };
  Kind kind = Kind::kRejected;
  std::string reason;
  /// The initial state the plan starts from, and the simulation time it stands for
  /// (< 0: a plan from rest that may start whenever the executor likes).
  core::State initial_state = core::State::Zero();
  double plan_start_sim_time = -1.0;
  std::shared_ptr<const planner::PlanSummary> summary;  ///< null when rejected
};

/// One message to publish: a status, preceded by a schedule when `schedule` is set.
struct Publication {
  Request request;
  std::uint64_t admission_seq = 0;     ///< 0: not admitted (rejected at admission)
  lifecycle::State state = lifecycle::State::kReceived;
  std::string reason;
  double planned_time = 0.0;
  std::uint64_t superseded_by = 0;     ///< kAborted by a newer request: its id
  std::shared_ptr<const Answer> schedule;  ///< publish this TorqueSchedule first
  bool with_status = true;             ///< false: the schedule alone (a retransmission)
};

/// A solve to run: call Solve(job) off the lock, then Finish(job, answer).
struct Job {
  Request request;
  std::uint64_t admission_seq = 0;
};

/// Tuning of the service.
struct ServiceOptions {
  /// Simulation time between the latest telemetry and the start of a plan from the current
  /// state. Must cover the telemetry age, the solve and the schedule's transit, in
  /// simulation time (so scale it with the plant's real-time factor). Larger wastes time.
  double planning_lead_time = 0.3;
  /// A "from rest" request is refused when a joint rate exceeds this (rad/time).
  double rest_rate_tolerance = 1e-3;
  /// Requests remembered per vehicle (for duplicates, repeats and the journal) beyond the
  /// ones still in progress; older settled ones are forgotten. Must exceed the number of
  /// writers that may still replay a durable request of the same vehicle (docs/PROTOCOL.md).
  int records_per_vehicle = 64;
  /// Seconds (the caller's clock, Tick) between re-publications of a schedule the executor
  /// has not acknowledged yet.
  double retransmit_interval_s = 1.0;
  /// Scale-out (docs/PROTOCOL.md, "Several planners"): this planner's name among the planners
  /// of the domain (1..64 printable characters, unique). Alone (no other planner heard),
  /// the service behaves as a single planner.
  std::string planner_id = "planner";
  /// Seconds (the caller's clock) after which a planner not heard from (ObservePresence) is
  /// taken as dead and its vehicles are taken over.
  double member_lease_s = 2.0;
  /// Seconds a planner that gains a vehicle waits after the membership change before it
  /// serves it (the previous owner's last publications arrive meanwhile).
  double takeover_delay_s = 2.0;
  /// Checks every field; false with the field named in *error.
  bool IsValid(std::string* error) const;
};

/// Thread-safe (one mutex); Solve runs without it.
class PlannerService {
 public:
  /// `journal` may be null (nothing survives a crash: tests only). Throws
  /// std::invalid_argument when the options are invalid.
  PlannerService(config::Fleet fleet, planner::PlannerOptions planner_options, ServiceOptions options,
                 journal::Journal* journal);

  /// Replays the journal: the admission sequences, every remembered request, the queue of
  /// unanswered ones (the newest per vehicle is queued again, older ones are closed as
  /// superseded). Returns what to publish at once: every remembered final state again (a
  /// crash may have lost it between journal and wire) and the closures. Call once, first.
  std::vector<Publication> Recover();

  /// A status or schedule seen on the bus before serving (e.g. the executor's durable
  /// reports): admission sequences continue above `seq` for that vehicle, so a planner whose
  /// journal was lost never reuses an order the executor has seen.
  void ObserveAdmissionFloor(const std::string& vehicle_id, std::uint64_t seq);
  /// Latest telemetry of a vehicle (simulation time, measured state).
  void ObserveTelemetry(const std::string& vehicle_id, double sim_time, const core::State& state);
  /// Latest torque command sent to a vehicle (segments in simulation time; hold = none).
  void ObserveCommand(const std::string& vehicle_id, bool hold, std::vector<core::TorqueSegment> segments);
  /// An executor status about an operator request: the executor has its schedule (the
  /// hand-over is acknowledged; the schedule is no longer re-sent).
  void ObserveExecutorStatus(const std::string& vehicle_id, std::uint64_t request_id);

  // ---- several planners (docs/PROTOCOL.md, "Several planners") --------------------------
  /// The owner of a vehicle among `members`: the highest rendezvous hash of (planner id,
  /// vehicle id) (FNV-1a 64, the same on every host); empty when `members` is empty.
  static std::string OwnerOf(const std::vector<std::string>& members, const std::string& vehicle_id);
  /// A presence sample of planner `planner_id` (incarnation `nonce`) arrived at `now_s` (the
  /// caller's clock). False when it names this planner with another nonce: two planners run
  /// with one id, and this one must stop (fail-stop) rather than serve vehicles twice.
  /// `leaving`: the planner said goodbye (a clean stop): gone at once, without the lease.
  bool ObservePresence(const std::string& planner_id, std::uint64_t nonce, double now_s, bool leaving = false);
  /// This planner's own incarnation nonce (what its presence samples carry).
  void SetNonce(std::uint64_t nonce);
  /// A planner's status seen on the bus (any planner's, this one's too): what the owner
  /// did, which a planner that takes the vehicle over continues from.
  struct BusStatus {
    std::string vehicle_id;
    std::uint64_t request_id = 0;
    std::uint64_t admission_seq = 0;
    lifecycle::State state = lifecycle::State::kReceived;
    std::string reason;
    std::uint64_t superseded_by = 0;
    double planned_time = 0.0;
  };
  void ObservePlannerStatus(const BusStatus& status);
  /// The live planners (this one included), sorted.
  std::vector<std::string> Members() const;
  /// True when this planner admits requests of the vehicle now.
  bool Serves(const std::string& vehicle_id) const;

  /// Admits a batch of requests: validation, duplicates, admission sequence, journal (one
  /// sync for the batch, before anything is acknowledged). Never throws except when the
  /// journal cannot be written (std::runtime_error: the planner must stop, fail-stop).
  std::vector<Publication> Admit(const std::vector<Request>& requests);
  /// The next solve: the oldest queued request of a vehicle with no solve in progress.
  std::optional<Job> TakeJob();
  /// Builds the planning problem (initial state from telemetry) and solves it. Never throws.
  /// Reads the latest observations; changes nothing.
  Answer Solve(const Job& job);
  /// Records the answer and says what to publish: the schedule and "planned", or a final
  /// state; "aborted, superseded" when a newer request of the vehicle was admitted meanwhile.
  std::vector<Publication> Finish(const Job& job, const Answer& answer);
  /// Periodic work on the caller's clock (seconds, any epoch): re-sends schedules the
  /// executor has not acknowledged, queues again those a restart lost; with several
  /// planners, expires members not heard from within member_lease_s and takes over the
  /// vehicles this planner gains (after takeover_delay_s). Call it once before Recover().
  std::vector<Publication> Tick(double now_s);

  /// Requests remembered (all vehicles), for tests and the soak benchmark.
  std::size_t RecordCount() const;
  /// True while a request is queued or being solved.
  bool HasWork() const;
  const config::Fleet& fleet() const { return fleet_; }

 private:
  using Key = std::pair<std::string, std::uint64_t>;
  enum class Phase { kQueued, kSolving, kHandedOver, kFinal };
  struct Record {
    Request request;
    std::uint64_t seq = 0;
    Phase phase = Phase::kQueued;
    lifecycle::State final_state = lifecycle::State::kAborted;
    std::string reason;
    double planned_time = 0.0;
    std::uint64_t superseded_by = 0;
    bool acknowledged = false;            // handed over and seen by the executor
    bool elsewhere = false;               // kFinal: ended by another planner, final not known here
    bool resend_needed = false;           // handed over before a restart: no schedule held
    std::shared_ptr<const Answer> answer; // held while handed over and unacknowledged
    bool sent = false;                    // published at least once (sent_at valid)
    double sent_at = 0.0;
  };
  struct VehicleQueue {
    std::uint64_t latest_seq = 0;         // admission sequence of the newest operator request
    std::uint64_t latest_request_id = 0;
    std::optional<std::uint64_t> pending; // queued request id (at most one per vehicle)
    std::uint64_t pending_order = 0;      // global admission counter of the pending one
    bool solving = false;
    std::deque<std::uint64_t> order;      // remembered request ids, oldest first
  };
  // What the bus said about one request (any planner's status, the executor's).
  struct BusRecord {
    std::uint64_t seq = 0;
    bool received = false;
    bool planned = false;
    bool executor = false;
    bool final = false;
    lifecycle::State final_state = lifecycle::State::kAborted;
    std::string reason;
    std::uint64_t superseded_by = 0;
    double planned_time = 0.0;
  };
  struct BusVehicle {
    std::map<std::uint64_t, BusRecord> requests;
    std::deque<std::uint64_t> order;      // oldest first, for the bound
    std::uint64_t max_seq = 0;
    std::uint64_t max_seq_request_id = 0;
  };
  // A vehicle this planner gained and does not serve yet.
  struct PendingTakeover {
    double since = 0.0;
    std::string previous_owner;           // empty: nobody owned it before
  };
  struct Observation {
    std::optional<double> sim_time;
    core::State state = core::State::Zero();
    std::vector<core::TorqueSegment> segments;
  };

  static bool SameContent(const Request& a, const Request& b);
  static std::string AdmissionLine(const Record& r);
  std::optional<Publication> AdmitOne(const Request& request);
  Publication Final(Record& record, lifecycle::State state, std::string reason, std::uint64_t superseded_by = 0);
  Publication Republish(const Record& record) const;
  void Queue(VehicleQueue& queue, Record& record, std::vector<Publication>& out);
  void Remember(VehicleQueue& queue, std::uint64_t request_id);
  void Prune(VehicleQueue& queue, const std::string& vehicle_id);
  void JournalRecord(const Record& record);
  void JournalFinal(const Record& record);
  void CompactIfNeeded();
  void SyncJournal();
  bool ServesLocked(const std::string& vehicle_id) const;
  void UpdateMembership(double now_s, std::vector<Publication>& out);
  bool DrainedOnBus(const std::string& vehicle_id) const;
  void TakeOver(const std::string& vehicle_id, std::vector<Publication>& out);
  BusRecord& Bus(const std::string& vehicle_id, std::uint64_t request_id);

  config::Fleet fleet_;
  ServiceOptions options_;
  planner::Planner planner_;
  journal::Journal* journal_;
  mutable std::mutex mutex_;
  std::map<std::string, Observation> observations_;
  std::map<std::string, VehicleQueue> queues_;
  std::map<Key, Record> records_;
  std::uint64_t admission_counter_ = 0;
  std::uint64_t journal_appends_ = 0;
  double now_s_ = 0.0;
  bool dirty_ = false;
  bool recovered_ = false;                // Recover() has run
  std::vector<Publication> pending_closures_;  // closures made while admitting one request
  // Several planners: the planners heard from (id -> last heard, caller's clock), the
  // members the ownership was last computed over, vehicles gained but not served yet,
  // requests of vehicles not served (kept for a takeover), and what the bus said.
  std::uint64_t nonce_ = 0;
  std::map<std::string, double> heard_;
  std::vector<std::string> members_;
  bool members_known_ = false;            // Tick has computed the membership once
  std::map<std::string, PendingTakeover> takeovers_;
  std::map<std::string, std::deque<Request>> shadow_;
  std::map<std::string, BusVehicle> bus_;
};

}  // namespace retarget::planner_node
