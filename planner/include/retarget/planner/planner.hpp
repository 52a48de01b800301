// Minimum-time pointing planner for the two-link vehicle, models A-D
// (paper: minimum-time-pointing-two-link.md; ERRATA.md for the corrected formulas).
//
// The API follows Ceres' split: a PlanningProblem (what to solve), PlannerOptions (how, every
// field with a default and its trade-off), and a PlanSummary (what came out, with the proof:
// every boundary and transversality residual, |H| along the trajectory, the agreement of the
// controls with the switching functions, pointing at rather than away from the target).
//
//   retarget::planner::PlanningProblem problem;
//   problem.vehicle.model = retarget::core::Model::C;
//   problem.target.angle_rad = M_PI / 2;               // Psi, any sign and size
//   retarget::planner::Planner planner;                 // default options
//   retarget::planner::PlanSummary summary = planner.Solve(problem);
//   if (summary.IsOptimal()) use(summary.segments);     // else summary.message says why
//
// Models A and B are solved in closed form (Eqs. (27)-(32)) and, as a check, numerically
// by the same shooting code as C and D. Models C and D are solved as the two-point
// boundary-value problem of Sec. III: state and costate equations (5)-(8), (14); bang-bang
// controls from the switching functions (16)-(18), switching times found by event location
// on the dense output of an 8th-order Runge-Kutta integrator (DOP853). Solve runs a pipeline
// (planner/src/pipeline.hpp; each stage in its own file, functions in namespace detail):
//   validate      PlanningProblem::IsValid, PlannerOptions::IsValid; a stop goes to SolveStop
//   frame         MakeFrame: shoulder angle shifted to 0, mirrored so that the turn is >= 0
//   A, B          OneAxisCandidates: the closed form, checked by ColdSearch from its own turn
//   warm          WarmCandidates: when the initial state lies on a cached plan (re-planning),
//                 that plan's costates there (TailGuess); else a cached neighbour's solution
//   cold          ColdSearch, when no warm candidate is plausible, for each turn direction:
//                 1. the extremal of the linearised problem (mass matrix frozen at x(0)) as a
//                    guess with its own control structure, solved by Newton on the
//                    structure-fixed shooting system (unknowns: lambda(0), the switching times,
//                    t_f; equations: (11), (12), (22), H(0) = 0 and H_ui = 0 at each switch),
//                    the structure repaired from the zeros of the switching functions until the
//                    controls agree with (18); if that fails, "states first, costates second"
//                    (SolveFromStructuredGuess, SolveStatesThenCostates);
//                 2. Newton on the event-located shooting map from the linearised costates;
//                 3. the minimizing-boundary-condition method of Sec. IV (NLopt LD_SLSQP: min
//                    H(0)^2 s.t. (26), then s.t. (26) and (22)), polished by Newton (with
//                    PlannerOptions::minimizing_boundary_condition_first it runs first, as in
//                    the paper) (2 and 3: SolveFromGuess);
//                 4. continuation in Psi from a small turn and, from a moving state, in the
//                    initial rates (Continue);
//   fallbacks     when no plausible extremal was found, or (PlannerOptions::
//                 compare_moving_solves) a cold solve from a moving state is slower than the
//                 independent switching-time structure search:
//                 5. model C with shoulder momentum (MomentumBoundCandidate): the schedules
//                    with u1 held against the shoulder's momentum p1. One that points at the
//                    target at rest in |p1(0)| / T1, the least time in which any control stops
//                    p1, is minimal outright; u2 is singular there, so no costate is verified
//                    (PlanSummary::at_momentum_bound; momentum_bound.hpp);
//                 6. the structure search's schedules, fastest first, as guesses of
//                    structure, switching times and lambda(0) from its KKT multipliers
//                    (StructureSearchCandidates; from_switching_times.hpp);
//   verify        Verify, for every candidate where it is made: polished at the final
//                 tolerance, arcs shorter than PlannerOptions::min_segment_duration merged
//                 (the rule at PlanSummary::segments), residuals, |H| along the trajectory,
//                 signs of the switching functions, pointing at the target
//   select        SelectBest: the fastest verified candidate
//   plausibility  Plausibility::Judge: an answer far slower than the linearised estimate, or
//                 slower than the structure search, is not returned as optimal
//   summary       FillSummary: back in the original frame
//   cache         CacheEntryOf, WarmStartCache::Insert (models C and D)
//
// Known limitations (measured, see the tests and docs/PLANNER_CONVERGENCE.md): within ~1e-4
// deg of an angle where the control structure changes (a pair of switches born from a
// tangential zero) a solve may fail with not_converged; a cold re-plan from a state in the last
// arcs of an optimal trajectory (no switch of some control left) may return a neighbouring
// extremal ~2e-5 slower (the cache solves those exactly). From moving states with large rates
// some optima chatter towards a singular arc (reported as singular_arc, not flown), and about
// 7 % of model D's moving states end not_converged; a moving-state solve takes 100-1500 ms.
//
// A stop (PlanningProblem::manoeuvre = kStop, brake to rest with the angles free) is solved
// otherwise: closed form for A and B, the switching-time structure search for C and D, each
// verified by integrating the costate equations from the costate the search implies
// (planner/src/stop.hpp). Stops are not cached.
//
// Nothing here throws for a bad problem: Solve() reports PlanStatus::kInvalidProblem with a
// message naming the bad field. Only the Planner constructor throws, for invalid options.
// Thread safety: Planner::Solve may be called concurrently from several threads on one
// Planner; the warm-start cache is guarded by a mutex (solves themselves run unlocked).
#pragma once

