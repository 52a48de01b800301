// Deterministic simulation test of the request lifecycle (issue 7, docs/PROTOCOL.md), in the
// spirit of FoundationDB's simulation testing and Jepsen's checkers.
//
// The DDS-free cores the processes run (planner_node::PlannerService, executor::Executor)
// and a fake plant per vehicle (core::Propagate of the latest accepted command, zero torque
// otherwise) are driven, single-threaded, by one seeded PRNG:
//   - operator clients send requests with unique ids at random times, single and in bursts,
//     from rest and from the current state, a few invalid ones; some clients are long-lived
//     writers, others exit soon after sending (their durable samples die with them);
//   - a simulated network delivers every message after a random delay: per writer in order
//     (DDS reliable) or fully reordered, depending on the seed; reliable messages are
//     sometimes duplicated, telemetry (best effort) is sometimes dropped; a reader keeps the
//     last N samples per vehicle (KEEP_LAST of config/dds_profiles.xml);
//   - every component crashes at random points (between two inputs, inside a journal sync,
//     or half-way through publishing its outputs) and restarts: a restarted component first
//     receives the durable history (TRANSIENT_LOCAL, depth 8 for requests and schedules, 16
//     for statuses, 1 for commands) of every live writer, waits its settle time, Recover()s
//     and serves; messages to a crashed component are lost, and so are some of those its
//     writers had in flight; only one component is down at a time;
//   - every component reads its own clock (simulation time plus an offset of up to +-600 s,
//     drawn again at every restart), so nothing may depend on clocks agreeing.
// The planner's workers and the executor's loop are modelled as in planner_node.cpp and
// executor_node.cpp: TakeJob / Solve / Finish with a random solve duration, and one loop
// iteration that takes all telemetry, then Process()es schedules and statuses (every
// admission of the batch noted first), then Ticks.
//
// Checkers, on every message published and after every step:
//   1. no request (vehicle, id) ever has two different final states (state and reason)
//      published; the identical final may be published again (republication after a
//      restart); no "executing" after a final; one admission sequence per request, never
//      two requests with the same one;
//   2. per vehicle, the executor never sends a torque command for request k after it has been
//      delivered a RECEIVED or a schedule of a newer admission of that vehicle (in an earlier
//      batch, in the same batch, or before a restart), nor one for a request whose final
//      state was published (zero-torque holds only stop a vehicle and are not counted);
//   3. newest wins and everything ends: a request is only ever superseded or preempted by a
//      newer admission; after a quiet period (no crashes, no new requests, bounded in
//      simulation time) every request the planner admitted (RECEIVED, or a later status or
//      schedule carrying its admission when a crash took the RECEIVED) has exactly one final
//      state, with a reason; each vehicle's last command serves its newest admitted request
//      unless that one ended otherwise; a completed newest request left the vehicle on target;
//   4. memory: PlannerService::RecordCount() <= vehicles x (records_per_vehicle + 3) + the
//      handed-over requests not acknowledged yet (loosened to the journal's compaction bound
//      right after a restart), Executor::RecordCount() <= vehicles x records_per_vehicle +
//      the requests reported planned within schedule_timeout_s.
// On a failure the seed, a diagnosis and the event trace are printed (the run is replayed
// with tracing): RETARGET_SIM_SEED=<seed> RETARGET_SIM_TRACE=1 replays one seed with its trace.
//
// What it found in the cores, by the diagnosis letter of the failure message (all fixed in
// the commit after b3d3c9d: A the executor journals each request it takes over (O) and
// closes one never commanded after a restart; B finals re-published in the order they were
// made; C a re-plan of a superseded request is never flown; D a failed re-solve of a lost
// hand-over is retried every retransmit interval; F the newest admission is journaled (Q);
// H superseded closures say the same thing however often they are made; I a re-plan of a
// forgotten request is ignored; J no second re-plan while one is pending, and a re-plan
// superseded by another re-plan is not a preemption; sent_at has a flag):
//   A  Executor::Start reports a request "executing" (which acknowledges the hand-over to the
//      planner) before it has sent a command for it (schedule arrived late or vehicle not at
//      the plan's initial state: re-plan; no telemetry yet: waiting), without journaling the
//      execution; an executor crash then forgets the request and no one ever ends it.
//   B  PlannerService::Recover republishes the last 8 finals per vehicle in admission order;
//      a final journaled just before a crash (e.g. a request superseded while being solved for
//      long, after many newer ones were admitted and closed) is not among them: never published.
//   C  Executor::OnSchedule continues a re-plan's schedule without looking at the vehicle's
//      newest admission: in a batch with a newer RECEIVED it sends the superseded request's
//      re-plan command, then preempts it.
//   D  (seen with settle times below the nodes' defaults) a handed-over request whose schedule
//      a planner crash lost, re-solved after the restart without success, is reported planned
//      without a schedule and never re-sent; only the executor's in-memory schedule timeout
//      would end it, and an executor restart forgets that.
//   F  The executor's newest admission per vehicle is not journaled: after a restart whose
//      durable history arrives late (slow discovery) it starts a superseded schedule from the
//      planner's schedule history (or from its re-sends: Tick re-sends every unacknowledged
//      schedule, superseded ones included) before the newer RECEIVED comes.
//   H  The executor forgets finished requests by count (records_per_vehicle, documented as
//      "must exceed the schedule topic's durable depth"), but the planner re-sends every
//      unacknowledged schedule, however many: after a storm during an executor outage a
//      forgotten request is closed a second time with another reason.
//   I  The planner forgets requests by count, but a low-traffic writer (the executor's
//      re-plans) keeps durable samples of any age: replayed to a restarted planner, a request
//      it forgot is admitted again (a re-plan: a second, different final state).
//   J  (since 1be9124) Executor::OnPlantRefusal(late) holds and re-plans even when a re-plan
//      is already pending, so two re-plans of one request are in flight; the planner closes
//      the one admitted first as "superseded by" the other (a re-plan id), and the executor,
//      taking any "aborted, superseded_by" of its pending re-plan for a newer admission,
//      aborts the request as "preempted by request <its own re-plan>".
//   Also seen (not a checker failure): PlannerService::Tick treats sent_at < 0 as "never
//   sent", so with a clock reading negative (any epoch is allowed) every Tick re-sends every
//   unacknowledged schedule, and a hand-over before the first Tick is stamped 0.
//
// Environment: RETARGET_SIM_SEEDS (number of seeds, default 2000; 200 under sanitizers),
// RETARGET_SIM_FIRST_SEED (default 1), RETARGET_SIM_SEED (one seed only),
// RETARGET_SIM_TRACE (print the trace of RETARGET_SIM_SEED), RETARGET_SIM_TRACE_FILE (write
// a failing seed's full trace there too), RETARGET_SIM_MAX_FAILURES (stop after that many,
// default 5), RETARGET_SIM_RUN_KNOWN=1 (also the seeds of kKnownFailures),
// RETARGET_SIM_SKIP_CHECKERS (e.g. "2": see what the other checkers catch).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <queue>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "retarget/common/journal.hpp"
#include "retarget/common/lifecycle.hpp"
#include "retarget/core/propagate.hpp"
#include "retarget/executor/executor.hpp"
#include "retarget/planner_node/planner_service.hpp"

#if defined(__SANITIZE_ADDRESS__)
#define RETARGET_SIM_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(undefined_behavior_sanitizer)
#define RETARGET_SIM_SANITIZED 1
#endif
#endif

namespace retarget::simulation {
namespace {

using lifecycle::State;

constexpr double kTelemetryPeriod = 0.05;   // simulation time between telemetry samples
constexpr double kExecutorLoop = 0.01;      // executor node loop period
constexpr double kPlannerTickPeriod = 0.1;  // planner node Tick period
constexpr double kPlannerPollLatency = 0.002;
constexpr std::size_t kRequestDepth = 8;  // config/dds_profiles.xml
constexpr std::size_t kScheduleDepth = 8;
constexpr std::size_t kStatusWriterDepth = 16;
constexpr std::size_t kStatusReaderDepth = 32;
constexpr std::size_t kCommandDepth = 1;
constexpr int kMaxEphemeralClients = 2;  // operator CLIs alive at once besides the console
constexpr double kPi = 3.14159265358979323846;

// ---- deterministic randomness --------------------------------------------------------------
// Only the raw 64-bit output of std::mt19937_64 is used (its sequence is fixed by the
// standard); the distributions are written here, so a seed means the same run everywhere.
std::uint64_t SplitMix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(SplitMix(seed)) {}
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }  // [0, 1)
  double Uniform(double a, double b) { return a + (b - a) * Uniform(); }
  bool Chance(double p) { return p > 0 && Uniform() < p; }
  std::uint64_t Below(std::uint64_t n) { return n <= 1 ? 0 : engine_() % n; }
  double Exponential(double mean) { return -mean * std::log1p(-Uniform()); }
  template <class T, std::size_t N>
  T Pick(const T (&values)[N]) {
    return values[Below(N)];
  }

 private:
  std::mt19937_64 engine_;
};

// ---- messages ----------------------------------------------------------------------------------
enum class Topic { kRequest, kSchedule, kStatus, kCommand, kTelemetry };
const char* TopicName(Topic t) {
  switch (t) {
    case Topic::kRequest:
      return "request";
    case Topic::kSchedule:
      return "schedule";
    case Topic::kStatus:
      return "status";
    case Topic::kCommand:
      return "command";
    case Topic::kTelemetry:
      return "telemetry";
  }
  return "?";
}
bool Reliable(Topic t) { return t != Topic::kTelemetry; }

enum Node { kPlanner = 0, kExecutor = 1, kPlant = 2, kNodes = 3 };
const char* NodeName(int n) { return n == kPlanner ? "planner" : n == kExecutor ? "executor" : "plant"; }

enum class Source { kOperator, kPlanner, kExecutor, kPlant };
const char* SourceName(Source s) {
  switch (s) {
    case Source::kOperator:
      return "operator";
    case Source::kPlanner:
      return "planner";
    case Source::kExecutor:
      return "executor";
    case Source::kPlant:
      return "plant";
  }
  return "?";
}

struct StatusBody {
  Source source = Source::kPlanner;
  std::uint64_t request_id = 0;
  std::uint64_t command_id = 0;
  std::uint64_t admission_seq = 0;
  std::uint64_t superseded_by = 0;
  State state = State::kReceived;
  bool refused = false;  // plant: COMMAND_REFUSED
  bool late = false;     // plant: refused as start_in_past (REFUSAL_START_IN_PAST)
  bool accepted = false; // plant: COMMAND_ACCEPTED
  double sim_time = 0.0; // plant: its simulation time when it handled the command
  std::string reason;
};

struct Message {
  Topic topic = Topic::kStatus;
  int writer = -1;
  std::uint64_t serial = 0;  // per writer
  std::string vehicle;
  planner_node::Request request;
  executor::Schedule schedule;
  StatusBody status;
  executor::Command command;
  executor::TelemetrySample telemetry;
};
using MsgPtr = std::shared_ptr<const Message>;

struct Writer {
  std::string name;
  Topic topic = Topic::kStatus;
  Source source = Source::kOperator;
  bool alive = true;
  std::size_t depth = 0;  // durable history per vehicle (0: volatile)
  std::map<std::string, std::deque<MsgPtr>> history;
  std::array<double, kNodes> last_arrival{};             // reliable, ordered mode: FIFO per reader
  std::array<std::uint64_t, kNodes> last_serial_seen{};  // best effort: older samples dropped
  std::uint64_t next_serial = 1;
};

