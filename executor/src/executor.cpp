#include "retarget/executor/executor.hpp"

#include <algorithm>
#include <cmath>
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

bool ExecutorOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (!Positive(lead_time)) return fail("lead_time must be > 0");
  if (!Positive(drift_angle_tolerance_rad)) return fail("drift_angle_tolerance_rad must be > 0");
  if (!Positive(drift_rate_tolerance)) return fail("drift_rate_tolerance must be > 0");
  if (max_replans < 0) return fail("max_replans must be >= 0");
  if (!Positive(completion_pointing_tolerance_rad)) return fail("completion_pointing_tolerance_rad must be > 0");
  if (!Positive(completion_rate_tolerance)) return fail("completion_rate_tolerance must be > 0");
  if (!(std::isfinite(settle_time) && settle_time >= 0)) return fail("settle_time must be >= 0");
  if (!Positive(telemetry_timeout_s)) return fail("telemetry_timeout_s must be > 0");
  if (!Positive(replan_timeout_s)) return fail("replan_timeout_s must be > 0");
  if (!Positive(prediction_step)) return fail("prediction_step must be > 0");
  if (!Positive(first_telemetry_timeout_s)) return fail("first_telemetry_timeout_s must be > 0");
  return true;
}

Executor::Executor(std::map<std::string, core::Vehicle> vehicles, ExecutorOptions options)
    : options_(options) {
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

StatusUpdate Executor::MakeStatus(const std::string& vehicle_id, const Execution& e, RequestState state,
                                  std::string reason) const {
  StatusUpdate s;
  s.vehicle_id = vehicle_id;
  s.request_id = e.request_id;
  s.command_id = e.command_id;
  s.state = state;
  s.reason = std::move(reason);
  s.planned_time = e.planned_time;
  s.pointing_error_rad = e.last_pointing_error;
  s.replan_count = e.replans;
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
  // The execution now follows this command: its prediction starts from the plan's initial
  // state at the start time, re-based on the first sample (see OnTelemetry).
  Execution& e = *track.execution;
  e.command_id = c.command_id;
  e.segments = c.segments;
  e.command_end_time = c.segments.empty() ? start_sim_time : c.segments.back().end_time;
  e.predicted_state = schedule.initial_state;
  e.predicted_time = start_sim_time;
  e.anchored = false;
  return c;
}

Outputs Executor::OnOperatorRequest(const std::string& vehicle_id, std::uint64_t request_id, double) {
  Outputs out;
  auto it = tracks_.find(vehicle_id);
  if (it == tracks_.end() || IsReplanId(request_id)) return out;
  VehicleTrack& track = it->second;
  if (track.execution && track.execution->request_id != request_id) {
    // Keep the old torques running: the planner predicts the state under them, and the new
    // schedule replaces them at its start time. Only the old request's lifecycle ends here.
    Execution& e = *track.execution;
    out.statuses.push_back(MakeStatus(vehicle_id, e, RequestState::kAborted,
                                      "preempted by request " + std::to_string(request_id)));
    finished_requests_.insert({vehicle_id, e.request_id});
    track.execution.reset();
  }
  return out;
}

Outputs Executor::OnSchedule(const Schedule& schedule, double wall_time) {
  Outputs out;
  auto it = tracks_.find(schedule.vehicle_id);
  if (it == tracks_.end()) return out;  // not a vehicle of this fleet: the planner rejects those
  VehicleTrack& track = it->second;
  if (IsReplanId(schedule.request_id)) {
    if (track.execution && track.execution->pending_replan == schedule.request_id) {
      return Continue(track, schedule, wall_time);
    }
    return out;  // a re-plan nobody waits for any more (request finished meanwhile)
  }
  if (finished_requests_.count({schedule.vehicle_id, schedule.request_id})) return out;  // repeat of a finished one
  if (track.execution && track.execution->request_id == schedule.request_id) return out;  // repeat
  if (!schedule.optimal) return out;  // the planner reports plan_failed itself
  if (track.execution) {
    out.Append(OnOperatorRequest(schedule.vehicle_id, schedule.request_id, wall_time));
  }
  out.Append(Start(track, schedule, wall_time));
  return out;
}

Outputs Executor::Start(VehicleTrack& track, const Schedule& schedule, double wall_time) {
  Outputs out;
  const std::string& id = schedule.vehicle_id;
  Execution e;
  e.request_id = schedule.request_id;
  e.target = schedule.target;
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
    if (std::max(std::abs(diff(0)), std::abs(diff(2))) > options_.drift_angle_tolerance_rad ||
        std::max(std::abs(diff(1)), std::abs(diff(3))) > options_.drift_rate_tolerance) {
      return RequestReplan(id, track, "vehicle is not at the plan's initial state", wall_time);
    }
    t0 = now.sim_time + options_.lead_time;
  } else if (t0 <= now.sim_time) {
    return RequestReplan(id, track,
                         "schedule arrived late: starts at sim time " + Fmt(t0) + ", vehicle already at " +
                             Fmt(now.sim_time),
                         wall_time);
  }
  Execution& ex = *track.execution;
  ex.first_torque_time = t0;
  Command command = MakeCommand(id, track, schedule, t0);
  ex.last_pointing_error = core::PointingError(ex.target, now.state);
  out.commands.push_back(std::move(command));
  out.statuses.push_back(MakeStatus(id, ex, RequestState::kExecuting,
                                    "executing plan: t_f = " + Fmt(schedule.final_time) + ", " +
                                        std::to_string(schedule.segments.size()) +
                                        " segments from sim time " + Fmt(t0)));
  return out;
}

