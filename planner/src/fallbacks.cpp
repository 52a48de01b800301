// The fallback stages of the pointing solve (pipeline.hpp): the momentum bound of model C and
// the structure search's schedules as guesses.
#include "pipeline.hpp"

#include "from_switching_times.hpp"
#include "momentum_bound.hpp"

#include <algorithm>
#include <limits>
#include <utility>

namespace retarget::planner::detail {

bool MomentumBoundCandidate(const ShootingProblem& P, const PlannerOptions& o, const Deadline& deadline,
                            WorkCounters* counters, std::vector<Verified>* candidates, Failure* failures) {
  BangBangSchedule at_bound;
  std::string why;
  const double remaining = o.max_solve_time_ms > 0.0 ? std::max(o.max_solve_time_ms - deadline.ElapsedMs(), 1e-3)
                                                     : std::numeric_limits<double>::infinity();
  if (!SearchPointingAtMomentumBound(P.vehicle, P.initial_state, P.target, o.integration_tolerance, remaining,
                                     &at_bound, &counters->integrations, &why)) {
    failures->Add(FailureKind::kNumerical, why);
    return false;
  }
  Verified v = VerifyAtMomentumBound(P, at_bound, o);
  const bool optimal = v.status == PlanStatus::kOptimal;
  if (!optimal) failures->Add(FailureKind::kNumerical, v.message);
  candidates->push_back(std::move(v));
  return optimal;
}

void StructureSearchCandidates(const ShootingProblem& P, const PlannerOptions& o, const SearchSettings& settings,
                               const StructureSearchSummary& search, WorkCounters* counters, const Deadline& deadline,
                               std::vector<Verified>* candidates, Failure* failures) {
  constexpr int kStructureSearchGuesses = 4;
  for (const Guess& g : GuessesFromStructureSearch(P.vehicle, P.initial_state, P.target, search, kStructureSearchGuesses)) {
    if (deadline.Expired()) break;
    Extremal e;
    Failure why;
    if (SolveFromStructuredGuess(P, g, settings, counters, deadline, &e, &why) &&
        Polish(P, settings, counters, deadline, &e, &why)) {
      e.origin = "structure search (switching-time optimisation) + " + e.origin;
      Verified v = Verify(P, e, o);
      const bool done = v.status == PlanStatus::kOptimal;
      candidates->push_back(std::move(v));
      if (done) break;  // fastest first: the next ones are slower
    } else {
      failures->Add("from the structure search's schedule: ", why);
    }
  }
}

}  // namespace retarget::planner::detail
