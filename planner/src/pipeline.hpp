// The stages of planner::Solve for the pointing problem (planner.cpp, SolveWith), each in
// its own file, and the types they hand each other. In the order Solve runs them:
//
//   validate       PlanningProblem / PlannerOptions::IsValid            planner.cpp
//   frame          MakeFrame: shoulder at 0, turn >= 0                  frame.cpp
//   closed forms   ClosedFormExtremal (A, B), checked by ColdSearch     closed_form.cpp
//   warm           WarmCandidates: along a cached plan, or a neighbour  warm_start_cache.cpp
//   cold           ColdSearch: linearised guesses, Newton, Sec. IV,     cold_search.cpp
//                  continuation
//   fallbacks      the momentum bound (model C), the structure search's momentum_bound.cpp,
//                  schedules as guesses                                 from_switching_times.cpp
//   verify         Verify / VerifyAtMomentumBound, every candidate      verify.cpp
//   select         SelectBest: the fastest verified                     verify.cpp
//   plausibility   Plausibility: slower than the independent search?    plausibility.cpp
//   summary        FillSummary: back to the original frame              summary.cpp
//   cache          CacheEntryOf + WarmStartCache::Insert                warm_start_cache.cpp
//
// A stop (core::Manoeuvre::kStop) leaves after validation for SolveStop (stop.cpp).
#pragma once

#include "retarget/planner/planner.hpp"
#include "retarget/planner/switching_time_optimizer.hpp"

#include "retarget/planner/extremal.hpp"
#include "solver.hpp"

#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace retarget::planner::detail {

inline constexpr double kPi = 3.14159265358979323846;

inline std::string Num(double v, int precision = 17) {
  std::ostringstream out;
  out.precision(precision);
  out << v;
  return out.str();
}

inline bool AtRest(const core::State& x) { return x(1) == 0.0 && x(3) == 0.0; }

// --- frame.cpp ------------------------------------------------------------------------------
// Canonical frame: shoulder angle shifted to 0 (the dynamics do not depend on x1, the
// pointing condition only on Psi - x1), and mirrored so that the turn is >= 0 (the dynamics
// are odd in (x, u): a negative turn mirrors a positive one).
struct Frame {
  double shoulder_offset = 0.0;  // x1(0) of the original problem
  double sign = 1.0;             // -1 when mirrored
  double turn = 0.0;             // estimated turn of link 2 in the canonical frame, [0, pi]
  ShootingProblem canonical;

  core::State StateOut(const core::State& x) const {
    core::State y = sign * x;
    y(0) += shoulder_offset;
    return y;
  }
};

/// The canonical frame of a problem: shoulder angle shifted to 0, mirrored so that the
/// estimated turn is >= 0.
Frame MakeFrame(const PlanningProblem& problem);

// --- verify.cpp -----------------------------------------------------------------------------
// One candidate extremal after verification, in the canonical frame.
struct Verified {
  PlanStatus status = PlanStatus::kNotConverged;
  std::string message;
  Extremal extremal;
  BoundaryResiduals residuals;
  double hamiltonian_max_abs = 0.0;
  double sign_violation = 0.0;
  bool points_at_target = false;
  double pointing_error = 0.0;
  bool at_momentum_bound = false;  // minimal by the bound, no costate (VerifyAtMomentumBound)
};

/// Checks every necessary condition on the extremal's own dense trajectory (after the
/// short-arc merge): residuals of (11), (12), (22), (23); |H| along the trajectory; the
/// controls against the signs of the switching functions (18); singular arcs (21); pointing
/// at (not away from) the target.
Verified Verify(const ShootingProblem& P, const Extremal& candidate, const PlannerOptions& o);
/// A model C plan at the shoulder-momentum bound as a candidate (momentum_bound.hpp).
Verified VerifyAtMomentumBound(const ShootingProblem& P, const BangBangSchedule& schedule, const PlannerOptions& o);
/// The fastest optimal candidate (ties keep the earlier one: e.g. at Psi = 180 deg, the turn
/// the shorter way first); with none optimal, the one closest to meeting the conditions;
/// null when there is none. *optimal_count: the optimal candidates compared.
Verified* SelectBest(std::vector<Verified>* candidates, int* optimal_count);

// --- closed_form.cpp ------------------------------------------------------------------------
/// The driven joint's acceleration per unit control, its initial angle and rate, and its
/// target angles (one per turn) for model A or B.
void OneAxisGeometry(const PlanningProblem& p, double* accel, double* q0, double* v0, std::vector<double>* targets);
/// The closed-form extremal of models A and B in the canonical frame (Eqs. (27)-(32)).
bool ClosedFormExtremal(const ShootingProblem& P, const PlannerOptions& o, Extremal* e, AnalyticSlew* slew_out);
/// Models A and B: the closed-form candidate, verified, and with
/// PlannerOptions::check_analytic_numerically its numerical check (ColdSearch from the closed
/// form's own turn): a closed form the check disagrees with is not optimal. *check_difference
/// is PlanSummary::analytic_check_difference (unchanged without the check).
std::vector<Verified> OneAxisCandidates(const Frame& frame, const PlannerOptions& o, const SearchSettings& settings,
                                        WorkCounters* counters, const Deadline& deadline, double* check_difference,
                                        Failure* failures);