#include "retarget/core/dynamics.hpp"
#include "retarget/core/propagate.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace retarget::planner {

namespace detail {
class WarmStartCache;  // planner.cpp
}  // namespace detail

using Costate = Eigen::Vector4d;  ///< lambda = (lambda1..lambda4), Eq. (14); lambda0 = 1

/// What to solve: point link 2 of `vehicle` at `target` in minimum time, from
/// `initial_state` at rest at the end (Eqs. (9)-(12)); or, for a stop, come to rest in
/// minimum time with the angles free (brake to rest: Eqs. (9)-(11), the target ignored).
struct PlanningProblem {
  core::Vehicle vehicle;                              ///< model, mass properties, torque limits
  core::State initial_state = core::State::Zero();    ///< x(0), Eq. (10) by default (rest)
  core::Target target;                                ///< Psi (rad, any value) and R (> 1, inf ok)
  core::Manoeuvre manoeuvre = core::Manoeuvre::kPoint;  ///< point at the target, or stop

  /// True when the problem can be solved; otherwise false and *error (if given) names the
  /// bad field and value: non-finite state, Psi not finite, R <= 1 or NaN, a torque limit or
  /// inertia <= 0, a singular mass matrix, an unknown model, or a locked joint (the elbow
  /// for model A, the shoulder for model B) given a non-zero initial rate.
  bool IsValid(std::string* error) const;
};

/// How to solve. Every field has a default suited to the paper's problem; the comments give
/// the trade-off of changing it.
struct PlannerOptions {
  // --- Integration of the state-costate system (5)-(8), (14) --------------------------------
  /// Relative and absolute local error tolerance of the DOP853 integrator in the final
  /// solve (Newton polish and verification). Smaller: more accurate switching times and
  /// residuals, more steps per integration. Must lie in [1e-14, 1e-6]; the residual
  /// threshold below needs it at least 100 times smaller than boundary_tolerance.
  double integration_tolerance = 1e-12;
  /// Tolerance used while searching (initial guess, continuation, the NLopt steps). Looser
  /// is faster but makes the finite-difference gradients noisier. In [1e-13, 1e-5].
  double search_integration_tolerance = 1e-10;
  /// Upper bound on the number of control switches in one trajectory; more are treated as
  /// chattering (a singular arc approximated by bang-bang, Sec. III) and reported.
  int max_switches = 24;

