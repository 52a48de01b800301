// The brake-to-rest solve of the planner (PlanningProblem::manoeuvre = core::Manoeuvre::kStop).
#pragma once

#include "retarget/planner/planner.hpp"

namespace retarget::planner::detail {

/// Minimum-time stop of problem.vehicle from problem.initial_state: both rates to zero, the
/// angles free (problem.target plays no part). The problem and options are already valid.
///
///   1. At rest already (every rate within options.boundary_tolerance): t_f = 0, no segment.
///   2. A candidate schedule. Models A and B in closed form: the driven joint decelerates at
///      its full torque, u = -sign(rate), t_f = I |rate| / T_max (I the one-axis inertia).
///      Models C and D by the switching-time structure search (SearchStopStructures), under
///      what is left of options.max_solve_time_ms.
///   3. Verification, by the costate equations the search did not use: lambda(0) recovered
///      from the search's KKT multipliers (CheckSwitchingSigns) is integrated with the
///      control law (18) (IntegrateExtremal). The plan is optimal only when that extremal
///      reproduces the schedule's switches, ends at rest with lambda3(t_f) = 0 (the free
///      elbow angle's transversality; lambda1 = 0 throughout) and keeps H = 0, and the
///      schedule's own signs satisfy (18) (the search's sign check).
///
/// Pontryagin's conditions are necessary: like the pointing solve, the claim of a global
/// minimum rests on the search having tried every structure (timed_out: not claimed).
PlanSummary SolveStop(const PlanningProblem& problem, const PlannerOptions& options);

}  // namespace retarget::planner::detail
