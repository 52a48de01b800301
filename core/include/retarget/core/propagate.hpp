// Propagation of the dynamics under a piecewise-constant torque schedule. Used by the
// executor (predicted trajectory to watch telemetry against) and the planner process
// (state predicted a lead time ahead of the latest telemetry). Fixed-step RK4 that steps
// exactly onto every segment boundary, so no step straddles a torque discontinuity.
#pragma once

#include "retarget/core/dynamics.hpp"

#include <vector>

namespace retarget::core {

/// One stretch of constant normalised torque u = (u1, u2) on [start_time, end_time).
struct TorqueSegment {
  double start_time = 0.0;  ///< time unit
  double end_time = 0.0;    ///< time unit, > start_time
  double u1 = 0.0;          ///< shoulder torque / its limit, [-1, 1]
  double u2 = 0.0;          ///< elbow (or link-2) torque / its limit, [-1, 1]
};

/// The control applied at time t: the segment containing t (start inclusive, end exclusive),
/// zero torque outside every segment. Segments must be sorted and not overlap.
Control ControlAt(const std::vector<TorqueSegment>& segments, double t);

/// State at t1 starting from x0 at t0 (t1 >= t0), under `segments` (zero torque outside them),
/// with RK4 steps of at most max_step, stepping exactly onto every segment boundary.
/// Fourth order: the default 1e-3 gives errors of ~1e-9 over a paper-sized manoeuvre of model C.
State Propagate(const Vehicle& vehicle, const State& x0, double t0, double t1,
                const std::vector<TorqueSegment>& segments, double max_step = 1e-3);

/// Shifts every segment by `offset` (plan time to simulation time).
std::vector<TorqueSegment> ShiftSegments(const std::vector<TorqueSegment>& segments, double offset);

}  // namespace retarget::core
