// The plant: every configured vehicle, each its own VehicleSimulator, plus what the
// telemetry needs beyond the physics (the active target and request of the last command, the
// telemetry sensor with its noise and bias: faults.hpp).
// DDS-free: the plant_sim node feeds it TorqueCommand contents and publishes its samples.
#pragma once

#include "retarget/sim/faults.hpp"
#include "retarget/sim/vehicle_simulator.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace retarget::sim {

/// A torque command for one vehicle (the content of retarget::msg::TorqueCommand).
struct Command {
  std::string vehicle_id;
  std::uint64_t command_id = 0;
  std::uint64_t request_id = 0;  ///< request served (0 for a bare hold)
  /// Target the command serves (Psi, R): telemetry's pointing error refers to it.
  core::Target target;
  /// true: cancel every pending segment, zero torque now; `segments` is ignored.
  bool hold = false;
  std::vector<Segment> segments;  ///< simulation time; replaces every pending segment
};

/// One telemetry sample of one vehicle (the content of retarget::msg::Telemetry, less the true
/// state and error, which stay in the simulator).
struct TelemetrySample {
  std::string vehicle_id;
  double sim_time = 0.0;  ///< time unit
  core::Model model = core::Model::C;
  /// The measured state, Eq. (2): true_state plus the sensor's bias and noise (equal to it,
  /// bit for bit, when the plant has no sensor noise). This is what is published.
  core::State state = core::State::Zero();
  /// The simulated (true) state; never published.
  core::State true_state = core::State::Zero();
  /// Normalised torque commanded (in force now); locked joint 0. A weak or stuck actuator
  /// delivers less (VehicleSimulator::delivered_control); the sample says what was commanded.
  core::Control applied_u = core::Control::Zero();
  /// Torque of the shoulder lock (model B, Eq. (32)) and of the elbow lock (model A,
  /// Eq. (29)), torque unit; 0 for a free joint.
  std::array<double, 2> holding_torque{0.0, 0.0};
  /// A lock needed more than its joint's torque limit at this sample or at any internal
  /// step since the previous sample of this vehicle.
  bool holding_torque_exceeds_limit = false;
  std::uint64_t active_command_id = 0;
  std::uint64_t active_request_id = 0;
  /// Target of the last accepted command; angle and distance NaN before any command.
  core::Target target;
  /// core::PointingError of the measured `state` to `target`, rad (0 on target, +-pi
  /// pointing away); NaN before any command set a target. Published.
  double pointing_error_rad = 0.0;
  /// The same of true_state (equal to pointing_error_rad without sensor noise); never published.
  double true_pointing_error_rad = 0.0;
};

/// A vehicle whose integration failed (IntegrationError); it is no longer advanced,
/// sampled or commanded.
struct VehicleFault {
  std::string vehicle_id;
  std::string reason;
};

/// Every vehicle of the plant.
class PlantSimulation {
 public:
  /// Every vehicle added later uses these options, limits and faults (the options and limits
  /// validated by AddVehicle). Throws std::invalid_argument when the faults are invalid.
  explicit PlantSimulation(IntegratorOptions options = {}, CommandLimits limits = {},
                           SimulatedFaults faults = {});

  /// Adds a vehicle at simulation time `start_time` (normally 0). Throws
  /// std::invalid_argument on a duplicate or empty id or anything VehicleSimulator refuses.
  void AddVehicle(std::string id, core::Vehicle vehicle, core::State initial_state,
                  double start_time = 0.0);

  /// Advances the commanded vehicle to `time` (or leaves it where it is if already later)
  /// and applies the command there. Refuses, changing nothing, an unknown or faulted
  /// vehicle, a non-hold command with an invalid target (core::Target::Validate), and
  /// whatever VehicleSimulator::ApplyCommand refuses. A hold's target is taken only when
  /// valid (else the previous target stays).
  CommandOutcome HandleCommand(const Command& command, double time);

  /// Advances every healthy vehicle to `time`. A vehicle whose integration fails is marked
  /// faulted; the faults of this call are returned (empty when all went well).
  std::vector<VehicleFault> AdvanceTo(double time);

  /// Telemetry of vehicle `index` at its current time; restarts its peak holding torque.
  /// With sensor noise each call draws the vehicle's next noise (one call per telemetry
  /// instant keeps a run reproducible). Throws std::out_of_range on a bad index.
  TelemetrySample Sample(std::size_t index);

  std::size_t size() const { return vehicles_.size(); }
  /// Throws std::out_of_range on a bad index.
  const VehicleSimulator& vehicle(std::size_t index) const;
  /// Index of the vehicle, or size() when unknown.
  std::size_t IndexOf(std::string_view id) const;
  /// True once the vehicle's integration failed.
  bool faulted(std::size_t index) const;
  /// The faults every vehicle was built with.
  const SimulatedFaults& faults() const { return faults_; }

 private:
  struct Slot {
    VehicleSimulator simulator;
    Sensor sensor;
    core::Target target;
    std::uint64_t request_id = 0;
    bool faulted = false;
  };
  IntegratorOptions options_;
  CommandLimits limits_;
  SimulatedFaults faults_;
  std::vector<Slot> vehicles_;
};

}  // namespace retarget::sim