  // --- Acceptance: when is a plan called optimal ---------------------------------------------
  /// Max |residual| of every boundary and transversality condition (11), (12), (22), (23)
  /// for a plan to be optimal. The paper reaches 1e-8; tighter needs a tighter
  /// integration_tolerance.
  double boundary_tolerance = 1e-8;
  /// Max |H| along the whole trajectory (H is constant for this autonomous system and must
  /// be 0 at the free final time, Eq. (23)). Looser accepts worse integrations.
  double hamiltonian_tolerance = 1e-7;
  /// A control is allowed to disagree with the sign of its switching function (18) only
  /// where |H_ui| is below this value times the switching function's scale (numerical zero
  /// around each switch). Larger hides real sign errors; smaller flags round-off.
  double switching_sign_tolerance = 1e-7;
  /// A switch is a candidate singular arc when |d/dt H_ui| at the switch is below this
  /// value times its scale (tangential zero, Eq. (21)); the arc is reported as singular when
  /// |H_ui| then stays below switching_sign_tolerance for longer than singular_arc_min_duration.
  double singular_arc_tolerance = 1e-6;
  /// Minimum duration (fraction of t_f) of a near-zero switching function for it to count
  /// as a singular arc rather than a tangential touch.
  double singular_arc_min_duration = 0.02;

  // --- Search --------------------------------------------------------------------------------
  /// Use the minimizing-boundary-condition method of Sec. IV (two NLopt SLSQP steps: min
  /// H^2 s.t. (26), then s.t. (26) and (22)) on a cold guess when the direct Newton solves
  /// from it fail, before falling back to continuation. Off: skip it (faster failures).
  bool use_minimizing_boundary_condition = true;
  /// Run the minimizing-boundary-condition method first on every cold guess, as the paper
  /// does, and polish its result with Newton. Slower (each SLSQP evaluation needs a
  /// finite-difference gradient: ~100 integrations per solve); for reproducing Sec. IV.
  bool minimizing_boundary_condition_first = false;
  /// Maximum iterations of each NLopt step of Sec. IV. More: slower failures.
  int max_mbc_iterations = 60;
  /// Maximum Newton iterations of the final polish (per candidate, per continuation step).
  int max_newton_iterations = 25;
  /// Also try the turn the other way round (Psi - 2 pi) when the turn exceeds 150 deg or
  /// the vehicle is moving, and return the fastest verified extremal. Off: only the
  /// shorter turn (faster; from a moving state the longer turn can be the faster one).
  bool search_all_candidates = true;
  /// Models C and D, a cold solve from a moving state: compare the fastest verified extremal
  /// with the independent switching-time structure search (switching_time_optimizer.hpp) and,
  /// where that finds a faster schedule, solve from it. From moving states the costate search
  /// can converge on a local extremal that is not the fastest (4 of 15 random moving states
  /// of planner.starting_states, 0.3-16 % slower). Off: faster (the search costs 100-800 ms)
  /// but such a plan can be returned as optimal. Warm solves along a cached plan are not
  /// compared (its tail is optimal by the principle of optimality).
  bool compare_moving_solves = true;
  /// Wall-time budget of one Solve, ms; the search stops and reports not_converged when it
  /// is exceeded. <= 0 means no limit.
  double max_solve_time_ms = 2000.0;

  // --- Warm start ----------------------------------------------------------------------------
  /// Reuse solved neighbours from the Planner's cache as initial guesses. A warm start is
  /// verified exactly like a cold one; it only changes where the search begins.
  bool use_warm_start = true;
  /// A cached solution of the same vehicle is tried as the guess before a cold start when
  /// |turn difference| + |1/R difference| + |initial-state difference| (rad, rad per time
  /// unit) is below this, or when the initial state is this close to a cached plan of the
  /// same target (re-planning along it). Larger: more warm attempts that may fail first.
  double warm_start_max_angle_rad = 0.35;
  /// Re-planning for a slightly different vehicle of the same model (an identified one, issue
  /// 13): a cached plan of the same target whose vehicle's inertias and torque limits each
  /// differ by at most this fraction also gives the tail guess when no plan of the vehicle
  /// itself passes the state. The guess is only a start: the answer is solved and verified for
  /// the vehicle asked. 0: the same vehicle only.
  double warm_start_max_vehicle_difference = 0.2;
  /// Number of solved problems the cache keeps (least recently used are dropped).
  std::size_t cache_capacity = 2048;

