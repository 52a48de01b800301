#include "retarget/executor/executor.hpp"

#include <algorithm>
#include <limits>
#include <cmath>
#include <utility>
#include <sstream>
#include <stdexcept>

namespace retarget::executor {
namespace {

std::string Fmt(double value, int precision = 6) {
  std::ostringstream out;
  out.precision(precision);
  out << value;
  return out.str();
}

bool Positive(double v) { return std::isfinite(v) && v > 0.0; }

std::string Id(std::uint64_t id) { return std::to_string(id); }

constexpr double kSqrt2 = 1.4142135623730951;
// Sigmas of telemetry noise a drift must exceed (per sample and component: a false re-plan
// about once in 10^6 samples) and that the completion test allows (about 3 in 10^3 at rest).
constexpr double kDriftSigmas = 5.0;
constexpr double kCompletionSigmas = 3.0;
// Span of the identifier's equations when the telemetry is noisy, time unit.
constexpr double kNoisyWindowSpan = 0.1;

// Finals re-published per vehicle after a restart (refills the status writer's durable
// history, config/dds_profiles.xml, for clients that wait on a request).
constexpr std::size_t kRepublishPerVehicle = 8;

}  // namespace

const char* RequestStateName(RequestState state) {
  switch (state) {
    case RequestState::kExecuting: return "executing";
    case RequestState::kCompleted: return "completed";
    case RequestState::kAborted: return "aborted";
  }
  return "?";
}

void Outputs::Append(Outputs other) {
  for (auto& c : other.commands) commands.push_back(std::move(c));
  for (auto& s : other.statuses) statuses.push_back(std::move(s));
  for (auto& r : other.replans) replans.push_back(std::move(r));
}

void LeadEstimator::Observe(double used) {
  if (!(std::isfinite(used) && used >= 0.0)) return;
  recent_.push_back(used);
  while (recent_.size() > static_cast<std::size_t>(kWindow)) recent_.pop_front();
}

double LeadEstimator::Lead() const {
  double largest = 0.0;
  for (double used : recent_) largest = std::max(largest, used);
  return std::clamp(kSafetyFactor * largest, floor_, std::max(floor_, ceiling_));
}

bool ExecutorOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (!Positive(lead_time)) return fail("lead_time must be > 0");
  if (!Positive(replan_lead_time)) return fail("replan_lead_time must be > 0");
  if (!(Positive(max_lead_time) && max_lead_time >= lead_time && max_lead_time >= replan_lead_time)) {
    return fail("max_lead_time must be >= lead_time and >= replan_lead_time");
  }
  if (!Positive(drift_angle_tolerance_rad)) return fail("drift_angle_tolerance_rad must be > 0");
  if (!Positive(drift_rate_tolerance)) return fail("drift_rate_tolerance must be > 0");
  if (max_replans < 0) return fail("max_replans must be >= 0");
  if (!Positive(completion_pointing_tolerance_rad)) return fail("completion_pointing_tolerance_rad must be > 0");
  if (!Positive(completion_rate_tolerance)) return fail("completion_rate_tolerance must be > 0");
  if (!(std::isfinite(settle_time) && settle_time >= 0)) return fail("settle_time must be >= 0");
  if (!Positive(telemetry_timeout_s)) return fail("telemetry_timeout_s must be > 0");
  if (!(Positive(telemetry_lost_timeout_s) && telemetry_lost_timeout_s >= telemetry_timeout_s)) {
    return fail("telemetry_lost_timeout_s must be >= telemetry_timeout_s");
  }
  if (!Positive(replan_timeout_s)) return fail("replan_timeout_s must be > 0");
  if (!Positive(prediction_step)) return fail("prediction_step must be > 0");
  if (!Positive(first_telemetry_timeout_s)) return fail("first_telemetry_timeout_s must be > 0");
  if (!Positive(schedule_timeout_s)) return fail("schedule_timeout_s must be > 0");
  if (records_per_vehicle < 8) return fail("retention.max_records must be >= 8");
  if (!(Positive(identification_max_relative_std) && identification_max_relative_std <= 1)) {
    return fail("identification.max_relative_std must be in (0, 1]");
  }
  if (!Positive(identification_min_relative_change)) return fail("identification.min_relative_change must be > 0");
  if (!(std::isfinite(telemetry_angle_noise_std_rad) && telemetry_angle_noise_std_rad >= 0) ||
      !(std::isfinite(telemetry_rate_noise_std) && telemetry_rate_noise_std >= 0)) {
    return fail("telemetry_noise: a standard deviation must be finite and >= 0");
  }
  if (!(std::isfinite(identification_drift_allowance) && identification_drift_allowance >= 1)) {
    return fail("identification.drift_allowance must be >= 1");
  }
  return true;
}

Executor::Executor(std::map<std::string, core::Vehicle> vehicles, ExecutorOptions options,
                   journal::Journal* journal)
    : options_(options),
      journal_(journal),
      start_lead_(options.lead_time, options.max_lead_time),
      replan_lead_(options.replan_lead_time, options.max_lead_time) {
  std::string error;
  if (!options_.IsValid(&error)) throw std::invalid_argument("executor options: " + error);
  for (auto& [id, vehicle] : vehicles) {
    VehicleTrack track;
    track.vehicle = vehicle;
    tracks_.emplace(id, std::move(track));
  }
}

bool Executor::IsExecuting(const std::string& vehicle_id) const {
  const auto it = tracks_.find(vehicle_id);
  return it != tracks_.end() && it->second.execution.has_value();
}

std::uint64_t Executor::ExecutingRequest(const std::string& vehicle_id) const {
  const auto it = tracks_.find(vehicle_id);
  return it != tracks_.end() && it->second.execution ? it->second.execution->request_id : 0;
}

std::size_t Executor::RecordCount() const {
  std::size_t n = 0;
  for (const auto& [id, track] : tracks_) n += track.finished.size() + track.awaiting_schedule.size();
  return n;
}

// ---- journal -----------------------------------------------------------------------------
// Records (one line each, journal::Fields):
//   I incarnation                                   one per start (part of re-plan ids)
//   Q vehicle seq request_id                        the newest admission seen
//   O vehicle id seq                                a request taken over (schedule started)
//   X vehicle id seq angle distance planned first_torque command_id command_end replans
//     next_command_id n (start end u1 u2)*n          the execution after each command
//   F vehicle id seq state command_id superseded_by planned achieved error replans
//     next_command_id reason                          a final state

void Executor::JournalOwnership(const std::string& vehicle_id, std::uint64_t request_id, std::uint64_t seq) {
  if (!journal_) return;
  journal_->Append(journal::Fields("O").Add(vehicle_id).Add(request_id).Add(seq).str());
  ++journal_appends_;
  dirty_ = true;
}

