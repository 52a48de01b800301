// One simulated vehicle: the equations of motion of models A-D (paper Eqs. (5)-(8), through
// retarget_core) integrated by SUNDIALS CVODE under time-tagged piecewise-constant torques
// (Eqs. (3)-(4)).
//
// Segments are applied exactly at their start and end times: the integrator stops at every
// discontinuity (CVodeSetStopTime) and restarts there (CVodeReInit) with the new torque; it
// never steps across one. Between discontinuities the output at an arbitrary time (a
// telemetry sample) comes from CVODE's dense output without restarting, so sampling does
// not perturb the trajectory. With no command the torque is zero.
//
// Models A and B: the core's right-hand side holds the locked joint fixed (its rate zero);
// the command's entry for the locked joint is ignored (the lock supplies whatever torque it
// needs). The torque the lock supplies, Eq. (29) for A and Eq. (32) for B, is reported and
// flagged when beyond that joint's torque limit (the paper notes it is for model B).
//
// Actuator faults (faults.hpp, default none): a weak joint delivers a fraction of the commanded
// torque, a stuck joint none. The equations of motion (and the lock's torque) see the delivered
// torque; applied_control() and the command stay what was commanded, as a real vehicle knows
// only what it was told to do. state() is always the true, integrated state.
//
// No DDS in here (PX4 shape: this is the algorithm; plant_sim_node.hpp is the shell).
// Not thread-safe: one thread drives one simulator.
#pragma once

#include "retarget/core/dynamics.hpp"
#include "retarget/core/propagate.hpp"
#include "retarget/sim/faults.hpp"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace retarget::sim {

/// One stretch of constant normalised torque u = T / T_max (Eqs. (3)-(4)), in simulation
/// time (the vehicle's time unit). Active on [start_time, end_time).
using Segment = core::TorqueSegment;

/// CVODE settings. Every field has a default fit for the paper's nondimensional vehicles.
struct IntegratorOptions {
  /// Linear multistep family.
  enum class Method {
    /// Adams-Moulton (orders 1-12) with fixed-point iteration: the right choice for this
    /// smooth, non-stiff system; no Jacobian needed. Default.
    kAdams,
    /// BDF (orders 1-5) with Newton iteration, a dense linear solver and the analytic
    /// Jacobian core::StateJacobianOf. Several times more steps here; kept as a cross-check.
    kBdf,
  };
  Method method = Method::kAdams;
  /// CVODE relative tolerance. Smaller is more accurate and takes more steps; 1e-11 keeps
  /// the analytic slews of models A and B within 1e-9 of the closed form.
  double relative_tolerance = 1e-11;
  /// CVODE absolute tolerance on every state (rad, rad/time unit).
  double absolute_tolerance = 1e-12;
  /// Internal steps allowed within one AdvanceTo call before it gives up with an
  /// IntegrationError (a runaway guard, like CVODE's mxstep).
  long max_steps_per_advance = 1000000;
  /// Largest internal step, time unit; 0 lets CVODE choose (it grows large at rest).
  double max_step_size = 0.0;

  /// True when every field is usable; otherwise false and, if error is not null, a message
  /// naming the field and its value.
  bool IsValid(std::string* error) const;
};

/// "adams" or "bdf".
std::string_view MethodName(IntegratorOptions::Method method);
/// Parses "adams" or "bdf" (case-insensitive). Throws std::invalid_argument naming the text.
IntegratorOptions::Method ParseMethod(std::string_view text);

/// Bounds on what one command may ask for.
struct CommandLimits {
  /// Segments in one command; more is refused (kTooManySegments).
  std::size_t max_segments = 10000;
  /// Time unit: a command whose last segment ends later than now + max_horizon is refused
  /// (kBeyondHorizon); catches a command in the wrong time base (e.g. wall-clock seconds).
  double max_horizon = 1e6;

  /// As IntegratorOptions::IsValid.
  bool IsValid(std::string* error) const;
};

/// Why a command was refused.
enum class CommandRefusal {
  kNone,               ///< accepted
  kUnknownVehicle,     ///< no vehicle with that id (PlantSimulation)
  kVehicleFaulted,     ///< the vehicle's integration failed earlier (PlantSimulation)
  kBadTarget,          ///< target angle not finite or distance not > 1 (PlantSimulation)
  kNoSegments,         ///< neither segments nor hold
  kTooManySegments,    ///< more than CommandLimits::max_segments
  kNotFinite,          ///< a time or torque is NaN or infinite
  kTorqueBeyondLimit,  ///< |u1| > 1 or |u2| > 1
  kEmptySegment,       ///< end_time <= start_time
  kOverlap,            ///< a segment starts before the previous one ends (out of order)
  kStartInPast,        ///< the first segment starts before the current simulation time
  kBeyondHorizon,      ///< the last segment ends beyond CommandLimits::max_horizon
};

/// Lower-case name, e.g. "torque_beyond_limit".
std::string_view CommandRefusalName(CommandRefusal refusal);

