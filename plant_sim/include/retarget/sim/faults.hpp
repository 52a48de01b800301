// Simulated sensor and actuator faults (issue 13): what a real vehicle would get wrong, so the
// closed loop can be tested against it. Configured per plant in config/plant_sim.yaml (keys
// sensor.* and actuators.*, docs/SETTINGS.md); the default is none of them, and then the
// simulator behaves bit for bit as without this file.
//
//   SensorNoise     Gaussian noise and a constant bias on the telemetry's angles and rates.
//                   It changes only what is published (the measured state), never the state
//                   CVODE integrates (the true state, VehicleSimulator::state()).
//   ActuatorFaults  a weak joint (it delivers a fraction of the commanded torque) and a stuck
//                   joint (it delivers none). The command and the telemetry's applied_u stay
//                   what was commanded; only the torque in the equations of motion changes.
//
// No DDS in here.
#pragma once

#include "retarget/core/dynamics.hpp"

#include <array>
#include <cstdint>
#include <random>
#include <string>
#include <string_view>

namespace retarget::sim {

/// Noise and bias of the telemetry's joint angles (x1, x3) and rates (x2, x4). A locked joint
/// (model A's elbow, model B's shoulder) is published as simulated: the lock holds it (its
/// rate is exactly 0, which the planner requires of a state it plans from).
struct SensorNoise {
  double angle_std_rad = 0.0;   ///< standard deviation of the angles' noise, rad, >= 0
  double rate_std = 0.0;        ///< standard deviation of the rates' noise, rad/time unit, >= 0
  double angle_bias_rad = 0.0;  ///< added to every free joint's angle, rad
  double rate_bias = 0.0;       ///< added to every free joint's rate, rad/time unit
  /// Seed of every vehicle's noise: each vehicle draws from its own stream, made from the
  /// seed and its id, so a run is reproducible and a vehicle's noise does not depend on the
  /// rest of the fleet.
  std::uint64_t seed = 1;

  /// True when it changes anything (a non-zero std or bias).
  bool any() const;
  /// True when usable; else false and, if error is not null, a message naming the field.
  bool IsValid(std::string* error) const;
};

/// Joint numbers of ActuatorFaults::stuck_joint.
enum class Joint { kNone = 0, kShoulder = 1, kElbow = 2 };

/// Actuator faults of a vehicle. Joint 1 is the shoulder (u1), joint 2 the elbow (u2; model D:
/// the torque on link 2). Faults on a locked joint (model A's elbow, B's shoulder) change
/// nothing: the lock, not the actuator, holds it.
struct ActuatorFaults {
  /// Joint j delivers torque_scale[j-1] x u_j x its torque limit: a weak actuator. In (0, 1].
  std::array<double, 2> torque_scale{1.0, 1.0};
  /// This joint delivers no torque at all, whatever is commanded (overrides its scale).
  Joint stuck_joint = Joint::kNone;

  /// True when it changes anything.
  bool any() const;
  bool IsValid(std::string* error) const;
  /// The normalised torque the joints deliver for the commanded one (the commanded one itself,
  /// unchanged, when there is no fault).
  core::Control Delivered(const core::Control& commanded) const;
};

/// Both, as configured for a plant.
struct SimulatedFaults {
  SensorNoise sensor;
  ActuatorFaults actuators;

  bool any() const { return sensor.any() || actuators.any(); }
  bool IsValid(std::string* error) const;
};

/// "none", "1" or "2" (the values of the setting actuators.stuck_joint).
std::string_view JointName(Joint joint);
/// Parses "none", "1" or "2". Throws std::invalid_argument naming the text.
Joint ParseJoint(std::string_view text);

/// One vehicle's telemetry sensor: its noise stream and the measurement it makes of a state.
/// Reproducible: std::mt19937_64 (its output is specified by the standard) and a Box-Muller
/// transform of our own (std::normal_distribution's algorithm differs between standard
/// libraries), so the same seed gives the same draws wherever std::log, std::cos and std::sin
/// agree.
class Sensor {
 public:
  /// The stream of `vehicle_id` for `noise.seed`.
  Sensor(const SensorNoise& noise, std::string_view vehicle_id);

  /// The measured state: true + bias + N(0, std^2) on every free joint's angle and rate; the
  /// true state itself, bit for bit, when the noise is off (nothing drawn).
  core::State Measure(const core::State& true_state, core::Model model);

  const SensorNoise& noise() const { return noise_; }
  /// A standard normal draw from this sensor's stream.
  double StandardNormal();

 private:
  SensorNoise noise_;
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace retarget::sim
