// The analytic minimum-time rest-to-rest slew of the one-axis models A and B (paper Sec. V,
// Eqs. (27)-(28) and (30)-(31)): full torque one way for half the time, the other way for
// the other half, as time-tagged segments. Used to drive the simulator with a known answer
// (demo, integration test, benchmark); the planner computes its own.
#pragma once

#include "retarget/sim/vehicle_simulator.hpp"

#include <vector>

namespace retarget::sim {

/// A bang-bang slew of the free joint of a model A or B vehicle.
struct AnalyticSlew {
  double start_time = 0.0;        ///< simulation time of the first torque, time unit
  double final_time = 0.0;        ///< duration t_f, time unit (Eq. (27) / (30))
  double acceleration = 0.0;      ///< |joint acceleration| = torque limit / inertia, rad/time^2
  int direction = 1;              ///< +1 or -1: sign of the first torque
  int joint = 0;                  ///< state index of the free joint's angle: 0 (A) or 2 (B)
  core::State initial_state = core::State::Zero();
  std::vector<Segment> segments;  ///< [start, start + t_f/2): +-1, [start + t_f/2, start + t_f): -+1

  /// Closed-form state at simulation time t (before start: the initial state; after the end:
  /// at rest at the final angle).
  core::State StateAt(double time) const;
  /// The state at start_time + final_time.
  core::State FinalState() const { return StateAt(start_time + final_time); }
};

/// Turns the free joint of a model A vehicle (theta1; inertia I3 + I2 + 2 I4 cos theta2 about
/// the shoulder) or model B vehicle (theta2; inertia I2 about the elbow) by `slew_rad` from
/// rest in minimum time, t_f = 2 sqrt(inertia |slew| / torque limit), starting at
/// `start_time`. For the paper's constants and slew Psi: t_f = 2 sqrt(2 Psi) (A), 2 sqrt(I2 Psi) (B).
/// Throws std::invalid_argument for models C and D, a state not at rest, a non-finite or zero
/// slew, or a non-finite start time.
AnalyticSlew BangBangSlew(const core::Vehicle& vehicle, const core::State& initial_state,
                          double slew_rad, double start_time);

}  // namespace retarget::sim
