// retarget/request as the planner receives it: CDR deserialisation of a RetargetRequest
// (the bytes are a DDS payload, encapsulation included), the reader-side validation
// (dds::ReceivedSampleProblem), and the planner's admission (PlannerService::Admit: validation,
// duplicates, admission order), as planner_node maps it: an invalid sample must be rejected.
#include "fuzz_support.hpp"

#include "retarget/dds/bounds.hpp"
#include "retarget/planner_node/planner_service.hpp"

#include <string>
#include <vector>

using namespace retarget;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::optional<msg::RetargetRequest> m = fuzz::Deserialize<msg::RetargetRequest>(data, size);
  if (!m) return 0;
  const std::string problem = dds::ReceivedSampleProblem(*m, dds::ReceivedVehicleIdLength());
  planner_node::Request r;
  r.vehicle_id = m->vehicle_id().to_string();
  r.request_id = m->request_id();
  r.target_angle_rad = m->target_angle_rad();
  r.target_distance = m->target_distance();
  r.from_current_state = m->initial_state() == msg::InitialState::FROM_CURRENT;
  r.replaces_request_id = m->replaces_request_id();
  r.stamp_s = m->stamp_s();
  planner_node::PlannerService service(fuzz::DefaultFleet(), planner::PlannerOptions{}, planner_node::ServiceOptions{},
                                       nullptr);
  if (!problem.empty()) {
    // planner_node answers an invalid sample through the service: rejected with the reason,
    // nothing admitted.
    r.invalid_reason = problem;
    const std::vector<planner_node::Publication> out = service.Admit({r});
    if (out.size() != 1 || out[0].state != lifecycle::State::kRejected || out[0].admission_seq != 0) {
      fuzz::Finding("an invalid request was not rejected at admission: " + problem);
    }
    if (service.TakeJob()) fuzz::Finding("an invalid request was queued for solving: " + problem);
    return 0;
  }
  service.Admit({r});
  service.Admit({r});  // a duplicate: the same answer again
  planner_node::Request changed = r;
  changed.target_angle_rad += 1.0;
  service.Admit({changed, r});  // same id, other content: rejected
  service.TakeJob();
  service.Tick(1.0);
  return 0;
}
