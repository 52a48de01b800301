#include "retarget/planner_node/planner_service.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace retarget::planner_node {
namespace {

std::string Fmt(double v) {
  std::ostringstream out;
  out.precision(6);
  out << v;
  return out.str();
}

Answer Rejection(std::string reason) {
  Answer a;
  a.kind = Answer::Kind::kRejected;
  a.reason = std::move(reason);
  return a;
}

}  // namespace

bool ServiceOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* what) {
    if (error) *error = what;
    return false;
  };
  if (!(std::isfinite(planning_lead_time) && planning_lead_time > 0)) return fail("planning_lead_time must be > 0");
  if (!(std::isfinite(rest_rate_tolerance) && rest_rate_tolerance > 0)) return fail("rest_rate_tolerance must be > 0");
  if (!std::isfinite(max_request_age_s)) return fail("max_request_age_s must be finite");
  return true;
}

PlannerService::PlannerService(config::Fleet fleet, planner::PlannerOptions planner_options,
                               ServiceOptions options)
    : fleet_(std::move(fleet)), options_(options), planner_(planner_options) {
  std::string error;
  if (!options_.IsValid(&error)) throw std::invalid_argument("planner service options: " + error);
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

void PlannerService::ObserveAnsweredRequest(const std::string& vehicle_id, std::uint64_t request_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  answered_elsewhere_[{vehicle_id, request_id}] = true;
}

bool PlannerService::SameContent(const Request& a, const Request& b) {
  auto same = [](double x, double y) { return x == y || (std::isnan(x) && std::isnan(y)); };
  return same(a.target_angle_rad, b.target_angle_rad) && same(a.target_distance, b.target_distance) &&
         a.from_current_state == b.from_current_state && a.replaces_request_id == b.replaces_request_id;
}

Admission PlannerService::Admit(const Request& request, double wall_time) {
  Admission admission;
  const config::VehicleConfig* vehicle = fleet_.Find(request.vehicle_id);
  if (vehicle == nullptr) {
    std::string known;
    for (const auto& v : fleet_.vehicles) known += (known.empty() ? "" : ", ") + v.id;
    admission.answer = Rejection("unknown vehicle '" + request.vehicle_id + "' (this planner knows: " + known + ")");
    return admission;
  }
  if (options_.max_request_age_s > 0 && request.stamp_s > 0 &&
      wall_time - request.stamp_s > options_.max_request_age_s) {
    admission.kind = Admission::Kind::kIgnored;
    return admission;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  const auto key = std::make_pair(request.vehicle_id, request.request_id);
  if (answered_elsewhere_.count(key) && !requests_.count(key)) {
    admission.kind = Admission::Kind::kIgnored;
    return admission;
  }
  const auto found = requests_.find(key);
  if (found != requests_.end()) {
    const Entry& entry = found->second;
    if (!SameContent(entry.request, request)) {
      admission.answer = Rejection("request id " + std::to_string(request.request_id) + " of " +
                                   request.vehicle_id + " was already used for Psi = " +
                                   Fmt(entry.request.target_angle_rad) + " rad, R = " +
                                   Fmt(entry.request.target_distance) + "; use a new request id");
      return admission;
    }
    if (entry.answer) {
      admission.kind = Admission::Kind::kRepeat;
      admission.answer = *entry.answer;
    } else {
      admission.kind = Admission::Kind::kInProgress;
    }
    return admission;
  }
  if (request.request_id == 0) {
    admission.answer = Rejection("request id 0 is reserved; use an id >= 1");
    return admission;
  }
  try {
    core::Target{request.target_angle_rad, request.target_distance}.Validate();
  } catch (const std::invalid_argument& e) {
    admission.answer = Rejection(e.what());
    return admission;
  }
  requests_[key] = Entry{request, std::nullopt};
  admission.kind = Admission::Kind::kNew;
  return admission;
}

Answer PlannerService::Plan(const Request& request) {
  const config::VehicleConfig* vehicle = fleet_.Find(request.vehicle_id);
  if (vehicle == nullptr) return Rejection("unknown vehicle '" + request.vehicle_id + "'");
  Observation seen;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = observations_.find(request.vehicle_id);
    if (it != observations_.end()) seen = it->second;
  }
  Answer answer;
  planner::PlanningProblem problem;
  problem.vehicle = vehicle->vehicle;
  problem.target = core::Target{request.target_angle_rad, request.target_distance};
  if (request.from_current_state) {
    if (!seen.sim_time) {
      return Rejection("no telemetry from " + request.vehicle_id +
                       " yet: cannot plan from its current state (is plant_sim running on this domain?)");
    }
    const double start = *seen.sim_time + options_.planning_lead_time;
    answer.initial_state = core::Propagate(vehicle->vehicle, seen.state, *seen.sim_time, start, seen.segments);
    answer.plan_start_sim_time = start;
  } else {
    const core::State measured = seen.sim_time ? seen.state : vehicle->initial_state;
    const double rate = std::max(std::abs(measured(1)), std::abs(measured(3)));
    if (rate > options_.rest_rate_tolerance) {
      return Rejection(request.vehicle_id + " is moving (joint rates " + Fmt(measured(1)) + ", " +
                       Fmt(measured(3)) + " rad/time): a plan from rest does not apply; request one "
                       "from the current state instead");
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
  } else if (summary->IsOptimal()) {
    answer.kind = Answer::Kind::kPlanned;
    answer.reason = summary->BriefReport();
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

void PlannerService::Record(const Request& request, const Answer& answer) {
  std::lock_guard<std::mutex> lock(mutex_);
  requests_[{request.vehicle_id, request.request_id}] = Entry{request, answer};
}

}  // namespace retarget::planner_node