  // --- Output --------------------------------------------------------------------------------
  /// Samples of the trajectory in the summary (uniform in time, plus every switching
  /// time); 0 for none. More: bigger summaries, no effect on accuracy.
  int trajectory_samples = 201;
  /// Also solve models A and B numerically and report the difference from the closed form
  /// in PlanSummary::analytic_check_difference (costs one numerical solve).
  bool check_analytic_numerically = true;
  /// Shortest arc (time unit, absolute) a returned schedule may contain: switching times
  /// closer than this are merged before verification, by the rule stated at
  /// PlanSummary::segments, so no segment of any plan is shorter. The arcs this catches are
  /// round-off, not physics: model D switches u1 and u2 at one instant and Newton leaves
  /// them apart by its residual (measured 1e-18..3.2e-12 over ~750 random model D plans; a
  /// 2.8e-17 segment became empty when anchored at simulation time ~139, and a polish
  /// accepted at 0.1 boundary_tolerance can leave them further apart); the shortest genuine
  /// arc seen was 3.3e-7 (model C near a structure change). The merge moves a switch by at
  /// most this much, and a switch moved by d changes the boundary residuals by up to ~40 d
  /// for the default vehicle (measured over random model C and D plans): at 1e-10, <= 4e-9,
  /// so even a plan polished only to 0.1 boundary_tolerance stays within boundary_tolerance
  /// (1e-9 would not: up to 4e-8); and the merged schedule is verified like any other. A
  /// 1e-10 segment stays non-empty when anchored at simulation times up to 2^19 ~ 5.2e5 time
  /// units (doubles below it are at most 5.8e-11 apart). Smaller: catches less round-off, shorter safe
  /// anchoring times; larger: perturbs the plan more (above ~boundary_tolerance / 50 a merge
  /// can push a plan out of boundary_tolerance; verification then refuses it). In
  /// [1e-15, 1e-6].
  double min_segment_duration = 1e-10;

  /// True when every field is in range; otherwise false and *error names the field.
  bool IsValid(std::string* error) const;
};

/// Outcome of a solve.
enum class PlanStatus {
  kOptimal,             ///< every necessary condition verified (see PlanSummary)
  kInvalidProblem,      ///< the problem or options were rejected before solving; see message
  kNotConverged,        ///< no candidate reached the boundary conditions (11), (12), (22), (23)
  kConditionsViolated,  ///< converged, but a verification check failed (|H|, control signs,
                        ///< pointing away from the target, ...); see message
  kSingularArc,         ///< a switching function vanishes over an interval (Eq. (21)):
                        ///< bang-bang is not optimal there, the plan is not returned as optimal
  kTimeLimit,           ///< PlannerOptions::max_solve_time_ms was exceeded
  kFeasible,            ///< no extremal verified; the structure search's fastest schedule meets
                        ///< (11), (12) (integrated afresh) but fails Pontryagin's signs (18):
                        ///< flown, not proven minimal (PlanSummary::switching_sign_violation)
};

/// "optimal", "invalid_problem", "not_converged", "conditions_violated", "singular_arc",
/// "time_limit", "feasible".
std::string_view PlanStatusName(PlanStatus status);

/// Residuals of the boundary and transversality conditions at t_f, as solved.
struct BoundaryResiduals {
  double final_rate_1 = 0.0;       ///< x2(t_f), Eq. (11), rad per time unit
  double final_rate_2 = 0.0;       ///< x4(t_f), Eq. (11), rad per time unit
  double pointing = 0.0;           ///< Eq. (12)
  double transversality = 0.0;     ///< Eq. (22) (0 for A and B: one pointing angle is free)
  double hamiltonian_final = 0.0;  ///< H(t_f), Eq. (23)

  /// Largest absolute value of the five.
  double MaxAbs() const;
};

/// One sample of the optimal trajectory.
struct TrajectorySample {
  double time = 0.0;                                         ///< plan time, time unit
  core::State state = core::State::Zero();                   ///< x(t)
  Costate costate = Costate::Zero();                         ///< lambda(t), Eq. (14)
  core::Control control = core::Control::Zero();             ///< u(t) on the arc from t
  Eigen::Vector2d switching = Eigen::Vector2d::Zero();       ///< (H_u1, H_u2) = lambda^T g_i
  Eigen::Vector2d switching_rate = Eigen::Vector2d::Zero();  ///< their time derivatives
  double hamiltonian = 0.0;                                  ///< H, Eq. (13), lambda0 = 1
};

