#pragma once

// Deterministic sample contents shared by retarget_dds_probe and the multi-process test, so
// the receiving side can check every field after the trip between processes.

#include <string>
#include <vector>

#include "Retarget.h"

namespace retarget::probe {

inline msg::RetargetRequest ProbeRequest(const std::string& vehicle, int id) {
  msg::RetargetRequest request;
  request.vehicle_id(vehicle);
  request.request_id(static_cast<unsigned long long>(id));
  request.target_angle_rad(0.01 * id);
  request.target_distance(10.0 + id);
  request.initial_state(id % 2 ? msg::InitialState::FROM_REST : msg::InitialState::FROM_CURRENT);
  return request;
}

// About the size of a real schedule with the default 10 segments: 2 switch lists, every
// scalar set.
inline msg::TorqueSchedule ProbeSchedule(const std::string& vehicle, int id, int segment_count = 10) {
  msg::TorqueSchedule schedule;
  schedule.vehicle_id(vehicle);
  schedule.request_id(static_cast<unsigned long long>(id));
  schedule.optimal(true);
  schedule.status(msg::PlanStatus::PLAN_OPTIMAL);
  schedule.reason("probe schedule " + std::to_string(id));
  schedule.model(msg::Model::MODEL_C);
  schedule.target_angle_rad(0.5 + id);
  schedule.target_distance(20.0);
  schedule.final_time(10.0 + id);
  std::vector<msg::TorqueSegment> segments(static_cast<std::size_t>(segment_count));
  for (int j = 0; j < segment_count; ++j) {
    segments[j].start_time(j + 0.001 * id);
    segments[j].end_time(j + 1 + 0.001 * id);
    segments[j].u1(j % 2 ? 1.0 : -1.0);
    segments[j].u2(j % 3 ? -1.0 : 1.0);
  }
  schedule.segments(segments);
  schedule.u1_switch_times(std::vector<double>{1.0 * id, 2.0 * id});
  schedule.u2_switch_times(std::vector<double>{3.0 * id});
  schedule.predicted_final_state({0.1 * id, 0.0, -0.2 * id, 0.0});
  schedule.boundary_residual(1e-10 * id);
  schedule.solve_time_ms(0.5 * id);
  return schedule;
}

inline msg::TorqueCommand ProbeCommand(const std::string& vehicle, int id) {
  msg::TorqueCommand command;
  command.vehicle_id(vehicle);
  command.command_id(static_cast<unsigned long long>(id));
  command.request_id(static_cast<unsigned long long>(100 + id));
  command.target_distance(100.0);  // a valid command: readers drop invalid samples
  std::vector<msg::TorqueSegment> segments(3);
  for (int j = 0; j < 3; ++j) {
    segments[j].start_time(10.0 * id + j);
    segments[j].end_time(10.0 * id + j + 1);
    segments[j].u1(1.0);
    segments[j].u2(-1.0);
  }
  command.segments(segments);
  return command;
}

inline msg::RetargetStatus ProbeStatus(const std::string& vehicle, int id) {
  msg::RetargetStatus status;
  status.vehicle_id(vehicle);
  status.request_id(static_cast<unsigned long long>(id));
  status.source(msg::StatusSource::SOURCE_OTHER);
  status.state(msg::RetargetState::EXECUTING);
  status.reason("probe status " + std::to_string(id));
  status.planned_time(1.5 * id);
  return status;
}

inline msg::Telemetry ProbeTelemetry(const std::string& vehicle, int id) {
  msg::Telemetry telemetry;
  telemetry.vehicle_id(vehicle);
  telemetry.sim_time(0.01 * id);
  telemetry.model(msg::Model::MODEL_C);
  telemetry.state({1.0 * id, 0.0, 0.0, 0.0});
  return telemetry;
}

// The id a sample was made from.
inline unsigned long long IdOf(const msg::RetargetRequest& sample) { return sample.request_id(); }
inline unsigned long long IdOf(const msg::TorqueSchedule& sample) { return sample.request_id(); }
inline unsigned long long IdOf(const msg::TorqueCommand& sample) { return sample.command_id(); }
inline unsigned long long IdOf(const msg::RetargetStatus& sample) { return sample.request_id(); }
inline unsigned long long IdOf(const msg::Telemetry& sample) {
  return static_cast<unsigned long long>(sample.state()[0] + 0.5);
}

}  // namespace retarget::probe