// --- cold_search.cpp ------------------------------------------------------------------------
/// Cold search of models C and D (and the numerical check of A and B): the linear guess for
/// each turn direction, every strategy from it, continuation when they fail; every converged
/// extremal is polished and verified; all are returned.
std::vector<Verified> ColdSearch(const Frame& frame, const PlannerOptions& o, const SearchSettings& settings,
                                 WorkCounters* counters, const Deadline& deadline, Failure* failures);

// --- fallbacks.cpp --------------------------------------------------------------------------
/// Model C with shoulder momentum: the plan at the shoulder-momentum bound, where u2 is
/// singular and the costate search cannot converge (momentum_bound.hpp), under what is left of
/// the budget. Appends it to *candidates when one was found; true when it is optimal.
bool MomentumBoundCandidate(const ShootingProblem& P, const PlannerOptions& o, const Deadline& deadline,
                            WorkCounters* counters, std::vector<Verified>* candidates, Failure* failures);
/// The structure search's converged schedules, fastest first, as guesses for the costate
/// search (from_switching_times.hpp); each result is verified and appended, up to the first
/// optimal one.
void StructureSearchCandidates(const ShootingProblem& P, const PlannerOptions& o, const SearchSettings& settings,
                               const StructureSearchSummary& search, WorkCounters* counters, const Deadline& deadline,
                               std::vector<Verified>* candidates, Failure* failures);

// --- plausibility.cpp -----------------------------------------------------------------------
/// Plausibility of a minimum (models C and D). The linearised problem's minimum time is a
/// rough estimate; an answer far slower than it may mean only slow extremals were found (seen
/// re-planning from a state just off the end of an optimal trajectory). Far from rest the
/// estimate itself can be far too low, so a slow-looking answer is put to the independent
/// switching-time structure search: it stands when no bang-bang schedule of the usual
/// structures is faster. The search runs at most once per solve, under what is left of
/// PlannerOptions::max_solve_time_ms; a search cut short proves nothing (fails closed).
class Plausibility {
 public:
  Plausibility(const Frame& frame, const PlannerOptions& options, const Deadline& deadline);
  /// The time left on a cached plan that passes the initial state: the estimate is then at
  /// most that (set before the first Plausible call).
  void SetRemainingOnCachedPlan(double remaining) { remaining_on_cached_plan_ = remaining; }
  /// True when `final_time` is not slower than kSlowFactor times the estimate and not slower
  /// than the structure search (if it ran); otherwise the search decides (it runs here).
  bool Plausible(double final_time);
  /// Runs the structure search (once).
  void RunStructureSearch();
  /// The search, once run (null before, or when it threw).
  const StructureSearchSummary* Search() const { return search_ ? &*search_ : nullptr; }
  /// The search ran and found a schedule faster than `final_time` (by more than 1e-6).
  bool SearchIsFaster(double final_time) const;
  /// The search's best needed switch pairs beyond its default structures and its signs (18)
  /// still fail: bang-bang chattering towards a singular arc (as for a stop).
  bool Chatters() const;
  /// The verdict on the selected candidate: an implausible optimal one is relabelled
  /// time_limit / conditions_violated (the check was cut short), singular_arc (the search
  /// chatters) or not_converged (a faster one exists), with the reason.
  void Judge(Verified* best);

 private:
  double Estimate();

  const Frame& frame_;
  const PlannerOptions& options_;
  const Deadline& deadline_;
  double remaining_on_cached_plan_ = std::numeric_limits<double>::infinity();
  double estimate_ = std::numeric_limits<double>::infinity();
  std::optional<StructureSearchSummary> search_;
  std::optional<double> search_best_;  // fastest t_f of the search, once run (inf: none)
  std::string note_;
  bool cut_short_ = false;  // the search did not try every structure, or threw
};

// --- summary.cpp ----------------------------------------------------------------------------
/// Fills the summary (original frame) from a verified extremal.
void FillSummary(const Frame& frame, const Verified& v, const PlannerOptions& o, PlanSummary* s);
/// Fills the plan fields of the summary (original frame) from a converged switching-time
/// solution in the canonical frame: t_f, controls, segments, the end state integrated afresh,
/// its residuals, the recovered costates and the trajectory samples. Status and message are
/// left to the caller. False (summary untouched) unless the schedule, re-integrated after
/// merging arcs shorter than min_segment_duration, meets (11), (12) to boundary_tolerance
/// and points at the target.
bool FillSummaryFromSchedule(const Frame& frame, const SwitchingTimeSummary& sto, const PlannerOptions& o,
                             PlanSummary* s);

}  // namespace retarget::planner::detail
