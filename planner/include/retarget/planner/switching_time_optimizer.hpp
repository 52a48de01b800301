// Switching-time optimisation (STO): the project's second, independent method for the
// minimum-time pointing problem of minimum-time-pointing-two-link.md.
//
// The main planner (planner.hpp) solves the two-point boundary-value problem of Sec. III
// with costates and the minimizing-boundary-condition method of Sec. IV. This file does not
// use costates at all. It fixes a bang-bang control structure (the sign of each control on
// its first arc and how many times it switches, Eq. (18)) and treats the switching times and
// t_f as the unknowns of a finite-dimensional problem:
//
//     minimise   t_f                                                       (Eq. (9))
//     subject to x2(t_f) = 0, x4(t_f) = 0                                  (Eq. (11))
//                sin x3(t_f)/R + sin(Psi - x1(t_f) - x3(t_f)) = 0          (Eq. (12))
//                link 2 points at the target, not away (ERRATA.md: R cos(Psi-x1-x3) > cos x3)
//                0 <= tau_1 <= ... <= tau_n <= t_f for each control's switching times
//
// where x(t_f) comes from integrating Eqs. (5)-(8) arc by arc under the piecewise-constant
// control (each arc separately, so no step straddles a switch) with Gragg-Bulirsch-Stoer
// extrapolation. Gradients are exact sensitivities: the state transition matrix of each arc
// is integrated with the state, and d x(t_f)/d tau = Phi(t_f, tau) [f(x(tau), u-) - f(x(tau), u+)].
// NLopt's SLSQP solves the problem; every answer is then re-integrated and its constraints
// (and first-order optimality) re-checked here, because SLSQP can report success with
// constraints violated.
//
// The two pointing conditions are handed to SLSQP as one equality on a continuous angle:
// x1 + x3 - beta(x1) = 2 pi k, beta the bearing of the target from the elbow and k the turn
// count nearest the starting point. That is the same set (pointing away would be an odd
// multiple of pi), but its gradient never vanishes, whereas (12) alone is flat where link 2
// is perpendicular to the line of sight (SLSQP's first step from a rough guess then jumps to
// t_f = 0) and a wrapped angle sends iterates to an extra full turn. The re-check evaluates
// (12) and PointsAtTarget themselves.
//
// The same machinery solves the brake-to-rest problem (SwitchingTimeProblem::manoeuvre =
// core::Manoeuvre::kStop): minimise t_f subject to (11) alone, the angles free. Its
// transversality conditions lambda1(t_f) = lambda3(t_f) = 0 hold by construction of the
// recovered costate (the constraints do not involve the angles), so the sign check below is
// again Pontryagin's condition (18) for that problem. DefaultStructures gives the stop its
// own structures (fewer switches: each control may keep its sign throughout).
//
// The result is a local minimum of t_f for one structure. SearchSwitchingStructures() tries
// the plausible structures from several starts, returns the fastest feasible one together
// with every candidate, and checks it against Pontryagin's sign condition (18) with a costate
// recovered afterwards from the KKT multipliers and the arcs' transition matrices (no costate
// equation is integrated and the search never uses it otherwise); where (18) fails it inserts
// a switch pair and solves again. This is how the planner's claim of a global minimum is
// checked independently.
//
// Dependencies: retarget_core (Eigen) and NLopt only. No DDS, no CVODE, no clock reads other
// than measuring solve time.
#pragma once

#include "retarget/core/dynamics.hpp"

#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace retarget::planner {

/// Bang-bang structure of one control (Eq. (18)): its sign on the first arc and how many
/// times it changes sign on [0, t_f].
struct ControlStructure {
  int initial_sign = +1;  ///< u_i on the first arc: +1 or -1
  int switch_count = 1;   ///< number of sign changes in (0, t_f), >= 0
};

