// The shoulder-momentum lower bound of every manoeuvre that ends at rest, and the pointing
// plans of model C that meet it.
//
// The shoulder's generalised momentum p1 = dT/dtheta1' changes only by the shoulder's
// generalised force Q1 = T1 u1 + (1 - alpha) T2 u2 (the kinetic energy does not depend on
// theta1), so no control brings the vehicle to rest sooner than
//   t_min = |p1(0)| / (T1 + (1 - alpha) T2).
// For model C (alpha = 1) the elbow's torque does not enter Q1. From a state with a large
// shoulder momentum the minimum time of a pointing (or a stop) is then often this bound: u1
// is at its limit against p1 throughout, and any u2 profile that also brings the elbow to
// rest pointing at the target in that time is as fast. u2 is not unique (a singular arc of
// u2 in Pontryagin's terms: its switching function vanishes), so the costate search of
// Sec. III chatters there and finds nothing. A bang-bang schedule meeting the bound that ends
// at rest on target is minimal outright, without costates; that is how these plans are
// proven.
#pragma once

#include "retarget/core/dynamics.hpp"
#include "retarget/planner/switching_time_optimizer.hpp"

#include <string>

namespace retarget::planner::detail {

/// |p1(x)| / (T1 + (1 - alpha) T2): a lower bound on t_f of any manoeuvre from x that ends at rest.
double MomentumLowerBound(const core::Vehicle& vehicle, const core::State& x);

/// A schedule whose t_f is within this relative distance of MomentumLowerBound is minimal by it.
constexpr double kMomentumBoundMatch = 1e-9;

/// Model C pointing from x0 with p1(x0) != 0: searches the schedules with u1 held at -sign(p1)
/// throughout and u2 with one to three switches (either sign, three starts each, under
/// max_solve_time_ms; infinity for none) for one that points at the target at rest in the
/// momentum bound's time. True with *schedule when the search found one meeting the bound to
/// kMomentumBoundMatch; false with *why otherwise (the bound is then not the minimum, or the
/// search missed it). *integrations counts the propagations spent.
bool SearchPointingAtMomentumBound(const core::Vehicle& vehicle, const core::State& x0, const core::Target& target,
                                   double integration_tolerance, double max_solve_time_ms,
                                   BangBangSchedule* schedule, int* integrations, std::string* why);

}  // namespace retarget::planner::detail
