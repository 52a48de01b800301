#include "retarget/executor_node/executor_node.hpp"

#include "retarget/dds/convert.hpp"
#include "retarget/dds/process.hpp"

#include <chrono>
#include <cstdio>
#include <map>
#include <thread>

namespace retarget::executor_node {
namespace {

std::map<std::string, core::Vehicle> Vehicles(const config::Fleet& fleet) {
  std::map<std::string, core::Vehicle> vehicles;
  for (const auto& v : fleet.vehicles) vehicles[v.id] = v.vehicle;
  return vehicles;
}

executor::Schedule FromMessage(const msg::TorqueSchedule& m) {
  executor::Schedule s;
  s.vehicle_id = m.vehicle_id();
  s.request_id = m.request_id();
  s.optimal = m.optimal();
  s.reason = m.reason().to_string();
  s.target = core::Target{m.target_angle_rad(), m.target_distance()};
  s.initial_state = dds::ToState(m.initial_state());
  s.plan_start_sim_time = m.plan_start_sim_time();
  s.final_time = m.final_time();
  s.segments = dds::SegmentsOf(m);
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

}  // namespace

// LoadNodeOptions: executor_settings.cpp.

ExecutorNode::ExecutorNode(dds::Participant& participant, const config::Fleet& fleet, NodeOptions options)
    : options_(options),
      started_wall_(dds::WallClockSeconds()),
      executor_(Vehicles(fleet), options.executor),
      // Durable, so a schedule published while this reader was still being matched is not
      // lost; Run() ignores those stamped before this executor started (not ours to execute).
      schedules_(participant),
      telemetry_(participant),
      statuses_(participant, [] {
        dds::ReaderOptions<msg::RetargetStatus> o;
        o.receive_durable_history = false;
        return o;
      }()),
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
    replans_.Write(m);
  }
  for (const executor::StatusUpdate& u : outputs.statuses) {
    msg::RetargetStatus m;
    m.vehicle_id(u.vehicle_id);
    m.request_id(u.request_id);
    m.command_id(u.command_id);
    m.stamp_s(dds::WallClockSeconds());
    m.source("executor");
    m.state(ToMessageState(u.state));
    m.reason(u.reason);
    m.planned_time(u.planned_time);
    m.achieved_time(u.achieved_time);
    m.pointing_error_rad(u.pointing_error_rad);
    m.replan_count(u.replan_count);
    status_.Write(m);
    std::printf("executor: %s request %llu: %s: %s\n", u.vehicle_id.c_str(),
                static_cast<unsigned long long>(u.request_id), executor::RequestStateName(u.state),
                u.reason.c_str());
  }
  std::fflush(stdout);
}

void ExecutorNode::Run(const std::function<bool()>& keep_running) {
  std::printf("executor: ready\n");
  std::fflush(stdout);
  const auto period = std::chrono::duration<double>(options_.loop_period_s);
  while (keep_running()) {
    const auto next = std::chrono::steady_clock::now() + period;
    const double now = dds::WallClockSeconds();
    for (const msg::Telemetry& t : telemetry_.TakeAll()) {
      executor::TelemetrySample sample;
      sample.vehicle_id = t.vehicle_id();
      sample.sim_time = t.sim_time();
      sample.state = dds::ToState(t.state());
      Publish(executor_.OnTelemetry(sample, now));
    }
    for (const msg::TorqueSchedule& s : schedules_.TakeAll()) {
      if (s.stamp_s() < started_wall_) continue;  // published before this executor started
      Publish(executor_.OnSchedule(FromMessage(s), now));
    }
    for (const msg::RetargetStatus& s : statuses_.TakeAll()) {
      const std::string source = s.source();
      if (source == "planner" && s.state() == msg::RetargetState::RECEIVED &&
          !executor::Executor::IsReplanId(s.request_id())) {
        // A new operator request the planner accepted preempts the vehicle's running one
        // (a rejected request never does).
        Publish(executor_.OnOperatorRequest(s.vehicle_id(), s.request_id(), now));
      } else if (source == "planner" && (s.state() == msg::RetargetState::PLAN_FAILED ||
                                         s.state() == msg::RetargetState::REJECTED)) {
        Publish(executor_.OnPlannerFailure(s.vehicle_id(), s.request_id(), s.reason().to_string(), now));
      } else if (source == "plant_sim" && s.command_id() != 0 &&
                 (s.state() == msg::RetargetState::REJECTED || s.state() == msg::RetargetState::ABORTED)) {
        Publish(executor_.OnPlantRefusal(s.vehicle_id(), s.command_id(), s.reason().to_string(), now));
      }
    }
    Publish(executor_.Tick(now));
    std::this_thread::sleep_until(next);
  }
}

}  // namespace retarget::executor_node