/// Bang-bang structure of both controls. For model A only u1 is driven (u2 is the lock's
/// holding torque, Eq. (29)), so u2.switch_count must be 0; for model B only u2 is driven
/// (Eq. (32)), so u1.switch_count must be 0.
struct BangBangStructure {
  ControlStructure u1;
  ControlStructure u2;

  /// Compact text such as "u1 -1 x2, u2 +1 x1" (initial sign, switch count).
  std::string ToString() const;
  /// Same initial signs and switch counts. Signs of a control that never switches and is
  /// not driven (u2 of model A, u1 of model B) are compared too.
  bool operator==(const BangBangStructure& other) const;
  bool operator!=(const BangBangStructure& other) const { return !(*this == other); }
};

/// The schedule of one control: its first-arc sign and ascending switching times.
struct ControlSchedule {
  int initial_sign = +1;             ///< +1 or -1
  std::vector<double> switch_times;  ///< ascending, in [0, t_f], time unit of the vehicle

  /// u_i(t) = initial_sign * (-1)^(number of switch times <= t), Eq. (18).
  double ValueAt(double t) const;
};

/// A bang-bang control history u(t) on [0, final_time], Eq. (18), each u_i in {-1, +1}.
struct BangBangSchedule {
  double final_time = 0.0;  ///< t_f, time unit of the vehicle
  ControlSchedule u1;
  ControlSchedule u2;

  /// (u1(t), u2(t)).
  core::Control ControlAt(double t) const;
  /// Initial signs and switch counts.
  BangBangStructure Structure() const;
  /// Throws std::invalid_argument unless final_time is finite and >= 0, the signs are +-1 and
  /// every switch time is finite, ascending and in [0, final_time]; names the bad field.
  void Validate() const;
};

/// Cost of a propagation, for benchmarks and reports.
struct PropagationStats {
  int steps = 0;                 ///< accepted extrapolation steps
  int rejected_steps = 0;        ///< steps retried with a smaller step size
  int function_evaluations = 0;  ///< evaluations of f(x, u) (Eqs. (5)-(8))
};

/// Final state of Eqs. (5)-(8) from x0 under the bang-bang schedule. Each constant-control
/// arc is integrated on its own with Gragg-Bulirsch-Stoer extrapolation (modified midpoint
/// rule, Richardson extrapolation in h^2), to a local error of `tolerance` * (1 + |x_i|)
/// per step. For models A and B the locked joint stays put (core::StateDerivative).
/// Throws std::invalid_argument for a bad vehicle, non-finite x0, an invalid schedule or a
/// tolerance outside (0, 1e-3] or max_steps < 1; std::runtime_error if the step size
/// underflows or more than max_steps steps are needed.
core::State PropagateBangBang(const core::Vehicle& vehicle, const core::State& x0,
                              const BangBangSchedule& schedule, double tolerance = 1e-12,
                              PropagationStats* stats = nullptr, int max_steps = 100000);

/// Sensitivity of the final state to the schedule: the 4 x (n1 + n2 + 1) matrix
/// d x(t_f) / d (u1 switch times, u2 switch times, t_f) for the schedule's structure, from the
/// variational equation d Phi/dt = (df/dx) Phi integrated arc by arc with the state:
/// d x(t_f)/d tau = Phi(t_f, tau) [f(x(tau), u before) - f(x(tau), u after)] for each switch,
/// d x(t_f)/d t_f = f(x(t_f), u(t_f)). The STO's gradients; also writes x(t_f) if asked.
/// Throws as PropagateBangBang.
Eigen::Matrix<double, 4, Eigen::Dynamic> FinalStateSensitivity(const core::Vehicle& vehicle,
                                                               const core::State& x0,
                                                               const BangBangSchedule& schedule,
                                                               double tolerance = 1e-12,
                                                               core::State* final_state = nullptr);