void Executor::JournalExecution(const std::string& vehicle_id, const VehicleTrack& track) {
  if (!journal_ || !track.execution) return;
  const Execution& e = *track.execution;
  if (e.command_id == 0) {  // owned, nothing commanded yet
    JournalOwnership(vehicle_id, e.request_id, e.seq);
    return;
  }
  journal::Fields f("X");
  f.Add(vehicle_id).Add(e.request_id).Add(e.seq).Add(e.target.angle_rad).Add(e.target.distance);
  f.Add(e.planned_time).Add(e.first_torque_time).Add(e.command_id).Add(e.command_end_time);
  f.Add(std::uint64_t{e.replans}).Add(track.next_command_id).Add(std::uint64_t{e.segments.size()});
  for (const core::TorqueSegment& g : e.segments) f.Add(g.start_time).Add(g.end_time).Add(g.u1).Add(g.u2);
  f.Add(e.manoeuvre == core::Manoeuvre::kStop);  // absent before stops existed: a pointing
  journal_->Append(f.str());
  ++journal_appends_;
  dirty_ = true;
}

namespace {
std::string FinalRecord(const StatusUpdate& u, std::uint64_t next_command_id) {
  return journal::Fields("F")
      .Add(u.vehicle_id)
      .Add(u.request_id)
      .Add(u.admission_seq)
      .Add(std::uint64_t{static_cast<std::uint64_t>(u.state)})
      .Add(u.command_id)
      .Add(u.superseded_by)
      .Add(u.planned_time)
      .Add(u.achieved_time)
      .Add(u.pointing_error_rad)
      .Add(std::uint64_t{u.replan_count})
      .Add(next_command_id)
      .Add(u.reason)
      .str();
}
}  // namespace

void Executor::SyncJournal() {
  if (!journal_ || !dirty_) return;
  journal_->Sync();
  dirty_ = false;
  if (journal_appends_ < 4 * RecordCount() + 1024) return;
  std::vector<std::string> snapshot{journal::Fields("I").Add(incarnation_).str()};
  for (const auto& [id, track] : tracks_) {
    snapshot.push_back(journal::Fields("Q").Add(id).Add(track.newest_seq).Add(track.newest_request_id).str());
    for (const std::uint64_t r : track.finished_order) snapshot.push_back(FinalRecord(track.finished.at(r), track.next_command_id));
  }
  journal_->Rewrite(snapshot);
  journal_appends_ = snapshot.size();
  for (const auto& [id, track] : tracks_) JournalExecution(id, track);
  if (dirty_) {
    journal_->Sync();
    dirty_ = false;
  }
}

std::uint64_t Executor::NextReplanId() {
  return (std::uint64_t{1} << 63) | ((incarnation_ & 0x7fffffffu) << 32) | (next_replan_serial_++ & 0xffffffffu);
}

Outputs Executor::Recover(double wall_time) {
  Outputs out;
  std::map<std::pair<std::string, std::uint64_t>, std::uint64_t> owned;  // taken over, maybe never commanded
  if (journal_) {
    std::size_t damaged = 0;
    const std::vector<std::string> lines = journal_->Load();
    journal_appends_ = lines.size();
    for (const std::string& line : lines) {
      try {
        const journal::Record j(line);
        if (j.tag() == "I") {
          incarnation_ = std::max(incarnation_, j.Unsigned(1));
          continue;
        }
        auto it = tracks_.find(j.Text(1));
        if (it == tracks_.end()) continue;  // a vehicle no longer in the fleet
        VehicleTrack& track = it->second;
        if (j.tag() == "Q") {
          if (j.Unsigned(2) > track.newest_seq) {
            track.newest_seq = j.Unsigned(2);
            track.newest_request_id = j.Unsigned(3);
          }
        } else if (j.tag() == "O") {
          owned[{it->first, j.Unsigned(2)}] = j.Unsigned(3);
        } else if (j.tag() == "X") {
          Execution e;
          e.request_id = j.Unsigned(2);
          e.seq = j.Unsigned(3);
          e.target = core::Target{j.Number(4), j.Number(5)};
          e.planned_time = j.Number(6);
          e.first_torque_time = j.Number(7);
          e.command_id = j.Unsigned(8);
          e.command_end_time = j.Number(9);
          e.replans = static_cast<std::uint32_t>(j.Unsigned(10));
          track.next_command_id = std::max(track.next_command_id, j.Unsigned(11));
          const std::size_t n = j.Unsigned(12);
          for (std::size_t k = 0; k < n; ++k) {
            e.segments.push_back(core::TorqueSegment{j.Number(13 + 4 * k), j.Number(14 + 4 * k),
                                                     j.Number(15 + 4 * k), j.Number(16 + 4 * k)});
          }
          if (j.size() > 13 + 4 * n && j.Flag(13 + 4 * n)) e.manoeuvre = core::Manoeuvre::kStop;
          track.execution = e;
        } else if (j.tag() == "F") {
          StatusUpdate u;
          u.vehicle_id = it->first;
          u.request_id = j.Unsigned(2);
          u.admission_seq = j.Unsigned(3);
          u.state = static_cast<RequestState>(j.Unsigned(4));
          u.command_id = j.Unsigned(5);
          u.superseded_by = j.Unsigned(6);
          u.planned_time = j.Number(7);
          u.achieved_time = j.Number(8);
          u.pointing_error_rad = j.Number(9);
          u.replan_count = static_cast<std::uint32_t>(j.Unsigned(10));
          track.next_command_id = std::max(track.next_command_id, j.Unsigned(11));
          u.reason = j.Text(12);
          if (!track.finished.count(u.request_id)) track.finished_order.push_back(u.request_id);
          track.finished[u.request_id] = u;
          if (track.execution && track.execution->request_id == u.request_id) track.execution.reset();
        }
      } catch (const std::exception&) {
        ++damaged;
      }
    }
    (void)damaged;
  }
  // A request taken over but never commanded before the crash (held for the vehicle's
  // first telemetry, or re-planning from its start): nothing flies it, and the planner has
  // seen it acknowledged. It is closed here, once, with the reason.
  for (const auto& [key, seq] : owned) {
    VehicleTrack& track = tracks_.at(key.first);
    if (track.finished.count(key.second) || (track.execution && track.execution->request_id == key.second)) continue;
    StatusUpdate s;
    s.vehicle_id = key.first;
    s.request_id = key.second;
    s.admission_seq = seq;
    s.state = RequestState::kAborted;
    s.reason = "the executor restarted before any torque of it was commanded; send the request again";
    out.statuses.push_back(Finish(key.first, track, s));
  }
  ++incarnation_;
  if (journal_) {
    journal_->Append(journal::Fields("I").Add(incarnation_).str());
    ++journal_appends_;
    dirty_ = true;
  }
  for (auto& [id, track] : tracks_) {
    while (track.finished_order.size() > static_cast<std::size_t>(options_.records_per_vehicle)) {
      track.finished.erase(track.finished_order.front());
      track.finished_order.pop_front();
    }
    const std::size_t n = track.finished_order.size();
    for (std::size_t k = n > kRepublishPerVehicle ? n - kRepublishPerVehicle : 0; k < n; ++k) {
      out.statuses.push_back(track.finished.at(track.finished_order[k]));
    }
    if (track.execution) {
      // Adopted: followed from its last command; the first sample re-bases the prediction.
      Execution& e = *track.execution;
      e.anchored = false;
      e.confirmed = true;  // sent before the restart; the plant's report on it may be gone
      e.predicted_time = -std::numeric_limits<double>::infinity();
      e.last_telemetry_wall = wall_time;
      e.heard = false;
      track.newest_seq = std::max(track.newest_seq, e.seq);
      if (track.newest_seq == e.seq) track.newest_request_id = e.request_id;
      out.statuses.push_back(MakeStatus(id, e, RequestState::kExecuting,
                                        "adopted after an executor restart: following command " + Id(e.command_id) +
                                            " (ends at sim time " + Fmt(e.command_end_time) + ")"));
    }
  }
  SyncJournal();
  return out;
}