std::vector<int> ReadersOf(Topic t) {
  switch (t) {
    case Topic::kRequest:
      return {kPlanner};
    case Topic::kSchedule:
      return {kExecutor};
    case Topic::kStatus:
      return {kPlanner, kExecutor};
    case Topic::kCommand:
      return {kPlant, kPlanner};
    case Topic::kTelemetry:
      return {kPlanner, kExecutor};
  }
  return {};
}

// ---- a journal that can crash in the middle of a sync ------------------------------------------
struct SimCrash {};  // not a std::exception: nothing in the cores catches it

class SimJournal final : public journal::Journal {
 public:
  std::vector<std::string> Load() override { return memory_.Load(); }
  void Append(const std::string& record) override { memory_.Append(record); }
  void Sync() override {
    if (crash_at_sync && crash_at_sync()) throw SimCrash{};  // before anything became durable
    memory_.Sync();
  }
  void Rewrite(const std::vector<std::string>& records) override {
    if (crash_at_sync && crash_at_sync()) throw SimCrash{};
    memory_.Rewrite(records);
  }
  void Crash() { memory_.Crash(); }
  std::size_t size() const { return memory_.size(); }
  std::function<bool()> crash_at_sync;

 private:
  journal::MemoryJournal memory_;
};

// ---- the scenario of one seed ----------------------------------------------------------------
struct Scenario {
  int vehicles = 2;
  std::vector<core::Model> models;
  bool ordered = true;  // reliable topics FIFO per (writer, reader); else fully reordered
  double max_delay = 0.01;
  double tail_prob = 0.0;  // a message is late by up to tail_delay
  double tail_delay = 0.0;
  double dup_prob = 0.0;  // a reliable message is delivered twice
  double telemetry_drop = 0.0;
  double crash_interval = 0.0;  // mean simulation time between crashes (0: none)
  double max_down = 0.5;
  double writer_loss = 0.5;  // in-flight messages of a crashed writer lost
  double late_replay = 0.0;  // durable history arriving after the settle time
  double request_interval = 0.5;
  double burst_prob = 0.3;
  double from_current_prob = 0.6;
  double bad_request_prob = 0.02;
  double active_time = 6.0;
  double planner_settle = 0.1;
  double executor_settle = 0.1;
  int workers = 2;
  double solve_mean = 0.01;
  double solve_long_prob = 0.05;
  bool plant_reset = false;  // plant restart: vehicles back at rest at zero, else coasting
};

planner_node::ServiceOptions SimServiceOptions() {
  planner_node::ServiceOptions o;
  o.planning_lead_time = 0.3;
  // > the request writers that may replay a durable request of a vehicle: the operator
  // console, kMaxEphemeralClients CLIs and the executor's re-plans, 8 samples each.
  o.records_per_vehicle = 40;
  o.retransmit_interval_s = 0.5;
  return o;
}

executor::ExecutorOptions SimExecutorOptions() {
  executor::ExecutorOptions o;
  o.lead_time = 0.2;
  o.max_replans = 4;
  o.telemetry_timeout_s = 0.3;  // 6 telemetry periods: a few drops in a row are tolerated
  // The simulation has no DDS presence (the plant counts as on the bus): one silence limit.
  o.telemetry_lost_timeout_s = 0.3;
  o.replan_timeout_s = 2.0;
  o.first_telemetry_timeout_s = 2.0;
  o.schedule_timeout_s = 2.0;
  o.records_per_vehicle = 16;  // > the schedule topic's durable depth (8)
  return o;
}

// ---- results -----------------------------------------------------------------------------------
struct Stats {
  std::uint64_t seeds = 0, steps = 0, crashes = 0, requests = 0, received = 0, completed = 0, aborted = 0, rejected = 0,
                plan_failed = 0, superseded = 0, commands = 0, messages = 0, lost = 0, duplicates = 0, refusals = 0,
                replans = 0;
  double sim_time = 0.0;
  std::size_t max_planner_records = 0, max_executor_records = 0;
  void Add(const Stats& o) {
    seeds += o.seeds;
    steps += o.steps;
    crashes += o.crashes;
    requests += o.requests;
    received += o.received;
    completed += o.completed;
    aborted += o.aborted;
    rejected += o.rejected;
    plan_failed += o.plan_failed;
    superseded += o.superseded;
    commands += o.commands;
    messages += o.messages;
    lost += o.lost;
    duplicates += o.duplicates;
    refusals += o.refusals;
    replans += o.replans;
    sim_time += o.sim_time;
    max_planner_records = std::max(max_planner_records, o.max_planner_records);
    max_executor_records = std::max(max_executor_records, o.max_executor_records);
  }
};

struct Result {
  std::uint64_t seed = 0;
  bool ok = true;
  std::string failure;
  Stats stats;
  std::uint64_t fingerprint = 1469598103934665603ull;
  std::vector<std::string> trace;
};

// ---- the simulation ----------------------------------------------------------------------------
class Simulation {
 public:
  Simulation(std::uint64_t seed, bool tracing) : rng_(seed), tracing_(tracing) {
    result_.seed = seed;
    result_.stats.seeds = 1;
    MakeScenario();
  }

  Result Run();

 private:
  enum class Ev {
    kDeliver,
    kPlannerPoll,
    kPlannerTick,
    kPlannerServe,
    kWorkerDone,
    kExecutorStep,
    kExecutorServe,
    kPlantStep,
    kOperator,
    kOperatorSend,
    kClientExit,
    kCrash,
    kRestart,
    kQuietCheck
  };
  struct Event {
    double time = 0.0;
    std::uint64_t order = 0;
    Ev kind = Ev::kDeliver;
    int node = 0;
    std::uint64_t incarnation = 0;
    int index = 0;
    MsgPtr msg;
    bool lose_if_writer_dies = false;
  };
  struct Later {
    bool operator()(const Event& a, const Event& b) const {
      return a.time != b.time ? a.time > b.time : a.order > b.order;
    }
  };
  enum class Armed { kNone, kSync, kPublish };

  struct PlannerProc {
    std::unique_ptr<planner_node::PlannerService> service;
    bool up = false, serving = false;
    std::uint64_t incarnation = 0;
    double clock_offset = 0.0;
    std::deque<MsgPtr> requests;  // the request reader's history (KEEP_LAST 8 per vehicle)
    bool poll_pending = false;
    struct Worker {
      bool busy = false;
      planner_node::Job job;
      planner_node::Answer answer;
    };
    std::vector<Worker> workers;
    int schedule_writer = -1, status_writer = -1;
    double recovered_at = -1.0;
    std::set<std::string> pruned_since_recover;  // vehicles admitted or finished since Recover
  };
  struct ExecutorProc {
    std::unique_ptr<executor::Executor> executor;
    bool up = false, serving = false;
    std::uint64_t incarnation = 0;
    double clock_offset = 0.0;
    std::map<std::string, MsgPtr> telemetry;  // KEEP_LAST 1 per vehicle
    std::deque<MsgPtr> schedules, statuses;
    int command_writer = -1, status_writer = -1, replan_writer = -1;
    std::deque<std::pair<double, std::pair<std::string, std::uint64_t>>> planned_deliveries;  // (wall, key)
  };
  struct PlantVehicle {
    std::string id;
    core::Vehicle vehicle;
    core::State x = core::State::Zero();
    double t = 0.0;
    std::vector<core::TorqueSegment> segments;
    double reset_at = -1.0;
  };
  struct PlantProc {
    bool up = false;
    std::uint64_t incarnation = 0;
    std::vector<PlantVehicle> vehicles;
    int telemetry_writer = -1, status_writer = -1;
  };
  // What the checkers know about one request (vehicle, id), from everything published.
  struct View {
    bool operator_request = true;
    bool received = false;
    std::uint64_t seq = 0;
    bool has_final = false;
    State final_state = State::kAborted;
    std::string final_reason;
    Source final_source = Source::kPlanner;
    double final_time = 0.0;
    bool planner_open = false;  // may hold an unsettled planner record (not acknowledged)
    // For the diagnosis of a request left without a final state.
    std::string last_planner_reason;
    bool executor_reported = false;
    std::uint64_t commands = 0;
    bool planner_final_withheld = false;  // journaled, then a crash before it went out
    // When the executor first decided "completed" (published or not: a crash half-way through
    // publishing withholds it, and its journal publishes it again after the restart).
    double completion_decided_at = std::numeric_limits<double>::infinity();
    core::Target target;
  };
  struct LastCommand {
    bool any = false;
    std::uint64_t request_id = 0;
    bool hold = false;
    double time = 0.0;
  };
  using Key = std::pair<std::string, std::uint64_t>;

  // ---- scaffolding
  void MakeScenario();
  void Build();
  void Push(Event e) {
    e.order = next_order_++;
    events_.push(std::move(e));
  }
  void At(double time, Ev kind, int node = 0, std::uint64_t incarnation = 0, int index = 0) {
    Event e;
    e.time = time;
    e.kind = kind;
    e.node = node;
    e.incarnation = incarnation;
    e.index = index;
    Push(std::move(e));
  }
  void Trace(const char* format, ...) __attribute__((format(printf, 2, 3)));
  void Fail(const std::string& what);
  void Mix(std::uint64_t v) {
    result_.fingerprint ^= v;
    result_.fingerprint *= 1099511628211ull;
  }
  void Mix(const std::string& s) {
    for (unsigned char c : s) Mix(c);
  }
  void MixDouble(double d) {
    std::uint64_t bits;
    std::memcpy(&bits, &d, sizeof bits);
    Mix(bits);
  }
  bool AllUp() const { return planner_.up && executor_.up && plant_.up; }
  bool CrashesAllowed() const { return !quiet_ && AllUp() && scenario_.crash_interval > 0; }
  double Delay();
  int NewWriter(const std::string& name, Topic topic, Source source);
  void KillWriter(int id);
  MsgPtr Write(int writer, Message m);
  void Send(const MsgPtr& m, int reader, double extra_delay = 0.0, bool replay = false);
  void Replay(int reader, Topic topic, double settle);

  // ---- components
  void Deliver(const Event& e);
  void PlannerPoll();
  void PlannerTick();
  void PlannerServe();
  void WorkerDone(int index);
  void FillWorkers();
  bool PublishPlanner(const std::vector<planner_node::Publication>& pubs);
  void ExecutorLoop();
  void ExecutorServe();
  bool PublishExecutor(const executor::Outputs& out);
  bool ProcessExecutorBatch(double wall);
  void PlantStep();
  void PlantCommand(const Message& m);
  void PlantAdvance(PlantVehicle& v, double t);
  void Operator();
  void OperatorSend(int vehicle_index, int writer);
  void CrashEvent();
  void CrashNow(int node, const char* where);
  void Restart(int node);
  template <class F>
  bool Guarded(int node, F&& f) {
    try {
      f();
      return true;
    } catch (const SimCrash&) {
      CrashNow(node, "inside a journal sync");
      return false;
    }
  }
  bool ArmedCrashAtSync(int node) {
    if (armed_[node] != Armed::kSync) return false;
    armed_[node] = Armed::kNone;
    return true;
  }

