#include "retarget/planner_node/planner_service.hpp"

#include "retarget/common/log.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace retarget::planner_node {
namespace {

using lifecycle::State;

// Finals re-published per vehicle after a restart: enough to refill the status writer's
// durable history (config/dds_profiles.xml) for clients that wait on a request.
constexpr std::size_t kRepublishPerVehicle = 8;

std::string Fmt(double v) {
  std::ostringstream out;
  out.precision(6);
  out << v;
  return out.str();
}

std::string Id(std::uint64_t id) { return std::to_string(id); }

Publication Status(const Request& request, std::uint64_t seq, State state, std::string reason) {
  Publication p;
  p.request = request;
  p.admission_seq = seq;
  p.state = state;
  p.reason = std::move(reason);
  return p;
}

}  // namespace

bool ServiceOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* what) {
    if (error) *error = what;
    return false;
  };
  if (!(std::isfinite(planning_lead_time) && planning_lead_time > 0)) return fail("planning_lead_time must be > 0");
  if (!(std::isfinite(rest_rate_tolerance) && rest_rate_tolerance > 0)) return fail("rest_rate_tolerance must be > 0");
  if (records_per_vehicle < 1) return fail("retention.max_records must be >= 1");
  if (!(std::isfinite(retransmit_interval_s) && retransmit_interval_s > 0)) {
    return fail("retransmit_interval_s must be > 0");
  }
  if (planner_id.empty() || planner_id.size() > 64 ||
      !std::all_of(planner_id.begin(), planner_id.end(), [](char c) { return c > ' ' && c < 127; })) {
    return fail("planner_id must be 1..64 printable characters without spaces");
  }
  if (!(std::isfinite(member_lease_s) && member_lease_s > 0)) return fail("failover.lease_s must be > 0");
  if (!(std::isfinite(takeover_delay_s) && takeover_delay_s >= 0)) return fail("failover.takeover_delay_s must be >= 0");
  return true;
}

PlannerService::PlannerService(config::Fleet fleet, planner::PlannerOptions planner_options,
                               ServiceOptions options, journal::Journal* journal)
    : fleet_(std::move(fleet)), options_(options), planner_(planner_options), journal_(journal) {
  std::string error;
  if (!options_.IsValid(&error)) throw std::invalid_argument("planner service options: " + error);
  members_ = {options_.planner_id};
}

// ---- journal -----------------------------------------------------------------------------
// Records (one line each, journal::Fields):
//   S vehicle latest_seq latest_request_id          admission order floor (compaction)
//   A vehicle id seq angle distance from_current replaces   admitted (acknowledged)
//   P vehicle id planned_time                       handed over: schedule published
//   K vehicle id                                    the executor acknowledged the hand-over
//   F vehicle id state superseded_by planned_time reason    final state published
//   X vehicle id                                    ended by another planner (several planners);
//                                                   remembered, never published by this one

// The admission line of a record; the manoeuvre is its last field (absent in journals written
// before stops existed: read as a pointing).
std::string PlannerService::AdmissionLine(const Record& r) {
  const Request& q = r.request;
  return journal::Fields("A")
      .Add(q.vehicle_id)
      .Add(q.request_id)
      .Add(r.seq)
      .Add(q.target_angle_rad)
      .Add(q.target_distance)
      .Add(q.from_current_state)
      .Add(q.replaces_request_id)
      .Add(q.manoeuvre == core::Manoeuvre::kStop)
      .str();
}

void PlannerService::JournalRecord(const Record& r) {
  if (!journal_) return;
  journal_->Append(AdmissionLine(r));
  ++journal_appends_;
  dirty_ = true;
}

Publication PlannerService::Final(Record& r, State state, std::string reason, std::uint64_t superseded_by) {
  r.phase = Phase::kFinal;
  r.final_state = state;
  r.reason = std::move(reason);
  r.superseded_by = superseded_by;
  r.answer.reset();
  JournalFinal(r);
  return Republish(r);
}

void PlannerService::JournalFinal(const Record& r) {
  if (!journal_) return;
  journal_->Append(journal::Fields("F")
                       .Add(r.request.vehicle_id)
                       .Add(r.request.request_id)
                       .Add(static_cast<std::uint64_t>(r.final_state))
                       .Add(r.superseded_by)
                       .Add(r.planned_time)
                       .Add(r.reason)
                       .str());
  ++journal_appends_;
  dirty_ = true;
}

Publication PlannerService::Republish(const Record& r) const {
  Publication p = Status(r.request, r.seq, r.final_state, r.reason);
  p.superseded_by = r.superseded_by;
  p.planned_time = r.planned_time;
  return p;
}

void PlannerService::SyncJournal() {
  if (!journal_ || !dirty_) return;
  journal_->Sync();
  dirty_ = false;
  CompactIfNeeded();
}

