#include "retarget/planner_node/planner_node.hpp"

#include "retarget/dds/convert.hpp"
#include "retarget/dds/process.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace retarget::planner_node {
namespace {

Request FromMessage(const msg::RetargetRequest& m) {
  Request r;
  r.vehicle_id = m.vehicle_id();
  r.request_id = m.request_id();
  r.target_angle_rad = m.target_angle_rad();
  r.target_distance = m.target_distance();
  r.from_current_state = m.initial_state() == msg::InitialState::FROM_CURRENT;
  r.replaces_request_id = m.replaces_request_id();
  r.stamp_s = m.stamp_s();
  return r;
}

std::string Describe(const Request& r) {
  std::ostringstream out;
  out.precision(6);
  out << "Psi = " << r.target_angle_rad * 180.0 / M_PI << " deg, R = " << r.target_distance << ", from "
      << (r.from_current_state ? "the current state" : "rest");
  if (r.replaces_request_id != 0) out << " (re-plan of request " << r.replaces_request_id << ")";
  return out.str();
}

}  // namespace

// LoadNodeOptions: planner_settings.cpp.

PlannerNode::PlannerNode(dds::Participant& participant, config::Fleet fleet, NodeOptions options)
    : options_(options),
      service_(std::move(fleet), options.planner, options.service),
      requests_(participant),
      telemetry_(participant, [this] {
        dds::ReaderOptions<msg::Telemetry> o;
        // Only copies the sample into the service (a lock and an assignment).
        o.on_sample = [this](const msg::Telemetry& t) {
          service_.ObserveTelemetry(t.vehicle_id(), t.sim_time(), dds::ToState(t.state()));
        };
        return o;
      }()),
      commands_(participant, [this] {
        dds::ReaderOptions<msg::TorqueCommand> o;
        o.on_sample = [this](const msg::TorqueCommand& c) {
          service_.ObserveCommand(c.vehicle_id(), c.hold(), dds::SegmentsOf(c));
        };
        return o;
      }()),
      earlier_schedules_(participant, [this] {
        dds::ReaderOptions<msg::TorqueSchedule> o;
        o.on_sample = [this](const msg::TorqueSchedule& s) {
          service_.ObserveAnsweredRequest(s.vehicle_id(), s.request_id());
        };
        return o;
      }()),
      earlier_statuses_(participant, [this] {
        // The executor's reports outlive a planner restart (its writer keeps them): a request
        // it has executed, completed or aborted was answered.
        dds::ReaderOptions<msg::RetargetStatus> o;
        o.on_sample = [this](const msg::RetargetStatus& s) {
          if (s.source() == "executor") service_.ObserveAnsweredRequest(s.vehicle_id(), s.request_id());
        };
        return o;
      }()),
      schedules_(participant),
      status_(participant) {}

PlannerNode::~PlannerNode() {
  stopping_ = true;
  work_.Close();
  for (std::thread& t : workers_) {
    if (t.joinable()) t.join();
  }
}

void PlannerNode::PublishStatus(const Request& request, int state, const std::string& reason,
                                double planned_time) {
  msg::RetargetStatus s;
  s.vehicle_id(request.vehicle_id);
  s.request_id(request.request_id);
  s.stamp_s(dds::WallClockSeconds());
  s.source("planner");
  s.state(static_cast<msg::RetargetState>(state));
  s.reason(reason);
  s.planned_time(planned_time);
  status_.Write(s);
}

void PlannerNode::Publish(const Request& request, const Answer& answer) {
  if (answer.summary && answer.kind != Answer::Kind::kRejected) {
    const planner::PlanSummary& p = *answer.summary;
    msg::TorqueSchedule m;
    m.vehicle_id(request.vehicle_id);
    m.request_id(request.request_id);
    m.stamp_s(dds::WallClockSeconds());
    m.request_stamp_s(request.stamp_s);
    m.optimal(p.IsOptimal());
    m.status(std::string(planner::PlanStatusName(p.status)));
    m.reason(answer.reason);
    m.model(std::string(core::ModelName(p.model)));
    m.target_angle_rad(p.target_angle_rad);
    m.target_distance(p.target_distance);
    m.initial_state(dds::ToArray(answer.initial_state));
    m.plan_start_sim_time(answer.plan_start_sim_time);
    m.final_time(p.final_time);
    dds::SetSegments(m, p.segments);
    m.u1_switch_times(p.u1_switch_times);
    m.u2_switch_times(p.u2_switch_times);
    m.predicted_final_state(dds::ToArray(p.predicted_final_state));
    m.boundary_residual(p.boundary_residual);
    m.hamiltonian_max_abs(p.hamiltonian_max_abs);
    m.solve_time_ms(p.solve_time_ms);
    schedules_.Write(m);
  }
  switch (answer.kind) {
    case Answer::Kind::kRejected:
      PublishStatus(request, static_cast<int>(msg::RetargetState::REJECTED), answer.reason, 0.0);
      break;
    case Answer::Kind::kPlanned:
      PublishStatus(request, static_cast<int>(msg::RetargetState::PLANNED), answer.reason,
                    answer.summary->final_time);
      break;
    case Answer::Kind::kPlanFailed:
      PublishStatus(request, static_cast<int>(msg::RetargetState::PLAN_FAILED), answer.reason, 0.0);
      break;
  }
}

void PlannerNode::Worker() {
  for (;;) {
    std::optional<Request> request = work_.PopFor(std::chrono::milliseconds(200));
    if (!request) {
      if (stopping_) return;
      continue;
    }
    const Answer answer = service_.Plan(*request);
    service_.Record(*request, answer);
    Publish(*request, answer);
  }
}

void PlannerNode::Run(const std::function<bool()>& keep_running) {
  // Let durable schedules of an earlier planner arrive, so their requests are not re-planned.
  const auto settle_until = std::chrono::steady_clock::now() + std::chrono::duration<double>(options_.startup_settle_s);
  while (keep_running() && std::chrono::steady_clock::now() < settle_until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  for (int i = 0; i < options_.worker_threads; ++i) {
    workers_.emplace_back([this] { Worker(); });
  }
  std::printf("planner: ready (%d worker threads)\n", options_.worker_threads);
  std::fflush(stdout);
  while (keep_running()) {
    std::optional<msg::RetargetRequest> message = requests_.WaitFor(std::chrono::milliseconds(50));
    if (!message) continue;
    const Request request = FromMessage(*message);
    const Admission admission = service_.Admit(request, dds::WallClockSeconds());
    switch (admission.kind) {
      case Admission::Kind::kNew:
        PublishStatus(request, static_cast<int>(msg::RetargetState::RECEIVED), "planning " + Describe(request), 0.0);
        work_.Push(request);
        break;
      case Admission::Kind::kRepeat:
        Publish(request, admission.answer);
        break;
      case Admission::Kind::kRejected:
        PublishStatus(request, static_cast<int>(msg::RetargetState::REJECTED), admission.answer.reason, 0.0);
        break;
      case Admission::Kind::kInProgress:
      case Admission::Kind::kIgnored:
        break;
    }
  }
  stopping_ = true;
  work_.Close();
  for (std::thread& t : workers_) t.join();
  workers_.clear();
}

}  // namespace retarget::planner_node
