// retarget/command as the plant receives it: CDR deserialisation of a TorqueCommand, the
// reader-side validation (dds::ReceivedSampleProblem), and the plant's own command validation and
// application (PlantSimulation::HandleCommand, then a short integration), as plant_sim_node
// maps it.
#include "fuzz_support.hpp"

#include "retarget/dds/bounds.hpp"
#include "retarget/dds/convert.hpp"
#include "retarget/sim/plant_simulation.hpp"
#include "retarget/sim/settings.hpp"

using namespace retarget;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::optional<msg::TorqueCommand> m = fuzz::Deserialize<msg::TorqueCommand>(data, size);
  if (!m) return 0;
  const msg::CommandRefusal reader_kind = dds::CommandProblem(*m).first;
  const bool content_problem =
      reader_kind != msg::CommandRefusal::REFUSAL_NONE && reader_kind != msg::CommandRefusal::REFUSAL_BAD_VEHICLE_ID;
  // plant_sim_node answers a command whose segments or target the reader refuses through the
  // plant's own checks (their reason is more precise): they must refuse it too.
  if (!content_problem && !dds::ReceivedSampleProblem(*m, dds::ReceivedVehicleIdLength()).empty()) return 0;
  sim::Command c;
  c.vehicle_id = m->vehicle_id().to_string();
  c.command_id = m->command_id();
  c.request_id = m->request_id();
  c.target = core::Target{m->target_angle_rad(), m->target_distance()};
  c.hold = m->hold();
  c.segments = dds::SegmentsOf(*m);
  const sim::PlantSimSettings settings;
  sim::PlantSimulation plant(settings.integrator, settings.limits);
  for (const config::VehicleConfig& v : fuzz::DefaultFleet().vehicles) plant.AddVehicle(v.id, v.vehicle, v.initial_state);
  const sim::CommandOutcome outcome = plant.HandleCommand(c, 0.0);
  if (content_problem && outcome.accepted()) {
    fuzz::Finding("the plant accepted a command the reader refuses: " + dds::CommandProblem(*m).second);
  }
  plant.AdvanceTo(0.05);
  for (std::size_t i = 0; i < plant.size(); ++i) plant.Sample(i);
  return 0;
}