void PlannerService::CompactIfNeeded() {
  if (journal_appends_ < 4 * records_.size() + 1024) return;
  std::vector<std::string> snapshot;
  for (const auto& [vehicle, q] : queues_) {
    snapshot.push_back(journal::Fields("S").Add(vehicle).Add(q.latest_seq).Add(q.latest_request_id).str());
    for (const std::uint64_t id : q.order) {
      const Record& r = records_.at({vehicle, id});
      snapshot.push_back(AdmissionLine(r));
      if (r.phase == Phase::kHandedOver) {
        snapshot.push_back(journal::Fields("P").Add(vehicle).Add(id).Add(r.planned_time).str());
        if (r.acknowledged) snapshot.push_back(journal::Fields("K").Add(vehicle).Add(id).str());
      } else if (r.phase == Phase::kFinal && r.elsewhere) {
        snapshot.push_back(journal::Fields("X").Add(vehicle).Add(id).str());
      } else if (r.phase == Phase::kFinal) {
        snapshot.push_back(journal::Fields("F")
                               .Add(vehicle)
                               .Add(id)
                               .Add(static_cast<std::uint64_t>(r.final_state))
                               .Add(r.superseded_by)
                               .Add(r.planned_time)
                               .Add(r.reason)
                               .str());
      }
    }
  }
  journal_->Rewrite(snapshot);
  journal_appends_ = snapshot.size();
}

std::vector<Publication> PlannerService::Recover() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<Publication> out;
  if (!journal_) return out;
  std::size_t damaged = 0;
  std::map<std::string, std::vector<std::uint64_t>> finalized;  // per vehicle, in journal order
  const std::vector<std::string> lines = journal_->Load();
  journal_appends_ = lines.size();
  for (const std::string& line : lines) {
    try {
      const journal::Record j(line);
      const std::string vehicle = j.Text(1);
      VehicleQueue& q = queues_[vehicle];
      if (j.tag() == "S") {
        q.latest_seq = std::max(q.latest_seq, j.Unsigned(2));
        q.latest_request_id = j.Unsigned(3);
        continue;
      }
      const Key key{vehicle, j.Unsigned(2)};
      if (j.tag() == "A") {
        Record r;
        r.request.vehicle_id = vehicle;
        r.request.request_id = key.second;
        r.seq = j.Unsigned(3);
        r.request.target_angle_rad = j.Number(4);
        r.request.target_distance = j.Number(5);
        r.request.from_current_state = j.Flag(6);
        r.request.replaces_request_id = j.Unsigned(7);
        if (j.size() > 8 && j.Flag(8)) r.request.manoeuvre = core::Manoeuvre::kStop;
        if (records_.count(key) == 0) Remember(q, key.second);
        records_[key] = r;
        if (r.request.replaces_request_id == 0 && r.seq >= q.latest_seq) {
          q.latest_seq = r.seq;
          q.latest_request_id = key.second;
        }
        continue;
      }
      auto it = records_.find(key);
      if (it == records_.end()) continue;  // its admission was compacted away
      Record& r = it->second;
      if (j.tag() == "P") {
        r.phase = Phase::kHandedOver;
        r.planned_time = j.Number(3);
        r.resend_needed = r.request.replaces_request_id == 0;
        r.acknowledged = r.request.replaces_request_id != 0;
      } else if (j.tag() == "K") {
        r.acknowledged = true;
        r.resend_needed = false;
      } else if (j.tag() == "X") {
        r.phase = Phase::kFinal;
        r.elsewhere = true;
        r.reason = "ended by another planner";
      } else if (j.tag() == "F") {
        finalized[vehicle].push_back(key.second);
        r.elsewhere = false;
        r.phase = Phase::kFinal;
        r.final_state = static_cast<State>(j.Unsigned(3));
        r.superseded_by = j.Unsigned(4);
        r.planned_time = j.Number(5);
        r.reason = j.Text(6);
      }
    } catch (const std::exception&) {
      ++damaged;
    }
  }
  if (damaged > 0) log::Warn("{} damaged journal records skipped", damaged);
  // The last few final states of each vehicle again, in the order they were made (the
  // newest finals are the ones a crash may have kept off the wire), then the queue.
  for (const auto& [vehicle, ids] : finalized) {
    std::vector<const Record*> finals;
    for (auto id = ids.rbegin(); id != ids.rend() && finals.size() < kRepublishPerVehicle; ++id) {
      const auto r = records_.find({vehicle, *id});
      if (r != records_.end() && r->second.phase == Phase::kFinal && !r->second.elsewhere &&
          std::find(finals.begin(), finals.end(), &r->second) == finals.end()) {
        finals.push_back(&r->second);
      }
    }
    for (auto r = finals.rbegin(); r != finals.rend(); ++r) out.push_back(Republish(**r));
  }
  recovered_ = true;
  for (auto& [vehicle, q] : queues_) {
    for (const std::uint64_t id : q.order) {
      Record& r = records_.at({vehicle, id});
      // Queued when the planner stopped: the newest is queued again, Queue() closes older ones.
      // A vehicle this planner does not serve yet waits for its takeover (TakeOver).
      if (r.phase == Phase::kQueued && ServesLocked(vehicle)) Queue(q, r, out);
    }
  }
  SyncJournal();
  return out;
}

void PlannerService::ObserveAdmissionFloor(const std::string& vehicle_id, std::uint64_t seq) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (fleet_.Find(vehicle_id) == nullptr) return;
  // Before serving: every vehicle. After: only the vehicles another planner serves (their
  // floor is where a takeover continues from).
  if (recovered_ && ServesLocked(vehicle_id)) return;
  VehicleQueue& q = queues_[vehicle_id];
  q.latest_seq = std::max(q.latest_seq, seq);
}

void PlannerService::ObserveTelemetry(const std::string& vehicle_id, double sim_time, const core::State& state) {
  std::lock_guard<std::mutex> lock(mutex_);
  Observation& o = observations_[vehicle_id];
  o.sim_time = sim_time;
  o.state = state;
}