  // ---- checkers
  void Observe(const Message& m);
  // A planner publication with an admission sequence: RECEIVED, or (when a crash lost the
  // RECEIVED after the admission was journaled) a later status or schedule.
  void NoteAdmitted(const std::string& vehicle, std::uint64_t id, View& v, std::uint64_t seq);
  void RecordFinal(const std::string& vehicle, std::uint64_t id, State state, const std::string& reason, Source source);
  // Newest wins: a request is only ever superseded (or preempted) by a newer admission.
  struct Superseded {
    std::string vehicle;
    std::uint64_t id, by;
  };
  void CheckSupersededBy(const Superseded& s, bool at_end = false) {
    const View& v = views_[{s.vehicle, s.id}];
    const auto by = views_.find({s.vehicle, s.by});
    if (by == views_.end() || !by->second.received) {
      if (at_end) {
        Fail("checker 3 (newest wins): request " + std::to_string(s.id) + " of " + s.vehicle +
             " was superseded by request " + std::to_string(s.by) + ", which was never admitted");
      }
      return;
    }
    if (by->second.seq <= v.seq) {
      Fail("checker 3 (newest wins): request " + std::to_string(s.id) + " of " + s.vehicle + " (admission " +
           std::to_string(v.seq) + ") ended as superseded by request " + std::to_string(s.by) + " (admission " +
           std::to_string(by->second.seq) + "), an older one: \"" + v.final_reason + "\"" +
           (lifecycle::IsReplanId(s.by)
                ? "; diagnosis J: two re-plans of the request were in flight, the planner closed one as superseded by "
                  "the other, and the executor took that for a preemption by a newer request"
                : ""));
    }
  }
  std::vector<Superseded> superseded_;
  void CheckMemory();
  void CheckEnd();
  bool Settled() const;
  void QuietCheck();

  Rng rng_;
  bool tracing_ = false;
  Scenario scenario_;
  config::Fleet fleet_;
  Result result_;
  bool failed_ = false;
  double now_ = 0.0;
  std::uint64_t next_order_ = 0;
  std::priority_queue<Event, std::vector<Event>, Later> events_;
  std::vector<Writer> writers_;
  int console_writer_ = -1;
  int ephemeral_alive_ = 0;
  std::uint64_t next_request_id_ = 1;
  bool quiet_ = false;
  bool stop_ = false;
  double quiet_bound_ = 0.0;
  double settled_since_ = -1.0;
  std::array<Armed, kNodes> armed_{Armed::kNone, Armed::kNone, Armed::kNone};
  std::array<bool, kNodes> restart_pending_{false, false, false};

  SimJournal planner_journal_, executor_journal_;
  PlannerProc planner_;
  ExecutorProc executor_;
  PlantProc plant_;
  planner_node::ServiceOptions service_options_ = SimServiceOptions();
  executor::ExecutorOptions executor_options_ = SimExecutorOptions();

  std::map<Key, View> views_;
  std::map<std::string, std::uint64_t> delivered_seq_;              // newest admission delivered to the executor
  std::map<std::string, std::uint64_t> delivered_seq_incarnation_;  // ... to its current incarnation, before this batch
  std::map<std::string, std::uint64_t> delivered_seq_current_;      // ... to its current incarnation
  std::map<std::string, std::uint64_t> newest_received_;            // newest admission published
  std::map<std::string, std::uint64_t> newest_received_id_;
  std::map<std::string, LastCommand> last_command_;
  std::string executor_call_;  // the executor input being handled (for the checkers' messages)
};

void Simulation::Trace(const char* format, ...) {
  if (!tracing_) return;
  char buffer[1024];
  int n = std::snprintf(buffer, sizeof buffer, "%10.4f  ", now_);
  va_list args;
  va_start(args, format);
  std::vsnprintf(buffer + n, sizeof buffer - static_cast<std::size_t>(n), format, args);
  va_end(args);
  result_.trace.emplace_back(buffer);
}

// Checkers switched off (RETARGET_SIM_SKIP_CHECKERS, e.g. "2" or "1,2"): to see what the
// others catch of a bug.
std::set<int> SkippedCheckers() {
  std::set<int> out;
  if (const char* v = std::getenv("RETARGET_SIM_SKIP_CHECKERS")) {
    for (const char* p = v; *p; ++p) {
      if (*p >= '1' && *p <= '4') out.insert(*p - '0');
    }
  }
  return out;
}

void Simulation::Fail(const std::string& what) {
  if (failed_) return;
  static const std::set<int> skipped = SkippedCheckers();
  if (what.rfind("checker ", 0) == 0 && skipped.count(what[8] - '0')) return;
  failed_ = true;
  stop_ = true;
  result_.ok = false;
  char head[96];
  std::snprintf(head, sizeof head, "seed %" PRIu64 " at sim time %.4f: ", result_.seed, now_);
  result_.failure = head + what;
  Trace("CHECK FAILED: %s", what.c_str());
}

void Simulation::MakeScenario() {
  Scenario& s = scenario_;
  s.vehicles = 2 + static_cast<int>(rng_.Below(2));
  for (int i = 0; i < s.vehicles; ++i) s.models.push_back(rng_.Chance(0.5) ? core::Model::A : core::Model::B);
  s.ordered = rng_.Chance(0.5);
  const double delays[] = {0.002, 0.01, 0.03, 0.08};
  s.max_delay = rng_.Pick(delays);
  if (rng_.Chance(0.3)) {
    s.tail_prob = 0.05;
    s.tail_delay = rng_.Uniform(0.1, 0.8);
  }
  s.dup_prob = rng_.Chance(0.5) ? rng_.Uniform(0.0, 0.1) : 0.0;
  s.telemetry_drop = rng_.Uniform(0.0, 0.25);
  s.crash_interval = rng_.Chance(0.1) ? 0.0 : rng_.Uniform(0.4, 3.0);
  s.max_down = rng_.Uniform(0.02, 1.5);
  s.writer_loss = rng_.Uniform(0.0, 1.0);
  s.late_replay = rng_.Chance(0.3) ? 0.2 : 0.0;
  const double intervals[] = {0.15, 0.4, 1.0, 2.0};  // request storms to calm operators
  s.request_interval = rng_.Pick(intervals);
  s.burst_prob = rng_.Uniform(0.1, 0.5);
  s.from_current_prob = rng_.Uniform(0.3, 0.9);
  s.active_time = rng_.Uniform(3.0, 10.0);
  // Up to the nodes' defaults (startup_settle_s 1.0 and 0.5): shorter ones are a harder test.
  s.planner_settle = rng_.Uniform(0.0, 1.0);
  s.executor_settle = rng_.Uniform(0.0, 0.5);
  s.workers = 1 + static_cast<int>(rng_.Below(3));
  const double solves[] = {0.001, 0.01, 0.05, 0.15};
  s.solve_mean = rng_.Pick(solves);
  s.solve_long_prob = rng_.Chance(0.5) ? 0.1 : 0.0;
  s.plant_reset = rng_.Chance(0.5);

  const char* ids[] = {"sc-a", "sc-b", "sc-c"};
  for (int i = 0; i < s.vehicles; ++i) {
    config::VehicleConfig v;
    v.id = ids[i];
    v.vehicle.model = s.models[static_cast<std::size_t>(i)];
    // Stronger than the paper's unit torques: manoeuvres of about a time unit, so that a
    // few simulated seconds hold many requests.
    v.vehicle.torque_limit_1 = 4.0;
    v.vehicle.torque_limit_2 = 4.0;
    fleet_.vehicles.push_back(v);
  }
  // Time for every acknowledged request to end once the system is quiet: a schedule's
  // timeout, re-sends, and a manoeuvre with every re-plan its budget allows.
  quiet_bound_ = 10.0 + (executor_options_.max_replans + 1) *
                            (executor_options_.replan_timeout_s + executor_options_.lead_time + 3.0);
}

double Simulation::Delay() {
  double d = rng_.Uniform(0.0002, scenario_.max_delay);
  if (rng_.Chance(scenario_.tail_prob)) d += rng_.Uniform(0.0, scenario_.tail_delay);
  return d;
}

int Simulation::NewWriter(const std::string& name, Topic topic, Source source) {
  Writer w;
  w.name = name;
  w.topic = topic;
  w.source = source;
  switch (topic) {
    case Topic::kRequest:
      w.depth = kRequestDepth;
      break;
    case Topic::kSchedule:
      w.depth = kScheduleDepth;
      break;
    case Topic::kStatus:
      w.depth = kStatusWriterDepth;
      break;
    case Topic::kCommand:
      w.depth = kCommandDepth;
      break;
    case Topic::kTelemetry:
      w.depth = 0;
      break;
  }
  w.last_arrival.fill(0.0);
  w.last_serial_seen.fill(0);
  writers_.push_back(std::move(w));
  return static_cast<int>(writers_.size()) - 1;
}

void Simulation::KillWriter(int id) {
  if (id < 0) return;
  writers_[static_cast<std::size_t>(id)].alive = false;
  writers_[static_cast<std::size_t>(id)].history.clear();
}

MsgPtr Simulation::Write(int writer_id, Message m) {
  Writer& w = writers_[static_cast<std::size_t>(writer_id)];
  if (!w.alive) return nullptr;
  m.topic = w.topic;
  m.writer = writer_id;
  m.serial = w.next_serial++;
  auto p = std::make_shared<const Message>(std::move(m));
  ++result_.stats.messages;
  Observe(*p);
  if (w.depth > 0) {
    std::deque<MsgPtr>& h = w.history[p->vehicle];
    h.push_back(p);
    while (h.size() > w.depth) h.pop_front();
  }
  for (int reader : ReadersOf(w.topic)) Send(p, reader);
  return p;
}

void Simulation::Send(const MsgPtr& m, int reader, double extra_delay, bool replay) {
  const bool up = reader == kPlanner ? planner_.up : reader == kExecutor ? executor_.up : plant_.up;
  if (!up) return;  // no matched reader: nothing is sent to it
  if (m->topic == Topic::kTelemetry && rng_.Chance(scenario_.telemetry_drop)) {
    ++result_.stats.lost;
    return;
  }
  Writer& w = writers_[static_cast<std::size_t>(m->writer)];
  double at = now_ + extra_delay + Delay();
  if (scenario_.ordered && Reliable(m->topic)) {
    at = std::max(at, w.last_arrival[static_cast<std::size_t>(reader)]);
    w.last_arrival[static_cast<std::size_t>(reader)] = at;
  }
  const std::uint64_t incarnation = reader == kPlanner    ? planner_.incarnation
                                    : reader == kExecutor ? executor_.incarnation
                                                          : plant_.incarnation;
  Event e;
  e.time = at;
  e.kind = Ev::kDeliver;
  e.node = reader;
  e.incarnation = incarnation;
  e.msg = m;
  e.lose_if_writer_dies = !replay && rng_.Chance(scenario_.writer_loss);
  Push(e);
  if (Reliable(m->topic) && rng_.Chance(scenario_.dup_prob)) {
    e.time = at + Delay();
    ++result_.stats.duplicates;
    Push(e);
  }
}

void Simulation::Replay(int reader, Topic topic, double settle) {
  for (std::size_t id = 0; id < writers_.size(); ++id) {
    const Writer& w = writers_[id];
    if (!w.alive || w.topic != topic) continue;
    for (const auto& [vehicle, history] : w.history) {
      for (const MsgPtr& m : history) {
        // Durable samples arrive during the settle time, or (slow discovery) after it.
        const double extra =
            rng_.Chance(scenario_.late_replay) ? settle + rng_.Uniform(0.0, 0.5) : rng_.Uniform(0.0, settle);
        Send(m, reader, extra, true);
      }
    }
  }
}