/// What a solve produced. Switching functions are lambda^T g_i(x) with g_i the columns of
/// core::ControlInput, i.e. the paper's (16)-(17) times the positive factor T_max_i / det M.
struct PlanSummary {
  PlanStatus status = PlanStatus::kNotConverged;
  std::string message;  ///< one line: why this status (names the failing check)

  core::Model model = core::Model::C;
  core::Manoeuvre manoeuvre = core::Manoeuvre::kPoint;  ///< as solved
  double target_angle_rad = 0.0;  ///< Psi as solved: wrapped to (-pi, pi]
  double target_distance = 0.0;   ///< R
  core::State initial_state = core::State::Zero();

  double final_time = 0.0;  ///< t_f, time unit, Eq. (9)
  /// Switching times of each control (plan time from 0, ascending). For A and B only the
  /// driven joint's control is listed (the locked joint's torque is a holding torque).
  std::vector<double> u1_switch_times;
  std::vector<double> u2_switch_times;
  double u1_initial = 0.0;  ///< sign of u1 on the first arc (0 for model B: not a control)
  double u2_initial = 0.0;  ///< sign of u2 on the first arc (0 for model A)
  /// Piecewise-constant controls covering [0, t_f], contiguous, in plan time. For A and B
  /// the locked joint's entry is 0: its lock holds it (see max_holding_torque).
  ///
  /// No segment is shorter than PlannerOptions::min_segment_duration (tol), by one rule
  /// applied to the switching times of u1 and u2 together, before verification (so the
  /// residuals, |H|, the sign checks and the switch lists above all describe the merged
  /// schedule, and the cache keeps it): take the boundaries 0, each distinct switching time,
  /// t_f; while the shortest arc between consecutive boundaries is shorter than tol, remove it
  ///  - an arc [0, t) : the switches at t move to 0 (they flip u1_initial / u2_initial);
  ///  - an arc [t, t_f): the switches at t are dropped (they only drove the vanishing arc);
  ///  - otherwise [a, b): the switches at a and at b move to one time, (a + b) / 2;
  /// and at any one time switches of the same control cancel in pairs (a pair of switches
  /// of one control closer than tol disappears; a switch of u1 and one of u2 closer than tol
  /// end up at the same time, listed once in each list). Each step removes a boundary, so the
  /// rule terminates; a plan whose t_f itself is below tol keeps its single arc.
  std::vector<core::TorqueSegment> segments;

  Costate initial_costate = Costate::Zero();  ///< lambda(0), scaled so that H = 0, lambda0 = 1
  Costate final_costate = Costate::Zero();    ///< lambda(t_f)
  core::State predicted_final_state = core::State::Zero();  ///< x(t_f)
  std::vector<TrajectorySample> trajectory;                 ///< sampled solution

  BoundaryResiduals residuals;         ///< every boundary / transversality residual
  double boundary_residual = 0.0;      ///< residuals.MaxAbs()
  double hamiltonian_max_abs = 0.0;    ///< max |H| over the trajectory (every step), Eq. (23)
  double switching_sign_violation = 0.0;  ///< max over t of u_i H_ui / scale (> 0: disagrees)
  bool points_at_target = false;       ///< link 2 points at, not away from, the target
  double final_pointing_error_rad = 0.0;  ///< core::PointingError at x(t_f)
  /// Models A and B: max |holding torque| / that joint's limit along the trajectory
  /// (Eqs. (29), (32)); > 1 means the lock needs more than the joint's torque limit.
  double max_holding_torque_ratio = 0.0;
  /// Models A and B with check_analytic_numerically: |t_f numerical - t_f closed form| /
  /// t_f; NaN when not computed.
  double analytic_check_difference = 0.0;

  /// Minimal by the shoulder-momentum bound rather than by Pontryagin's conditions: model C
  /// (a pointing or a stop) with t_f = |p1(0)| / T1, the least time in which any control
  /// brings the shoulder's momentum to zero (planner/src/momentum_bound.hpp). u2 is then
  /// singular (not unique), so no costate is verified: initial_costate and final_costate are
  /// zero, hamiltonian_max_abs and switching_sign_violation 0; the residuals of (11) and (12)
  /// are the schedule's own.
  bool at_momentum_bound = false;
  std::string method;            ///< which search strategy produced the returned plan
  int iterations = 0;            ///< optimiser + Newton iterations, all candidates
  int integrations = 0;          ///< integrations of the state-costate system
  int candidates_compared = 0;   ///< verified extremals compared for the minimum
  bool warm_started = false;     ///< the returned plan started from a cached neighbour
  double solve_time_ms = 0.0;    ///< wall time of Solve