void PlannerService::ObserveCommand(const std::string& vehicle_id, bool hold,
                                    std::vector<core::TorqueSegment> segments) {
  std::lock_guard<std::mutex> lock(mutex_);
  observations_[vehicle_id].segments = hold ? std::vector<core::TorqueSegment>{} : std::move(segments);
}

void PlannerService::ObserveExecutorStatus(const std::string& vehicle_id, std::uint64_t request_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (fleet_.Find(vehicle_id) != nullptr) Bus(vehicle_id, request_id).executor = true;
  auto it = records_.find({vehicle_id, request_id});
  if (it == records_.end() || it->second.phase != Phase::kHandedOver || it->second.acknowledged) return;
  it->second.acknowledged = true;
  it->second.resend_needed = false;
  it->second.answer.reset();
  if (journal_) {
    journal_->Append(journal::Fields("K").Add(vehicle_id).Add(request_id).str());
    ++journal_appends_;
    dirty_ = true;  // synced with the next batch: losing it costs one re-sent schedule
  }
}

bool PlannerService::SameContent(const Request& a, const Request& b) {
  auto same = [](double x, double y) { return x == y || (std::isnan(x) && std::isnan(y)); };
  if (a.manoeuvre != b.manoeuvre) return false;
  const bool stop = a.manoeuvre == core::Manoeuvre::kStop;  // its target is ignored
  return (stop || (same(a.target_angle_rad, b.target_angle_rad) && same(a.target_distance, b.target_distance))) &&
         a.from_current_state == b.from_current_state && a.replaces_request_id == b.replaces_request_id;
}

void PlannerService::Remember(VehicleQueue& q, std::uint64_t request_id) { q.order.push_back(request_id); }

void PlannerService::Queue(VehicleQueue& q, Record& r, std::vector<Publication>& out) {
  if (q.pending) {
    Record& older = records_.at({r.request.vehicle_id, *q.pending});
    if (older.phase == Phase::kQueued) {
      out.push_back(Final(older, State::kAborted,
                          "superseded by request " + Id(r.request.request_id) + " before it was planned",
                          r.request.request_id));
    }
  }
  q.pending = r.request.request_id;
  q.pending_order = ++admission_counter_;
}

std::optional<Publication> PlannerService::AdmitOne(const Request& request) {
  if (!request.invalid_reason.empty()) {
    return Status(request, 0, State::kRejected, "invalid request: " + request.invalid_reason);
  }
  const config::VehicleConfig* vehicle = fleet_.Find(request.vehicle_id);
  if (vehicle == nullptr) {
    std::string known;
    for (const auto& v : fleet_.vehicles) known += (known.empty() ? "" : ", ") + v.id;
    return Status(request, 0, State::kRejected,
                  "unknown vehicle '" + request.vehicle_id + "' (this planner knows: " + known + ")");
  }
  const Key key{request.vehicle_id, request.request_id};
  const auto found = records_.find(key);
  if (found != records_.end()) {
    const Record& r = found->second;
    if (!SameContent(r.request, request)) {
      return Status(request, 0, State::kRejected,
                    "request id " + Id(request.request_id) + " of " + request.vehicle_id +
                        " was already used for Psi = " + Fmt(r.request.target_angle_rad) + " rad, R = " +
                        Fmt(r.request.target_distance) + "; use a new request id");
    }
    if (r.phase == Phase::kFinal && r.elsewhere) return std::nullopt;  // its final is another planner's
    if (r.phase == Phase::kFinal) return Republish(r);
    if (r.phase == Phase::kHandedOver && r.answer) {
      Publication p = Status(r.request, r.seq, State::kPlanned, r.answer->reason);
      p.planned_time = r.planned_time;
      p.schedule = r.answer;
      return p;
    }
    return std::nullopt;  // queued, being solved, or handed over: its owner answers
  }
  if (request.request_id == 0) return Status(request, 0, State::kRejected, "request id 0 is reserved; use an id >= 1");
  const bool replan = request.replaces_request_id != 0;
  if (!replan && lifecycle::IsReplanId(request.request_id)) {
    return Status(request, 0, State::kRejected,
                  "request ids with the top bit set are reserved for the executor's re-plans");
  }
  if (request.manoeuvre != core::Manoeuvre::kStop) {
    try {
      core::Target{request.target_angle_rad, request.target_distance}.Validate();
    } catch (const std::invalid_argument& e) {
      return Status(request, 0, State::kRejected, e.what());
    }
  }
  VehicleQueue& q = queues_[request.vehicle_id];
  Record r;
  r.request = request;
  if (replan) {
    const auto op = records_.find({request.vehicle_id, request.replaces_request_id});
    if (op == records_.end()) {
      // A replay of the executor's durable re-plan history (the request it served was
      // forgotten long ago): nobody waits for it; answering would give the re-plan id a
      // second final state. An executor really waiting times out (replan_timeout_s).
      log::Warn("ignored re-plan {} of {}: request {} is not remembered", request.request_id, request.vehicle_id,
                request.replaces_request_id);
      return std::nullopt;
    }
    r.seq = op->second.seq;
    const bool newest = op->second.seq == q.latest_seq && request.replaces_request_id == q.latest_request_id;
    const bool handed_over = op->second.phase == Phase::kHandedOver;
    if (!newest || !handed_over) {
      Remember(q, request.request_id);
      Record& stored = records_[key] = r;
      JournalRecord(stored);
      if (!newest) {
        return Final(stored, State::kAborted,
                     "re-plan of request " + Id(request.replaces_request_id) + ", superseded by request " +
                         Id(q.latest_request_id),
                     q.latest_request_id);
      }
      return Final(stored, State::kRejected,
                   "re-plan of request " + Id(request.replaces_request_id) + ", which has no schedule");
    }
  } else {
    r.seq = ++q.latest_seq;
    q.latest_request_id = request.request_id;
  }
  Remember(q, request.request_id);
  Record& stored = records_[key] = r;
  JournalRecord(stored);
  std::vector<Publication> closed;
  Queue(q, stored, closed);
  std::ostringstream what;
  what.precision(6);
  if (request.manoeuvre == core::Manoeuvre::kStop) {
    what << "planning a stop (brake to rest, angles free)";
  } else {
    what << "planning Psi = " << request.target_angle_rad * 180.0 / M_PI << " deg, R = " << request.target_distance;
  }
  what << ", from " << (request.from_current_state ? "the current state" : "rest");
  if (replan) what << " (re-plan of request " << request.replaces_request_id << ")";
  if (request.vehicle) {
    const Request::Parameters& v = *request.vehicle;
    what << " for the identified vehicle I = (" << v.mass.I1 << ", " << v.mass.I2 << ", " << v.mass.I3 << ", "
         << v.mass.I4 << "), T = (" << v.torque_limit_1 << ", " << v.torque_limit_2 << ")";
  }
  what << "; admission " << stored.seq << " of " << request.vehicle_id;
  // Back-pressure, said rather than timed out: the solves ahead of this one (queued earlier
  // for other vehicles, or running), which the worker threads take oldest first.
  std::size_t ahead = 0;
  for (const auto& [other_vehicle, other] : queues_) {
    if (other_vehicle == request.vehicle_id) {
      ahead += other.solving ? 1 : 0;
      continue;
    }
    ahead += (other.solving ? 1 : 0) + (other.pending && other.pending_order < q.pending_order ? 1 : 0);
  }
  if (ahead > 0) what << "; queued behind " << ahead << (ahead == 1 ? " solve" : " solves");
  // The closure of a superseded queued request goes out with this acknowledgement.
  pending_closures_.insert(pending_closures_.end(), closed.begin(), closed.end());
  return Status(request, stored.seq, State::kReceived, what.str());
}