/// The answer to a command: accepted, or refused with a reason (and nothing changed).
struct CommandOutcome {
  CommandRefusal refusal = CommandRefusal::kNone;
  std::string reason;  ///< human-readable; for a refusal names the segment, field and value

  bool accepted() const { return refusal == CommandRefusal::kNone; }
};

/// CVODE failed (too much work, error test failures). what() names the vehicle, the time
/// and CVODE's flag and message. The simulator keeps its last good time and state.
class IntegrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Work counters since construction.
struct IntegratorStatistics {
  long steps = 0;                 ///< CVODE internal steps
  long rhs_evaluations = 0;       ///< calls of core::StateDerivative
  long jacobian_evaluations = 0;  ///< calls of core::StateJacobianOf (BDF only)
  long restarts = 0;              ///< CVodeReInit calls (torque changes, new commands)
  long stops = 0;                 ///< segment starts and ends reached exactly
};

/// One vehicle and its CVODE instance.
class VehicleSimulator {
 public:
  /// Starts at simulation time start_time in initial_state with zero torque.
  /// Throws std::invalid_argument (message names the vehicle id) when the vehicle fails
  /// core::Vehicle::Validate, the state or start time is not finite, the locked joint of
  /// model A (theta2') or B (theta1') has a non-zero rate, or options, limits or faults are
  /// invalid. `faults`: what the joints deliver of the commanded torque (default: all of it).
  VehicleSimulator(std::string id, core::Vehicle vehicle, core::State initial_state,
                   IntegratorOptions options = {}, CommandLimits limits = {},
                   double start_time = 0.0, ActuatorFaults faults = {});
  ~VehicleSimulator();
  VehicleSimulator(VehicleSimulator&&) noexcept;
  VehicleSimulator& operator=(VehicleSimulator&&) noexcept;
  VehicleSimulator(const VehicleSimulator&) = delete;
  VehicleSimulator& operator=(const VehicleSimulator&) = delete;

  /// Replaces the pending segments from the first new segment's start time on by
  /// `segments` (simulation time, ascending): what was commanded before that start still
  /// applies, truncated there, so a re-plan takes over exactly at its start time. Gaps and
  /// everything after the last end get zero torque (Hold() stops at once). Refuses, changing nothing,
  /// when: there are no segments or more than the limit; any value is NaN or infinite;
  /// |u1| or |u2| > 1; end_time <= start_time; a segment starts before the previous one
  /// ends; the first starts before time(); the last ends beyond time() + max_horizon.
  /// command_id is only recorded (active_command_id()).
  CommandOutcome ApplyCommand(std::uint64_t command_id, std::vector<Segment> segments);

  /// Cancels every pending segment: zero torque from time() on. Records command_id.
  void Hold(std::uint64_t command_id = 0);

  /// Integrates to `time`, stopping exactly at every segment start and end on the way.
  /// Throws std::invalid_argument if time < this->time() or is not finite, IntegrationError
  /// if CVODE fails (the simulator then stays at the last discontinuity or output reached).
  void AdvanceTo(double time);

  const std::string& id() const;
  const core::Vehicle& vehicle() const;
  /// Simulation time, time unit.
  double time() const;
  /// x = (theta1, theta1', theta2, theta2') at time(), Eq. (2): the true state (sensor noise
  /// is added only to the telemetry, PlantSimulation::Sample).
  const core::State& state() const;
  /// Normalised torque commanded from time() on (right-continuous at a segment boundary);
  /// the locked joint's entry is 0 (models A, B). Without actuator faults it is also the
  /// torque delivered.
  core::Control applied_control() const;
  /// Normalised torque the joints deliver from time() on: applied_control() through the
  /// actuator faults (equal to it without faults).
  core::Control delivered_control() const;
  /// The actuator faults given at construction.
  const ActuatorFaults& actuator_faults() const;
  /// Segments not yet finished (the one being applied first), simulation time.
  const std::vector<Segment>& pending_segments() const;
  /// Command whose segments (or hold) are in force; 0 before any.
  std::uint64_t active_command_id() const;

  /// Torque the lock of the locked joint supplies now, torque unit (Eq. (29) for model A's
  /// elbow, Eq. (32) for model B's shoulder); 0 for models C and D.
  double holding_torque() const;
  /// Torque limit of the locked joint (torque_limit_2 for A, torque_limit_1 for B),
  /// +infinity for C and D.
  double holding_torque_limit() const;
  /// |holding_torque()| > holding_torque_limit().
  bool holding_torque_exceeds_limit() const;
  /// Largest |holding torque| at every internal step, stop and output since construction
  /// or the last ResetPeakHoldingTorque(), torque unit: a limit breach between two
  /// telemetry samples is not missed.
  double peak_holding_torque() const;
  /// Restarts peak_holding_torque() from the current value.
  void ResetPeakHoldingTorque();

  const IntegratorOptions& options() const;
  const CommandLimits& limits() const;
  IntegratorStatistics statistics() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace retarget::sim
