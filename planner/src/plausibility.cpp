// Plausibility of a minimum (pipeline.hpp).
#include "pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <exception>

namespace retarget::planner::detail {

using core::Model;

namespace {

// An answer slower than this many times the linearised minimum time is put to the structure
// search; the largest ratio over the paper's sweep and random targets is about 1.5.
constexpr double kSlowFactor = 3.0;
// The search is faster than an answer when it beats it by more than this, relative.
constexpr double kFaster = 1e-6;

}  // namespace

Plausibility::Plausibility(const Frame& frame, const PlannerOptions& options, const Deadline& deadline)
    : frame_(frame), options_(options), deadline_(deadline) {}

double Plausibility::Estimate() {
  if (!std::isfinite(estimate_)) {
    for (const Guess& g : LinearExtremalGuesses(frame_.canonical, frame_.turn)) estimate_ = std::min(estimate_, g.final_time);
    if (std::isfinite(remaining_on_cached_plan_)) estimate_ = std::min(estimate_, remaining_on_cached_plan_);
  }
  return estimate_;
}

void Plausibility::RunStructureSearch() {
  if (search_best_) return;
  search_best_ = std::numeric_limits<double>::infinity();
  StructureSearchOptions check;
  if (options_.max_solve_time_ms > 0.0) {
    check.max_solve_time_ms = std::max(options_.max_solve_time_ms - deadline_.ElapsedMs(), 1e-3);
  }
  const ShootingProblem& P = frame_.canonical;
  try {
    search_ = SearchSwitchingStructures(P.vehicle, P.initial_state, P.target, check);
    if (search_->found) search_best_ = search_->best.final_time;
    cut_short_ = search_->timed_out;
  } catch (const std::exception& e) {
    // Fails closed: an answer the check could not judge is not called optimal.
    note_ = std::string("; switching-time check failed: ") + e.what();
    cut_short_ = true;
  }
}

bool Plausibility::SearchIsFaster(double final_time) const {
  return search_best_ && *search_best_ < final_time * (1.0 - kFaster);
}

bool Plausibility::Plausible(double final_time) {
  const Model model = frame_.canonical.vehicle.model;
  if (!(model == Model::C || model == Model::D)) return true;
  if (!(final_time > kSlowFactor * Estimate()) && !SearchIsFaster(final_time)) return true;
  RunStructureSearch();
  return !cut_short_ && !SearchIsFaster(final_time);
}

bool Plausibility::Chatters() const {
  if (!search_ || !search_->found || !search_->best.sign_check.computed) return false;
  const BangBangStructure b = search_->best.effective_structure;
  return (b.u1.switch_count > 3 || b.u2.switch_count > 2) &&
         search_->best.sign_check.violation > options_.switching_sign_tolerance;
}

void Plausibility::Judge(Verified* best) {
  if (!best || best->status != PlanStatus::kOptimal) return;
  const double tf = best->extremal.final_time;
  if (Plausible(tf)) return;
  if (cut_short_ && !SearchIsFaster(tf)) {
    best->status = deadline_.Expired() ? PlanStatus::kTimeLimit : PlanStatus::kConditionsViolated;
    best->message = "t_f " + Num(tf, 6) + " is " + Num(tf / Estimate(), 3) +
                    " times the linearised estimate and its check by the switching-time optimisation " +
                    (deadline_.Expired() ? "ran out of the time budget of " + Num(options_.max_solve_time_ms, 6) + " ms"
                                         : std::string("could not finish")) +
                    note_ + ": not returned as optimal";
  } else if (Chatters()) {
    best->status = PlanStatus::kSingularArc;
    best->message = "the structure search's inserted switch pairs keep shortening t_f (to " + Num(*search_best_, 8) +
                    ", the fastest verified bang-bang extremal takes " + Num(tf, 8) +
                    ") while the signs (18) still fail by " + Num(search_->best.sign_check.violation, 3) +
                    ": bang-bang chatters towards a singular arc, and no bang-bang plan is minimal";
  } else {
    best->status = PlanStatus::kNotConverged;
    best->message = "only a slow extremal was found (t_f " + Num(tf, 6) + ", " + Num(tf / Estimate(), 3) +
                    " times the linearised estimate " + Num(Estimate(), 6) +
                    "; the switching-time optimisation reaches " +
                    (search_best_ && std::isfinite(*search_best_) ? Num(*search_best_, 6) : std::string("no solution")) +
                    note_ + "): a faster one exists and was missed, so this is not returned as optimal";
  }
}

}  // namespace retarget::planner::detail
