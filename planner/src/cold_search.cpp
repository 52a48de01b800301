// The cold search of the pointing problem (pipeline.hpp).
#include "pipeline.hpp"

#include "turn_bound.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace retarget::planner::detail {

using core::Model;

namespace {

// Every extremal of the other turn direction turns link 2 by at least 2 pi - turn - delta,
// where delta = 2 asin(1/R) bounds how far the bearing of the target can move as the elbow
// moves (frame.hpp's turn is the bearing from the starting elbow). When the energy bound of
// such a turn (turn_bound.hpp) is slower than a verified extremal already found, that
// direction cannot hold the minimum: its search is skipped, which is exact, not a heuristic.
bool OtherWayCannotWin(const Frame& frame, const std::vector<Verified>& found) {
  double best = std::numeric_limits<double>::infinity();
  for (const Verified& v : found) {
    if (v.status == PlanStatus::kOptimal) best = std::min(best, v.extremal.final_time);
  }
  if (!std::isfinite(best)) return false;
  const ShootingProblem& P = frame.canonical;
  const double delta = 2.0 * std::asin(std::min(1.0, P.target.InverseDistance()));
  const double other_turn = 2.0 * kPi - std::abs(frame.turn) - delta;
  return other_turn > 0.0 && TurnLowerBound(P.vehicle, P.initial_state, other_turn) > best;
}

}  // namespace

std::vector<Verified> ColdSearch(const Frame& frame, const PlannerOptions& o,
                                 const SearchSettings& settings, WorkCounters* counters,
                                 const Deadline& deadline, Failure* failures) {
  std::vector<Verified> found;
  const ShootingProblem& P = frame.canonical;
  const bool at_rest = AtRest(P.initial_state);
  std::vector<double> turns{frame.turn};
  if (o.search_all_candidates && (std::abs(frame.turn) > 150.0 * kPi / 180.0 || !at_rest)) {
    turns.push_back(frame.turn - std::copysign(2.0 * kPi, frame.turn));  // the other way round
  }
  auto accept = [&](Extremal e) {
    Failure why;
    if (!detail::Polish(P, settings, counters, deadline, &e, &why)) {
      failures->Add("polish: ", why);
      return false;
    }
    found.push_back(Verify(P, e, o));
    return true;
  };
  // Solves problem_at(0) directly (rest, small turn) for continuation starts.
  auto direct = [&](const ShootingProblem& problem, double turn, Extremal* e, Failure* why) {
    Costate l0;
    double tf;
    detail::LinearGuess(problem, turn, &l0, &tf);
    return detail::SolveFromGuess(problem, l0, tf, settings, counters, deadline, e, why);
  };

  const bool two_axis = P.vehicle.model == Model::C || P.vehicle.model == Model::D;
  for (double turn : turns) {
    if (deadline.Expired()) break;
    if (two_axis && turn != turns.front() && OtherWayCannotWin(frame, found)) break;
    Extremal e;
    Failure why;
    // Models C and D: the extremals of the linearised problem, each with its own structure
    // (from rest one; with initial rates possibly two sign patterns, both tried).
    bool solved_here = false;
    // (With minimizing_boundary_condition_first the paper's method runs first instead.)
    if (two_axis && !o.minimizing_boundary_condition_first) {
      for (const detail::Guess& linear : detail::LinearExtremalGuesses(P, turn)) {
        // From rest the linearised extremal alone; with initial rates also its variants
        // with a short extra first arc.
        const std::vector<detail::Guess> variants =
            at_rest ? std::vector<detail::Guess>{linear}
                    : detail::StructureVariants(linear, P.vehicle.model);
        for (const detail::Guess& g : variants) {
          if (deadline.Expired()) break;
          Failure reason;
          if (detail::SolveFromStructuredGuess(P, g, settings, counters, deadline, &e, &reason)) {
            solved_here = accept(e) || solved_here;
          } else {
            failures->Add("linearised extremal: ", reason);
          }
        }
        if (at_rest && solved_here) break;
      }
    }
    if (solved_here) continue;
    if (direct(P, turn, &e, &why)) {
      accept(e);
      continue;
    }
    failures->Add("turn " + Num(turn * 180.0 / kPi, 4) + " deg from the linear guess: ", why);
    if (why.SingularArc() || deadline.Expired()) continue;

    // Continuation from rest and a small turn.
    ShootingProblem rest = P;
    rest.initial_state(1) = 0.0;
    rest.initial_state(3) = 0.0;
    const double small = std::copysign(std::min(std::abs(turn), 20.0 * kPi / 180.0), turn);
    auto rest_at = [&](double s) {
      ShootingProblem q = rest;
      q.target.angle_rad = P.target.angle_rad + (small - turn) * (1.0 - s);
      return q;
    };
    auto turn_at = [&](double s) { return small + s * (turn - small); };
    Extremal start;
    Failure start_why;
    if (!direct(rest_at(0.0), small, &start, &start_why)) {
      failures->Add("continuation start: ", start_why);
      continue;
    }
    start.origin = "small-turn start";
    Extremal rest_solution;
    if (std::abs(small - turn) > 0.0) {
      if (!detail::Continue(rest_at, turn_at, start, settings, counters, deadline, &rest_solution,
                            &why)) {
        failures->Add("continuation in Psi: ", why);
        continue;
      }
    } else {
      rest_solution = start;
    }
    if (at_rest) {
      accept(rest_solution);
      continue;
    }
    // Homotopy in the initial rates, from rest to the given state.
    auto moving_at = [&](double s) {
      ShootingProblem q = P;
      q.initial_state(1) = s * P.initial_state(1);
      q.initial_state(3) = s * P.initial_state(3);
      return q;
    };
    auto constant_turn = [&](double) { return turn; };
    if (detail::Continue(moving_at, constant_turn, rest_solution, settings, counters, deadline, &e,
                         &why)) {
      accept(e);
    } else {
      failures->Add("continuation in the initial rates: ", why);
    }
  }
  return found;
}

}  // namespace retarget::planner::detail