std::vector<Publication> PlannerService::Admit(const std::vector<Request>& requests) {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<Publication> out;
  for (const Request& request : requests) {
    if (!ServesLocked(request.vehicle_id)) {
      // Another planner serves it (or this one takes it over soon): kept, so a takeover
      // loses no request that its owner read but never acknowledged.
      if (fleet_.Find(request.vehicle_id) == nullptr) continue;  // its owner rejects it
      std::deque<Request>& kept = shadow_[request.vehicle_id];
      const bool known = std::any_of(kept.begin(), kept.end(), [&](const Request& k) {
        return k.request_id == request.request_id;
      });
      if (!known) kept.push_back(request);
      while (kept.size() > static_cast<std::size_t>(options_.records_per_vehicle)) kept.pop_front();
      continue;
    }
    std::optional<Publication> p = AdmitOne(request);
    for (Publication& c : pending_closures_) out.push_back(std::move(c));
    pending_closures_.clear();
    if (p) out.push_back(std::move(*p));
    auto q = queues_.find(request.vehicle_id);
    if (q != queues_.end()) Prune(q->second, request.vehicle_id);
  }
  SyncJournal();  // acknowledged only once durable
  return out;
}

std::optional<Job> PlannerService::TakeJob() {
  std::lock_guard<std::mutex> lock(mutex_);
  VehicleQueue* best = nullptr;
  const std::string* best_vehicle = nullptr;
  for (auto& [vehicle, q] : queues_) {
    if (!q.pending || q.solving) continue;
    if (best == nullptr || q.pending_order < best->pending_order) {
      best = &q;
      best_vehicle = &vehicle;
    }
  }
  if (best == nullptr) return std::nullopt;
  Record& r = records_.at({*best_vehicle, *best->pending});
  best->pending.reset();
  best->solving = true;
  if (r.phase == Phase::kQueued) r.phase = Phase::kSolving;
  return Job{r.request, r.seq};
}

bool PlannerService::HasWork() const {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& [vehicle, q] : queues_) {
    if (q.pending || q.solving) return true;
  }
  return false;
}

std::size_t PlannerService::RecordCount() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return records_.size();
}