void Simulation::Build() {
  for (const auto& v : fleet_.vehicles) {
    PlantVehicle p;
    p.id = v.id;
    p.vehicle = v.vehicle;
    plant_.vehicles.push_back(p);
  }
  console_writer_ = NewWriter("console", Topic::kRequest, Source::kOperator);
  planner_journal_.crash_at_sync = [this] { return ArmedCrashAtSync(kPlanner); };
  executor_journal_.crash_at_sync = [this] { return ArmedCrashAtSync(kExecutor); };
  // Everything starts at once, each component on its first incarnation.
  Restart(kPlant);
  Restart(kExecutor);
  Restart(kPlanner);
  At(kTelemetryPeriod, Ev::kPlantStep);
  At(rng_.Exponential(scenario_.request_interval), Ev::kOperator);
  if (scenario_.crash_interval > 0) At(rng_.Exponential(scenario_.crash_interval), Ev::kCrash);
  At(scenario_.active_time, Ev::kQuietCheck);
}

// ---- network delivery ----------------------------------------------------------------------------

void Simulation::Deliver(const Event& e) {
  const Message& m = *e.msg;
  const Writer& w = writers_[static_cast<std::size_t>(m.writer)];
  const std::uint64_t incarnation = e.node == kPlanner    ? planner_.incarnation
                                    : e.node == kExecutor ? executor_.incarnation
                                                          : plant_.incarnation;
  const bool up = e.node == kPlanner ? planner_.up : e.node == kExecutor ? executor_.up : plant_.up;
  if (!up || incarnation != e.incarnation || (!w.alive && e.lose_if_writer_dies)) {
    ++result_.stats.lost;
    Trace("lost      %s #%" PRIu64 " of %s to %s", TopicName(m.topic), m.serial, w.name.c_str(), NodeName(e.node));
    return;
  }
  if (m.topic == Topic::kTelemetry && scenario_.ordered) {
    // Best effort: a sample older than one already received from the writer is dropped.
    Writer& ww = writers_[static_cast<std::size_t>(m.writer)];
    if (m.serial <= ww.last_serial_seen[static_cast<std::size_t>(e.node)]) return;
    ww.last_serial_seen[static_cast<std::size_t>(e.node)] = m.serial;
  }
  if (m.topic != Topic::kTelemetry) {
    Trace("deliver   %s #%" PRIu64 " of %s to %s: %s id %" PRIu64, TopicName(m.topic), m.serial, w.name.c_str(),
          NodeName(e.node), m.vehicle.c_str(),
          m.topic == Topic::kRequest    ? m.request.request_id
          : m.topic == Topic::kSchedule ? m.schedule.request_id
          : m.topic == Topic::kStatus   ? m.status.request_id
                                        : m.command.command_id);
  }
  if (e.node == kPlanner) {
    planner_node::PlannerService& s = *planner_.service;
    switch (m.topic) {
      case Topic::kRequest: {
        std::size_t same = 0;
        for (const MsgPtr& r : planner_.requests) same += r->vehicle == m.vehicle;
        if (same >= kRequestDepth) {  // KEEP_LAST: the reader's oldest sample of the vehicle goes
          for (auto it = planner_.requests.begin(); it != planner_.requests.end(); ++it) {
            if ((*it)->vehicle == m.vehicle) {
              planner_.requests.erase(it);
              break;
            }
          }
        }
        planner_.requests.push_back(e.msg);
        if (planner_.serving && !planner_.poll_pending) {
          planner_.poll_pending = true;
          At(now_ + kPlannerPollLatency, Ev::kPlannerPoll, kPlanner, planner_.incarnation);
        }
        break;
      }
      case Topic::kTelemetry:
        s.ObserveTelemetry(m.vehicle, m.telemetry.sim_time, m.telemetry.state);
        break;
      case Topic::kCommand:
        s.ObserveCommand(m.vehicle, m.command.hold, m.command.segments);
        break;
      case Topic::kStatus:
        // planner_node.cpp: the status reader's callback.
        if (!planner_.serving) s.ObserveAdmissionFloor(m.vehicle, m.status.admission_seq);
        if (m.status.source == Source::kExecutor) {
          s.ObserveExecutorStatus(m.vehicle, m.status.request_id);
          if (planner_.serving) {
            auto it = views_.find({m.vehicle, m.status.request_id});
            if (it != views_.end()) it->second.planner_open = false;
          }
        }
        break;
      case Topic::kSchedule:
        break;
    }
  } else if (e.node == kExecutor) {
    auto keep_last = [&](std::deque<MsgPtr>& q, std::size_t depth) {
      std::size_t same = 0;
      for (const MsgPtr& r : q) same += r->vehicle == m.vehicle;
      if (same >= depth) {
        for (auto it = q.begin(); it != q.end(); ++it) {
          if ((*it)->vehicle == m.vehicle) {
            q.erase(it);
            break;
          }
        }
      }
      q.push_back(e.msg);
    };
    switch (m.topic) {
      case Topic::kTelemetry:
        executor_.telemetry[m.vehicle] = e.msg;
        break;
      case Topic::kSchedule:
        keep_last(executor_.schedules, kScheduleDepth);
        break;
      case Topic::kStatus:
        keep_last(executor_.statuses, kStatusReaderDepth);
        break;
      default:
        break;
    }
  } else if (m.topic == Topic::kCommand) {
    PlantCommand(m);
  }
}

// ---- planner -----------------------------------------------------------------------------------

bool Simulation::PublishPlanner(const std::vector<planner_node::Publication>& pubs) {
  std::size_t total = 0;
  for (const auto& p : pubs) total += (p.schedule && p.schedule->summary ? 1 : 0) + (p.with_status ? 1 : 0);
  std::size_t budget = total;
  if (armed_[kPlanner] == Armed::kPublish && total > 0) {
    budget = rng_.Below(total);  // crash half-way: only the first `budget` messages go out
    armed_[kPlanner] = Armed::kNone;
  }
  std::size_t sent = 0;
  for (const planner_node::Publication& pub : pubs) {
    const planner_node::Request& q = pub.request;
    if (pub.schedule && pub.schedule->summary) {
      if (sent++ == budget) break;
      const planner_node::Answer& a = *pub.schedule;
      const planner::PlanSummary& p = *a.summary;
      Message m;
      m.vehicle = q.vehicle_id;
      executor::Schedule& s = m.schedule;
      s.vehicle_id = q.vehicle_id;
      s.request_id = q.request_id;
      s.admission_seq = pub.admission_seq;
      s.optimal = p.IsOptimal();
      s.reason = a.reason;
      s.target = core::Target{p.target_angle_rad, p.target_distance};
      s.initial_state = a.initial_state;
      s.plan_start_sim_time = a.plan_start_sim_time;
      s.final_time = p.final_time;
      s.segments = p.segments;
      Write(planner_.schedule_writer, std::move(m));
    }
    if (!pub.with_status) continue;
    if (sent++ == budget) break;
    Message m;
    m.vehicle = q.vehicle_id;
    StatusBody& st = m.status;
    st.source = Source::kPlanner;
    st.request_id = q.request_id;
    st.admission_seq = pub.admission_seq;
    st.superseded_by = pub.superseded_by;
    st.state = pub.state;
    st.reason = pub.reason;
    Write(planner_.status_writer, std::move(m));
  }
  if (budget < total) {
    std::size_t withheld = 0;
    for (const planner_node::Publication& pub : pubs) {
      withheld += pub.schedule && pub.schedule->summary;
      if (pub.with_status && withheld++ >= budget && lifecycle::IsFinal(pub.state)) {
        views_[{pub.request.vehicle_id, pub.request.request_id}].planner_final_withheld = true;
      }
    }
    if (tracing_) {
      std::size_t k = 0;
      for (const planner_node::Publication& pub : pubs) {
        if (pub.schedule && pub.schedule->summary && k++ >= budget) {
          Trace("withheld  schedule of %s id %" PRIu64, pub.request.vehicle_id.c_str(), pub.request.request_id);
        }
        if (pub.with_status && k++ >= budget) {
          Trace("withheld  status of %s id %" PRIu64 ": %s: %s", pub.request.vehicle_id.c_str(), pub.request.request_id,
                lifecycle::Name(pub.state), pub.reason.c_str());
        }
      }
    }
    CrashNow(kPlanner, "half-way through publishing");
    return false;
  }
  return true;
}

void Simulation::FillWorkers() {
  if (!planner_.up || !planner_.serving) return;
  for (std::size_t i = 0; i < planner_.workers.size(); ++i) {
    PlannerProc::Worker& w = planner_.workers[i];
    if (w.busy) continue;
    std::optional<planner_node::Job> job = planner_.service->TakeJob();
    if (!job) return;
    w.busy = true;
    w.job = *job;
    w.answer = planner_.service->Solve(*job);  // reads the observations of now
    double duration = rng_.Exponential(scenario_.solve_mean);
    if (rng_.Chance(scenario_.solve_long_prob)) duration += rng_.Uniform(0.2, 1.5);
    Trace("solve     %s id %" PRIu64 " seq %" PRIu64 " on worker %zu: kind %d, done in %.3f",
          job->request.vehicle_id.c_str(), job->request.request_id, job->admission_seq, i,
          static_cast<int>(w.answer.kind), duration);
    At(now_ + duration, Ev::kWorkerDone, kPlanner, planner_.incarnation, static_cast<int>(i));
  }
}

void Simulation::PlannerPoll() {
  planner_.poll_pending = false;
  if (planner_.requests.empty()) return;
  std::vector<planner_node::Request> batch;
  for (const MsgPtr& m : planner_.requests) {
    batch.push_back(m->request);
    planner_.pruned_since_recover.insert(m->vehicle);
  }
  planner_.requests.clear();
  Trace("admit     %zu requests", batch.size());
  std::vector<planner_node::Publication> pubs;
  if (!Guarded(kPlanner, [&] { pubs = planner_.service->Admit(batch); })) return;
  if (!PublishPlanner(pubs)) return;
  FillWorkers();
}

void Simulation::PlannerTick() {
  std::vector<planner_node::Publication> pubs;
  if (!Guarded(kPlanner, [&] { pubs = planner_.service->Tick(now_ + planner_.clock_offset); })) return;
  if (!PublishPlanner(pubs)) return;
  FillWorkers();
  At(now_ + kPlannerTickPeriod, Ev::kPlannerTick, kPlanner, planner_.incarnation);
}

void Simulation::WorkerDone(int index) {
  PlannerProc::Worker& w = planner_.workers[static_cast<std::size_t>(index)];
  if (!w.busy) return;
  w.busy = false;
  planner_.pruned_since_recover.insert(w.job.request.vehicle_id);
  std::vector<planner_node::Publication> pubs;
  if (!Guarded(kPlanner, [&] { pubs = planner_.service->Finish(w.job, w.answer); })) return;
  if (!PublishPlanner(pubs)) return;
  FillWorkers();
}

void Simulation::PlannerServe() {
  std::vector<planner_node::Publication> pubs;
  Trace("planner   recover (journal %zu records)", planner_journal_.size());
  if (!Guarded(kPlanner, [&] { pubs = planner_.service->Recover(); })) return;
  planner_.recovered_at = now_;
  planner_.pruned_since_recover.clear();
  if (!PublishPlanner(pubs)) return;
  planner_.serving = true;
  FillWorkers();
  if (!planner_.requests.empty()) {
    planner_.poll_pending = true;
    At(now_ + kPlannerPollLatency, Ev::kPlannerPoll, kPlanner, planner_.incarnation);
  }
  At(now_, Ev::kPlannerTick, kPlanner, planner_.incarnation);
}

// ---- executor ----------------------------------------------------------------------------------