void Executor::NoteAdmission(const std::string& vehicle_id, std::uint64_t seq, std::uint64_t request_id) {
  auto it = tracks_.find(vehicle_id);
  if (it == tracks_.end() || IsReplanId(request_id)) return;
  VehicleTrack& track = it->second;
  if (seq > track.newest_seq) {
    track.newest_seq = seq;
    track.newest_request_id = request_id;
    if (journal_) {  // survives a restart whose replayed history arrives late
      journal_->Append(journal::Fields("Q").Add(vehicle_id).Add(seq).Add(request_id).str());
      ++journal_appends_;
      dirty_ = true;
    }
  }
}

StatusUpdate Executor::Finish(const std::string& vehicle_id, VehicleTrack& track, StatusUpdate u) {
  if (!track.finished.count(u.request_id)) track.finished_order.push_back(u.request_id);
  track.finished[u.request_id] = u;
  while (track.finished_order.size() > static_cast<std::size_t>(options_.records_per_vehicle)) {
    track.finished.erase(track.finished_order.front());
    track.finished_order.pop_front();
  }
  track.awaiting_schedule.erase(u.request_id);
  if (track.execution && track.execution->request_id == u.request_id) track.execution.reset();
  if (journal_) {
    journal_->Append(FinalRecord(u, track.next_command_id));
    ++journal_appends_;
    dirty_ = true;
  }
  (void)vehicle_id;
  return u;
}

Outputs Executor::Preempt(const std::string& vehicle_id, VehicleTrack& track, std::uint64_t by) {
  Outputs out;
  if (!track.execution) return out;
  // Keep the old torques running: the planner predicts the state under them, and the new
  // schedule replaces them at its start time. Only the old request's lifecycle ends here.
  StatusUpdate s = MakeStatus(vehicle_id, *track.execution, RequestState::kAborted, "preempted by request " + Id(by));
  s.superseded_by = by;
  out.statuses.push_back(Finish(vehicle_id, track, s));
  return out;
}

StatusUpdate Executor::MakeStatus(const std::string& vehicle_id, const Execution& e, RequestState state,
                                  std::string reason) const {
  StatusUpdate s;
  s.vehicle_id = vehicle_id;
  s.request_id = e.request_id;
  s.command_id = e.command_id;
  s.admission_seq = e.seq;
  s.state = state;
  s.reason = std::move(reason);
  s.planned_time = e.planned_time;
  s.pointing_error_rad = e.last_pointing_error;
  s.replan_count = e.replans;
  s.identified = e.estimate;
  return s;
}

Command Executor::MakeCommand(const std::string& vehicle_id, VehicleTrack& track, const Schedule& schedule,
                              double start_sim_time) {
  Command c;
  c.vehicle_id = vehicle_id;
  c.command_id = track.next_command_id++;
  c.request_id = track.execution->request_id;
  c.target = schedule.target;
  c.segments = core::ShiftSegments(schedule.segments, start_sim_time);
  c.hold = c.segments.empty();  // a stop of a vehicle at rest: no torque, nothing pending
  // The execution now follows this command: its prediction starts from the plan's initial
  // state at the start time, re-based on the first sample (see OnTelemetry).
  Execution& e = *track.execution;
  e.command_id = c.command_id;
  e.segments = c.segments;
  e.command_end_time = c.segments.empty() ? start_sim_time : c.segments.back().end_time;
  e.predicted_state = schedule.initial_state;
  e.predicted_time = start_sim_time;
  e.anchored = false;
  e.confirmed = false;
  e.refinement_refused = false;
  return c;
}

void Executor::NoteSent(VehicleTrack& track, std::uint64_t command_id, double made_from, bool is_replan) {
  track.sent.push_back(SentCommand{command_id, made_from, is_replan});
  while (track.sent.size() > 16) track.sent.pop_front();
}

void Executor::MeasureLead(const VehicleTrack& track, std::uint64_t command_id, double plant_sim_time) {
  if (!(plant_sim_time > 0.0)) return;  // a plant that does not say
  for (const SentCommand& c : track.sent) {
    if (c.command_id == command_id) (c.is_replan ? replan_lead_ : start_lead_).Observe(plant_sim_time - c.made_from);
  }
}

Outputs Executor::OnPlannerStatus(const PlannerStatus& p, double wall_time) {
  Outputs out = FollowPlannerStatus(p, wall_time);
  SyncJournal();
  return out;
}

Outputs Executor::FollowPlannerStatus(const PlannerStatus& p, double wall_time) {
  Outputs out;
  auto it = tracks_.find(p.vehicle_id);
  if (it == tracks_.end()) return out;
  VehicleTrack& track = it->second;
  using lifecycle::State;
  if (IsReplanId(p.request_id)) {
    if (!track.execution || track.execution->pending_replan != p.request_id) return out;
    if (p.state == State::kAborted && p.superseded_by != 0 && !IsReplanId(p.superseded_by)) {
      return Preempt(p.vehicle_id, track, p.superseded_by);  // a newer operator request was admitted
    }
    if (p.state == State::kAborted && IsReplanId(p.superseded_by)) return out;  // our own newer re-plan
    if (p.state == State::kPlanFailed || p.state == State::kRejected || p.state == State::kAborted) {
      track.execution->pending_replan.reset();
      return RequestReplan(p.vehicle_id, track,
                           "re-plan " + Id(track.execution->replans) + " failed: " + p.reason, wall_time);
    }
    return out;
  }
  // Any planner status of a request names its admission: a newer one than the request flying
  // ends that request (RECEIVED is the usual messenger, but after a restart or a lost sample the
  // first one here may be PLANNED or a final: the newest admission wins all the same).
  if (p.admission_seq != 0) {
    NoteAdmission(p.vehicle_id, p.admission_seq, p.request_id);
    if (track.execution && track.execution->seq < p.admission_seq) {
      out.Append(Preempt(p.vehicle_id, track, p.request_id));
      SyncJournal();
    }
  }
  if (p.state != State::kPlanned) return out;  // RECEIVED: noted; the planner's own finals are not ours
  // A hand-over: this executor owns the request from now on.
  const auto done = track.finished.find(p.request_id);
  if (done != track.finished.end()) {
    out.statuses.push_back(done->second);  // finished already: say so again (acknowledges)
    return out;
  }
  if (track.execution && track.execution->request_id == p.request_id) return out;
  if (p.admission_seq < track.newest_seq) {  // (its admission was noted above)
    out.statuses.push_back(NotFlown(p.vehicle_id, track, p.request_id, p.admission_seq, 0.0));
    SyncJournal();
    return out;
  }
  track.awaiting_schedule.emplace(p.request_id, std::make_pair(p.admission_seq, wall_time));
  return out;
}