Answer PlannerService::Solve(const Job& job) {
  const Request& request = job.request;
  auto reject = [](std::string reason) {
    Answer a;
    a.kind = Answer::Kind::kRejected;
    a.reason = std::move(reason);
    return a;
  };
  const config::VehicleConfig* vehicle = fleet_.Find(request.vehicle_id);
  if (vehicle == nullptr) return reject("unknown vehicle '" + request.vehicle_id + "'");
  Observation seen;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = observations_.find(request.vehicle_id);
    if (it != observations_.end()) seen = it->second;
  }
  Answer answer;
  planner::PlanningProblem problem;
  problem.vehicle = vehicle->vehicle;
  if (request.vehicle) {
    problem.vehicle.mass = request.vehicle->mass;
    problem.vehicle.torque_limit_1 = request.vehicle->torque_limit_1;
    problem.vehicle.torque_limit_2 = request.vehicle->torque_limit_2;
    try {
      problem.vehicle.Validate();
    } catch (const std::exception& e) {
      return reject(std::string("the identified vehicle is not valid: ") + e.what());
    }
  }
  problem.target = core::Target{request.target_angle_rad, request.target_distance};
  problem.manoeuvre = request.manoeuvre;
  if (request.from_current_state) {
    if (!seen.sim_time) {
      return reject("no telemetry from " + request.vehicle_id +
                    " yet: cannot plan from its current state (is plant_sim running on this domain?)");
    }
    const double start = *seen.sim_time + std::max(options_.planning_lead_time, request.planning_lead_time);
    answer.initial_state = core::Propagate(problem.vehicle, seen.state, *seen.sim_time, start, seen.segments);
    answer.plan_start_sim_time = start;
  } else {
    const core::State measured = seen.sim_time ? seen.state : vehicle->initial_state;
    const double rate = std::max(std::abs(measured(1)), std::abs(measured(3)));
    if (rate > options_.rest_rate_tolerance) {
      return reject(request.vehicle_id + " is moving (joint rates " + Fmt(measured(1)) + ", " + Fmt(measured(3)) +
                    " rad/time): a plan from rest does not apply; request one from the current state instead");
    }
    answer.initial_state = core::State(measured(0), 0.0, measured(2), 0.0);
    answer.plan_start_sim_time = -1.0;
  }
  problem.initial_state = answer.initial_state;
  auto summary = std::make_shared<planner::PlanSummary>(planner_.Solve(problem));
  answer.summary = summary;
  if (summary->status == planner::PlanStatus::kInvalidProblem) {
    answer.kind = Answer::Kind::kRejected;
    answer.reason = summary->message;
  } else if (summary->IsFlyable()) {
    answer.kind = Answer::Kind::kPlanned;
    answer.reason = summary->BriefReport();
    if (!summary->IsOptimal()) answer.reason += " (" + summary->message + ")";
  } else {
    answer.kind = Answer::Kind::kPlanFailed;
    std::ostringstream from;
    from.precision(17);
    from << " (from x0 = [" << answer.initial_state(0) << ", " << answer.initial_state(1) << ", "
         << answer.initial_state(2) << ", " << answer.initial_state(3) << "])";
    answer.reason = std::string(planner::PlanStatusName(summary->status)) + ": " + summary->message + from.str();
  }
  return answer;
}

std::vector<Publication> PlannerService::Finish(const Job& job, const Answer& answer) {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<Publication> out;
  const std::string& vehicle = job.request.vehicle_id;
  VehicleQueue& q = queues_[vehicle];
  q.solving = false;
  const auto it = records_.find({vehicle, job.request.request_id});
  if (it == records_.end()) return out;
  Record& r = it->second;
  auto shared = std::make_shared<const Answer>(answer);
  const double planned_time = answer.summary ? answer.summary->final_time : 0.0;
  if (r.phase == Phase::kHandedOver) {
    // A schedule a restart lost, solved again: the executor owns the request, so only it
    // may end it; whatever the solve gave, the hand-over is published again.
    r.resend_needed = false;
    if (answer.kind == Answer::Kind::kPlanned) {
      r.answer = shared;
      r.sent = true;
      r.sent_at = now_s_;
      Publication p = Status(r.request, r.seq, State::kPlanned, answer.reason);
      p.planned_time = planned_time;
      p.schedule = shared;
      out.push_back(std::move(p));
    } else {
      // Said again (and solved again) every retransmit interval until the executor
      // acknowledges: it closes the request when no schedule follows (schedule_timeout_s).
      r.resend_needed = true;
      r.sent = true;
      r.sent_at = now_s_;
      out.push_back(Status(r.request, r.seq, State::kPlanned,
                           "planned before a planner restart; solving it again failed: " + answer.reason));
    }
    SyncJournal();
    return out;
  }
  if (r.phase != Phase::kSolving) return out;
  const bool is_replan = r.request.replaces_request_id != 0;
  const bool newer_queued = q.pending.has_value();
  if (r.seq < q.latest_seq || newer_queued) {
    const std::uint64_t by = newer_queued ? *q.pending : q.latest_request_id;
    out.push_back(Final(r, State::kAborted,
                        "superseded by request " + Id(by) + " while being planned; its schedule was not published",
                        by));
  } else if (answer.kind == Answer::Kind::kRejected) {
    out.push_back(Final(r, State::kRejected, answer.reason));
  } else if (answer.kind == Answer::Kind::kPlanFailed) {
    Publication p = Final(r, State::kPlanFailed, answer.reason);
    p.schedule = shared;  // for diagnosis; the executor never flies a failed plan
    out.push_back(std::move(p));
  } else {
    r.phase = Phase::kHandedOver;
    r.planned_time = planned_time;
    r.acknowledged = is_replan;  // a lost re-plan is the executor's to ask again
    if (!is_replan) {
      r.answer = shared;
      r.sent = true;
      r.sent_at = now_s_;
    }
    if (journal_) {
      journal_->Append(journal::Fields("P").Add(vehicle).Add(r.request.request_id).Add(planned_time).str());
      ++journal_appends_;
      dirty_ = true;
    }
    Publication p = Status(r.request, r.seq, State::kPlanned, answer.reason);
    p.planned_time = planned_time;
    p.schedule = shared;
    out.push_back(std::move(p));
  }
  Prune(q, vehicle);
  SyncJournal();  // the hand-over or the final state is durable before it is published
  return out;
}

