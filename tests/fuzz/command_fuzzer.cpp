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
  if (!dds::ReceivedSampleProblem(*m, dds::ReceivedVehicleIdLength()).empty()) return 0;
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
  (void)outcome;
  plant.AdvanceTo(0.05);
  for (std::size_t i = 0; i < plant.size(); ++i) plant.Sample(i);
  return 0;
}