StatusUpdate Executor::NotFlown(const std::string& vehicle_id, VehicleTrack& track, std::uint64_t request_id,
                                std::uint64_t admission_seq, double planned_time) {
  StatusUpdate s;
  s.vehicle_id = vehicle_id;
  s.request_id = request_id;
  s.admission_seq = admission_seq;
  s.superseded_by = track.newest_request_id;
  s.state = RequestState::kAborted;
  s.planned_time = planned_time;
  s.reason = "superseded by a newer request of " + vehicle_id + " (admitted later); not flown";
  return Finish(vehicle_id, track, s);
}

Outputs Executor::OnSchedule(const Schedule& schedule, double wall_time) {
  Outputs out;
  auto it = tracks_.find(schedule.vehicle_id);
  if (it == tracks_.end()) return out;  // not a vehicle of this fleet: the planner rejects those
  VehicleTrack& track = it->second;
  if (IsReplanId(schedule.request_id)) {
    if (track.execution && track.execution->pending_replan == schedule.request_id) {
      // A newer admission seen in this batch (or before) ends the request first: its
      // re-plan is never flown.
      out = track.execution->seq < track.newest_seq ? Preempt(schedule.vehicle_id, track, track.newest_request_id)
                                                     : Continue(track, schedule, wall_time);
      SyncJournal();
    }
    if (track.brake && track.brake->replan_id == schedule.request_id) return FlyBrake(track, schedule);
    return out;  // else a re-plan nobody waits for any more (request finished meanwhile)
  }
  const auto done = track.finished.find(schedule.request_id);
  if (done != track.finished.end()) {
    out.statuses.push_back(done->second);  // a repeat (retransmission): its final state again
    return out;
  }
  if (track.execution && track.execution->request_id == schedule.request_id) return out;  // repeat
  if (!schedule.Flyable()) return out;  // the planner's plan_failed is final and its own
  track.awaiting_schedule.erase(schedule.request_id);
  NoteAdmission(schedule.vehicle_id, schedule.admission_seq, schedule.request_id);
  if (schedule.admission_seq < track.newest_seq) {
    // Solved for an older request than one already admitted: never flown.
    out.statuses.push_back(
        NotFlown(schedule.vehicle_id, track, schedule.request_id, schedule.admission_seq, schedule.final_time));
    SyncJournal();
    return out;
  }
  if (track.execution) out.Append(Preempt(schedule.vehicle_id, track, schedule.request_id));
  out.Append(Start(track, schedule, wall_time));
  SyncJournal();
  return out;
}

Outputs Executor::Start(VehicleTrack& track, const Schedule& schedule, double wall_time) {
  Outputs out;
  const std::string& id = schedule.vehicle_id;
  JournalOwnership(id, schedule.request_id, schedule.admission_seq);
  track.brake.reset();  // a new request takes the vehicle
  Execution e;
  e.request_id = schedule.request_id;
  e.seq = schedule.admission_seq;
  e.target = schedule.target;
  e.manoeuvre = schedule.manoeuvre;
  e.planned_time = schedule.final_time;
  e.last_telemetry_wall = wall_time;
  if (!track.latest) {
    // The plant may not be discovered yet: hold the schedule until its first telemetry.
    e.awaiting_telemetry = schedule;
    e.awaiting_since_wall = wall_time;
    track.execution = e;
    out.statuses.push_back(MakeStatus(id, e, RequestState::kExecuting, "waiting for the first telemetry of " + id));
    return out;
  }
  track.execution = e;
  const TelemetrySample& now = *track.latest;
  double t0 = schedule.plan_start_sim_time;
  if (t0 < 0) {
    // From rest: any start time will do once the vehicle is where the plan begins.
    const core::State diff = now.state - schedule.initial_state;
    if (std::max(std::abs(diff(0)), std::abs(diff(2))) > DriftAngleTolerance(0.0) ||
        std::max(std::abs(diff(1)), std::abs(diff(3))) > DriftRateTolerance()) {
      return RequestReplan(id, track, "vehicle is not at the plan's initial state", wall_time);
    }
    t0 = now.sim_time + start_lead_.Lead();
    track.execution->from_rest = schedule;
    track.execution->torques_known_from = -std::numeric_limits<double>::infinity();  // at rest, no torque before

  } else if (t0 <= now.sim_time && AtRestAtItsStart(now, schedule)) {
    // Late, but planned from a rest the vehicle still holds (seen when a slow solve from rest
    // outlasts the lead): it starts later, as a plan from rest does, instead of a re-plan
    // that would be as slow and as late.
    t0 = now.sim_time + start_lead_.Lead();
    track.execution->from_rest = schedule;
  } else if (t0 <= now.sim_time) {
    return RequestReplan(id, track,
                         "schedule arrived late: starts at sim time " + Fmt(t0) + ", vehicle already at " +
                             Fmt(now.sim_time),
                         wall_time);
  }
  Execution& ex = *track.execution;
  ex.first_torque_time = t0;
  if (schedule.plan_start_sim_time >= 0) ex.torques_known_from = t0;  // what flies until t0 is not ours
  Command command = MakeCommand(id, track, schedule, t0);
  ex.command_made_from = now.sim_time;
  ex.command_is_replan = schedule.plan_start_sim_time >= 0;
  NoteSent(track, command.command_id, ex.command_made_from, ex.command_is_replan);
  ex.last_pointing_error = PointingErrorOf(ex, now.state);
  JournalExecution(id, track);
  out.commands.push_back(std::move(command));
  out.statuses.push_back(MakeStatus(id, ex, RequestState::kExecuting,
                                    std::string(ex.manoeuvre == core::Manoeuvre::kStop ? "executing stop"
                                                                                       : "executing plan") +
                                        ": t_f = " + Fmt(schedule.final_time) + ", " +
                                        std::to_string(schedule.segments.size()) + " segments from sim time " +
                                        Fmt(t0)));
  return out;
}