/// States at the requested ascending times in [0, final_time] under the schedule (same
/// integrator as PropagateBangBang). Throws as PropagateBangBang, and if the times are not
/// ascending and inside [0, final_time].
std::vector<core::State> SampleBangBang(const core::Vehicle& vehicle, const core::State& x0,
                                        const BangBangSchedule& schedule,
                                        const std::vector<double>& sample_times,
                                        double tolerance = 1e-12);

/// One switching-time problem: a vehicle, where it starts, what to point at, and the
/// control structure whose switching times and t_f are sought.
struct SwitchingTimeProblem {
  core::Vehicle vehicle;
  core::State initial_state = core::State::Zero();  ///< x(0), Eq. (10) by default (rest)
  core::Target target;  ///< ignored (and not validated) for a stop
  BangBangStructure structure;
  /// kPoint: Eqs. (11), (12) at t_f; kStop: (11) only (brake to rest, angles free).
  core::Manoeuvre manoeuvre = core::Manoeuvre::kPoint;

  /// Throws std::invalid_argument naming what is wrong: bad vehicle or target
  /// (core::Vehicle/Target::Validate), non-finite initial state, a sign other than +-1, a
  /// negative or absurd (> 12) switch count, a driven-control count for the locked joint of
  /// model A or B, or a locked joint that moves in x(0) (x4 for A, x2 for B).
  void Validate() const;
};

/// A starting point for SLSQP: t_f and the switching times of each control (ascending, in
/// [0, final_time], as many as the structure says).
struct SwitchingTimeGuess {
  double final_time = 1.0;
  std::vector<double> u1_switch_times;
  std::vector<double> u2_switch_times;
};

/// Options of SolveSwitchingTimes(), each with its trade-off.
struct SwitchingTimeOptions {
  /// Local error per integration step, relative to 1 + |x_i|. 1e-12 makes t_f good to about
  /// 1e-11; looser is faster but the re-check below must stay well above the integration error.
  double integration_tolerance = 1e-12;
  /// Largest |x2(t_f)|, |x4(t_f)| and |residual of (12)| accepted when re-checking a solution
  /// (integrated afresh). The paper reports 1e-8; tighter than ~100x the integration
  /// tolerance cannot be met.
  double constraint_tolerance = 1e-10;
  /// Tolerance handed to SLSQP for each equality constraint (smaller than the re-check).
  double solver_constraint_tolerance = 1e-12;
  /// SLSQP stops when a step changes every time by less than this (time unit).
  double time_tolerance = 1e-13;
  /// Largest accepted residual of the first-order optimality condition at the solution:
  /// || grad t_f + J^T lambda || with least-squares multipliers lambda, J the Jacobian of
  /// (11), (12) in the switching times and t_f (|grad t_f| = 1). Catches SLSQP stopping on a
  /// feasible point that is not a minimum. Square structures (as many unknowns as
  /// constraints) pass trivially.
  double stationarity_tolerance = 1e-6;
  /// Cap on SLSQP evaluations per solve (each costs one integration with sensitivities).
  int max_evaluations = 200;
  /// Cap on integration steps per propagation. A normal slew needs a few dozen; an SLSQP
  /// iterate far from any solution can spin the links up and cost thousands, so it is cut
  /// short and reported as an integration failure instead.
  int max_integration_steps = 400;
  /// Arcs shorter than this fraction of t_f count as collapsed: the solution then belongs to
  /// a simpler structure, which is re-solved from that point (and reported as the effective
  /// structure). Too large merges genuinely short arcs (the paper's near-t_f switches of
  /// model C at 56-59 deg); too small leaves degenerate switches in.
  double collapsed_arc_fraction = 1e-7;
  /// Upper bound on t_f as a multiple of the problem's reference time (see
  /// ReferenceFinalTime()); keeps SLSQP from wandering off to huge times.
  double max_final_time_factor = 6.0;
  /// Wall-time cap of one solve, ms (SLSQP's maxtime, restarts included); +inf: none.
  /// StructureSearch sets it to what is left of its own max_solve_time_ms, so that one
  /// solve cannot carry the search far past its budget. A solve cut short is kTimeLimit.
  double max_time_ms = std::numeric_limits<double>::infinity();