std::vector<Publication> PlannerService::Tick(double now_s) {
  std::lock_guard<std::mutex> lock(mutex_);
  now_s_ = now_s;
  std::vector<Publication> out;
  UpdateMembership(now_s, out);
  for (auto& [vehicle, q] : queues_) {
    for (const std::uint64_t id : q.order) {
      Record& r = records_.at({vehicle, id});
      if (r.phase != Phase::kHandedOver || r.acknowledged) continue;
      if (r.sent && now_s - r.sent_at < options_.retransmit_interval_s) continue;
      if (r.answer) {
        Publication p = Status(r.request, r.seq, State::kPlanned, r.answer->reason);
        p.planned_time = r.planned_time;
        p.schedule = r.answer;
        p.with_status = false;
        out.push_back(std::move(p));
        r.sent = true;
          r.sent_at = now_s;
      } else if (r.resend_needed && ServesLocked(vehicle)) {
        const bool newest = r.seq == q.latest_seq && id == q.latest_request_id;
        if (newest && !q.pending && !q.solving) {
          q.pending = id;  // solved again, published again (Finish)
          q.pending_order = ++admission_counter_;
          r.sent = true;
          r.sent_at = now_s;
        } else if (!newest) {
          // Superseded while the schedule was lost: the executor closes it on this status.
          Publication p = Status(r.request, r.seq, State::kPlanned, "planned before a planner restart; superseded");
          p.planned_time = r.planned_time;
          out.push_back(std::move(p));
          r.sent = true;
          r.sent_at = now_s;
        }
      }
    }
  }
  SyncJournal();
  return out;
}

void PlannerService::Prune(VehicleQueue& q, const std::string& vehicle) {
  if (q.order.size() <= static_cast<std::size_t>(options_.records_per_vehicle)) return;
  std::deque<std::uint64_t> kept;
  std::size_t excess = q.order.size() - static_cast<std::size_t>(options_.records_per_vehicle);
  for (const std::uint64_t id : q.order) {
    const Key key{vehicle, id};
    const Record& r = records_.at(key);
    const bool settled = r.phase == Phase::kFinal || (r.phase == Phase::kHandedOver && r.acknowledged);
    const bool in_use = q.pending == id || id == q.latest_request_id;
    if (excess > 0 && settled && !in_use) {
      records_.erase(key);
      --excess;
    } else {
      kept.push_back(id);
    }
  }
  q.order.swap(kept);
}

}  // namespace retarget::planner_node

// ---- several planners ----------------------------------------------------------------------

namespace retarget::planner_node {
namespace {

// FNV-1a 64 of the text, then splitmix64's finaliser: the same on every host and build.
std::uint64_t RendezvousHash(const std::string& planner_id, const std::string& vehicle_id) {
  std::uint64_t h = 14695981039346656037ull;
  auto add = [&h](unsigned char c) {
    h ^= c;
    h *= 1099511628211ull;
  };
  for (const char c : planner_id) add(static_cast<unsigned char>(c));
  add(0);
  for (const char c : vehicle_id) add(static_cast<unsigned char>(c));
  h ^= h >> 30;
  h *= 0xbf58476d1ce4e5b9ull;
  h ^= h >> 27;
  h *= 0x94d049bb133111ebull;
  h ^= h >> 31;
  return h;
}

std::string Join(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& i : items) out += (out.empty() ? "" : ", ") + i;
  return out;
}

// How long a gaining planner waits at most for the previous (live) owner to finish what it
// acknowledged before taking the vehicle over anyway.
constexpr double kDrainLimitS = 30.0;

}  // namespace

std::string PlannerService::OwnerOf(const std::vector<std::string>& members, const std::string& vehicle_id) {
  std::string best;
  std::uint64_t best_hash = 0;
  for (const std::string& m : members) {
    const std::uint64_t h = RendezvousHash(m, vehicle_id);
    if (best.empty() || h > best_hash || (h == best_hash && m < best)) {
      best = m;
      best_hash = h;
    }
  }
  return best;
}

bool PlannerService::ObservePresence(const std::string& planner_id, std::uint64_t nonce, double now_s,
                                     bool leaving) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (planner_id == options_.planner_id) return nonce == nonce_;
  if (leaving) {
    if (heard_.erase(planner_id) > 0) log::Info("planner '{}' stopped", planner_id);
    return true;
  }
  heard_[planner_id] = now_s;
  return true;
}

void PlannerService::SetNonce(std::uint64_t nonce) {
  std::lock_guard<std::mutex> lock(mutex_);
  nonce_ = nonce;
}

std::vector<std::string> PlannerService::Members() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return members_;
}

bool PlannerService::Serves(const std::string& vehicle_id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return ServesLocked(vehicle_id);
}

bool PlannerService::ServesLocked(const std::string& vehicle_id) const {
  if (members_.size() == 1) return takeovers_.count(vehicle_id) == 0;  // alone: every vehicle
  return OwnerOf(members_, vehicle_id) == options_.planner_id && takeovers_.count(vehicle_id) == 0;
}