Outputs Executor::Continue(VehicleTrack& track, const Schedule& schedule, double wall_time) {
  const std::string& id = schedule.vehicle_id;
  Execution& e = *track.execution;
  e.pending_replan.reset();
  if (!schedule.Flyable()) {
    // The next state may well be solvable: try again, within the re-plan budget.
    return RequestReplan(id, track, "re-plan " + std::to_string(e.replans) + " failed: " + schedule.reason,
                         wall_time);
  }
  const double now = track.latest ? track.latest->sim_time : 0.0;
  double t0 = schedule.plan_start_sim_time;
  if (t0 >= 0 && t0 <= now && e.command_id == 0 && AtRestAtItsStart(*track.latest, schedule)) {
    // Late, but nothing of ours flies yet and the vehicle still rests where the re-plan
    // begins: it starts later unchanged (as in Start).
    t0 = now + start_lead_.Lead();
  }
  if (t0 < 0 || t0 <= now) {
    return RequestReplan(id, track,
                         "re-plan arrived late: starts at sim time " + Fmt(t0) + ", vehicle already at " +
                             Fmt(now),
                         wall_time);
  }
  if (std::exchange(e.pending_is_refinement, false)) {
    // A refinement of a plan that nearly hits the target should end when it does. One that
    // ends much later is a slower extremal the solver settled on (seen from moving states):
    // keep the plan in flight, whose miss is small, and ask no more refinements of it.
    const double slack = std::max(0.05, 0.1 * (e.command_end_time - now));
    if (t0 + schedule.final_time > e.command_end_time + slack) {
      e.refinement_refused = true;
      Outputs kept;
      kept.statuses.push_back(MakeStatus(
          id, e, RequestState::kExecuting,
          "kept the plan in flight: re-plan " + std::to_string(e.replans) + " would end at sim time " +
              Fmt(t0 + schedule.final_time) + ", later than the plan in flight (" + Fmt(e.command_end_time) + ")"));
      return kept;
    }
  }
  Outputs out;
  if (e.first_torque_time < 0) e.first_torque_time = t0;
  if (e.command_id != 0) {
    e.replaced =
        Execution::Flown{e.segments, e.command_end_time, e.predicted_state, e.predicted_time, e.anchored, e.anchored_at};
  }
  e.restoring = false;
  // The first command of this execution (its own schedule arrived late, so this re-plan flies
  // first): until t0 the plant flies what it had, another request's torques, not ours.
  if (e.command_id == 0) e.torques_known_from = std::max(e.torques_known_from, t0);
  Command command = MakeCommand(id, track, schedule, t0);
  e.command_made_from = e.replan_made_from;
  e.command_is_replan = true;
  e.from_rest.reset();
  NoteSent(track, command.command_id, e.command_made_from, true);
  JournalExecution(id, track);
  out.commands.push_back(std::move(command));
  out.statuses.push_back(MakeStatus(id, e, RequestState::kExecuting,
                                    "executing re-plan " + std::to_string(e.replans) + ": t_f = " +
                                        Fmt(schedule.final_time) + " from sim time " + Fmt(t0)));
  return out;
}

Outputs Executor::Abort(const std::string& vehicle_id, VehicleTrack& track, const std::string& reason,
                        bool may_brake, double wall_time) {
  Outputs out;
  Execution& e = *track.execution;
  std::string outcome;
  const bool moving = track.latest && std::max(std::abs(track.latest->state(1)), std::abs(track.latest->state(3))) >
                                          CompletionRateTolerance();
  const bool brake = options_.abort_action == ExecutorOptions::AbortAction::kBrake && may_brake && moving &&
                     e.command_id != 0 && e.manoeuvre != core::Manoeuvre::kStop;
  if (brake) {
    VehicleTrack::Brake b;
    b.replan_id = NextReplanId();
    b.aborted_request_id = e.request_id;
    b.seq = e.seq;
    b.asked_wall = wall_time;
    track.brake = b;
    ReplanRequest r;
    r.vehicle_id = vehicle_id;
    r.request_id = b.replan_id;
    r.replaces_request_id = e.request_id;
    r.manoeuvre = core::Manoeuvre::kStop;
    r.target = core::Target{0.0, std::numeric_limits<double>::infinity()};
    r.planning_lead_time = replan_lead_.Lead();
    if (Identified(track, e)) r.vehicle = e.estimate;  // braked as the vehicle it is
    out.replans.push_back(r);
    outcome = "; braking to rest (stop asked as re-plan " + Id(b.replan_id) +
              "; until its command the plant flies the segments it has)";
  } else if (e.command_id == 0) {
    outcome = "; no torque had been commanded";
  } else if (options_.abort_action == ExecutorOptions::AbortAction::kZeroTorque) {
    Command hold;
    hold.vehicle_id = vehicle_id;
    hold.command_id = track.next_command_id++;
    hold.request_id = e.request_id;
    hold.target = e.target;
    hold.hold = true;
    out.commands.push_back(hold);
    e.command_id = hold.command_id;
    outcome = "; zero torque commanded";
  } else if (e.segments.empty()) {
    outcome = "; the vehicle stays under zero torque (its last command was a hold)";
  } else {
    outcome = "; the plant finishes the " + std::to_string(e.segments.size()) +
              " time-tagged segments of command " + std::to_string(e.command_id) + " (to sim time " +
              Fmt(e.command_end_time) + "), then applies zero torque";
  }
  out.statuses.push_back(Finish(vehicle_id, track, MakeStatus(vehicle_id, e, RequestState::kAborted, reason + outcome)));
  return out;
}

Outputs Executor::FlyBrake(VehicleTrack& track, const Schedule& schedule) {
  Outputs out;
  const VehicleTrack::Brake b = *track.brake;
  track.brake.reset();
  const double now = track.latest ? track.latest->sim_time : 0.0;
  const double t0 = schedule.plan_start_sim_time;
  if (track.execution || track.newest_seq > b.seq || !schedule.Flyable() || !(t0 > now)) return out;
  Command c;
  c.vehicle_id = schedule.vehicle_id;
  c.command_id = track.next_command_id++;
  // Under the brake's own (re-plan) id, which the planner admitted: no torque is ever commanded
  // for a request after its final state (the lifecycle's invariant), and the telemetry shows
  // the stop for what it is.
  c.request_id = b.replan_id;
  c.target = schedule.target;
  c.segments = core::ShiftSegments(schedule.segments, t0);
  c.hold = c.segments.empty();
  NoteSent(track, c.command_id, now, true);
  out.commands.push_back(std::move(c));
  return out;
}

Outputs Executor::RequestReplan(const std::string& vehicle_id, VehicleTrack& track, const std::string& why,
                                double wall_time) {
  Execution& e = *track.execution;
  if (static_cast<int>(e.replans) >= options_.max_replans) {
    return Abort(vehicle_id, track,
                 "re-plan limit reached (" + std::to_string(options_.max_replans) + "): " + why,
                 /*may_brake=*/true, wall_time);
  }
  Outputs out;
  e.replans += 1;
  e.pending_is_refinement = false;
  const std::uint64_t replan_id = NextReplanId();
  e.pending_replan = replan_id;
  e.pending_since_wall = wall_time;
  e.pending_replan_lead = replan_lead_.Lead();
  e.replan_made_from = track.latest ? track.latest->sim_time : 0.0;
  ReplanRequest r;
  r.vehicle_id = vehicle_id;
  r.request_id = replan_id;
  r.replaces_request_id = e.request_id;
  r.target = e.target;
  r.manoeuvre = e.manoeuvre;
  r.planning_lead_time = e.pending_replan_lead;
  if (const std::optional<core::Vehicle> identified = Identified(track, e)) {
    // Every re-plan is for the best vehicle known; the prediction of its plan follows it.
    r.vehicle = e.estimate;
    e.planned_for = *identified;
  }
  out.replans.push_back(r);
  out.statuses.push_back(MakeStatus(vehicle_id, e, RequestState::kExecuting,
                                    "re-planning (" + std::to_string(e.replans) + "/" +
                                        std::to_string(options_.max_replans) + "): " + why));
  return out;
}

