// The switching-time optimisation (switching_time_optimizer.hpp) as a source of guesses for
// the costate search of models C and D.
//
// Where the costate search finds no extremal from the linearised guesses and continuation
// (measured: about 1 % of starts from rest at random joint angles and 17-25 % of moving
// starts, docs/PLANNER_CONVERGENCE.md), the STO still finds bang-bang schedules that meet
// the terminal conditions, because it needs no costate guess. Each such schedule, fastest
// first, gives the costate search its structure and switching times, and lambda(0) from the
// STO's KKT multipliers; SolveFromStructuredGuess then solves the structured shooting system
// from there (or, failing that, states first and costates second from the same times). What
// comes out is verified like every other extremal: the STO only chooses where Newton starts.
#pragma once

#include "retarget/core/propagate.hpp"
#include "retarget/planner/switching_time_optimizer.hpp"
#include "solver.hpp"

#include <vector>

namespace retarget::planner::detail {

/// The schedule's structure and switching times as a search guess: switches in time order,
/// at one time u1's before u2's (the order MergeShortArcs keeps); lambda(0) the sign check's
/// initial costate (zero when it was not computed).
Guess GuessFromSchedule(const BangBangSchedule& schedule, const SwitchingSignCheck& check);

/// Guesses from the converged runs of a structure search, fastest first, one per distinct
/// switch count and initial signs, at most max_guesses of them. The best run's costate is
/// the search's own sign check; the others' are computed here (CheckSwitchingSigns).
std::vector<Guess> GuessesFromStructureSearch(const core::Vehicle& vehicle, const core::State& initial_state,
                                              const core::Target& target, const StructureSearchSummary& search,
                                              int max_guesses);

/// The schedule as torque segments (constant controls between consecutive distinct switch
/// times, plan time), each control multiplied by `sign` (-1 maps the canonical frame's mirror
/// back); controls the model does not drive are 0.
std::vector<core::TorqueSegment> SegmentsOf(const BangBangSchedule& schedule, core::Model model, double sign = 1.0);

}  // namespace retarget::planner::detail