Outputs Executor::Continue(VehicleTrack& track, const Schedule& schedule, double wall_time) {
  const std::string& id = schedule.vehicle_id;
  Execution& e = *track.execution;
  e.pending_replan.reset();
  if (!schedule.optimal) {
    // The next state may well be solvable: try again, within the re-plan budget.
    return RequestReplan(id, track, "re-plan " + std::to_string(e.replans) + " failed: " + schedule.reason,
                         wall_time);
  }
  const double now = track.latest ? track.latest->sim_time : 0.0;
  const double t0 = schedule.plan_start_sim_time;
  if (t0 < 0 || t0 <= now) {
    return RequestReplan(id, track,
                         "re-plan arrived late: starts at sim time " + Fmt(t0) + ", vehicle already at " +
                             Fmt(now),
                         wall_time);
  }
  Outputs out;
  if (e.first_torque_time < 0) e.first_torque_time = t0;
  Command command = MakeCommand(id, track, schedule, t0);
  out.commands.push_back(std::move(command));
  out.statuses.push_back(MakeStatus(id, e, RequestState::kExecuting,
                                    "executing re-plan " + std::to_string(e.replans) + ": t_f = " +
                                        Fmt(schedule.final_time) + " from sim time " + Fmt(t0)));
  return out;
}

Outputs Executor::Abort(const std::string& vehicle_id, VehicleTrack& track, const std::string& reason) {
  Outputs out;
  Execution& e = *track.execution;
  Command hold;
  hold.vehicle_id = vehicle_id;
  hold.command_id = track.next_command_id++;
  hold.request_id = e.request_id;
  hold.target = e.target;
  hold.hold = true;
  out.commands.push_back(hold);
  e.command_id = hold.command_id;
  out.statuses.push_back(MakeStatus(vehicle_id, e, RequestState::kAborted, reason + "; zero torque commanded"));
  finished_requests_.insert({vehicle_id, e.request_id});
  track.execution.reset();
  return out;
}

Outputs Executor::RequestReplan(const std::string& vehicle_id, VehicleTrack& track, const std::string& why,
                                double wall_time) {
  Execution& e = *track.execution;
  if (static_cast<int>(e.replans) >= options_.max_replans) {
    return Abort(vehicle_id, track,
                 "re-plan limit reached (" + std::to_string(options_.max_replans) + "): " + why);
  }
  Outputs out;
  e.replans += 1;
  const std::uint64_t replan_id = (std::uint64_t{1} << 63) | next_replan_serial_++;
  e.pending_replan = replan_id;
  e.pending_since_wall = wall_time;
  ReplanRequest r;
  r.vehicle_id = vehicle_id;
  r.request_id = replan_id;
  r.replaces_request_id = e.request_id;
  r.target = e.target;
  out.replans.push_back(r);
  out.statuses.push_back(MakeStatus(vehicle_id, e, RequestState::kExecuting,
                                    "re-planning (" + std::to_string(e.replans) + "/" +
                                        std::to_string(options_.max_replans) + "): " + why));
  return out;
}