bool Simulation::PublishExecutor(const executor::Outputs& out) {
  for (const executor::StatusUpdate& u : out.statuses) {
    if (u.state != executor::RequestState::kCompleted) continue;
    const auto it = views_.find({u.vehicle_id, u.request_id});
    if (it != views_.end()) it->second.completion_decided_at = std::min(it->second.completion_decided_at, now_);
  }
  const std::size_t total = out.commands.size() + out.replans.size() + out.statuses.size();
  std::size_t budget = total;
  if (armed_[kExecutor] == Armed::kPublish && total > 0) {
    budget = rng_.Below(total);
    armed_[kExecutor] = Armed::kNone;
  }
  std::size_t sent = 0;
  // executor_node.cpp's order: commands, re-plan requests, statuses.
  for (const executor::Command& c : out.commands) {
    if (sent++ >= budget) break;
    Message m;
    m.vehicle = c.vehicle_id;
    m.command = c;
    Write(executor_.command_writer, std::move(m));
  }
  for (const executor::ReplanRequest& r : out.replans) {
    if (sent++ >= budget) break;
    Message m;
    m.vehicle = r.vehicle_id;
    m.request.vehicle_id = r.vehicle_id;
    m.request.request_id = r.request_id;
    m.request.target_angle_rad = r.target.angle_rad;
    m.request.target_distance = r.target.distance;
    m.request.from_current_state = true;
    m.request.replaces_request_id = r.replaces_request_id;
    ++result_.stats.replans;
    Write(executor_.replan_writer, std::move(m));
  }
  for (const executor::StatusUpdate& u : out.statuses) {
    if (sent++ >= budget) break;
    Message m;
    m.vehicle = u.vehicle_id;
    StatusBody& st = m.status;
    st.source = Source::kExecutor;
    st.request_id = u.request_id;
    st.command_id = u.command_id;
    st.admission_seq = u.admission_seq;
    st.superseded_by = u.superseded_by;
    st.state = u.state == executor::RequestState::kExecuting   ? State::kExecuting
               : u.state == executor::RequestState::kCompleted ? State::kCompleted
                                                               : State::kAborted;
    st.reason = u.reason;
    Write(executor_.status_writer, std::move(m));
  }
  if (budget < total) {
    if (tracing_) {
      std::size_t k = 0;
      for (const auto& c : out.commands) {
        if (k++ >= budget) Trace("withheld  command %" PRIu64 " for request %" PRIu64, c.command_id, c.request_id);
      }
      for (const auto& r : out.replans) {
        if (k++ >= budget)
          Trace("withheld  re-plan request %" PRIu64 " of %" PRIu64, r.request_id, r.replaces_request_id);
      }
      for (const auto& u : out.statuses) {
        if (k++ >= budget) {
          Trace("withheld  status of %s id %" PRIu64 ": %s: %s", u.vehicle_id.c_str(), u.request_id,
                executor::RequestStateName(u.state), u.reason.c_str());
        }
      }
    }
    CrashNow(kExecutor, "half-way through publishing");
    return false;
  }
  return true;
}

bool Simulation::ProcessExecutorBatch(double wall) {
  // executor_node.cpp, ExecutorNode::Process.
  std::vector<MsgPtr> schedules(executor_.schedules.begin(), executor_.schedules.end());
  std::vector<MsgPtr> statuses(executor_.statuses.begin(), executor_.statuses.end());
  executor_.schedules.clear();
  executor_.statuses.clear();
  if (schedules.empty() && statuses.empty()) return true;
  executor::Executor& ex = *executor_.executor;
  // Checker 2: a torque command for an older admission is wrong from this batch on (every
  // admission of the batch is noted first); a zero-torque hold only from the next batch (a
  // refusal or a timeout of the running request may be handled before the newer RECEIVED).
  std::map<std::string, std::uint64_t> batch_seq;
  auto delivered = [&](const std::string& vehicle, std::uint64_t seq, std::uint64_t id) {
    if (lifecycle::IsReplanId(id)) return;
    std::uint64_t& all = delivered_seq_[vehicle];
    all = std::max(all, seq);
    delivered_seq_current_[vehicle] = std::max(delivered_seq_current_[vehicle], seq);
    batch_seq[vehicle] = std::max(batch_seq[vehicle], seq);
  };
  struct AfterBatch {
    std::map<std::string, std::uint64_t>& from;
    std::map<std::string, std::uint64_t>& to;
    std::uint64_t incarnation;
    const std::uint64_t& current;
    ~AfterBatch() {
      if (incarnation != current) return;  // crashed meanwhile
      for (const auto& [v, seq] : from) to[v] = std::max(to[v], seq);
    }
  } after{batch_seq, delivered_seq_incarnation_, executor_.incarnation, executor_.incarnation};
  for (const MsgPtr& s : schedules) {
    ex.NoteAdmission(s->vehicle, s->schedule.admission_seq, s->schedule.request_id);
    delivered(s->vehicle, s->schedule.admission_seq, s->schedule.request_id);
  }
  for (const MsgPtr& s : statuses) {
    if (s->status.source == Source::kPlanner && s->status.admission_seq != 0) {
      ex.NoteAdmission(s->vehicle, s->status.admission_seq, s->status.request_id);
      delivered(s->vehicle, s->status.admission_seq, s->status.request_id);
    }
  }
  for (const MsgPtr& s : schedules) {
    executor::Outputs out;
    executor_call_ =
        std::string(lifecycle::IsReplanId(s->schedule.request_id) ? "OnSchedule(re-plan " : "OnSchedule(") +
        std::to_string(s->schedule.request_id) + ", admission " + std::to_string(s->schedule.admission_seq) + ")";
    if (!Guarded(kExecutor, [&] { out = ex.OnSchedule(s->schedule, wall); })) return false;
    if (!PublishExecutor(out)) return false;
  }
  for (const MsgPtr& s : statuses) {
    const StatusBody& b = s->status;
    executor::Outputs out;
    if (b.source == Source::kPlanner) {
      executor::PlannerStatus p;
      p.vehicle_id = s->vehicle;
      p.request_id = b.request_id;
      p.admission_seq = b.admission_seq;
      p.superseded_by = b.superseded_by;
      p.state = b.state;
      p.reason = b.reason;
      if (b.state == State::kPlanned && !lifecycle::IsReplanId(b.request_id)) {
        executor_.planned_deliveries.push_back({wall, {s->vehicle, b.request_id}});
      }
      executor_call_ =
          std::string("OnPlannerStatus(") + lifecycle::Name(b.state) + " " + std::to_string(b.request_id) + ")";
      if (!Guarded(kExecutor, [&] { out = ex.OnPlannerStatus(p, wall); })) return false;
    } else if (b.source == Source::kPlant && b.command_id != 0 && b.refused) {
      executor_call_ = "OnPlantRefusal(command " + std::to_string(b.command_id) + ")";
      if (!Guarded(kExecutor,
                   [&] { out = ex.OnPlantRefusal(s->vehicle, b.command_id, b.reason, wall, b.late, b.sim_time); })) {
        return false;
      }
    } else if (b.source == Source::kPlant && b.command_id != 0 && b.accepted) {
      executor_call_ = "OnPlantAcceptance(command " + std::to_string(b.command_id) + ")";
      if (!Guarded(kExecutor, [&] { ex.OnPlantAcceptance(s->vehicle, b.command_id, b.sim_time); })) return false;
      continue;
    } else {
      continue;
    }
    if (!PublishExecutor(out)) return false;
  }
  return true;
}

void Simulation::ExecutorLoop() {
  const double wall = now_ + executor_.clock_offset;
  executor::Executor* ex = executor_.executor.get();
  std::map<std::string, MsgPtr> telemetry;
  telemetry.swap(executor_.telemetry);
  for (const auto& [vehicle, m] : telemetry) {
    executor::Outputs out;
    executor_call_ = "OnTelemetry";
    if (!Guarded(kExecutor, [&] { out = ex->OnTelemetry(m->telemetry, wall); })) return;
    if (!PublishExecutor(out)) return;
  }
  if (!ProcessExecutorBatch(wall)) return;
  executor::Outputs out;
  executor_call_ = "Tick";
  if (!Guarded(kExecutor, [&] { out = ex->Tick(wall); })) return;
  if (!PublishExecutor(out)) return;
  At(now_ + kExecutorLoop, Ev::kExecutorStep, kExecutor, executor_.incarnation);
}

void Simulation::ExecutorServe() {
  executor::Outputs out;
  Trace("executor  recover (journal %zu records)", executor_journal_.size());
  if (!Guarded(kExecutor, [&] { out = executor_.executor->Recover(now_ + executor_.clock_offset); })) return;
  if (!PublishExecutor(out)) return;
  executor_.serving = true;
  At(now_ + kExecutorLoop * rng_.Uniform(), Ev::kExecutorStep, kExecutor, executor_.incarnation);
}

// ---- plant -------------------------------------------------------------------------------------

void Simulation::PlantAdvance(PlantVehicle& v, double t) {
  if (t > v.t) v.x = core::Propagate(v.vehicle, v.x, v.t, t, v.segments, 2e-3);
  v.t = std::max(v.t, t);
}

void Simulation::PlantStep() {
  At(now_ + kTelemetryPeriod, Ev::kPlantStep);
  if (!plant_.up) return;
  for (PlantVehicle& v : plant_.vehicles) {
    PlantAdvance(v, now_);
    Message m;
    m.vehicle = v.id;
    m.telemetry = executor::TelemetrySample{v.id, v.t, v.x};
    Write(plant_.telemetry_writer, std::move(m));
  }
}

void Simulation::PlantCommand(const Message& m) {
  PlantVehicle* v = nullptr;
  for (PlantVehicle& p : plant_.vehicles) {
    if (p.id == m.vehicle) v = &p;
  }
  if (v == nullptr) return;
  PlantAdvance(*v, now_);
  const executor::Command& c = m.command;
  std::string refusal;
  bool late = false;
  if (!c.hold) {
    if (c.segments.empty()) refusal = "no segments";
    for (std::size_t i = 0; i < c.segments.size() && refusal.empty(); ++i) {
      const core::TorqueSegment& g = c.segments[i];
      if (!(g.end_time > g.start_time)) refusal = "empty segment " + std::to_string(i);
      if (i > 0 && g.start_time < c.segments[i - 1].end_time) refusal = "overlap at segment " + std::to_string(i);
      if (std::abs(g.u1) > 1.0 || std::abs(g.u2) > 1.0) refusal = "torque beyond limit";
    }
    if (refusal.empty() && c.segments.front().start_time < v->t) {
      late = true;
      refusal = "start_in_past: segment 0 starts at " + std::to_string(c.segments.front().start_time) +
                ", the simulation time is " + std::to_string(v->t);
    }
  }
  // The plant's report on the command: accepted or refused, with its simulation time.
  Message s;
  s.vehicle = v->id;
  s.status.source = Source::kPlant;
  s.status.request_id = c.request_id;
  s.status.command_id = c.command_id;
  s.status.sim_time = v->t;
  if (refusal.empty()) {
    v->segments = c.hold ? std::vector<core::TorqueSegment>{} : c.segments;
    Trace("plant     %s applies command %" PRIu64 " (request %" PRIu64 "%s)", v->id.c_str(), c.command_id, c.request_id,
          c.hold ? ", hold" : "");
    s.status.accepted = true;
    s.status.state = State::kExecuting;  // unused: accepted
    s.status.reason = "command " + std::to_string(c.command_id) + " accepted";
  } else {
    ++result_.stats.refusals;
    s.status.refused = true;
    s.status.late = late;
    s.status.state = State::kAborted;  // unused: refused
    s.status.reason = "command " + std::to_string(c.command_id) + " refused: " + refusal;
  }
  Write(plant_.status_writer, std::move(s));
}

