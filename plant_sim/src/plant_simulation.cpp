#include "retarget/sim/plant_simulation.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace retarget::sim {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool TargetValid(const core::Target& target, std::string* error) {
  try {
    target.Validate();
    return true;
  } catch (const std::invalid_argument& e) {
    if (error != nullptr) *error = e.what();
    return false;
  }
}

}  // namespace

PlantSimulation::PlantSimulation(IntegratorOptions options, CommandLimits limits, SimulatedFaults faults)
    : options_(options), limits_(limits), faults_(faults) {
  std::string error;
  if (!faults_.IsValid(&error)) throw std::invalid_argument("plant faults: " + error);
}

void PlantSimulation::AddVehicle(std::string id, core::Vehicle vehicle, core::State initial_state,
                                 double start_time) {
  if (id.empty()) throw std::invalid_argument("vehicle id is empty");
  if (IndexOf(id) != size()) throw std::invalid_argument("duplicate vehicle id '" + id + "'");
  Sensor sensor(faults_.sensor, id);
  VehicleSimulator simulator(std::move(id), vehicle, initial_state, options_, limits_, start_time,
                             faults_.actuators);
  vehicles_.push_back(Slot{std::move(simulator), std::move(sensor), core::Target{kNaN, kNaN}, 0, false});
}

CommandOutcome PlantSimulation::HandleCommand(const Command& command, double time) {
  const std::size_t index = IndexOf(command.vehicle_id);
  if (index == size()) {
    return CommandOutcome{CommandRefusal::kUnknownVehicle,
                          "unknown vehicle '" + command.vehicle_id + "'"};
  }
  Slot& slot = vehicles_[index];
  if (slot.faulted) {
    return CommandOutcome{CommandRefusal::kVehicleFaulted,
                          "vehicle '" + command.vehicle_id +
                              "' is faulted (its integration failed) and takes no commands"};
  }
  std::string target_error;
  const bool target_valid = TargetValid(command.target, &target_error);
  if (!command.hold && !target_valid) {
    return CommandOutcome{CommandRefusal::kBadTarget, "target: " + target_error};
  }
  if (time > slot.simulator.time()) {
    try {
      slot.simulator.AdvanceTo(time);
    } catch (const IntegrationError& e) {
      slot.faulted = true;
      return CommandOutcome{CommandRefusal::kVehicleFaulted, e.what()};
    }
  }
  CommandOutcome outcome;
  if (command.hold) {
    slot.simulator.Hold(command.command_id);
    outcome.reason = "hold: zero torque from t = " + std::to_string(slot.simulator.time());
    if (!command.segments.empty()) {
      outcome.reason += " (its " + std::to_string(command.segments.size()) + " segments ignored: a hold stops the torque)";
    }
  } else {
    outcome = slot.simulator.ApplyCommand(command.command_id, command.segments);
    if (!outcome.accepted()) return outcome;
  }
  slot.request_id = command.request_id;
  if (target_valid) slot.target = command.target;
  return outcome;
}

std::vector<VehicleFault> PlantSimulation::AdvanceTo(double time) {
  std::vector<VehicleFault> faults;
  for (Slot& slot : vehicles_) {
    if (slot.faulted || time <= slot.simulator.time()) continue;
    try {
      slot.simulator.AdvanceTo(time);
    } catch (const IntegrationError& e) {
      slot.faulted = true;
      faults.push_back(VehicleFault{slot.simulator.id(), e.what()});
    }
  }
  return faults;
}

TelemetrySample PlantSimulation::Sample(std::size_t index) {
  Slot& slot = vehicles_.at(index);
  VehicleSimulator& sim = slot.simulator;
  TelemetrySample sample;
  sample.vehicle_id = sim.id();
  sample.sim_time = sim.time();
  sample.model = sim.vehicle().model;
  sample.true_state = sim.state();
  sample.state = slot.sensor.Measure(sample.true_state, sample.model);
  sample.applied_u = sim.applied_control();
  const double holding = sim.holding_torque();
  // The lock's torque, at the locked joint (paper numbering 1, 2); none for C and D.
  if (const int locked = core::LockedJoint(sample.model); locked > 0) sample.holding_torque[locked - 1] = holding;
  sample.holding_torque_exceeds_limit =
      sim.holding_torque_exceeds_limit() || sim.peak_holding_torque() > sim.holding_torque_limit();
  sim.ResetPeakHoldingTorque();
  sample.active_command_id = sim.active_command_id();
  sample.active_request_id = slot.request_id;
  sample.target = slot.target;
  const bool no_target = std::isnan(slot.target.angle_rad);
  sample.pointing_error_rad = no_target ? kNaN : core::PointingError(slot.target, sample.state);
  sample.true_pointing_error_rad = no_target ? kNaN : core::PointingError(slot.target, sample.true_state);
  return sample;
}

const VehicleSimulator& PlantSimulation::vehicle(std::size_t index) const {
  return vehicles_.at(index).simulator;
}

std::size_t PlantSimulation::IndexOf(std::string_view id) const {
  for (std::size_t i = 0; i < vehicles_.size(); ++i) {
    if (vehicles_[i].simulator.id() == id) return i;
  }
  return vehicles_.size();
}

bool PlantSimulation::faulted(std::size_t index) const { return vehicles_.at(index).faulted; }

}  // namespace retarget::sim