Outputs Executor::OnPlannerFailure(const std::string& vehicle_id, std::uint64_t request_id,
                                   const std::string& reason, double wall_time) {
  auto it = tracks_.find(vehicle_id);
  if (it == tracks_.end() || !it->second.execution) return {};
  VehicleTrack& track = it->second;
  if (track.execution->pending_replan == request_id) {
    track.execution->pending_replan.reset();
    return RequestReplan(vehicle_id, track,
                         "re-plan " + std::to_string(track.execution->replans) + " failed: " + reason, wall_time);
  }
  return {};
}

Outputs Executor::OnPlantRefusal(const std::string& vehicle_id, std::uint64_t command_id,
                                 const std::string& reason, double) {
  auto it = tracks_.find(vehicle_id);
  if (it == tracks_.end() || !it->second.execution) return {};
  VehicleTrack& track = it->second;
  if (track.execution->command_id != command_id) return {};
  return Abort(vehicle_id, track, "plant refused command " + std::to_string(command_id) + ": " + reason);
}

Outputs Executor::OnTelemetry(const TelemetrySample& sample, double wall_time) {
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
  e.last_pointing_error = core::PointingError(e.target, sample.state);
  if (e.pending_replan || sample.sim_time < e.predicted_time) return {};

  if (!e.anchored) {
    // The first sample of a plan re-bases the prediction on the measured state: a plan from
    // the current state starts from a state predicted a lead time ahead, and the error of
    // that prediction (model error over the lead) is not a reason to re-plan at once. The
    // plan's own drift from here on is.
    e.anchored = true;
    e.predicted_state = sample.state;
    e.predicted_time = sample.sim_time;
    return {};
  }
  // Follow the prediction up to this sample.
  e.predicted_state = core::Propagate(track.vehicle, e.predicted_state, e.predicted_time, sample.sim_time,
                                      e.segments, options_.prediction_step);
  e.predicted_time = sample.sim_time;
  const core::State diff = sample.state - e.predicted_state;
  const double angle_drift = std::max(std::abs(diff(0)), std::abs(diff(2)));
  const double rate_drift = std::max(std::abs(diff(1)), std::abs(diff(3)));

  if (sample.sim_time < e.command_end_time) {
    if (angle_drift > options_.drift_angle_tolerance_rad || rate_drift > options_.drift_rate_tolerance) {
      return RequestReplan(sample.vehicle_id, track,
                           "drift from prediction at sim time " + Fmt(sample.sim_time) + ": angle " +
                               Fmt(angle_drift, 3) + " rad, rate " + Fmt(rate_drift, 3),
                           wall_time);
    }
    return {};
  }
  const double rate = std::max(std::abs(sample.state(1)), std::abs(sample.state(3)));
  if (std::abs(e.last_pointing_error) <= options_.completion_pointing_tolerance_rad &&
      rate <= options_.completion_rate_tolerance && core::PointsAtTarget(e.target, sample.state)) {
    Outputs out;
    StatusUpdate done = MakeStatus(sample.vehicle_id, e, RequestState::kCompleted,
                                   "at rest and aligned: pointing error " + Fmt(e.last_pointing_error, 3) +
                                       " rad after " + std::to_string(e.replans) + " re-plans");
    done.achieved_time = e.command_end_time - e.first_torque_time;
    out.statuses.push_back(done);
    finished_requests_.insert({sample.vehicle_id, e.request_id});
    track.execution.reset();
    return out;
  }
  if (sample.sim_time >= e.command_end_time + options_.settle_time) {
    return RequestReplan(sample.vehicle_id, track,
                         "not at rest and aligned after the last torque: pointing error " +
                             Fmt(e.last_pointing_error, 3) + " rad, rate " + Fmt(rate, 3),
                         wall_time);
  }
  return {};
}

Outputs Executor::Tick(double wall_time) {
  Outputs out;
  for (auto& [id, track] : tracks_) {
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
    if (silent > options_.telemetry_timeout_s) {
      out.Append(Abort(id, track, "telemetry lost: no sample for " + Fmt(silent, 3) + " s (limit " +
                                      Fmt(options_.telemetry_timeout_s, 3) + " s)"));
      continue;
    }
    if (e.pending_replan && wall_time - e.pending_since_wall > options_.replan_timeout_s) {
      out.Append(Abort(id, track, "re-plan " + std::to_string(e.replans) + " not answered within " +
                                      Fmt(options_.replan_timeout_s, 3) + " s"));
    }
  }
  return out;
}

}  // namespace retarget::executor
