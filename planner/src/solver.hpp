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
  int max_switches = 24;
  int max_newton_iterations = 25;
  int max_mbc_iterations = 60;
  bool use_mbc = true;                ///< run Sec. IV's method when direct Newton fails
  bool mbc_first = false;             ///< run it first on every cold guess (the paper's order)
};

/// The small-turn (linearised, rest-to-rest) extremal as a guess for a turn of `turn` rad
/// of link 2: each control switches once, at t_f / 2, as for a pair of double integrators
/// q'' = B u (B = the rate rows of G(x0)); lambda_q = nu c with c = (1, 1) (the absolute
/// angle of link 2), lambda_v(t) = nu c (t_f / 2 - t), t_f = 2 sqrt(|turn| / sum_i |c^T b_i|),
/// and nu fixed by H(0) = 0. Exact for models A and B from rest.
void LinearGuess(const ShootingProblem& problem, double turn, Costate* lambda0, double* final_time);

/// Structure-fixed Newton (StructuredShooting) from (lambda0, final_time, structure, times),
/// repaired until consistent: after each converge the switching functions are scanned on
/// the dense output and, where their zeros differ from the structure, the structure is
/// rebuilt from those zeros and solved again (a pair is inserted where a tangential zero has
/// become a crossing, collapsed pairs disappear).
bool SolveStructured(const ShootingProblem& problem, Costate lambda0, double final_time,
                     SwitchStructure structure, std::vector<double> switch_times,
                     const SearchSettings& settings, WorkCounters* counters,
                     const Deadline& deadline, Extremal* out, std::string* why);

/// All strategies from one costate guess, in order: structure-fixed Newton from the guess's
/// own structure, event-located Newton, and (settings.use_mbc) the minimizing-boundary-
/// condition method followed by structure-fixed Newton. With settings.mbc_first the
/// minimizing-boundary-condition method runs first.
bool SolveFromGuess(const ShootingProblem& problem, const Costate& lambda0, double final_time,
                    const SearchSettings& settings, WorkCounters* counters,
                    const Deadline& deadline, Extremal* out, std::string* why);

/// Continuation from a solved extremal of problem_at(0) to problem_at(1): adaptive steps in
/// the path parameter s, a secant predictor in scaled unknowns (costates of the angles times
/// t_f, switching times as fractions of t_f, t_f / sqrt(turn)), a structure-fixed corrector
/// with structure repair at each step.
bool Continue(const std::function<ShootingProblem(double)>& problem_at,
              const std::function<double(double)>& turn_at, const Extremal& start,
              const SearchSettings& settings, WorkCounters* counters, const Deadline& deadline,
              Extremal* out, std::string* why);

/// Re-solves the extremal's structured system at settings.final_tolerance to
/// settings.polish_residual (with structure repair). False if that fails.
bool Polish(const ShootingProblem& problem, const SearchSettings& settings,
            WorkCounters* counters, const Deadline& deadline, Extremal* extremal, std::string* why);

/// Warm start: solves directly at the final tolerance from a neighbour's extremal
/// (predicted for this problem), starting Broyden from the neighbour's Jacobian when the
/// structure is the same.
bool SolveWarm(const ShootingProblem& problem, const Extremal& guess, const SearchSettings& settings,
               WorkCounters* counters, const Deadline& deadline, Extremal* out, std::string* why);

/// The scaled unknowns used for prediction (see Continue) and back.
Eigen::VectorXd ScaleExtremal(core::Model model, const Extremal& e, double turn);
Extremal UnscaleExtremal(core::Model model, const Eigen::VectorXd& v, const SwitchStructure& s,
                         double turn);

}  // namespace retarget::planner::detail
