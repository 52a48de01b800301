// retarget/telemetry as the executor and the planner receive it: CDR deserialisation of a
// Telemetry sample, the reader-side validation (dds::ReceivedSampleProblem), then the executor's
// OnTelemetry and the planner's ObserveTelemetry (and an admission that uses it).
#include "fuzz_support.hpp"

#include "retarget/dds/bounds.hpp"
#include "retarget/dds/convert.hpp"
#include "retarget/executor/executor.hpp"
#include "retarget/planner_node/planner_service.hpp"

#include <map>

using namespace retarget;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::optional<msg::Telemetry> m = fuzz::Deserialize<msg::Telemetry>(data, size);
  if (!m) return 0;
  if (!dds::ReceivedSampleProblem(*m, dds::ReceivedVehicleIdLength()).empty()) return 0;
  std::map<std::string, core::Vehicle> vehicles;
  for (const config::VehicleConfig& v : fuzz::DefaultFleet().vehicles) vehicles[v.id] = v.vehicle;
  executor::Executor executor(vehicles, executor::ExecutorOptions{});
  executor::TelemetrySample t;
  t.vehicle_id = m->vehicle_id().to_string();
  t.sim_time = m->sim_time();
  t.state = dds::ToState(m->state());
  executor.OnTelemetry(t, 1000.0);
  executor.Tick(1000.1);

  planner_node::PlannerService service(fuzz::DefaultFleet(), planner::PlannerOptions{}, planner_node::ServiceOptions{},
                                       nullptr);
  service.ObserveTelemetry(t.vehicle_id, t.sim_time, t.state);
  planner_node::Request r;
  r.vehicle_id = t.vehicle_id;
  r.request_id = 7;
  r.target_angle_rad = 1.0;
  r.from_current_state = m->active_request_id() % 2 == 1;
  service.Admit({r});
  return 0;
}