  /// True when every field is finite and in range; otherwise false with *error naming it.
  bool IsValid(std::string* error) const;
};

/// Outcome of one switching-time solve. Only kConverged is a usable answer.
enum class SwitchingTimeStatus {
  kConverged,            ///< SLSQP stopped, re-check passed: a feasible local minimum of t_f
  kConstraintsViolated,  ///< SLSQP stopped but the re-integrated residuals exceed the tolerance
  kPointsAway,           ///< constraints met but link 2 points away from the target
  kNotStationary,        ///< feasible, but not a first-order (KKT) point of the problem
  kEvaluationLimit,      ///< max_evaluations reached before convergence
  kSolverFailure,        ///< NLopt returned an error code (roundoff, failure, ...)
  kIntegrationFailure,   ///< the propagation failed (step-size underflow)
  kTimeLimit,            ///< SwitchingTimeOptions::max_time_ms ran out before convergence
};

/// "converged", "constraints_violated", ...
std::string_view SwitchingTimeStatusName(SwitchingTimeStatus status);

/// Pontryagin's sign condition along a switching-time solution. The STO fixes the control
/// structure, so its KKT conditions only give H_ui(tau) = 0 at the switches (and H(t_f) = 0,
/// Eq. (23)); they cannot see a switch pair missing elsewhere. This check recovers the costate
/// from the KKT multipliers nu of the equality constraints, lambda(t_f) = (dc/dx)^T nu, carries
/// it back with the arcs' state transition matrices, lambda(t) = Phi(t_f, t)^T lambda(t_f) (no
/// costate equation is integrated), and evaluates the switching functions
/// H_ui(t) = lambda(t)^T g_i(x(t)) (Eqs. (16)-(17) up to a positive factor) on a grid. The
/// minimum principle (18) needs u_i(t) H_ui(t) <= 0 everywhere; a positive value means that
/// flipping u_i around that time shortens t_f, i.e. a faster structure exists.
struct SwitchingSignCheck {
  bool computed = false;  ///< false until CheckSwitchingSigns ran
  /// max over sample times and driven controls of u_i(t) H_ui(t) / max_t |H_ui(t)|:
  /// <= ~0 when (18) holds, > 0 when it is violated somewhere. The switches of u_i are not
  /// samples for u_i (H_ui vanishes there by the KKT conditions).
  double violation = 0.0;
  int control = -1;        ///< control of the worst sample: 0 for u1, 1 for u2
  double time = 0.0;       ///< time of the worst sample, time unit
  double hamiltonian_final = 0.0;  ///< 1 + lambda(t_f)^T f(x(t_f), u(t_f)), 0 at a KKT point
  core::State final_costate = core::State::Zero();  ///< lambda(t_f) from the multipliers
  core::State initial_costate = core::State::Zero();  ///< lambda(0) = Phi(t_f, 0)^T lambda(t_f)
  double stationarity_residual = 0.0;  ///< || grad t_f + J^T nu || (see SwitchingTimeOptions)
};

/// Runs the sign check of SwitchingSignCheck on `schedule` (a feasible solution of `problem`,
/// e.g. SwitchingTimeSummary::schedule) with `samples` uniform sample times plus the arc ends.
/// Throws std::invalid_argument for a bad problem or schedule, or samples < 2.
SwitchingSignCheck CheckSwitchingSigns(const SwitchingTimeProblem& problem, const BangBangSchedule& schedule,
                                       int samples = 256, double tolerance = 1e-12);

