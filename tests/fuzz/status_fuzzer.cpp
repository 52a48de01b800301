// retarget/status as the executor receives it: CDR deserialisation of a RetargetStatus, the
// reader-side validation (dds::ReceivedSampleProblem), then the executor's handling of the planner's
// statuses and the plant's refusals, as executor_node maps them (and the planner's
// observation of the executor's statuses).
#include "fuzz_support.hpp"

#include "retarget/common/lifecycle.hpp"
#include "retarget/dds/bounds.hpp"
#include "retarget/executor/executor.hpp"
#include "retarget/planner_node/planner_service.hpp"

#include <map>
#include <optional>

using namespace retarget;

namespace {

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

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::optional<msg::RetargetStatus> m = fuzz::Deserialize<msg::RetargetStatus>(data, size);
  if (!m) return 0;
  if (!dds::ReceivedSampleProblem(*m, dds::ReceivedVehicleIdLength()).empty()) return 0;
  std::map<std::string, core::Vehicle> vehicles;
  for (const config::VehicleConfig& v : fuzz::DefaultFleet().vehicles) vehicles[v.id] = v.vehicle;
  executor::Executor executor(vehicles, executor::ExecutorOptions{});
  const double now = 1000.0;
  if (m->source() == msg::StatusSource::SOURCE_PLANNER) {
    if (m->admission_seq() != 0) executor.NoteAdmission(m->vehicle_id().to_string(), m->admission_seq(), m->request_id());
    if (const std::optional<lifecycle::State> state = FromMessageState(m->state())) {
      executor::PlannerStatus p;
      p.vehicle_id = m->vehicle_id().to_string();
      p.request_id = m->request_id();
      p.admission_seq = m->admission_seq();
      p.superseded_by = m->superseded_by();
      p.state = *state;
      p.reason = m->reason().to_string();
      executor.OnPlannerStatus(p, now);
    }
  } else if (m->source() == msg::StatusSource::SOURCE_PLANT_SIM && m->command_id() != 0 &&
             m->state() == msg::RetargetState::COMMAND_REFUSED) {
    executor.OnPlantRefusal(m->vehicle_id().to_string(), m->command_id(), m->reason().to_string(), now);
  }
  executor.Tick(now + 0.1);
  planner_node::PlannerService service(fuzz::DefaultFleet(), planner::PlannerOptions{}, planner_node::ServiceOptions{},
                                       nullptr);
  service.ObserveAdmissionFloor(m->vehicle_id().to_string(), m->admission_seq());
  if (m->source() == msg::StatusSource::SOURCE_EXECUTOR) service.ObserveExecutorStatus(m->vehicle_id().to_string(), m->request_id());
  return 0;
}