// ---- operators ---------------------------------------------------------------------------------

void Simulation::Operator() {
  if (quiet_) return;
  At(now_ + rng_.Exponential(scenario_.request_interval), Ev::kOperator);
  int writer = console_writer_;
  if (ephemeral_alive_ < kMaxEphemeralClients && rng_.Chance(0.5)) {
    writer = NewWriter("cli-" + std::to_string(writers_.size()), Topic::kRequest, Source::kOperator);
    ++ephemeral_alive_;
  }
  const int vehicle = static_cast<int>(rng_.Below(static_cast<std::uint64_t>(scenario_.vehicles)));
  const int burst = rng_.Chance(scenario_.burst_prob) ? 2 + static_cast<int>(rng_.Below(5)) : 1;
  double at = now_;
  for (int i = 0; i < burst; ++i) {
    At(at, Ev::kOperatorSend, vehicle, 0, writer);
    at += rng_.Uniform(0.001, 0.05);
  }
  if (writer != console_writer_) At(at + rng_.Uniform(0.0, 3.0), Ev::kClientExit, 0, 0, writer);
}

void Simulation::OperatorSend(int vehicle_index, int writer) {
  Message m;
  planner_node::Request& r = m.request;
  r.vehicle_id = fleet_.vehicles[static_cast<std::size_t>(vehicle_index)].id;
  r.request_id = next_request_id_++;
  r.target_angle_rad = rng_.Uniform(-3.0, 3.0);
  r.target_distance = rng_.Chance(0.8) ? 100.0 : rng_.Uniform(2.0, 50.0);
  r.from_current_state = rng_.Chance(scenario_.from_current_prob);
  r.stamp_s = now_;
  if (rng_.Chance(scenario_.bad_request_prob)) {
    switch (rng_.Below(3)) {
      case 0:
        r.target_angle_rad = std::nan("");
        break;
      case 1:
        r.target_distance = 0.5;
        break;
      default:
        r.vehicle_id = "sc-x";
        break;
    }
  }
  m.vehicle = r.vehicle_id;
  ++result_.stats.requests;
  Trace("operator  %s sends request %" PRIu64 " to %s: Psi %.4f R %.1f from %s",
        writers_[static_cast<std::size_t>(writer)].name.c_str(), r.request_id, r.vehicle_id.c_str(), r.target_angle_rad,
        r.target_distance, r.from_current_state ? "current" : "rest");
  Write(writer, std::move(m));
}

// ---- crashes -----------------------------------------------------------------------------------

void Simulation::CrashEvent() {
  if (quiet_) return;
  At(now_ + rng_.Exponential(scenario_.crash_interval), Ev::kCrash);
  if (!CrashesAllowed()) return;
  if (armed_[kPlanner] != Armed::kNone || armed_[kExecutor] != Armed::kNone) return;
  const int node = static_cast<int>(rng_.Below(kNodes));
  const double how = rng_.Uniform();
  if (node == kPlant || how < 0.5) {
    CrashNow(node, "between two inputs");
  } else {
    armed_[node] = how < 0.75 ? Armed::kSync : Armed::kPublish;  // at its next sync / publication
    Trace("arm       %s crash at its next %s", NodeName(node), how < 0.75 ? "journal sync" : "publication");
  }
}

void Simulation::CrashNow(int node, const char* where) {
  ++result_.stats.crashes;
  armed_.fill(Armed::kNone);
  Trace("CRASH     %s (%s)", NodeName(node), where);
  Mix(0xC0FFEE00u + static_cast<unsigned>(node));
  if (node == kPlanner) {
    planner_.service.reset();
    planner_journal_.Crash();
    planner_.up = planner_.serving = false;
    planner_.requests.clear();
    planner_.workers.clear();
    planner_.poll_pending = false;
    ++planner_.incarnation;
    KillWriter(planner_.schedule_writer);
    KillWriter(planner_.status_writer);
  } else if (node == kExecutor) {
    executor_.executor.reset();
    executor_journal_.Crash();
    executor_.up = executor_.serving = false;
    executor_.telemetry.clear();
    executor_.schedules.clear();
    executor_.statuses.clear();
    executor_.planned_deliveries.clear();
    ++executor_.incarnation;
    KillWriter(executor_.command_writer);
    KillWriter(executor_.status_writer);
    KillWriter(executor_.replan_writer);
  } else {
    // The simulator's state is kept as of the crash (a checkpoint), or reset at the restart.
    for (PlantVehicle& v : plant_.vehicles) PlantAdvance(v, now_);
    plant_.up = false;
    ++plant_.incarnation;
    KillWriter(plant_.telemetry_writer);
    KillWriter(plant_.status_writer);
  }
  if (!restart_pending_[static_cast<std::size_t>(node)]) {
    restart_pending_[static_cast<std::size_t>(node)] = true;
    At(now_ + rng_.Uniform(0.01, scenario_.max_down), Ev::kRestart, node);
  }
}

void Simulation::Restart(int node) {
  restart_pending_[static_cast<std::size_t>(node)] = false;
  const std::string gen = std::to_string(writers_.size());
  if (node == kPlanner) {
    ++planner_.incarnation;
    planner_.up = true;
    planner_.serving = false;
    planner_.clock_offset = rng_.Uniform(-600.0, 600.0);
    planner_.service = std::make_unique<planner_node::PlannerService>(fleet_, planner::PlannerOptions(),
                                                                      service_options_, &planner_journal_);
    planner_.workers.assign(static_cast<std::size_t>(scenario_.workers), PlannerProc::Worker{});
    planner_.schedule_writer = NewWriter("planner.schedule-" + gen, Topic::kSchedule, Source::kPlanner);
    planner_.status_writer = NewWriter("planner.status-" + gen, Topic::kStatus, Source::kPlanner);
    Trace("START     planner (incarnation %" PRIu64 ", clock offset %.1f s, settle %.3f)", planner_.incarnation,
          planner_.clock_offset, scenario_.planner_settle);
    Replay(kPlanner, Topic::kStatus, scenario_.planner_settle);
    Replay(kPlanner, Topic::kCommand, scenario_.planner_settle);
    Replay(kPlanner, Topic::kRequest, scenario_.planner_settle);
    At(now_ + scenario_.planner_settle, Ev::kPlannerServe, kPlanner, planner_.incarnation);
  } else if (node == kExecutor) {
    ++executor_.incarnation;
    executor_.up = true;
    executor_.serving = false;
    executor_.clock_offset = rng_.Uniform(-600.0, 600.0);
    std::map<std::string, core::Vehicle> vehicles;
    for (const auto& v : fleet_.vehicles) vehicles[v.id] = v.vehicle;
    executor_.executor = std::make_unique<executor::Executor>(vehicles, executor_options_, &executor_journal_);
    executor_.command_writer = NewWriter("executor.command-" + gen, Topic::kCommand, Source::kExecutor);
    executor_.status_writer = NewWriter("executor.status-" + gen, Topic::kStatus, Source::kExecutor);
    executor_.replan_writer = NewWriter("executor.replan-" + gen, Topic::kRequest, Source::kExecutor);
    delivered_seq_incarnation_.clear();
    delivered_seq_current_.clear();
    Trace("START     executor (incarnation %" PRIu64 ", clock offset %.1f s, settle %.3f)", executor_.incarnation,
          executor_.clock_offset, scenario_.executor_settle);
    Replay(kExecutor, Topic::kSchedule, scenario_.executor_settle);
    Replay(kExecutor, Topic::kStatus, scenario_.executor_settle);
    At(now_ + scenario_.executor_settle, Ev::kExecutorServe, kExecutor, executor_.incarnation);
  } else {
    ++plant_.incarnation;
    const bool first = plant_.telemetry_writer < 0;
    plant_.up = true;
    for (PlantVehicle& v : plant_.vehicles) {
      v.segments.clear();  // a restarted simulator has no pending torques
      if (!first && scenario_.plant_reset) {
        v.x = core::State::Zero();
        v.reset_at = now_;
      }
      v.t = now_;
    }
    plant_.telemetry_writer = NewWriter("plant.telemetry-" + gen, Topic::kTelemetry, Source::kPlant);
    plant_.status_writer = NewWriter("plant.status-" + gen, Topic::kStatus, Source::kPlant);
    Trace("START     plant (%s)", first                   ? "first start"
                                  : scenario_.plant_reset ? "state reset"
                                                          : "state kept, coasting");
    Replay(kPlant, Topic::kCommand, 0.02);
  }
}

// ---- checkers ----------------------------------------------------------------------------------

void Simulation::NoteAdmitted(const std::string& vehicle, std::uint64_t id, View& v, std::uint64_t seq) {
  if (v.received) {
    if (v.seq != seq) {
      Fail("checker 1 (one admission per request): request " + std::to_string(id) + " of " + vehicle +
           " published with admission " + std::to_string(v.seq) + " and " + std::to_string(seq) +
           "; diagnosis I: a durable request outlived the planner's record of it (pruned by count) and was "
           "admitted again after a restart");
    }
    return;
  }
  v.received = true;
  v.seq = seq;
  if (lifecycle::IsReplanId(id)) return;
  ++result_.stats.received;
  if (seq > newest_received_[vehicle]) {
    newest_received_[vehicle] = seq;
    newest_received_id_[vehicle] = id;
  } else if (seq == newest_received_[vehicle]) {
    Fail("checker 1 (one admission per request): requests " + std::to_string(newest_received_id_[vehicle]) + " and " +
         std::to_string(id) + " of " + vehicle + " both have admission " + std::to_string(seq));
  }
}

void Simulation::RecordFinal(const std::string& vehicle, std::uint64_t id, State state, const std::string& reason,
                             Source source) {
  View& v = views_[{vehicle, id}];
  if (v.has_final) {
    if (v.final_state != state || v.final_reason != reason) {
      const bool forgot = v.final_source == Source::kExecutor && source == Source::kExecutor;
      Fail("checker 1 (one final state): request " + std::to_string(id) + " of " + vehicle +
           " ended twice: " + lifecycle::Name(v.final_state) + " by the " + SourceName(v.final_source) + " (\"" +
           v.final_reason + "\"), then " + lifecycle::Name(state) + " by the " + SourceName(source) + " (\"" + reason +
           "\"); diagnosis " +
           (forgot ? "H: the executor forgot the request's final state (records_per_vehicle) and closed it again on a "
                     "re-sent schedule or status"
            : v.final_source == Source::kPlanner && source == Source::kPlanner
                ? "I: a durable request outlived the planner's record of it (pruned by count) and was admitted again "
                  "after a restart"
                : "unclassified"));
    }
    return;
  }
  if (reason.empty()) {
    Fail("checker 3 (final with a reason): request " + std::to_string(id) + " of " + vehicle + " ended " +
         lifecycle::Name(state) + " without a reason");
  }
  v.has_final = true;
  v.final_state = state;
  v.final_reason = reason;
  v.final_source = source;
  v.final_time = now_;
  if (source == Source::kPlanner) v.planner_open = false;  // its record is final, so settled
  if (lifecycle::IsReplanId(id)) return;
  switch (state) {
    case State::kCompleted:
      ++result_.stats.completed;
      break;
    case State::kAborted:
      ++result_.stats.aborted;
      if (reason.find("supersed") != std::string::npos || reason.find("preempted") != std::string::npos) {
        ++result_.stats.superseded;
      }
      break;
    case State::kRejected:
      ++result_.stats.rejected;
      break;
    case State::kPlanFailed:
      ++result_.stats.plan_failed;
      break;
    default:
      break;
  }
}