PlannerService::BusRecord& PlannerService::Bus(const std::string& vehicle_id, std::uint64_t request_id) {
  BusVehicle& v = bus_[vehicle_id];
  auto [it, added] = v.requests.try_emplace(request_id);
  if (added) {
    v.order.push_back(request_id);
    // Bounded like the records: the oldest are forgotten first.
    const std::size_t limit = 2 * static_cast<std::size_t>(options_.records_per_vehicle) + 16;
    while (v.order.size() > limit) {
      v.requests.erase(v.order.front());
      v.order.pop_front();
    }
  }
  return v.requests.at(request_id);
}

void PlannerService::ObservePlannerStatus(const BusStatus& s) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (fleet_.Find(s.vehicle_id) == nullptr) return;
  BusRecord& b = Bus(s.vehicle_id, s.request_id);
  if (s.admission_seq > 0) {
    b.seq = s.admission_seq;
    BusVehicle& v = bus_[s.vehicle_id];
    if (!lifecycle::IsReplanId(s.request_id) && s.admission_seq >= v.max_seq) {
      v.max_seq = s.admission_seq;
      v.max_seq_request_id = s.request_id;
    }
  }
  switch (s.state) {
    case State::kReceived: b.received = true; break;
    case State::kPlanned:
      b.planned = true;
      b.planned_time = s.planned_time;
      break;
    case State::kRejected:
    case State::kPlanFailed:
    case State::kAborted:
    case State::kCompleted:
      if (!b.final) {
        b.final = true;
        b.final_state = s.state;
        b.reason = s.reason;
        b.superseded_by = s.superseded_by;
        b.planned_time = s.planned_time;
      }
      break;
    case State::kExecuting: break;
  }
}

bool PlannerService::DrainedOnBus(const std::string& vehicle_id) const {
  const auto v = bus_.find(vehicle_id);
  if (v == bus_.end()) return true;
  for (const auto& [id, b] : v->second.requests) {
    if (b.final || b.executor) continue;
    if (b.received && !b.planned) return false;  // acknowledged, not answered
    // The newest hand-over not acknowledged by the executor yet (its owner re-sends it). An
    // older one is superseded, and its acknowledgement may have left the durable history.
    if (b.planned && !lifecycle::IsReplanId(id) && b.seq == v->second.max_seq) return false;
  }
  return true;
}

void PlannerService::UpdateMembership(double now_s, std::vector<Publication>& out) {
  const std::string& self = options_.planner_id;
  std::vector<std::string> live{self};
  for (auto it = heard_.begin(); it != heard_.end();) {
    if (now_s - it->second > options_.member_lease_s) {
      log::Warn("planner '{}' not heard from for {:.3g} s (lease {:g} s): taken as gone", it->first,
                now_s - it->second, options_.member_lease_s);
      it = heard_.erase(it);
      continue;
    }
    live.push_back(it->first);
    ++it;
  }
  std::sort(live.begin(), live.end());
  if (!members_known_ || live != members_) {
    // At the first computation, the vehicles this planner owns were the others' until now.
    std::vector<std::string> before = members_;
    if (!members_known_) {
      before.clear();
      for (const std::string& m : live) {
        if (m != self) before.push_back(m);
      }
    }
    members_known_ = true;
    if (live != members_ || live.size() > 1) log::Info("planners of this domain: {}", Join(live));
    for (const config::VehicleConfig& vehicle : fleet_.vehicles) {
      const std::string was = OwnerOf(before, vehicle.id);
      const std::string now_owner = OwnerOf(live, vehicle.id);
      if (now_owner != self) {
        if (takeovers_.erase(vehicle.id) > 0 || was == self) {
          log::Info("{} is served by planner '{}' from now on", vehicle.id, now_owner);
        }
        continue;
      }
      if (was == self || was.empty()) continue;  // kept, or alone from the start
      PendingTakeover& t = takeovers_[vehicle.id];
      if (t.previous_owner.empty()) t.previous_owner = was;  // the one that had it
      t.since = now_s;
      log::Info("{} gained from planner '{}': served after {:g} s", vehicle.id, was, options_.takeover_delay_s);
    }
    members_ = live;
  }
  if (!recovered_) return;  // the journal first (Recover), then takeovers
  for (auto it = takeovers_.begin(); it != takeovers_.end();) {
    const PendingTakeover& t = it->second;
    const bool previous_alive = std::binary_search(members_.begin(), members_.end(), t.previous_owner);
    const double waited = now_s - t.since;
    if (waited < options_.takeover_delay_s ||
        (previous_alive && !DrainedOnBus(it->first) && waited < options_.takeover_delay_s + kDrainLimitS)) {
      ++it;
      continue;
    }
    const std::string vehicle = it->first;
    it = takeovers_.erase(it);
    TakeOver(vehicle, out);
  }
}

