// Search for extremals of the canonical problem: initial guesses, the solve strategies
// (structure-fixed Newton with structure repair, event-located Newton, the
// minimizing-boundary-condition method of Sec. IV), continuation, and the final polish.
// Internal to retarget_planner.
#pragma once

#include "shooting.hpp"

#include <functional>
#include <string>
#include <vector>

namespace retarget::planner::detail {

/// A solved extremal of the canonical problem, with the control structure it has.
struct Extremal {
  Costate initial_costate = Costate::Zero();
  double final_time = 0.0;
  SwitchStructure structure;          ///< initial control and the control flipping at each switch
  std::vector<double> switch_times;   ///< one per structure.switch_controls entry, ascending
  double residual = 0.0;              ///< max |r| of the structured system when solved
  std::string origin;                 ///< which strategy produced it (for reports)
  double tolerance = 0.0;             ///< integration tolerance it was solved at
  Eigen::MatrixXd jacobian;           ///< Jacobian of the structured system at the solution
  ScheduledTrajectory trajectory;     ///< its integration with dense output, at `tolerance`
};

/// Settings of the search, taken from PlannerOptions.
struct SearchSettings {
  double search_tolerance = 1e-10;    ///< integration tolerance while searching
  double final_tolerance = 1e-12;     ///< integration tolerance of the polish
  double polish_residual = 1e-11;     ///< Newton target of the polish
  double polish_acceptable = 1e-9;    ///< a polish that stalls below this still counts
  int max_switches = 24;
  int max_newton_iterations = 25;
  int max_mbc_iterations = 60;
  bool use_mbc = true;                ///< run Sec. IV's method when direct Newton fails
  bool mbc_first = false;             ///< run it first on every cold guess (the paper's order)
};

/// Minimum-time slew of a double integrator q'' = a u, |u| <= 1, from (0, v0) to (d, 0):
/// one switch; initial_sign is the first arc's u.
struct DoubleIntegratorSlew {
  double final_time = 0.0;
  double switch_time = 0.0;
  double initial_sign = 1.0;
};
DoubleIntegratorSlew MinimumTimeSlew(double d, double v0, double a);

/// The linearised extremal as a guess for a turn of `turn` rad of link 2: the vehicle as a
/// pair of double integrators q'' = B u (B = the rate rows of G(x0)), link 2's absolute
/// angle c^T q (c = (1, 1)) slewed by `turn` from its rate c^T q'(0) with the acceleration
/// sum_i |c^T b_i|: each control switches once, at the slew's switch t_s (t_f / 2 from
/// rest); lambda_q = nu c, lambda_v(t) = nu c (t_s - t), nu fixed by H(0) = 0. Exact for
/// models A and B.
void LinearGuess(const ShootingProblem& problem, double turn, Costate* lambda0, double* final_time);

/// A starting point for the search: costates, t_f and the structure with its times.
struct Guess {
  Costate lambda0 = Costate::Zero();
  double final_time = 0.0;
  SwitchStructure structure;
  std::vector<double> switch_times;
};

/// Extremals of the linearised problem (models C and D): the mass matrix frozen at x(0),
/// q'' = B u, each control switching once (S_i is linear in t), link 2's absolute angle
/// c^T q turned by `turn` and both rates brought to rest from the rates of x(0). In closed
/// form: t_i = (t_f - s_i w_i) / 2 with w = B^-1 q'(0), and t_f the root of a quadratic.
/// Both sign patterns s = +-(sign c^T b_1, sign c^T b_2) are returned when they exist (from
/// rest only the one that turns the right way does). Costates lambda_q = nu c,
/// lambda_v(0) = B^-T (nu c^T b_i t_i)_i, nu from H(0) = 0.
std::vector<Guess> LinearExtremalGuesses(const ShootingProblem& problem, double turn);

/// Variants of a guess for a moving initial state: the guess itself and, for each driven
/// control and for both together, the structure with a short extra first arc of the
/// opposite sign (an arc that a perturbed state may need to reach the target with rates
/// zero: 3 terminal conditions need at least 2 switches plus t_f).
std::vector<Guess> StructureVariants(const Guess& guess, core::Model model);

/// "States first, costates second" for a fixed structure: solves the terminal conditions
/// x2(t_f) = x4(t_f) = 0, e(t_f) = 0 for the switching times and t_f alone (the controls
/// are prescribed, so no costate is needed: 3 equations, as many unknowns when the
/// structure has two switches), then the costates from the linear conditions H_{c_k}(tau_k)
/// = 0, (22) and H(0) = 0 along that trajectory (the costate equation (14) is linear in
/// lambda: its transition matrix comes from four integrations). No costate guess is needed,
/// which matters where the costates depend discontinuously on the initial state (re-planning
/// from a state just off an optimal trajectory). Models C and D only.
bool SolveStatesThenCostates(const ShootingProblem& problem, const Guess& guess,
                             const SearchSettings& settings, WorkCounters* counters,
                             const Deadline& deadline, Extremal* out, Failure* why);

/// Solves from a guess with its own structure (structure-fixed Newton with repair).
bool SolveFromStructuredGuess(const ShootingProblem& problem, const Guess& guess,
                              const SearchSettings& settings, WorkCounters* counters,
                              const Deadline& deadline, Extremal* out, Failure* why);

/// Structure-fixed Newton (StructuredShooting) from (lambda0, final_time, structure, times),
/// repaired until consistent: after each converge the switching functions are scanned on
/// the dense output and, where their zeros differ from the structure, the structure is
/// rebuilt from those zeros and solved again (a pair is inserted where a tangential zero has
/// become a crossing, collapsed pairs disappear).
bool SolveStructured(const ShootingProblem& problem, Costate lambda0, double final_time,
                     SwitchStructure structure, std::vector<double> switch_times,
                     const SearchSettings& settings, WorkCounters* counters,
                     const Deadline& deadline, Extremal* out, Failure* why);

/// All strategies from one costate guess, in order: structure-fixed Newton from the guess's
/// own structure, event-located Newton, and (settings.use_mbc) the minimizing-boundary-
/// condition method followed by structure-fixed Newton. With settings.mbc_first the
/// minimizing-boundary-condition method runs first.
bool SolveFromGuess(const ShootingProblem& problem, const Costate& lambda0, double final_time,
                    const SearchSettings& settings, WorkCounters* counters,
                    const Deadline& deadline, Extremal* out, Failure* why);

/// Continuation from a solved extremal of problem_at(0) to problem_at(1): adaptive steps in
/// the path parameter s, a secant predictor in scaled unknowns (costates of the angles times
/// t_f, switching times as fractions of t_f, t_f / sqrt(turn)), a structure-fixed corrector
/// with structure repair at each step.
bool Continue(const std::function<ShootingProblem(double)>& problem_at,
              const std::function<double(double)>& turn_at, const Extremal& start,
              const SearchSettings& settings, WorkCounters* counters, const Deadline& deadline,
              Extremal* out, Failure* why);

/// Re-solves the extremal's structured system at settings.final_tolerance to
/// settings.polish_residual (with structure repair). False if that fails.
bool Polish(const ShootingProblem& problem, const SearchSettings& settings,
            WorkCounters* counters, const Deadline& deadline, Extremal* extremal, Failure* why);

/// Warm start: solves directly at the final tolerance from a neighbour's extremal
/// (predicted for this problem), starting Broyden from the neighbour's Jacobian when the
/// structure is the same.
bool SolveWarm(const ShootingProblem& problem, const Extremal& guess, const SearchSettings& settings,
               WorkCounters* counters, const Deadline& deadline, Extremal* out, Failure* why);

/// The scaled unknowns used for prediction (see Continue) and back.
Eigen::VectorXd ScaleExtremal(core::Model model, const Extremal& e, double turn);
Extremal UnscaleExtremal(core::Model model, const Eigen::VectorXd& v, const SwitchStructure& s,
                         double turn);

}  // namespace retarget::planner::detail