void Simulation::Observe(const Message& m) {
  Mix(static_cast<std::uint64_t>(m.topic) * 1000003u + static_cast<std::uint64_t>(m.writer));
  Mix(m.vehicle);
  switch (m.topic) {
    case Topic::kRequest: {
      Mix(m.request.request_id);
      View& v = views_[{m.vehicle, m.request.request_id}];
      v.operator_request = !lifecycle::IsReplanId(m.request.request_id);
      v.target = core::Target{m.request.target_angle_rad, m.request.target_distance};
      break;
    }
    case Topic::kSchedule: {
      const executor::Schedule& s = m.schedule;
      Mix(s.request_id);
      Mix(s.admission_seq);
      MixDouble(s.plan_start_sim_time);
      Trace("publish   schedule of %s id %" PRIu64 " seq %" PRIu64 " (%s, start %.4f, t_f %.4f)", m.vehicle.c_str(),
            s.request_id, s.admission_seq, s.optimal ? "optimal" : "not optimal", s.plan_start_sim_time, s.final_time);
      View& v = views_[{m.vehicle, s.request_id}];
      NoteAdmitted(m.vehicle, s.request_id, v, s.admission_seq);
      if (s.optimal && !lifecycle::IsReplanId(s.request_id)) v.planner_open = true;
      break;
    }
    case Topic::kStatus: {
      const StatusBody& b = m.status;
      Mix(b.request_id);
      Mix(static_cast<std::uint64_t>(b.state));
      if (lifecycle::IsFinal(b.state)) Mix(b.reason);  // "planned" reasons hold the solve's wall time
      Trace("publish   status %s of %s id %" PRIu64 " seq %" PRIu64 ": %s: %s", SourceName(b.source), m.vehicle.c_str(),
            b.request_id, b.admission_seq, b.refused ? "command_refused" : lifecycle::Name(b.state), b.reason.c_str());
      if (b.source == Source::kPlant) break;
      const Key key{m.vehicle, b.request_id};
      View& v = views_[key];
      if (b.source == Source::kPlanner && b.admission_seq != 0)
        NoteAdmitted(m.vehicle, b.request_id, v, b.admission_seq);
      if (b.source == Source::kPlanner) v.last_planner_reason = b.reason;
      if (b.source == Source::kExecutor) v.executor_reported = true;
      if (b.source == Source::kPlanner && b.state == State::kPlanned && !lifecycle::IsReplanId(b.request_id)) {
        v.planner_open = true;
      }
      if (lifecycle::IsFinal(b.state)) {
        RecordFinal(m.vehicle, b.request_id, b.state, b.reason, b.source);
        if (b.superseded_by != 0 && !lifecycle::IsReplanId(b.request_id)) {
          superseded_.push_back({m.vehicle, b.request_id, b.superseded_by});
          CheckSupersededBy(superseded_.back());
        }
      } else if (b.source == Source::kExecutor && v.has_final) {
        Fail("checker 1 (one final state): the executor reports request " + std::to_string(b.request_id) + " of " +
             m.vehicle + " " + lifecycle::Name(b.state) + " (\"" + b.reason + "\") after its final state " +
             lifecycle::Name(v.final_state) + " (\"" + v.final_reason + "\")");
      }
      break;
    }
    case Topic::kCommand: {
      const executor::Command& c = m.command;
      Mix(c.command_id);
      Mix(c.request_id);
      Mix(c.hold);
      if (!c.segments.empty()) MixDouble(c.segments.front().start_time);
      ++result_.stats.commands;
      Trace("publish   command %" PRIu64 " to %s for request %" PRIu64 "%s", c.command_id, m.vehicle.c_str(),
            c.request_id, c.hold ? " (hold)" : "");
      const auto it = views_.find({m.vehicle, c.request_id});
      if (it == views_.end() || !it->second.received) {
        Fail("checker 2: command " + std::to_string(c.command_id) + " for request " + std::to_string(c.request_id) +
             " of " + m.vehicle + ", which the planner never admitted");
        break;
      }
      const View& v = it->second;
      // Zero-torque holds only stop the vehicle: the executor ends the request it runs with
      // one (telemetry lost, refusal, re-plan budget), even when a newer admission is known
      // but not yet its RECEIVED (the protocol preempts on the RECEIVED).
      const std::uint64_t newest = c.hold ? 0 : delivered_seq_[m.vehicle];
      if (v.seq < newest) {
        std::string when, why = "unclassified";
        if (delivered_seq_incarnation_[m.vehicle] >= newest) {
          when = " in an earlier batch";
        } else if (delivered_seq_current_[m.vehicle] >= newest) {
          when = " in the same batch";
          if (executor_call_.rfind("OnSchedule(re-plan", 0) == 0) {
            why = "C: a re-plan's schedule is continued although a newer admission was noted in the batch";
          }
        } else {
          when = " before its last restart only";
          why = "F: the newest admission of a vehicle does not survive an executor restart";
        }
        Fail("checker 2 (newest admission wins): " + std::string(c.hold ? "hold " : "") + "command " +
             std::to_string(c.command_id) + " for request " + std::to_string(c.request_id) + " of " + m.vehicle +
             " (admission " + std::to_string(v.seq) + ") after the executor was delivered admission " +
             std::to_string(newest) + when + " (output of " + executor_call_ + ", executor incarnation " +
             std::to_string(executor_.incarnation) + "); diagnosis " + why);
      }
      if (!c.hold && v.has_final) {
        Fail("checker 2: command " + std::to_string(c.command_id) + " for request " + std::to_string(c.request_id) +
             " of " + m.vehicle + " after its final state " + lifecycle::Name(v.final_state) + " (\"" + v.final_reason +
             "\")");
      }
      last_command_[m.vehicle] = LastCommand{true, c.request_id, c.hold, now_};
      ++it->second.commands;
      break;
    }
    case Topic::kTelemetry:
      MixDouble(m.telemetry.sim_time);
      break;
  }
}

void Simulation::CheckMemory() {
  const std::size_t vehicles = fleet_.vehicles.size();
  if (planner_.service) {
    // Per vehicle: records_per_vehicle settled ones, plus the queued, the solving and the
    // newest (never pruned), plus every handed-over request the executor has not
    // acknowledged yet (counted from the outside: planned, no executor report since).
    std::size_t open = 0;
    for (const auto& [key, v] : views_) open += v.operator_request && v.planner_open;
    const std::size_t bound = vehicles * (static_cast<std::size_t>(service_options_.records_per_vehicle) + 3) + open;
    // Right after a restart the journal's uncompacted records (also of requests pruned from
    // memory before the crash) come back; they are pruned at the vehicle's next admission.
    // Bounded meanwhile by the journal's compaction threshold (4 x records + 1024 lines).
    const bool recovering = planner_.recovered_at < 0 || planner_.pruned_since_recover.size() < vehicles ||
                            now_ - planner_.recovered_at < 2.0;
    const std::size_t n = planner_.service->RecordCount();
    result_.stats.max_planner_records = std::max(result_.stats.max_planner_records, n);
    const std::size_t limit = recovering ? 4 * bound + 1024 : bound;
    if (n > limit) {
      Fail("checker 4 (bounded memory): the planner remembers " + std::to_string(n) + " requests, more than " +
           std::to_string(limit) + (recovering ? " (just recovered)" : "") + " (records_per_vehicle " +
           std::to_string(service_options_.records_per_vehicle) + " x " + std::to_string(vehicles) +
           " vehicles + 3 each + " + std::to_string(open) + " unacknowledged)");
    }
  }
  if (executor_.executor) {
    // records_per_vehicle finished ones per vehicle, plus the requests reported planned
    // within the schedule timeout whose schedule has not come yet.
    const double wall = now_ + executor_.clock_offset;
    auto& d = executor_.planned_deliveries;
    while (!d.empty() && wall - d.front().first > executor_options_.schedule_timeout_s + 2 * kExecutorLoop)
      d.pop_front();
    std::set<Key> awaiting;
    for (const auto& p : d) awaiting.insert(p.second);
    const std::size_t bound =
        vehicles * static_cast<std::size_t>(executor_options_.records_per_vehicle) + awaiting.size();
    const std::size_t n = executor_.executor->RecordCount();
    result_.stats.max_executor_records = std::max(result_.stats.max_executor_records, n);
    if (n > bound) {
      Fail("checker 4 (bounded memory): the executor remembers " + std::to_string(n) + " requests, more than " +
           std::to_string(bound));
    }
  }
}

bool Simulation::Settled() const {
  if (!AllUp() || !planner_.serving || !executor_.serving) return false;
  for (const auto& [key, v] : views_) {
    if (v.operator_request && v.received && !v.has_final) return false;
  }
  for (const auto& w : planner_.workers) {
    if (w.busy) return false;
  }
  if (planner_.service->HasWork()) return false;
  for (const auto& v : fleet_.vehicles) {
    if (executor_.executor->IsExecuting(v.id)) return false;
  }
  return true;
}

void Simulation::QuietCheck() {
  if (!quiet_) {
    quiet_ = true;  // no more requests, no more crashes
    armed_.fill(Armed::kNone);
    Trace("QUIET     no more requests or crashes");
  }
  if (Settled()) {
    if (settled_since_ < 0) settled_since_ = now_;
    // A while longer: late duplicates and re-sends must not change anything.
    if (now_ - settled_since_ >= 2.0) {
      stop_ = true;
      return;
    }
  } else {
    settled_since_ = -1.0;
  }
  if (now_ - scenario_.active_time > quiet_bound_) {
    stop_ = true;
    return;
  }
  At(now_ + 0.25, Ev::kQuietCheck);
}

