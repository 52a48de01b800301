// Settings files (planner.yaml, executor.yaml, plant_sim.yaml) as each process loads them:
// the YAML parse, the check against the declarations, the loader. The only acceptable
// failure is a config::ConfigError (the process then stops with file, line and key).
#include "fuzz_support.hpp"

#include "retarget/common/declared_settings.hpp"
#include "retarget/executor_node/executor_node.hpp"
#include "retarget/planner_node/planner_node.hpp"
#include "retarget/sim/settings.hpp"

#include <string>

using namespace retarget;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  config::Settings settings;
  try {
    settings = config::Settings::Parse(text, "fuzz.yaml");
  } catch (const config::ConfigError&) {
    return 0;
  }
  try {
    planner_node::NodeOptionsFrom(config::PlannerScheme().Apply(settings));
  } catch (const config::ConfigError&) {
  }
  try {
    executor_node::NodeOptionsFrom(config::ExecutorScheme().Apply(settings));
  } catch (const config::ConfigError&) {
  }
  try {
    const sim::PlantSimSettings s = sim::LoadPlantSimSettings(config::PlantSimScheme().Apply(settings));
    std::string error;
    if (!s.integrator.IsValid(&error)) fuzz::Finding("plant_sim settings loaded but invalid: " + error);
  } catch (const config::ConfigError&) {
  }
  // The getters of the raw Settings (still used for dotted lookups) on the same text.
  try {
    settings.GetDouble("a.b", 0.0);
    settings.GetString("fleet_file", "");
  } catch (const config::ConfigError&) {
  }
  return 0;
}
