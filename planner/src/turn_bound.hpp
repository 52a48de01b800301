// An energy lower bound on the time any control needs to turn link 2 by a given angle and
// end at rest (models C and D). Built to let the cold search skip a turn direction that cannot
// win; not wired in (docs/PLANNER_CONVERGENCE.md says why), tested on its own.
//
// The models have no potential energy, so the kinetic energy E = q'^T M(theta2) q' / 2
// changes only by the power of the joint torques: dE/dt = q'^T B u, with |u_i| <= 1 and B's
// columns b_i the generalised forces of each unit control. By Cauchy-Schwarz in the metric M,
// |q'^T b_i| <= sqrt(2E) sqrt(b_i^T M^-1 b_i), so s = sqrt(2E) changes no faster than
//   beta = max over theta2 of sum_i sqrt(b_i^T M^-1 b_i).
// Link 2's absolute angle phi = theta1 + theta2 turns at |phi'| = |c^T q'| <= gamma s, with
// c = (1, 1) and gamma = max over theta2 of sqrt(c^T M^-1 c). From s(0) = s0 and ending at rest
// (s(t_f) = 0), s(t) <= min(s0 + beta t, beta (t_f - t)), so
//   |phi(t_f) - phi(0)| <= gamma * integral_0^t_f min(s0 + beta t, beta (t_f - t)) dt,
// and the least t_f for which the right side reaches a required turn is a lower bound on every
// manoeuvre that turns that far. It is loose (about 0.65 of the true minimum for a 180 deg
// slew from rest) but exact in its claim: no schedule beats it.
#pragma once

#include "retarget/core/dynamics.hpp"

namespace retarget::planner::detail {

/// Models C and D: no manoeuvre from x0 that ends at rest with link 2's absolute angle changed
/// by at least `turn` (rad, >= 0) takes less than this. 0 for models A and B (not derived).
double TurnLowerBound(const core::Vehicle& vehicle, const core::State& x0, double turn);

}  // namespace retarget::planner::detail
