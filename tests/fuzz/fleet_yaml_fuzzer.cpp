// The fleet file (vehicles.yaml) as every process loads it (config::ParseFleet), and the
// property the issue asks for: a fleet the loader accepts is accepted identically by every
// process, i.e. the plant simulator, the executor and the planner service take every
// vehicle of it without an exception. The only acceptable failure is a config::ConfigError.
#include "fuzz_support.hpp"

#include "retarget/executor/executor.hpp"
#include "retarget/planner_node/planner_service.hpp"
#include "retarget/sim/plant_simulation.hpp"
#include "retarget/sim/settings.hpp"

#include <map>
#include <string>

using namespace retarget;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  config::Fleet fleet;
  try {
    fleet = config::ParseFleet(text, "fuzz.yaml");
  } catch (const config::ConfigError&) {
    return 0;
  }
  if (fleet.vehicles.size() > 16) return 0;  // each vehicle below costs an integrator
  try {
    const sim::PlantSimSettings settings;
    sim::PlantSimulation plant(settings.integrator, settings.limits);
    for (const config::VehicleConfig& v : fleet.vehicles) plant.AddVehicle(v.id, v.vehicle, v.initial_state);
  } catch (const std::exception& e) {
    fuzz::Finding(std::string("a fleet the loader accepts is refused by the plant simulator: ") + e.what());
  }
  try {
    std::map<std::string, core::Vehicle> vehicles;
    for (const config::VehicleConfig& v : fleet.vehicles) vehicles[v.id] = v.vehicle;
    executor::Executor executor(vehicles, executor::ExecutorOptions{});
  } catch (const std::exception& e) {
    fuzz::Finding(std::string("a fleet the loader accepts is refused by the executor: ") + e.what());
  }
  try {
    planner_node::PlannerService service(fleet, planner::PlannerOptions{}, planner_node::ServiceOptions{}, nullptr);
  } catch (const std::exception& e) {
    fuzz::Finding(std::string("a fleet the loader accepts is refused by the planner: ") + e.what());
  }
  return 0;
}