  bool IsOptimal() const { return status == PlanStatus::kOptimal; }
  /// A plan to fly: optimal, or not proven minimal (kSingularArc: bang-bang chatters towards
  /// a singular arc; kFeasible: the signs (18) fail) but with a schedule that meets the
  /// boundary conditions: a stop that brings the vehicle to rest, or a pointing plan with its
  /// segments (a manoeuvre a little slow is better than none). Either status without segments
  /// (a pointing solve) is a failure.
  bool IsFlyable() const {
    return IsOptimal() || ((status == PlanStatus::kSingularArc || status == PlanStatus::kFeasible) &&
                           (manoeuvre == core::Manoeuvre::kStop || !segments.empty()));
  }
  /// One line: status, t_f, switch counts, residual, |H|, time.
  std::string BriefReport() const;
  /// Several lines: everything above plus switch times, costates, final state, residuals.
  std::string FullReport() const;
};

/// The rule of PlanSummary::segments, applied to a bang-bang schedule on [0, final_time]
/// given as PlanSummary gives it: the controls on the first arc and each control's switching
/// times (ascending). On return no arc between 0, the switching times and final_time is
/// shorter than min_duration (unless final_time itself is); returns whether anything
/// changed. The planner applies it to every candidate before verifying it; it is public so
/// that a schedule found otherwise (e.g. by event location from lambda(0)) can be compared
/// with a published plan.
bool MergeShortArcs(double min_duration, double final_time, double* u1_initial,
                    double* u2_initial, std::vector<double>* u1_switch_times,
                    std::vector<double>* u2_switch_times);

/// Closed-form minimum-time slews of the one-axis models (Sec. V, Eqs. (27)-(32)), from
/// any initial state of the free joint (rest included), for any mass properties and torque
/// limits: a double integrator of acceleration T_max / I moving the free joint to the
/// exact angle at which link 2 points at the target (for B, the bearing of the target from
/// the elbow; for A, the shoulder angle solving Eq. (12) with the elbow locked).
struct AnalyticSlew {
  double final_time = 0.0;      ///< t_f, Eqs. (27), (30) when from rest
  double switch_time = 0.0;     ///< the single switch of the driven control
  double initial_sign = 0.0;    ///< +1 or -1: the driven control on the first arc (28), (31)
  double final_angle_rad = 0.0; ///< x1(t_f) for A, x3(t_f) for B
};

/// Closed form for model A or B. Throws std::invalid_argument when the problem is invalid
/// (see PlanningProblem::IsValid) or the model is C or D.
AnalyticSlew SolveOneAxisAnalytic(const PlanningProblem& problem);

/// The planner: solves problems and keeps a cache of solved ones for warm starts.
class Planner {
 public:
  /// Throws std::invalid_argument naming the field when `options` is invalid.
  explicit Planner(PlannerOptions options = PlannerOptions());
  ~Planner();
  Planner(const Planner&) = delete;
  Planner& operator=(const Planner&) = delete;

  /// Solves `problem` (never throws for a bad problem: kInvalidProblem). Thread-safe.
  PlanSummary Solve(const PlanningProblem& problem);
  /// Solves without reading or writing the cache (a cold start). Thread-safe.
  PlanSummary SolveCold(const PlanningProblem& problem) const;

  const PlannerOptions& options() const { return options_; }
  /// Number of cached solutions.
  std::size_t CacheSize() const;
  /// Drops every cached solution.
  void ClearCache();

 private:
  PlannerOptions options_;
  std::unique_ptr<detail::WarmStartCache> cache_;
};

/// One cold solve with the given options (no cache). Never throws: invalid options or
/// problem give kInvalidProblem.
PlanSummary Solve(const PlanningProblem& problem, const PlannerOptions& options = PlannerOptions());

}  // namespace retarget::planner
