#include "retarget/executor_node/executor_node.hpp"

#include "retarget/common/log.hpp"
#include "retarget/dds/convert.hpp"
#include "retarget/dds/process.hpp"

#include <chrono>
#include <cstdio>
#include <map>
#include <thread>

namespace retarget::executor_node {
namespace {

msg::VehicleParameters ToMessage(const core::VehicleEstimate& e) {
  msg::VehicleParameters m;
  m.identified(true);
  const core::MassProperties& p = e.vehicle.mass;
  m.inertias({p.I1, p.I2, p.I3, p.I4});
  m.torque_limits({e.vehicle.torque_limit_1, e.vehicle.torque_limit_2});
  m.relative_std(e.max_relative_std);
  m.windows(static_cast<std::uint32_t>(e.windows));
  return m;
}

std::map<std::string, core::Vehicle> Vehicles(const config::Fleet& fleet) {
  std::map<std::string, core::Vehicle> vehicles;
  for (const auto& v : fleet.vehicles) vehicles[v.id] = v.vehicle;
  return vehicles;
}

executor::Schedule FromMessage(const msg::TorqueSchedule& m) {
  executor::Schedule s;
  s.vehicle_id = m.vehicle_id().to_string();
  s.request_id = m.request_id();
  s.admission_seq = m.admission_seq();
  s.optimal = m.optimal();
  s.reason = m.reason().to_string();
  s.target = core::Target{m.target_angle_rad(), m.target_distance()};
  s.initial_state = dds::ToState(m.initial_state());
  s.plan_start_sim_time = m.plan_start_sim_time();
  s.final_time = m.final_time();
  s.segments = dds::SegmentsOf(m);
  s.manoeuvre = dds::FromMessage(m.manoeuvre()).value_or(core::Manoeuvre::kPoint);  // checked on receipt
  s.singular_arc = m.status() == msg::PlanStatus::PLAN_SINGULAR_ARC;
  s.feasible = m.status() == msg::PlanStatus::PLAN_FEASIBLE;
  return s;
}

msg::RetargetState ToMessageState(executor::RequestState state) {
  switch (state) {
    case executor::RequestState::kExecuting: return msg::RetargetState::EXECUTING;
    case executor::RequestState::kCompleted: return msg::RetargetState::COMPLETED;
    case executor::RequestState::kAborted: return msg::RetargetState::ABORTED;
  }
  return msg::RetargetState::ABORTED;
}

std::optional<lifecycle::State> FromMessageState(msg::RetargetState state) {
  switch (state) {
    case msg::RetargetState::RECEIVED: return lifecycle::State::kReceived;
    case msg::RetargetState::REJECTED: return lifecycle::State::kRejected;
    case msg::RetargetState::PLANNED: return lifecycle::State::kPlanned;
    case msg::RetargetState::PLAN_FAILED: return lifecycle::State::kPlanFailed;
    case msg::RetargetState::EXECUTING: return lifecycle::State::kExecuting;
    case msg::RetargetState::COMPLETED: return lifecycle::State::kCompleted;
    case msg::RetargetState::ABORTED: return lifecycle::State::kAborted;
    default: return std::nullopt;
  }
}

}  // namespace

// LoadNodeOptions: executor_settings.cpp.

ExecutorNode::ExecutorNode(dds::Participant& participant, const config::Fleet& fleet, NodeOptions options)
    : options_(options),
      journal_(options.state_dir + "/journal.log"),
      executor_(Vehicles(fleet), options.executor, &journal_),
      schedules_(participant),
      telemetry_(participant),
      statuses_(participant),
      commands_(participant),
      status_(participant),
      replans_(participant) {}

void ExecutorNode::Publish(executor::Outputs outputs) {
  for (const executor::Command& c : outputs.commands) {
    msg::TorqueCommand m;
    m.vehicle_id(c.vehicle_id);
    m.command_id(c.command_id);
    m.request_id(c.request_id);
    m.stamp_s(dds::WallClockSeconds());
    m.target_angle_rad(c.target.angle_rad);
    m.target_distance(c.target.distance);
    m.hold(c.hold);
    dds::SetSegments(m, c.segments);
    commands_.Write(m);
  }
  for (const executor::ReplanRequest& r : outputs.replans) {
    msg::RetargetRequest m;
    m.vehicle_id(r.vehicle_id);
    m.request_id(r.request_id);
    m.stamp_s(dds::WallClockSeconds());
    m.target_angle_rad(r.target.angle_rad);
    m.target_distance(r.target.distance);
    m.initial_state(msg::InitialState::FROM_CURRENT);
    m.replaces_request_id(r.replaces_request_id);
    m.planning_lead_time(r.planning_lead_time);
    m.manoeuvre(dds::ToMessage(r.manoeuvre));
    if (r.vehicle) m.vehicle(ToMessage(*r.vehicle));
    replans_.Write(m);
  }
  for (const executor::StatusUpdate& u : outputs.statuses) {
    msg::RetargetStatus m;
    m.vehicle_id(u.vehicle_id);
    m.request_id(u.request_id);
    m.command_id(u.command_id);
    m.admission_seq(u.admission_seq);
    m.superseded_by(u.superseded_by);
    m.stamp_s(dds::WallClockSeconds());
    m.source(msg::StatusSource::SOURCE_EXECUTOR);
    m.state(ToMessageState(u.state));
    m.reason(u.reason);
    m.planned_time(u.planned_time);
    m.achieved_time(u.achieved_time);
    m.pointing_error_rad(u.pointing_error_rad);
    m.replan_count(u.replan_count);
    if (u.identified) m.identified_vehicle(ToMessage(*u.identified));
    status_.Write(m);
    log::Info("{} request {}: {}: {}", u.vehicle_id, u.request_id, executor::RequestStateName(u.state), u.reason);
  }
  std::fflush(stdout);
}

void ExecutorNode::Process(std::vector<msg::TorqueSchedule> schedules, std::vector<msg::RetargetStatus> statuses,
                           double now) {
  // Newest admissions of the batch first: an older schedule of the same batch is then
  // closed as superseded instead of being started and preempted at once.
  for (const msg::TorqueSchedule& s : schedules) {
    executor_.NoteAdmission(s.vehicle_id().to_string(), s.admission_seq(), s.request_id());
  }
  // Every planner status of an admitted request names its admission, not only RECEIVED: after a
  // restart the durable history may hold a request's PLANNED and no longer its RECEIVED (the
  // lifecycle simulation's seed 8312: an older schedule was started, the newer admission known
  // only from its PLANNED, handled after it).
  for (const msg::RetargetStatus& s : statuses) {
    if (s.source() == msg::StatusSource::SOURCE_PLANNER && s.admission_seq() != 0) {
      executor_.NoteAdmission(s.vehicle_id().to_string(), s.admission_seq(), s.request_id());
    }
  }
  for (const msg::TorqueSchedule& s : schedules) Publish(executor_.OnSchedule(FromMessage(s), now));
  for (const msg::RetargetStatus& s : statuses) {
    if (s.source() == msg::StatusSource::SOURCE_PLANNER) {
      const std::optional<lifecycle::State> state = FromMessageState(s.state());
      if (!state) continue;
      executor::PlannerStatus p;
      p.vehicle_id = s.vehicle_id().to_string();
      p.request_id = s.request_id();
      p.admission_seq = s.admission_seq();
      p.superseded_by = s.superseded_by();
      p.state = *state;
      p.reason = s.reason().to_string();
      Publish(executor_.OnPlannerStatus(p, now));
    } else if (s.source() == msg::StatusSource::SOURCE_PLANT_SIM && s.command_id() != 0 &&
               s.state() == msg::RetargetState::COMMAND_REFUSED) {
      Publish(executor_.OnPlantRefusal(s.vehicle_id().to_string(), s.command_id(), s.reason().to_string(), now,
                                       s.refusal() == msg::CommandRefusal::REFUSAL_START_IN_PAST, s.sim_time()));
    } else if (s.source() == msg::StatusSource::SOURCE_PLANT_SIM && s.command_id() != 0 &&
               s.state() == msg::RetargetState::COMMAND_ACCEPTED) {
      executor_.OnPlantAcceptance(s.vehicle_id().to_string(), s.command_id(), s.sim_time());
    }
  }
}

void ExecutorNode::Run(const std::function<bool()>& keep_running) {
  // Collect the durable history (schedules and statuses published while this executor was
  // down) before acting on any of it.
  const auto settle_until =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(options_.startup_settle_s);
  while (keep_running() && std::chrono::steady_clock::now() < settle_until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  Publish(executor_.Recover(dds::WallClockSeconds()));
  log::Info("ready (journal {})", journal_.path());
  const auto period = std::chrono::duration<double>(options_.loop_period_s);
  while (keep_running()) {
    const auto next = std::chrono::steady_clock::now() + period;
    const double now = dds::WallClockSeconds();  // this process's clock only
    for (const msg::Telemetry& t : telemetry_.TakeAll()) {
      executor::TelemetrySample sample;
      sample.vehicle_id = t.vehicle_id();
      sample.sim_time = t.sim_time();
      sample.state = dds::ToState(t.state());
      Publish(executor_.OnTelemetry(sample, now));
    }
    Process(schedules_.TakeAll(), statuses_.TakeAll(), now);
    // A plant on the bus: a matched telemetry writer (unmatched when its DDS lease expires).
    executor_.SetPlantPresent(telemetry_.MatchedWriters() > 0);
    Publish(executor_.Tick(now));
    std::this_thread::sleep_until(next);
  }
}

}  // namespace retarget::executor_node