void Executor::OnPlantAcceptance(const std::string& vehicle_id, std::uint64_t command_id, double plant_sim_time) {
  auto it = tracks_.find(vehicle_id);
  if (it == tracks_.end()) return;
  MeasureLead(it->second, command_id, plant_sim_time);
  if (!it->second.execution) return;
  Execution& e = *it->second.execution;
  if (e.command_id != command_id) return;
  e.confirmed = true;
  e.from_rest.reset();  // it flies: a later refusal is not the first command's
  // The torques the plant now flies: what it flew before, up to this command's first start
  // (a hold's: its receipt), then this command's.
  const double from = e.segments.empty() ? plant_sim_time : e.segments.front().start_time;
  std::vector<core::TorqueSegment> applied;
  for (const core::TorqueSegment& g : e.applied) {
    if (g.start_time < from) applied.push_back({g.start_time, std::min(g.end_time, from), g.u1, g.u2});
  }
  applied.insert(applied.end(), e.segments.begin(), e.segments.end());
  constexpr std::size_t kMaxApplied = 512;  // old segments are no longer in any window
  if (applied.size() > kMaxApplied) applied.erase(applied.begin(), applied.end() - kMaxApplied);
  e.applied = std::move(applied);
  e.applied_command = command_id;
}

// Noise-aware tolerances: never tighter than the telemetry noise allows (a measured state
// differs from a noise-free one by up to a few sigma per sample; a pointing error and a
// difference of two samples combine two noisy numbers, hence sqrt 2).
double Executor::DriftAngleTolerance(double since_anchor) const {
  // The prediction is anchored on one measured sample: its rate noise moves the predicted
  // angles by sigma_rate per time unit since.
  return std::max(options_.drift_angle_tolerance_rad,
                  kDriftSigmas * kSqrt2 *
                      (options_.telemetry_angle_noise_std_rad + options_.telemetry_rate_noise_std * since_anchor));
}
bool Executor::AtRestAtItsStart(const TelemetrySample& now, const Schedule& schedule) const {
  const core::State diff = now.state - schedule.initial_state;
  const double rest = DriftRateTolerance();
  return std::max(std::abs(now.state(1)), std::abs(now.state(3))) <= rest &&
         std::max(std::abs(schedule.initial_state(1)), std::abs(schedule.initial_state(3))) <= rest &&
         std::max(std::abs(diff(0)), std::abs(diff(2))) <= DriftAngleTolerance(0.0);
}

double Executor::DriftRateTolerance() const {
  return std::max(options_.drift_rate_tolerance, kDriftSigmas * kSqrt2 * options_.telemetry_rate_noise_std);
}
double Executor::PointingErrorOf(const Execution& e, const core::State& x) {
  return e.manoeuvre == core::Manoeuvre::kStop ? 0.0 : core::PointingError(e.target, x);
}

double Executor::CompletionPointingTolerance() const {
  return std::max(options_.completion_pointing_tolerance_rad,
                  kCompletionSigmas * kSqrt2 * options_.telemetry_angle_noise_std_rad);
}
double Executor::CompletionRateTolerance() const {
  return std::max(options_.completion_rate_tolerance, kCompletionSigmas * options_.telemetry_rate_noise_std);
}

std::optional<core::Vehicle> Executor::Identified(const VehicleTrack& track, const Execution& e) const {
  if (!options_.identification || !e.estimate) return std::nullopt;
  // Within its own spread of the fleet file's vehicle, the estimate says nothing the fleet file
  // does not (and an early estimate's error would only be flown in). Nor within
  // identification_min_relative_change: the spread counts the telemetry's scatter, not the
  // estimate's systematic errors (e2e.faults: commands the plant took late biased an exact
  // model's estimate by 1e-4, 6 of its standard deviations, and its predicted miss of 1e-4
  // rad/time cost 4 re-plans). Below that change the drift and settle checks correct the flight.
  if (core::RelativeDifference(e.estimate->vehicle, track.vehicle) <=
      std::max(options_.identification_min_relative_change, 3.0 * e.estimate->max_relative_std)) {
    return std::nullopt;
  }
  return e.estimate->vehicle;
}

std::optional<std::string> Executor::PredictedMiss(const VehicleTrack& track, Execution& e,
                                                   const TelemetrySample& sample) {
  const std::optional<core::Vehicle> identified = Identified(track, e);
  if (!identified || e.refinement_refused) return std::nullopt;
  // A few times per time unit, and only while a re-plan can still take over before the end.
  constexpr double kCheckPeriod = 0.05;
  if (sample.sim_time - e.miss_checked_at < kCheckPeriod) return std::nullopt;
  if (e.command_end_time - sample.sim_time < 1.25 * replan_lead_.Lead()) return std::nullopt;
  e.miss_checked_at = sample.sim_time;
  // Coarse RK4 steps: the error of a 1e-2 step over a unit-time manoeuvre is ~1e-9, far
  // below the completion tolerances.
  const core::State end = core::Propagate(*identified, sample.state, sample.sim_time, e.command_end_time,
                                          e.segments, 1e-2);
  const double error = std::abs(PointingErrorOf(e, end));
  const double rate = std::max(std::abs(end(1)), std::abs(end(3)));
  // The prediction starts from a measured state: its noise moves the end by about the angle
  // noise plus the rate noise times the time left. Five of those are not a miss.
  const double left = e.command_end_time - sample.sim_time;
  const double noise_angle = kSqrt2 * (options_.telemetry_angle_noise_std_rad + options_.telemetry_rate_noise_std * left);
  const double noise_rate = kSqrt2 * options_.telemetry_rate_noise_std;
  if (error <= std::max(0.5 * CompletionPointingTolerance(), 5.0 * noise_angle) &&
      rate <= std::max(0.5 * CompletionRateTolerance(), 5.0 * noise_rate)) {
    return std::nullopt;
  }
  return "predicted to end " + Fmt(error, 3) + " rad off the target at rate " + Fmt(rate, 3) +
         " under the identified vehicle (" + e.estimate->Describe() + ")";
}

bool Executor::Identify(const VehicleTrack& track, Execution& e, const TelemetrySample& sample) {
  if (!options_.identification) return false;
  if (!e.identifier) {
    // Against noisy rates, equations over 0.1 time units (core::InertiaIdentifier).
    const bool noisy = options_.telemetry_angle_noise_std_rad > 0 || options_.telemetry_rate_noise_std > 0;
    e.identifier.emplace(track.vehicle, noisy ? kNoisyWindowSpan : 0.0);
  }
  if (e.applied_command == 0 || e.applied_command != e.command_id) {
    e.identifier->Restart();  // a command on its way: the torques from here on are not known
    return false;
  }
  // Before torques_known_from nothing is known of the torques: a request from the current
  // state takes over at its first segment, and until then the plant flies the previous
  // request's, which `applied` does not hold (CI saw them read as zero torque and a healthy
  // elbow judged "-9.57 of the torque commanded", a stuck joint).
  if (sample.sim_time < e.torques_known_from) {
    e.identifier->Restart();
    return false;
  }
  e.identifier->Add(sample.sim_time, sample.state, e.applied);
  const auto estimate = e.identifier->Estimate();
  if (!estimate || estimate->max_relative_std > options_.identification_max_relative_std) return false;
  e.estimate = estimate;
  const double change = core::RelativeDifference(estimate->vehicle, e.planned_for ? *e.planned_for : track.vehicle);
  return change > std::max(options_.identification_min_relative_change, 3.0 * estimate->max_relative_std);
}

