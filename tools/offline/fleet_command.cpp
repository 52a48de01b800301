// retarget fleet generate: write a fleet file of N vehicles (the format of config/vehicles.yaml)
// for tests, benchmarks and trials of a large fleet. No DDS.
#include "offline_commands.hpp"
#include "offline_common.hpp"

#include "exit_codes.hpp"

#include "retarget/common/config.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace retarget::tools::offline {

namespace {

struct FleetArgs {
  std::string count_text;  // parsed here, so a bad count is an error naming --count
  std::string models = "A,B,C,D";
  std::uint64_t seed = 1;
  double vary = 0.0;
  std::string prefix = "v";
  std::string output;
};

/// A uniform number in [-1, 1] from the generator's raw bits (std::uniform_real_distribution
/// is implementation-defined: the same seed would not give the same fleet everywhere).
double Symmetric(std::mt19937_64& random) {
  const double unit = static_cast<double>(random() >> 11) * (1.0 / 9007199254740992.0);  // [0, 1)
  return 2.0 * unit - 1.0;
}

std::string Num(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.9g", value);
  return buffer;
}

}  // namespace

int ParseFleetCount(const std::string& text, std::string* error) {
  std::size_t used = 0;
  long long count = 0;
  try {
    count = std::stoll(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size()) {
    *error = "--count: '" + text + "' is not a whole number";
    return 0;
  }
  if (count < 1 || count > kMaxGeneratedFleet) {
    *error = "--count must be between 1 and " + std::to_string(kMaxGeneratedFleet) + ", got " + text;
    return 0;
  }
  return static_cast<int>(count);
}

std::string GenerateFleetYaml(const FleetSpec& spec) {
  if (spec.count < 1 || spec.count > kMaxGeneratedFleet) {
    throw std::invalid_argument("--count must be between 1 and " + std::to_string(kMaxGeneratedFleet) + ", got " +
                                std::to_string(spec.count));
  }
  if (spec.models.empty()) throw std::invalid_argument("--models: no model given (expected A,B,C,D)");
  if (!(spec.vary >= 0.0 && spec.vary <= kMaxFleetVariation)) {
    throw std::invalid_argument("--vary must be between 0 and " + Num(kMaxFleetVariation) + ", got " + Num(spec.vary));
  }
  const int width = std::max(4, static_cast<int>(std::to_string(spec.count).size()));
  const std::string id_problem = config::VehicleIdProblem(spec.prefix + std::string(static_cast<std::size_t>(width), '0'));
  if (!id_problem.empty()) throw std::invalid_argument("--id-prefix: the vehicle id " + id_problem);

  std::ostringstream out;
  out << "# A generated fleet (retarget fleet generate --count " << spec.count << " --models ";
  for (std::size_t m = 0; m < spec.models.size(); ++m) out << (m ? "," : "") << core::ModelName(spec.models[m]);
  out << " --seed " << spec.seed << " --vary " << Num(spec.vary) << " --id-prefix " << spec.prefix << ").\n"
      << "# The format of config/vehicles.yaml: the models in turn, the paper's nondimensional constants\n"
      << "# (I1 = I2 = 0.25, I3 = 1, I4 = 0.375, unit torque limits)"
      << (spec.vary > 0 ? ", each of I1, I2, I3 - I1 (m2 L1^2), I4\n# and each torque limit scaled by "
                          "1 + vary * u, u uniform in [-1, 1], redrawn until I4^2 <= 0.9 I2 I3"
                        : "")
      << ".\nvehicles:\n";
  std::mt19937_64 random(spec.seed);
  const core::MassProperties paper = core::MassProperties::Paper();
  for (int i = 0; i < spec.count; ++i) {
    const std::string number = std::to_string(i + 1);
    const std::string id = spec.prefix + std::string(static_cast<std::size_t>(width) - number.size(), '0') + number;
    const core::Model model = spec.models[static_cast<std::size_t>(i) % spec.models.size()];
    core::Vehicle v;
    v.model = model;
    v.mass = paper;
    if (spec.vary > 0.0) {
      // Redrawn until the mass matrix is well conditioned at every elbow angle (det M =
      // I2 I3 - I4^2 cos^2 >= 0.1 I2 I3); with vary <= 0.5 a few draws at most.
      for (int attempt = 0;; ++attempt) {
        const double i1 = paper.I1 * (1.0 + spec.vary * Symmetric(random));
        const double i2 = paper.I2 * (1.0 + spec.vary * Symmetric(random));
        const double m2l1 = (paper.I3 - paper.I1) * (1.0 + spec.vary * Symmetric(random));
        const double i4 = paper.I4 * (1.0 + spec.vary * Symmetric(random));
        v.mass = core::MassProperties{i1, i2, i1 + m2l1, i4};
        if (i4 * i4 <= 0.9 * i2 * (i1 + m2l1)) break;
        if (attempt > 10000) throw std::logic_error("no well-conditioned mass properties drawn");
      }
      v.torque_limit_1 = 1.0 + spec.vary * Symmetric(random);
      v.torque_limit_2 = 1.0 + spec.vary * Symmetric(random);
    }
    v.Validate();  // by construction; a failure here is a bug of this generator
    out << "  - id: " << id << "\n"
        << "    model: " << core::ModelName(model) << "\n"
        << "    mass_properties: {I1: " << Num(v.mass.I1) << ", I2: " << Num(v.mass.I2) << ", I3: " << Num(v.mass.I3)
        << ", I4: " << Num(v.mass.I4) << "}\n"
        << "    torque_limits: {shoulder: " << Num(v.torque_limit_1) << ", elbow: " << Num(v.torque_limit_2) << "}\n"
        << "    initial_state: [0, 0, 0, 0]\n";
  }
  return out.str();
}

namespace {

int RunFleetGenerate(const FleetArgs& args) {
  FleetSpec spec;
  std::string error;
  spec.count = ParseFleetCount(args.count_text, &error);
  if (!error.empty()) {
    std::cerr << "retarget fleet generate: " << error << std::endl;
    return kExitUsage;
  }
  std::string yaml;
  try {
    try {
      spec.models = ParseModels(args.models);
    } catch (const std::invalid_argument& e) {
      // ParseModels names --model (plan, sweep); this option is --models.
      throw std::invalid_argument("--models" + std::string(e.what()).substr(std::string("--model").size()));
    }
    spec.seed = args.seed;
    spec.vary = args.vary;
    spec.prefix = args.prefix;
    yaml = GenerateFleetYaml(spec);
    // The file is read back as every process reads it, so what is written always loads.
    config::ParseFleet(yaml, args.output.empty() ? "<generated fleet>" : args.output);
  } catch (const std::invalid_argument& e) {
    std::cerr << "retarget fleet generate: " << e.what() << std::endl;
    return kExitUsage;
  }
  if (spec.count > kDdsMaxInstances) {
    std::cerr << "retarget fleet generate: note: " << spec.count << " vehicles exceed max_instances = "
              << kDdsMaxInstances << " of the shipped dds_profiles.xml (per topic); raise it for such a fleet\n";
  }
  if (args.output.empty()) {
    std::cout << yaml << std::flush;
    return kExitSuccess;
  }
  std::ofstream file(args.output);
  file << yaml;
  file.close();
  if (!file) {
    std::cerr << "retarget fleet generate: cannot write " << args.output << std::endl;
    return kExitEnvironment;
  }
  std::cerr << "retarget fleet generate: " << spec.count << " vehicles written to " << args.output << std::endl;
  return kExitSuccess;
}

}  // namespace

void AddFleetCommand(CLI::App& app, int& exit_code) {
  CLI::App* fleet = app.add_subcommand("fleet", "fleet files: generate a fleet of N vehicles");
  fleet->require_subcommand(1);
  auto args = std::make_shared<FleetArgs>();
  CLI::App* generate = fleet->add_subcommand(
      "generate", "write a fleet file of N vehicles (the format of config/vehicles.yaml), ids v0001, v0002, ...");
  generate->add_option("--count", args->count_text, "number of vehicles, 1.." + std::to_string(kMaxGeneratedFleet))
      ->required();
  generate->add_option("--models", args->models, "models in turn, comma-separated (A,B,C,D)")->capture_default_str();
  generate->add_option("--seed", args->seed, "seed of the variations (--vary)")->capture_default_str();
  generate
      ->add_option("--vary", args->vary,
                   "relative spread of mass properties and torque limits, 0.." + Num(kMaxFleetVariation) +
                       " (0: every vehicle has the paper's constants)")
      ->capture_default_str();
  generate->add_option("--id-prefix", args->prefix, "vehicle ids are PREFIX0001, PREFIX0002, ...")->capture_default_str();
  generate->add_option("--output", args->output, "file to write (default: stdout)");
  generate->footer(kExitCodeTable);
  generate->callback([args, &exit_code] { exit_code = RunFleetGenerate(*args); });
}

}  // namespace retarget::tools::offline
