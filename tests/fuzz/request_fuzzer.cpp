// retarget/request as the planner receives it: CDR deserialisation of a RetargetRequest
// (the bytes are a DDS payload, encapsulation included), the reader-side validation
// (dds::SampleProblem), and the planner's admission (PlannerService::Admit: validation,
// duplicates, admission order) of what passes, as planner_node maps it.
#include "fuzz_support.hpp"

#include "retarget/dds/bounds.hpp"
#include "retarget/planner_node/planner_service.hpp"

#include <string>
#include <vector>

using namespace retarget;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::optional<msg::RetargetRequest> m = fuzz::Deserialize<msg::RetargetRequest>(data, size);
  if (!m) return 0;
  if (!dds::SampleProblem(*m).empty()) return 0;  // answered with a reason, not acted on
  planner_node::Request r;
  r.vehicle_id = m->vehicle_id();
  r.request_id = m->request_id();
  r.target_angle_rad = m->target_angle_rad();
  r.target_distance = m->target_distance();
  r.from_current_state = m->initial_state() == msg::InitialState::FROM_CURRENT;
  r.replaces_request_id = m->replaces_request_id();
  r.stamp_s = m->stamp_s();
  planner_node::PlannerService service(fuzz::DefaultFleet(), planner::PlannerOptions{}, planner_node::ServiceOptions{},
                                       nullptr);
  service.Admit({r});
  service.Admit({r});  // a duplicate: the same answer again
  planner_node::Request changed = r;
  changed.target_angle_rad += 1.0;
  service.Admit({changed, r});  // same id, other content: rejected
  service.TakeJob();
  service.Tick(1.0);
  return 0;
}