/// Everything SolveSwitchingTimes() found out.
struct SwitchingTimeSummary {
  SwitchingTimeStatus status = SwitchingTimeStatus::kSolverFailure;
  std::string message;                      ///< human-readable reason, always set
  BangBangStructure requested_structure;    ///< the structure asked for
  BangBangStructure effective_structure;    ///< after removing collapsed arcs
  BangBangSchedule schedule;                ///< the solution (effective structure)
  double final_time = 0.0;                  ///< t_f = schedule.final_time
  core::State final_state = core::State::Zero();  ///< x(t_f), re-integrated
  double rate1_residual = 0.0;     ///< x2(t_f), Eq. (11) (0 by construction for model B)
  double rate2_residual = 0.0;     ///< x4(t_f), Eq. (11) (0 by construction for model A)
  double pointing_residual = 0.0;  ///< left side of Eq. (12) at t_f (0 for a stop)
  double pointing_error_rad = 0.0; ///< core::PointingError at t_f (0 on target, +-pi away; 0 for a stop)
  bool points_at_target = false;   ///< core::PointsAtTarget at t_f (true for a stop: nothing to point at)
  double shortest_arc = 0.0;       ///< shortest constant-sign arc of either control, time unit
  double stationarity_residual = 0.0;  ///< first-order optimality residual (see options); 0 if not reached
  /// Pontryagin sign check; computed only by SearchSwitchingStructures (for its best) or on
  /// request (CheckSwitchingSigns), else computed == false.
  SwitchingSignCheck sign_check;
  int evaluations = 0;             ///< SLSQP evaluations (integrations with sensitivities)
  int integrations = 0;            ///< all propagations, including the re-checks
  int restarts = 0;                ///< re-solves after a collapsed arc or a loose stop
  double solve_time_ms = 0.0;      ///< wall time of the whole solve
  std::string nlopt_result;        ///< NLopt's last return code, e.g. "XTOL_REACHED"

  /// True when status is kConverged.
  bool IsConverged() const { return status == SwitchingTimeStatus::kConverged; }
  /// Largest of |rate1_residual|, |rate2_residual|, |pointing_residual|.
  double MaxResidual() const;
  /// One line: status, t_f, switching times, residual, cost.
  std::string BriefReport() const;
};

/// A reference time scale for the problem: 2 sqrt(I |dPsi| / T) for the inertia and torque
/// of the link that turns (the double-integrator slew of Eqs. (27), (30)), plus the time to
/// stop the initial rates, floored at 1e-3. Used to build guesses and bound t_f.
/// Throws std::invalid_argument as SwitchingTimeProblem::Validate.
double ReferenceFinalTime(const SwitchingTimeProblem& problem);

/// Solves the switching-time problem for the problem's structure from `guess` with SLSQP,
/// then re-integrates and re-checks the constraints. If an arc collapses, re-solves with the
/// simpler structure. Throws std::invalid_argument for a bad problem, guess (wrong number of
/// switch times, not ascending in [0, final_time], t_f not finite and > 0) or options;
/// solver outcomes are reported in the summary's status, never thrown.
SwitchingTimeSummary SolveSwitchingTimes(const SwitchingTimeProblem& problem,
                                         const SwitchingTimeGuess& guess,
                                         const SwitchingTimeOptions& options = {});

/// The structures SearchSwitchingStructures() tries by default. Models C and D: u1 with
/// 1 to 3 switches, u2 with 1 or 2, each with either initial sign (24 structures).
/// Model A: u1 with 1 to 3 switches, either sign; model B: u2 likewise (6 structures).
///
/// A stop (core::Manoeuvre::kStop): models C and D, each control with 0 to 2 switches, not
/// both 0, either initial sign (32 structures); model A: u1 constant, model B: u2 constant,
/// either sign (2 structures).
std::vector<BangBangStructure> DefaultStructures(core::Model model,
                                                 core::Manoeuvre manoeuvre = core::Manoeuvre::kPoint);