Outputs Executor::OnPlantRefusal(const std::string& vehicle_id, std::uint64_t command_id,
                                 const std::string& reason, double wall_time, bool late, double plant_sim_time) {
  auto it = tracks_.find(vehicle_id);
  if (it == tracks_.end()) return {};
  if (late) MeasureLead(it->second, command_id, plant_sim_time);
  if (!it->second.execution) return {};
  VehicleTrack& track = it->second;
  Execution& e = *track.execution;
  if (e.command_id != command_id) return {};
  // (Both repairs below fly this request on: not when a newer admission of the vehicle is known,
  // which preempts it; then the hold below.)
  const bool newest = e.seq >= track.newest_seq;
  if (late && newest && e.from_rest && static_cast<int>(e.replans) < options_.max_replans) {
    // The first command of a plan from rest came too late: the plant applied none of it and
    // the vehicle is still at rest where the plan begins, so the same plan is sent again with
    // the lead measured now (no hold, no re-plan). Counted as a re-plan: bounded. A re-plan
    // asked meanwhile (the vehicle "drifted" from a plan that never started) is dropped, and
    // not counted: its answer no longer matches the pending re-plan and is ignored.
    const Schedule schedule = *e.from_rest;
    const std::uint32_t replans = e.replans - (e.pending_replan ? 1 : 0) + 1;
    const double old_lead = e.first_torque_time - e.command_made_from;
    track.execution.reset();
    Outputs out = Start(track, schedule, wall_time);
    if (track.execution) {
      track.execution->replans = replans;
      for (StatusUpdate& status : out.statuses) {
        status.replan_count = replans;
        if (status.state == RequestState::kExecuting && !out.commands.empty()) {
          status.reason = "command " + Id(command_id) + " reached the plant too late (" + reason + "); lead " +
                          Fmt(old_lead, 3) + " raised to " + Fmt(start_lead_.Lead(), 3) + ", sent again: " +
                          status.reason;
        }
      }
    }
    SyncJournal();
    return out;
  }
  if (late && e.restoring) {
    // A repeat of the torques the plant flies anyway: refused or not, nothing changed.
    return {};
  }
  if (late && newest && e.command_is_replan && e.replaced && track.latest &&
      (e.pending_replan || static_cast<int>(e.replans) < options_.max_replans)) {
    // A re-plan's command came too late: the plant applied none of it and flies on under the
    // command it replaced. Say so on the bus (the planner predicts a re-plan's start under
    // the last command it saw: a command repeating those torques from a lead ahead; if that
    // is late too, the plant still flies the same torques), follow that prediction again,
    // and re-plan with the larger lead the refusal measured. No hold: the vehicle does not
    // coast.
    Outputs out;
    const Execution::Flown flown = *e.replaced;
    Command restore;
    restore.vehicle_id = vehicle_id;
    restore.command_id = track.next_command_id++;
    restore.request_id = e.request_id;
    restore.target = e.target;
    const double from = track.latest->sim_time + start_lead_.Lead();
    for (const core::TorqueSegment& g : flown.segments) {
      if (g.end_time > from) restore.segments.push_back({std::max(g.start_time, from), g.end_time, g.u1, g.u2});
    }
    restore.hold = restore.segments.empty();  // its torques had ended: zero torque, as the plant applies
    e.command_id = restore.command_id;
    e.segments = flown.segments;
    e.command_end_time = flown.command_end_time;
    e.predicted_state = flown.predicted_state;
    e.predicted_time = flown.predicted_time;
    e.anchored = flown.anchored;
    e.anchored_at = flown.anchored_at;
    e.restoring = true;
    e.confirmed = true;  // the torques the plant flies (accepted before)
    e.command_is_replan = false;
    e.command_made_from = track.latest->sim_time;
    NoteSent(track, restore.command_id, e.command_made_from, false);
    out.commands.push_back(restore);
    JournalExecution(vehicle_id, track);
    if (!e.pending_replan) {
      out.Append(RequestReplan(vehicle_id, track,
                               "command " + Id(command_id) + " reached the plant too late (" + reason +
                                   "); flying on under the command it replaced, re-planning with lead " +
                                   Fmt(replan_lead_.Lead(), 3),
                               wall_time));
    }
    SyncJournal();
    return out;
  }
  if (late && (e.pending_replan || static_cast<int>(e.replans) < options_.max_replans)) {
    // Late, not malformed (a slow host or link): stop the torques, so the state the planner
    // predicts (under the last command it saw, this hold) is the state the vehicle is in, and
    // plan again from it.
    Outputs out;
    Command hold;
    hold.vehicle_id = vehicle_id;
    hold.command_id = track.next_command_id++;
    hold.request_id = e.request_id;
    hold.target = e.target;
    hold.hold = true;
    e.command_id = hold.command_id;
    e.segments.clear();
    e.command_end_time = track.latest ? track.latest->sim_time : 0.0;
    e.confirmed = false;
    out.commands.push_back(hold);
    JournalExecution(vehicle_id, track);
    if (e.pending_replan) {
      SyncJournal();
      return out;  // a re-plan is on its way already: it takes over from the held state
    }
    out.Append(RequestReplan(vehicle_id, track,
                             "command " + Id(command_id) + " reached the plant too late (" + reason +
                                 "); holding and re-planning from the current state",
                             wall_time));
    SyncJournal();
    return out;
  }
  Outputs out = Abort(vehicle_id, track, "plant refused command " + std::to_string(command_id) + ": " + reason,
                      /*may_brake=*/true, wall_time);
  SyncJournal();
  return out;
}

Outputs Executor::OnTelemetry(const TelemetrySample& sample, double wall_time) {
  Outputs out = FollowTelemetry(sample, wall_time);
  SyncJournal();  // a final state or a command is durable before it is published
  return out;
}

