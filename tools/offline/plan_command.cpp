// retarget plan: solve one target with the planner library and report it.
#include "offline_commands.hpp"
#include "offline_common.hpp"

#include "exit_codes.hpp"

#include "retarget/planner/planner.hpp"

#include <cmath>
#include <iostream>
#include <memory>
#include <string>

namespace retarget::tools::offline {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct PlanArgs {
  VehicleOptions vehicle;
  double psi_deg = 0.0;
  std::string distance = "100";
  std::string initial_state;
  bool json = false;
  bool stop = false;
  bool psi_given = false;
  bool mbc_first = false;
  double max_time_ms = 2000.0;
};

int RunPlan(const PlanArgs& args) {
  planner::PlanningProblem problem;
  ChosenVehicle chosen;
  try {
    chosen = ChooseVehicle(args.vehicle);
    problem.vehicle = chosen.vehicle;
    problem.target.distance = ParseDistance(args.distance);
    // A fleet vehicle starts where the file puts it (as the simulator starts it), unless told.
    if (!args.initial_state.empty()) {
      problem.initial_state = ParseState(args.initial_state);
    } else if (chosen.initial_state) {
      problem.initial_state = *chosen.initial_state;
    }
  } catch (const std::exception& e) {
    if (args.json) {
      std::cout << nlohmann::json{{"status", "invalid_problem"}, {"optimal", false},
                                  {"message", e.what()}}
                       .dump()
                << std::endl;
    }
    std::cerr << "retarget plan: " << e.what() << std::endl;
    return kExitUsage;
  }
  if (args.stop == args.psi_given) {
    const std::string why = args.stop ? "--stop takes no --psi-deg (a stop has no target)"
                                      : "--psi-deg is required (or --stop, to brake to rest)";
    if (args.json) {
      std::cout << nlohmann::json{{"status", "invalid_problem"}, {"optimal", false}, {"message", why}}.dump()
                << std::endl;
    }
    std::cerr << "retarget plan: " << why << std::endl;
    return kExitUsage;
  }
  problem.target.angle_rad = args.psi_deg * kPi / 180.0;
  if (args.stop) problem.manoeuvre = core::Manoeuvre::kStop;
  planner::PlannerOptions options;
  options.minimizing_boundary_condition_first = args.mbc_first;
  options.max_solve_time_ms = args.max_time_ms;
  std::string error;
  if (!options.IsValid(&error)) {
    std::cerr << "retarget plan: " << error << std::endl;
    return kExitUsage;
  }
  const planner::PlanSummary summary = planner::Solve(problem, options);
  if (args.json) {
    std::cout << SummaryToJson(summary, &chosen).dump() << std::endl;
  } else {
    std::cout << DescribeVehicle(chosen) << summary.FullReport();
  }
  // The problem comes from the options alone: one the planner refuses is a usage error.
  if (summary.status == planner::PlanStatus::kInvalidProblem) {
    if (!args.json) std::cerr << "retarget plan: " << summary.message << std::endl;
    return kExitUsage;
  }
  return summary.IsOptimal() ? kExitSuccess : kExitNegative;
}

}  // namespace

void AddPlanCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<PlanArgs>();
  CLI::App* cmd = app.add_subcommand(
      "plan", "Solve one minimum-time pointing problem offline (no DDS) and print the plan");
  cmd->add_option("--model", args->vehicle.model,
                  "Pointing model A, B, C or D (paper Sec. II); required unless --fleet gives it");
  cmd->add_option("--inertias", args->vehicle.inertias,
                  "Mass properties I1,I2,I3,I4 (paper Sec. II; I3 >= I1 > 0, I2 > 0, I4 >= 0, "
                  "I2 I3 > I4^2); default the paper's 0.25,0.25,1,0.375");
  cmd->add_option("--torque-limits", args->vehicle.torque_limits,
                  "Torque limits T1,T2 of the shoulder and of the elbow (or link 2), > 0; default 1,1");
  cmd->add_option("--fleet", args->vehicle.fleet,
                  "With --vehicle: solve a vehicle of this fleet file (the format of vehicles.yaml, SI "
                  "links included), starting at its initial_state; excludes --inertias, --torque-limits");
  cmd->add_option("--vehicle", args->vehicle.vehicle_id, "With --fleet: the id of the vehicle to solve");
  CLI::Option* psi = cmd->add_option("--psi-deg", args->psi_deg,
                                     "Target angle Psi in degrees (any sign and size); required unless --stop");
  cmd->add_flag("--stop", args->stop,
                "Brake to rest instead: the minimum-time stop from --initial-state, angles free "
                "(no target; --distance is ignored)");
  cmd->add_option("--distance", args->distance,
                  "Target distance R in units of L1 (> 1), or 'inf' for a direction")
      ->capture_default_str();
  cmd->add_option("--initial-state", args->initial_state,
                  "Initial state x1,x2,x3,x4 (rad, rad per time unit); default rest at zero "
                  "angles, or with --fleet the vehicle's initial_state");
  cmd->add_flag("--json", args->json, "Print one JSON object on stdout instead of the report");
  cmd->add_flag("--mbc-first", args->mbc_first,
                "Run the minimizing-boundary-condition method (Sec. IV) first, as the paper does");
  cmd->add_option("--max-time-ms", args->max_time_ms, "Wall-time budget of the solve, ms")
      ->capture_default_str();
  cmd->callback([args, psi, &exit_code] {
    args->psi_given = psi->count() > 0;
    exit_code = RunPlan(*args);
  });
}

}  // namespace retarget::tools::offline