/// Options of SearchSwitchingStructures().
struct StructureSearchOptions {
  /// Structures to try; empty means DefaultStructures(vehicle.model).
  std::vector<BangBangStructure> structures;
  /// Starting points per structure: the first spaces the switches evenly over the reference
  /// time, the others scale t_f and jitter the switches (deterministically from `seed`).
  /// More starts find more local minima, at proportional cost. The structures overlap (a
  /// structure with more switches collapses onto simpler ones), so on 80 test targets of
  /// models C and D 1, 2, 3 and 4 starts gave the same best t_f to 1e-10; 2 keeps a margin.
  int starts_per_structure = 2;
  /// Seed of the jitter of starts after the first.
  unsigned seed = 20240601u;
  /// Options of each solve.
  SwitchingTimeOptions solver;
  /// After the search, check the best candidate's signs against Pontryagin's principle
  /// (CheckSwitchingSigns); where they are violated, flip the control around the worst time
  /// (a new switch pair) and solve again, up to this many times. 0 disables the check.
  int max_refinements = 4;
  /// Sign violation (see SwitchingSignCheck::violation) above which the best candidate is
  /// refined. With the switches themselves excluded from the samples the noise is ~2e-11
  /// (models C and D, Psi = 1..180 deg); near a change of structure a genuinely missing pair
  /// shows up first as a small violation, so the threshold sits just above the noise.
  double sign_violation_tolerance = 1e-9;
  /// Samples of the sign check (uniform in time, plus both ends of every arc). A missing
  /// switch pair is born as a sign change of H_ui over an interval that is narrow near a
  /// change of structure; denser sampling sees it earlier, at linear cost (~1 ms per 256).
  int sign_check_samples = 1024;
  /// Wall-time budget of the whole search, ms: no new solve starts once it is spent (the
  /// one running finishes; each is bounded by solver.max_evaluations), and the summary says
  /// timed_out. Infinity: no budget.
  double max_solve_time_ms = std::numeric_limits<double>::infinity();

  /// True when starts_per_structure is in [1, 100], max_refinements in [0, 20],
  /// sign_violation_tolerance > 0, sign_check_samples >= 2, every structure is well formed
  /// and the solver options are valid; otherwise false with *error naming the problem.
  bool IsValid(std::string* error) const;
};

/// Result of a structure search.
struct StructureSearchSummary {
  bool found = false;             ///< at least one candidate converged
  SwitchingTimeSummary best;      ///< the fastest converged candidate (if found)
  /// Per requested structure, its fastest converged run, or its last failure when none
  /// converged; in the order of the requested structures; then one entry per refinement.
  std::vector<SwitchingTimeSummary> candidates;
  /// (t_f of the fastest candidate with a different effective structure - best t_f) / best
  /// t_f; +infinity when no other structure converged. Small values mean the optimum is
  /// nearly shared by two structures (near a structure change).
  double runner_up_relative_gap = 0.0;
  bool timed_out = false;         ///< max_solve_time_ms ran out before every structure was tried
  int refinements = 0;            ///< switch pairs inserted after a failed sign check
  int solves = 0;                 ///< SolveSwitchingTimes calls
  int integrations = 0;           ///< propagations over all solves
  double solve_time_ms = 0.0;     ///< wall time of the whole search

  /// Best result, the runner-up gap, and one line per candidate.
  std::string BriefReport() const;
};

/// Tries every structure of options.structures from several starts and returns the fastest
/// feasible solution with the list of candidates. Throws std::invalid_argument for a bad
/// vehicle, initial state, target or options.
StructureSearchSummary SearchSwitchingStructures(const core::Vehicle& vehicle,
                                                 const core::State& initial_state,
                                                 const core::Target& target,
                                                 const StructureSearchOptions& options = {});

/// The same search for the brake-to-rest problem (core::Manoeuvre::kStop) from
/// `initial_state`: the fastest bang-bang schedule bringing both rates to zero, checked
/// against Pontryagin's sign condition (18) for that problem. Throws std::invalid_argument
/// for a bad vehicle, initial state or options.
StructureSearchSummary SearchStopStructures(const core::Vehicle& vehicle, const core::State& initial_state,
                                            const StructureSearchOptions& options = {});

}  // namespace retarget::planner