Outputs Executor::FollowTelemetry(const TelemetrySample& sample, double wall_time) {
  auto it = tracks_.find(sample.vehicle_id);
  if (it == tracks_.end()) return {};
  VehicleTrack& track = it->second;
  track.latest = sample;
  track.latest_wall = wall_time;
  if (!track.execution) return {};
  Execution& e = *track.execution;
  if (e.awaiting_telemetry) {
    const Schedule schedule = *e.awaiting_telemetry;
    track.execution.reset();
    return Start(track, schedule, wall_time);
  }
  e.last_telemetry_wall = wall_time;
  e.heard = true;
  e.last_pointing_error = PointingErrorOf(e, sample.state);
  const bool identified_differs = Identify(track, e, sample);
  if (options_.identification && e.identifier) {
    if (const std::optional<int> joint = e.identifier->UnresponsiveJoint()) {
      const double response = e.identifier->JointResponse(*joint).value_or(0.0);
      return Abort(sample.vehicle_id, track,
                   "joint " + std::to_string(*joint) + " does not respond: its motion shows " + Fmt(response, 3) +
                       " of the torque commanded (stuck or failed actuator; under " +
                       Fmt(core::InertiaIdentifier::kMinResponse, 2) + " is a failure)");
    }
  }
  if (e.pending_replan || sample.sim_time < e.predicted_time) return {};

  if (!e.anchored) {
    // The first sample of a plan re-bases the prediction on the measured state: a plan from
    // the current state starts from a state predicted a lead time ahead, and the error of
    // that prediction (model error over the lead) is not a reason to re-plan at once. The
    // plan's own drift from here on is.
    e.anchored = true;
    e.anchored_at = sample.sim_time;
    e.predicted_state = sample.state;
    e.predicted_time = sample.sim_time;
    return {};
  }
  // Follow the prediction up to this sample.
  e.predicted_state = core::Propagate(e.planned_for ? *e.planned_for : track.vehicle, e.predicted_state,
                                      e.predicted_time, sample.sim_time, e.segments, options_.prediction_step);
  e.predicted_time = sample.sim_time;
  const core::State diff = sample.state - e.predicted_state;
  const double angle_drift = std::max(std::abs(diff(0)), std::abs(diff(2)));
  const double rate_drift = std::max(std::abs(diff(1)), std::abs(diff(3)));

  if (sample.sim_time < e.command_end_time) {
    if (!e.confirmed) return {};  // the plant has not taken this command (yet): no drift from it
    if (identified_differs) {
      // Re-plan once for the vehicle as it is, instead of chasing the drift its model error makes.
      return RequestReplan(sample.vehicle_id, track,
                           "identified the vehicle at sim time " + Fmt(sample.sim_time) + ": " + e.estimate->Describe() +
                               "; drift so far: angle " + Fmt(angle_drift, 3) + " rad, rate " + Fmt(rate_drift, 3),
                           wall_time);
    }
    // While the vehicle is being identified (no confident estimate yet), drift waits up to
    // identification_drift_allowance times its tolerances: the identified re-plan corrects the
    // drift and its cause together, where a re-plan for the model would drift again.
    const double allowance =
        options_.identification && !e.estimate ? options_.identification_drift_allowance : 1.0;
    if (angle_drift > allowance * DriftAngleTolerance(sample.sim_time - e.anchored_at) ||
        rate_drift > allowance * DriftRateTolerance()) {
      return RequestReplan(sample.vehicle_id, track,
                           "drift from prediction at sim time " + Fmt(sample.sim_time) + ": angle " +
                               Fmt(angle_drift, 3) + " rad, rate " + Fmt(rate_drift, 3),
                           wall_time);
    }
    if (auto miss = PredictedMiss(track, e, sample)) {
      Outputs out = RequestReplan(sample.vehicle_id, track, *miss, wall_time);
      if (track.execution && track.execution->pending_replan) track.execution->pending_is_refinement = true;
      return out;
    }
    return {};
  }
  const double rate = std::max(std::abs(sample.state(1)), std::abs(sample.state(3)));
  const bool stop = e.manoeuvre == core::Manoeuvre::kStop;  // rest is all a stop asks
  if ((stop || (std::abs(e.last_pointing_error) <= CompletionPointingTolerance() &&
                core::PointsAtTarget(e.target, sample.state))) &&
      rate <= CompletionRateTolerance()) {
    Outputs out;
    StatusUpdate done = MakeStatus(sample.vehicle_id, e, RequestState::kCompleted,
                                   stop ? "stopped: at rest (rate " + Fmt(rate, 3) + ") after " +
                                              std::to_string(e.replans) + " re-plans"
                                        : "at rest and aligned: pointing error " + Fmt(e.last_pointing_error, 3) +
                                              " rad after " + std::to_string(e.replans) + " re-plans");
    // Measured, not commanded: from the simulation time the first torque took effect to the
    // simulation time of the sample that showed rest and alignment.
    done.achieved_time = sample.sim_time - e.first_torque_time;
    out.statuses.push_back(Finish(sample.vehicle_id, track, done));
    SyncJournal();
    return out;
  }
  if (sample.sim_time >= e.command_end_time + options_.settle_time) {
    return RequestReplan(sample.vehicle_id, track,
                         std::string(stop ? "not at rest after the stop's last torque" : "not at rest and aligned after the last torque") + ": pointing error " +
                             Fmt(e.last_pointing_error, 3) + " rad, rate " + Fmt(rate, 3),
                         wall_time);
  }
  return {};
}

Outputs Executor::Tick(double wall_time) {
  Outputs out;
  for (auto& [id, track] : tracks_) {
    // A brake's stop not answered in time is given up: the plant finishes what it has.
    if (track.brake && wall_time - track.brake->asked_wall > options_.replan_timeout_s) track.brake.reset();
    for (auto a = track.awaiting_schedule.begin(); a != track.awaiting_schedule.end();) {
      const auto [request_id, since] = *a++;
      if (wall_time - since.second <= options_.schedule_timeout_s) continue;
      StatusUpdate s;
      s.vehicle_id = id;
      s.request_id = request_id;
      s.admission_seq = since.first;
      s.state = RequestState::kAborted;
      s.reason = "the planner reported it planned, but its schedule did not arrive within " +
                 Fmt(options_.schedule_timeout_s, 3) + " s";
      out.statuses.push_back(Finish(id, track, s));  // erases it from awaiting_schedule
    }
    if (!track.execution) continue;
    Execution& e = *track.execution;
    if (e.awaiting_telemetry) {
      if (wall_time - e.awaiting_since_wall > options_.first_telemetry_timeout_s) {
        out.Append(Abort(id, track, "no telemetry from vehicle " + id + " within " +
                                        Fmt(options_.first_telemetry_timeout_s, 3) +
                                        " s: is plant_sim running on this domain?"));
      }
      continue;
    }
    const double silent = wall_time - e.last_telemetry_wall;
    if (!e.heard) {
      // Adopted after a restart, the vehicle not heard yet: this executor may not have
      // discovered the plant yet (e2e.lifecycle under two CPU burners: aborted 0.126 s after
      // adoption, "no plant on the bus", while the plant flew on).
      if (silent > options_.first_telemetry_timeout_s) {
        out.Append(Abort(id, track, "no telemetry from vehicle " + id + " within " +
                                        Fmt(options_.first_telemetry_timeout_s, 3) +
                                        " s of adopting its manoeuvre after a restart: is plant_sim running on this domain?"));
      }
      continue;
    }
    if (silent > options_.telemetry_timeout_s && !plant_present_) {
      out.Append(Abort(id, track, "telemetry lost: no sample for " + Fmt(silent, 3) + " s (limit " +
                                      Fmt(options_.telemetry_timeout_s, 3) + " s) and no plant on the bus"));
      continue;
    }
    if (silent > options_.telemetry_lost_timeout_s) {
      out.Append(Abort(id, track, "telemetry lost: no sample for " + Fmt(silent, 3) + " s (limit " +
                                      Fmt(options_.telemetry_lost_timeout_s, 3) +
                                      " s while the plant is on the bus: a slow host or a broken link)"));
      continue;
    }
    if (e.pending_replan && wall_time - e.pending_since_wall > options_.replan_timeout_s) {
      out.Append(Abort(id, track, "re-plan " + std::to_string(e.replans) + " not answered within " +
                                      Fmt(options_.replan_timeout_s, 3) + " s"));
    }
  }
  SyncJournal();
  return out;
}

}  // namespace retarget::executor
