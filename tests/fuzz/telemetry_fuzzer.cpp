// retarget/telemetry as the executor and the planner receive it: CDR deserialisation of a
// TelemetryBatch, the reader-side validation (the batch, then each sample), then the executor's
// OnTelemetry and the planner's ObserveTelemetry (and an admission that uses it).
#include "fuzz_support.hpp"

#include "retarget/dds/bounds.hpp"
#include "retarget/dds/convert.hpp"
#include "retarget/executor/executor.hpp"
#include "retarget/planner_node/planner_service.hpp"

#include <map>

using namespace retarget;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::optional<msg::TelemetryBatch> batch = fuzz::Deserialize<msg::TelemetryBatch>(data, size);
  if (!batch) return 0;
  // As Reader<msg::Telemetry> takes it: the batch as a whole, then each sample on its own.
  if (!dds::ReceivedSampleProblem(*batch, dds::ReceivedVehicleIdLength()).empty()) return 0;
  std::map<std::string, core::Vehicle> vehicles;
  for (const config::VehicleConfig& v : fuzz::DefaultFleet().vehicles) vehicles[v.id] = v.vehicle;
  executor::Executor executor(vehicles, executor::ExecutorOptions{});
  planner_node::PlannerService service(fuzz::DefaultFleet(), planner::PlannerOptions{}, planner_node::ServiceOptions{},
                                       nullptr);
  for (const msg::Telemetry& m : batch->samples()) {
    if (!dds::SampleProblem(m).empty()) continue;
    executor::TelemetrySample t;
    t.vehicle_id = m.vehicle_id();
    t.sim_time = m.sim_time();
    t.state = dds::ToState(m.state());
    executor.OnTelemetry(t, 1000.0);
    service.ObserveTelemetry(t.vehicle_id, t.sim_time, t.state);
    planner_node::Request r;
    r.vehicle_id = t.vehicle_id;
    r.request_id = 7;
    r.target_angle_rad = 1.0;
    r.from_current_state = m.active_request_id() % 2 == 1;
    service.Admit({r});
  }
  executor.Tick(1000.1);
  return 0;
}