void Simulation::CheckEnd() {
  const double quiet_for = now_ - scenario_.active_time;
  for (const auto& [key, v] : views_) {
    if (!v.operator_request || !v.received || v.has_final) continue;
    // A diagnosis from what was published (docs of the bugs found: the test's report).
    std::string why = "unclassified";
    if (v.planner_final_withheld) {
      why =
          "B: its final state was journaled by the planner, a crash kept it from going out, and Recover() did not "
          "publish it again";
    } else if (v.last_planner_reason.rfind("planned before a planner restart; solving it again failed", 0) == 0) {
      why = "D: re-solved after a planner restart without success, reported planned without a schedule, never re-sent";
    } else if (v.executor_reported && v.commands == 0) {
      why = "A: the executor reported it executing without having sent a command for it, and forgot it in a crash";
    }
    Fail("checker 3 (every acknowledged request ends): request " + std::to_string(key.second) + " of " + key.first +
         " (admission " + std::to_string(v.seq) + ") has no final state after " + std::to_string(quiet_for) +
         " time units of quiet (bound " + std::to_string(quiet_bound_) + "); diagnosis " + why);
    return;
  }
  for (const auto& vc : fleet_.vehicles) {
    const std::string& id = vc.id;
    const auto newest = newest_received_id_.find(id);
    if (newest == newest_received_id_.end()) continue;
    const View& n = views_.at({id, newest->second});
    const LastCommand& last = last_command_[id];
    if (last.any && last.request_id != newest->second) {
      if (n.final_state == State::kCompleted) {
        Fail("checker 3 (newest wins): " + id + "'s newest request " + std::to_string(newest->second) +
             " is completed, but the last command served request " + std::to_string(last.request_id));
        return;
      }
    } else if (!last.any && n.final_state == State::kCompleted) {
      Fail("checker 3 (newest wins): " + id + "'s newest request " + std::to_string(newest->second) +
           " is completed, but no command was ever sent");
      return;
    }
    if (n.final_state == State::kCompleted) {
      const PlantVehicle* p = nullptr;
      for (const PlantVehicle& q : plant_.vehicles) {
        if (q.id == id) p = &q;
      }
      // A plant reset (the vehicle put back to zero) after the completion was decided moves
      // it off a target it reached; the completion may have gone out later, re-published
      // from the executor's journal after a crash (seed 1544).
      if (p->reset_at < std::min(n.final_time, n.completion_decided_at)) {
        const double error = core::PointingError(n.target, p->x);
        const double rate = std::max(std::abs(p->x(1)), std::abs(p->x(3)));
        if (!(std::abs(error) <= 1e-3 && rate <= 1e-3)) {
          Fail("checker 3 (newest wins): " + id + "'s newest request " + std::to_string(newest->second) +
               " is completed but the vehicle ended with pointing error " + std::to_string(error) + " rad, rate " +
               std::to_string(rate));
          return;
        }
      }
    }
  }
  for (const Superseded& s : superseded_) {
    if (failed_) return;
    CheckSupersededBy(s, true);
  }
  // Settled, nothing in flight: only settled records are left.
  const std::size_t vehicles = fleet_.vehicles.size();
  if (planner_.service && planner_.service->RecordCount() >
                              vehicles * (static_cast<std::size_t>(service_options_.records_per_vehicle) + 3)) {
    std::size_t open = 0;
    for (const auto& [key, v] : views_) open += v.operator_request && v.planner_open;
    if (open == 0 && planner_.pruned_since_recover.size() == vehicles) {
      Fail("checker 4 (bounded memory): the planner remembers " + std::to_string(planner_.service->RecordCount()) +
           " requests when quiet");
    }
  }
}

Result Simulation::Run() {
  Build();
  const double hard_stop = scenario_.active_time + quiet_bound_ + 5.0;
  while (!stop_ && !events_.empty()) {
    Event e = events_.top();
    events_.pop();
    if (e.time > hard_stop) break;
    now_ = e.time;
    ++result_.stats.steps;
    switch (e.kind) {
      case Ev::kDeliver:
        Deliver(e);
        break;
      case Ev::kPlannerPoll:
        if (planner_.up && planner_.serving && e.incarnation == planner_.incarnation) PlannerPoll();
        break;
      case Ev::kPlannerTick:
        if (planner_.up && planner_.serving && e.incarnation == planner_.incarnation) PlannerTick();
        break;
      case Ev::kPlannerServe:
        if (planner_.up && e.incarnation == planner_.incarnation) PlannerServe();
        break;
      case Ev::kWorkerDone:
        if (planner_.up && e.incarnation == planner_.incarnation) WorkerDone(e.index);
        break;
      case Ev::kExecutorStep:
        if (executor_.up && executor_.serving && e.incarnation == executor_.incarnation) ExecutorLoop();
        break;
      case Ev::kExecutorServe:
        if (executor_.up && e.incarnation == executor_.incarnation) ExecutorServe();
        break;
      case Ev::kPlantStep:
        PlantStep();
        break;
      case Ev::kOperator:
        Operator();
        break;
      case Ev::kOperatorSend:
        OperatorSend(e.node, e.index);
        break;
      case Ev::kClientExit:
        Trace("operator  %s exits", writers_[static_cast<std::size_t>(e.index)].name.c_str());
        KillWriter(e.index);
        --ephemeral_alive_;
        break;
      case Ev::kCrash:
        CrashEvent();
        break;
      case Ev::kRestart:
        Restart(e.node);
        break;
      case Ev::kQuietCheck:
        QuietCheck();
        break;
    }
    if (!failed_) CheckMemory();
  }
  if (!failed_) CheckEnd();
  result_.stats.sim_time = now_;
  return result_;
}

// ---- the test ----------------------------------------------------------------------------------

std::uint64_t EnvNumber(const char* name, std::uint64_t fallback) {
  const char* v = std::getenv(name);
  if (v == nullptr || *v == '\0') return fallback;
  return std::strtoull(v, nullptr, 10);
}

void PrintTrace(const Result& r, std::size_t last_lines) {
  const std::size_t from = r.trace.size() > last_lines ? r.trace.size() - last_lines : 0;
  if (from > 0) std::printf("... (%zu earlier trace lines)\n", from);
  for (std::size_t i = from; i < r.trace.size(); ++i) std::printf("%s\n", r.trace[i].c_str());
}

std::string Summary(const Stats& s) {
  char line[768];
  std::snprintf(line, sizeof line,
                "%" PRIu64 " schedules, %" PRIu64 " steps, %" PRIu64 " crashes, checks passed (%" PRIu64
                " requests, %" PRIu64 " acknowledged: %" PRIu64 " completed, %" PRIu64 " aborted (%" PRIu64
                " superseded or preempted), %" PRIu64 " rejected, %" PRIu64 " plan_failed; %" PRIu64
                " commands, %" PRIu64 " re-plans, %" PRIu64 " plant refusals, %" PRIu64 " messages, %" PRIu64
                " lost, %" PRIu64 " duplicated; %.0f time units simulated; most records: planner %zu, executor %zu)",
                s.seeds, s.steps, s.crashes, s.requests, s.received, s.completed, s.aborted, s.superseded, s.rejected,
                s.plan_failed, s.commands, s.replans, s.refusals, s.messages, s.lost, s.duplicates, s.sim_time,
                s.max_planner_records, s.max_executor_records);
  return line;
}

// Seeds of the default range that fail on bugs of the cores (planner_service.cpp,
// executor.cpp; diagnoses A-J of the file's header, all fixed since). The default run skips
// them; RETARGET_SIM_RUN_KNOWN=1 runs them too. Any change of the cores' behaviour reshuffles
// every schedule after its first difference, so after a fix run the default range with
// RETARGET_SIM_RUN_KNOWN=1 RETARGET_SIM_MAX_FAILURES=1000 and replace this list by the seeds
// that still fail (the message of each names its diagnosis), ideally by none.
struct KnownFailure {
  std::uint64_t seed;
  char diagnosis;
};
// Empty since the fixes of A-J (all of 1..7000 pass with RETARGET_SIM_RUN_KNOWN=1).
constexpr std::array<KnownFailure, 0> kKnownFailures{};

const KnownFailure* Known(std::uint64_t seed) {
  for (const KnownFailure& k : kKnownFailures) {
    if (k.seed == seed) return &k;
  }
  return nullptr;
}

// Seeds that once failed, run in every build (each is a few ms): 8312 (diagnosis F: the newest
// admission known after an executor restart only from its PLANNED status, an older schedule
// started first), 2821 and 8470 (a newer admission known from a PLANNED or final status while
// an older request flew on), found by RETARGET_SIM_SEEDS=10000; 5285 and 7558 failed in
// earlier versions (classes F and H).
TEST(LifecycleSimulation, SeedsThatOnceFailed) {
  for (const std::uint64_t seed : {8312u, 2821u, 8470u, 5285u, 7558u}) {
    const Result r = Simulation(seed, false).Run();
    EXPECT_TRUE(r.ok) << r.failure << "\n  replay: RETARGET_SIM_SEED=" << seed << " RETARGET_SIM_TRACE=1 "
                      << "retarget_lifecycle_simulation_test";
  }
}

TEST(LifecycleSimulation, InvariantsHoldOverRandomSchedules) {
  const char* one = std::getenv("RETARGET_SIM_SEED");
#ifdef RETARGET_SIM_SANITIZED
  const std::uint64_t default_seeds = 200;
#else
  const std::uint64_t default_seeds = 2000;
#endif
  const std::uint64_t first = one ? EnvNumber("RETARGET_SIM_SEED", 1) : EnvNumber("RETARGET_SIM_FIRST_SEED", 1);
  const std::uint64_t count = one ? 1 : EnvNumber("RETARGET_SIM_SEEDS", default_seeds);
  const bool trace = one && EnvNumber("RETARGET_SIM_TRACE", 0) != 0;
  const bool run_known = one || EnvNumber("RETARGET_SIM_RUN_KNOWN", 0) != 0;
  const std::size_t max_failures = EnvNumber("RETARGET_SIM_MAX_FAILURES", 5);
  const auto start = std::chrono::steady_clock::now();
  Stats total;
  std::vector<Result> failures;
  std::vector<std::uint64_t> skipped;
  for (std::uint64_t seed = first; seed < first + count; ++seed) {
    const KnownFailure* known = Known(seed);
    if (known && !run_known) {
      skipped.push_back(seed);
      continue;
    }
    Result r = Simulation(seed, trace).Run();
    total.Add(r.stats);
    if (trace) {
      PrintTrace(r, static_cast<std::size_t>(-1));
      std::printf("%s\n", r.ok ? "checks passed" : r.failure.c_str());
      return;
    }
    if (known && r.ok) {
      std::printf("seed %" PRIu64 ", listed as failing (diagnosis %c), passes: update kKnownFailures\n", seed,
                  known->diagnosis);
    }
    if (!r.ok) {
      failures.push_back(std::move(r));
      if (failures.size() >= max_failures) break;
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::string summary = Summary(total);
  if (!failures.empty()) {
    summary.replace(summary.find("checks passed"), 13, std::to_string(failures.size()) + " FAILED");
  }
  std::printf("%s\n", summary.c_str());
  std::printf("seeds %" PRIu64 "..%" PRIu64 " in %.1f s", first, first + count - 1, seconds);
  if (!skipped.empty()) {
    std::printf(
        "; %zu seeds skipped that fail on known bugs of the cores (kKnownFailures; RETARGET_SIM_RUN_KNOWN=1 "
        "runs them):",
        skipped.size());
    for (const std::uint64_t k : skipped) std::printf(" %" PRIu64 "%c", k, Known(k)->diagnosis);
  }
  std::printf("\n");
  for (const Result& f : failures) {
    ADD_FAILURE() << f.failure << "\n  replay: RETARGET_SIM_SEED=" << f.seed << " RETARGET_SIM_TRACE=1 "
                  << "retarget_lifecycle_simulation_test";
  }
  if (!failures.empty()) {
    // The run is deterministic: replay the first failing seed with its trace.
    Result replay = Simulation(failures.front().seed, true).Run();
    std::printf("---- trace of seed %" PRIu64 " (last 400 lines) ----\n", replay.seed);
    PrintTrace(replay, 400);
    if (const char* file = std::getenv("RETARGET_SIM_TRACE_FILE")) {
      std::ofstream out(file);
      for (const std::string& line : replay.trace) out << line << "\n";
      std::printf("full trace written to %s\n", file);
    }
    EXPECT_EQ(replay.failure, failures.front().failure) << "the replay differs: the simulation is not deterministic";
  }
}

TEST(LifecycleSimulation, SameSeedSameRun) {
  for (std::uint64_t seed : {3u, 77u, 1234u}) {
    const Result a = Simulation(seed, false).Run();
    const Result b = Simulation(seed, true).Run();  // tracing changes nothing
    EXPECT_EQ(a.fingerprint, b.fingerprint) << "seed " << seed;
    EXPECT_EQ(a.stats.steps, b.stats.steps) << "seed " << seed;
    EXPECT_EQ(a.failure, b.failure) << "seed " << seed;
  }
}

}  // namespace
}  // namespace retarget::simulation
