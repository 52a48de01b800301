// retarget/schedule as the executor receives it: CDR deserialisation of a TorqueSchedule,
// the reader-side validation (dds::ReceivedSampleProblem), and the executor's handling of what
// passes (NoteAdmission, OnSchedule, then telemetry and ticks), as executor_node maps it.
#include "fuzz_support.hpp"

#include "retarget/dds/bounds.hpp"
#include "retarget/dds/convert.hpp"
#include "retarget/executor/executor.hpp"

#include <map>

using namespace retarget;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::optional<msg::TorqueSchedule> m = fuzz::Deserialize<msg::TorqueSchedule>(data, size);
  if (!m) return 0;
  if (!dds::ReceivedSampleProblem(*m, dds::ReceivedVehicleIdLength()).empty()) return 0;
  executor::Schedule s;
  s.vehicle_id = m->vehicle_id().to_string();
  s.request_id = m->request_id();
  s.admission_seq = m->admission_seq();
  s.optimal = m->optimal();
  s.reason = m->reason().to_string();
  s.target = core::Target{m->target_angle_rad(), m->target_distance()};
  s.initial_state = dds::ToState(m->initial_state());
  s.plan_start_sim_time = m->plan_start_sim_time();
  s.final_time = m->final_time();
  s.segments = dds::SegmentsOf(*m);
  std::map<std::string, core::Vehicle> vehicles;
  for (const config::VehicleConfig& v : fuzz::DefaultFleet().vehicles) vehicles[v.id] = v.vehicle;
  executor::Executor executor(vehicles, executor::ExecutorOptions{});
  double wall = 1000.0;
  executor::TelemetrySample t;
  t.vehicle_id = s.vehicle_id;
  t.sim_time = 1.0;
  executor.OnTelemetry(t, wall);
  executor.NoteAdmission(s.vehicle_id, s.admission_seq, s.request_id);
  executor.OnSchedule(s, wall);
  for (int i = 0; i < 5; ++i) {
    wall += 0.01;
    t.sim_time += 0.05;
    executor.OnTelemetry(t, wall);
    executor.Tick(wall);
  }
  return 0;
}
