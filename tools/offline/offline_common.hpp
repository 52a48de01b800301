// Helpers shared by `retarget plan` and `retarget sweep`.
#pragma once

#include "retarget/planner/planner.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace retarget::tools::offline {

/// Target distance from text: a number > 1 or "inf"/"infinity". Throws std::invalid_argument
/// naming the text.
double ParseDistance(const std::string& text);

/// Comma-separated models ("A,B,C,D", case-insensitive). Throws std::invalid_argument naming
/// the bad entry.
std::vector<core::Model> ParseModels(const std::string& text);

/// An angle range FROM:TO:STEP in degrees (STEP > 0, FROM <= TO, at most 100000 angles);
/// the angles FROM, FROM + STEP, ... up to TO (TO itself included when it is on the grid
/// to 1e-9). Throws std::invalid_argument saying what is wrong.
std::vector<double> ParseAngleRange(const std::string& text);

/// Four comma-separated finite numbers x1,x2,x3,x4 (rad, rad per time unit). Throws
/// std::invalid_argument naming the bad entry.
core::State ParseState(const std::string& text);

/// --inertias I1,I2,I3,I4: four comma-separated numbers, checked by
/// core::MassProperties::Validate(). Throws std::invalid_argument "--inertias: ..." naming the
/// bad entry or Validate()'s reason (e.g. "--inertias: I1 must be > 0, got -1").
core::MassProperties ParseInertias(const std::string& text);

/// --torque-limits T1,T2: the shoulder and elbow (or link-2) limits, both finite and > 0.
/// Throws std::invalid_argument "--torque-limits: ..." naming the bad entry.
std::pair<double, double> ParseTorqueLimits(const std::string& text);

/// How `retarget plan` was told which vehicle to solve: the option texts as given ("" when
/// absent). Either --model [--inertias] [--torque-limits] (defaults: the paper's inertias,
/// unit torque limits) or --fleet FILE --vehicle ID [--model M] (the vehicle as every process
/// reads it, config::LoadFleet; --model, if given, must be the file's).
struct VehicleOptions {
  std::string model;
  std::string inertias;
  std::string torque_limits;
  std::string fleet;
  std::string vehicle_id;
};

/// The vehicle chosen by VehicleOptions.
struct ChosenVehicle {
  core::Vehicle vehicle;
  std::string id;     ///< the fleet's id; "" when given by options
  std::string fleet;  ///< the fleet file; "" when given by options
  /// The fleet file's initial_state of the vehicle (the state it starts the simulation in);
  /// nullopt when given by options.
  std::optional<core::State> initial_state;
};

/// Resolves VehicleOptions. Throws std::invalid_argument naming the option and the reason: a
/// missing --model, --fleet without --vehicle (or the reverse), --fleet with --inertias or
/// --torque-limits, a bad value, a fleet file that cannot be read or is invalid (the
/// loader's "FILE:LINE: KEY: what"), an id not in the file, a --model the file contradicts.
ChosenVehicle ChooseVehicle(const VehicleOptions& options);

/// One line naming the vehicle: "vehicle sc-c of FILE: model C, I1..I4 = ..., torque limits
/// ..." (or "vehicle: model C, ..." when given by options).
std::string DescribeVehicle(const ChosenVehicle& chosen);

/// The vehicle as JSON: model, I1, I2, I3, I4, torque_limit_1, torque_limit_2, id and fleet
/// (null when given by options).
nlohmann::json VehicleToJson(const ChosenVehicle& chosen);

/// The summary as one JSON object: status, message, model, psi_deg, distance (null for a
/// pure direction), tf, u1_switch_times, u2_switch_times, u1_initial, u2_initial,
/// final_state, initial_costate, boundary_residual, residuals, hamiltonian_max_abs,
/// switching_sign_violation, points_at_target, solve_time_ms, integrations, ...; `segments`:
/// PlanSummary::segments (the schedule the planner node publishes) as objects {start, end,
/// u1, u2} in plan time, u the torque over its limit; and `vehicle` (VehicleToJson) when
/// `chosen` is given.
nlohmann::json SummaryToJson(const planner::PlanSummary& summary,
                             const ChosenVehicle* chosen = nullptr);

/// Writes the summary's sampled trajectory as CSV: t, x1..x4, u1, u2, H_u1, H_u2 (ours:
/// lambda^T g_i), their rates, the paper's H_u1, H_u2 of Eqs. (16)-(17) (ours times
/// det M / T_max_i) and their rates, and H. Returns false if the file cannot be written.
bool WriteTrajectoryCsv(const std::string& path, const planner::PlanningProblem& problem,
                        const planner::PlanSummary& summary);

/// `retarget fleet generate` (fleet_command.cpp).
inline constexpr int kMaxGeneratedFleet = 100000;
inline constexpr double kMaxFleetVariation = 0.5;
/// max_instances of every topic in the shipped config/dds_profiles.xml: a larger fleet gets a note.
inline constexpr int kDdsMaxInstances = 1024;

struct FleetSpec {
  int count = 0;                       ///< 1..kMaxGeneratedFleet vehicles
  std::vector<core::Model> models;     ///< vehicle i has models[i % size]
  std::uint64_t seed = 1;              ///< of the variations
  double vary = 0.0;                   ///< 0..kMaxFleetVariation: relative spread of inertias and torque limits
  std::string prefix = "v";            ///< ids PREFIX0001, PREFIX0002, ... (at least 4 digits)
};

/// --count from text: a whole number in 1..kMaxGeneratedFleet; else 0 and `error` names --count.
int ParseFleetCount(const std::string& text, std::string* error);

/// The fleet file (the format of config/vehicles.yaml, config::LoadFleet): deterministic for a
/// spec. Throws std::invalid_argument naming the bad option.
std::string GenerateFleetYaml(const FleetSpec& spec);

}  // namespace retarget::tools::offline