void PlannerService::TakeOver(const std::string& vehicle, std::vector<Publication>& out) {
  VehicleQueue& q = queues_[vehicle];
  BusVehicle& bus = bus_[vehicle];
  std::map<std::uint64_t, Request> seen;
  for (const Request& r : shadow_[vehicle]) seen[r.request_id] = r;
  // Admission order continues above everything the bus showed.
  if (bus.max_seq > q.latest_seq) {
    q.latest_seq = bus.max_seq;
    q.latest_request_id = bus.max_seq_request_id;
  }
  std::size_t adopted = 0, ended = 0, fresh = 0;
  // What the bus says moves this planner's records forward, never back.
  std::vector<std::pair<std::uint64_t, std::uint64_t>> by_seq;  // (seq, request id)
  for (const std::uint64_t id : bus.order) by_seq.emplace_back(bus.requests.at(id).seq, id);
  std::stable_sort(by_seq.begin(), by_seq.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& [seq, id] : by_seq) {
    const BusRecord& b = bus.requests.at(id);
    const Key key{vehicle, id};
    auto it = records_.find(key);
    if (it != records_.end() && it->second.phase == Phase::kFinal) continue;
    if (it == records_.end()) {
      if (b.seq == 0) continue;  // refused at admission (not acknowledged), or only the executor's
      const auto content = seen.find(id);
      if (content == seen.end()) {
        if (b.final || b.planned || b.executor) continue;  // answered; nothing left to do
        // Acknowledged by a planner that stopped, but its content never reached this one
        // (sent before it started, by a sender that has exited): ended, with the reason.
        Record r;
        r.request.vehicle_id = vehicle;
        r.request.request_id = id;
        r.request.target_angle_rad = std::nan("");
        r.request.target_distance = std::nan("");
        r.seq = b.seq;
        Remember(q, id);
        Record& stored = records_[key] = r;
        JournalRecord(stored);
        out.push_back(Final(stored, State::kRejected,
                            "taken over by planner '" + options_.planner_id +
                                "' from a planner that stopped, which never showed it the request's content; send it "
                                "again"));
        ++ended;
        continue;
      }
      Record r;
      r.request = content->second;
      r.seq = b.seq;
      Remember(q, id);
      it = records_.emplace(key, r).first;
      JournalRecord(it->second);
    }
    Record& r = it->second;
    if (b.final) {
      // Ended by the other planner (or by the executor): remembered with that final.
      r.phase = Phase::kFinal;
      r.final_state = b.final_state;
      r.reason = b.reason;
      r.superseded_by = b.superseded_by;
      r.planned_time = b.planned_time;
      r.answer.reset();
      r.elsewhere = false;
      JournalFinal(r);
      continue;
    }
    if (b.planned || b.executor) {
      // Handed over: the executor owns it. Not acknowledged yet: solved and sent again (Tick),
      // as after a restart, unless this planner still holds its schedule.
      if (r.phase != Phase::kHandedOver) {
        r.phase = Phase::kHandedOver;
        r.planned_time = b.planned_time;
        r.answer.reset();
        if (journal_) {
          journal_->Append(journal::Fields("P").Add(vehicle).Add(id).Add(r.planned_time).str());
          ++journal_appends_;
          dirty_ = true;
        }
      }
      const bool acknowledged = b.executor || r.request.replaces_request_id != 0;
      if (acknowledged && !r.acknowledged && journal_) {
        journal_->Append(journal::Fields("K").Add(vehicle).Add(id).str());
        ++journal_appends_;
        dirty_ = true;
      }
      r.acknowledged = r.acknowledged || acknowledged;
      r.resend_needed = !r.acknowledged && !r.answer;
      continue;
    }
    if (r.phase == Phase::kQueued) ++adopted;  // acknowledged, not answered: served by this planner
  }
  // This planner's own unanswered records that the bus shows nothing of: still this
  // planner's to answer if newer than anything on the bus; an older one was ended by the
  // planner that had the vehicle meanwhile (its statuses may have left the durable history).
  std::vector<Record*> queued;
  for (const std::uint64_t id : q.order) {
    Record& r = records_.at({vehicle, id});
    if (r.phase != Phase::kQueued) continue;
    const auto b = bus.requests.find(id);
    const bool on_bus = b != bus.requests.end() && b->second.seq > 0;
    if (!on_bus && r.seq <= bus.max_seq && r.request.replaces_request_id == 0) {
      r.phase = Phase::kFinal;
      r.elsewhere = true;
      r.reason = "ended by another planner";
      if (journal_) {
        journal_->Append(journal::Fields("X").Add(vehicle).Add(id).str());
        ++journal_appends_;
        dirty_ = true;
      }
      continue;
    }
    queued.push_back(&r);
  }
  std::stable_sort(queued.begin(), queued.end(), [](const Record* a, const Record* b) { return a->seq < b->seq; });
  if (!q.solving) q.pending.reset();
  for (Record* r : queued) {
    if (q.pending && *q.pending == r->request.request_id) continue;
    Queue(q, *r, out);
  }
  // Requests read while another planner served the vehicle that it never acknowledged.
  for (const Request& request : shadow_[vehicle]) {
    const auto b = bus.requests.find(request.request_id);
    if (b != bus.requests.end() && (b->second.seq > 0 || b->second.final)) continue;  // answered by its owner
    if (records_.count({vehicle, request.request_id}) > 0) continue;
    std::optional<Publication> p = AdmitOne(request);
    for (Publication& c : pending_closures_) out.push_back(std::move(c));
    pending_closures_.clear();
    if (p) out.push_back(std::move(*p));
    ++fresh;
  }
  shadow_.erase(vehicle);
  Prune(q, vehicle);
  log::Info("{} taken over by planner '{}': admission floor {}, {} acknowledged requests adopted, {} ended, {} "
            "unacknowledged admitted",
            vehicle, options_.planner_id, q.latest_seq, adopted, ended, fresh);
}

}  // namespace retarget::planner_node
