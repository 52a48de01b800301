// planner::Solve and the Planner: validation, then the pipeline of pipeline.hpp (SolveWith
// below calls each stage in order); the public enums, options and reports.
#include "retarget/planner/planner.hpp"
#include "retarget/planner/switching_time_optimizer.hpp"

#include "from_switching_times.hpp"
#include "momentum_bound.hpp"
#include "pipeline.hpp"
#include "stop.hpp"
#include "warm_start_cache.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iomanip>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>

namespace retarget::planner {
namespace {

using core::Model;
using detail::AtRest;
using detail::CacheEntry;
using detail::ClosedFormExtremal;
using detail::ColdSearch;
using detail::Deadline;
using detail::Extremal;
using detail::FillSummary;
using detail::Frame;
using detail::kPi;
using detail::MakeFrame;
using detail::OneAxisCandidates;
using detail::WarmCandidates;
using detail::Num;
using detail::SearchSettings;
using detail::ShootingProblem;
using detail::TailGuess;
using detail::Verified;
using detail::Verify;
using detail::VerifyAtMomentumBound;
using detail::WorkCounters;

// ------------------------------------------------------------------------------------------
SearchSettings SettingsFrom(const PlannerOptions& o) {
  SearchSettings s;
  s.search_tolerance = o.search_integration_tolerance;
  s.final_tolerance = o.integration_tolerance;
  s.polish_residual = std::max(std::min(1e-2 * o.boundary_tolerance, 1e-11),
                               50.0 * o.integration_tolerance);
  s.polish_acceptable = 0.1 * o.boundary_tolerance;
  s.max_switches = o.max_switches;
  s.max_newton_iterations = o.max_newton_iterations;
  s.max_mbc_iterations = o.max_mbc_iterations;
  s.use_mbc = o.use_minimizing_boundary_condition;
  s.mbc_first = o.minimizing_boundary_condition_first;
  return s;
}

}  // namespace

// ------------------------------------------------------------------------------------------

std::string_view PlanStatusName(PlanStatus status) {
  switch (status) {
    case PlanStatus::kOptimal: return "optimal";
    case PlanStatus::kInvalidProblem: return "invalid_problem";
    case PlanStatus::kNotConverged: return "not_converged";
    case PlanStatus::kConditionsViolated: return "conditions_violated";
    case PlanStatus::kSingularArc: return "singular_arc";
    case PlanStatus::kTimeLimit: return "time_limit";
    case PlanStatus::kFeasible: return "feasible";
  }
  return "unknown";
}

double BoundaryResiduals::MaxAbs() const {
  return std::max({std::abs(final_rate_1), std::abs(final_rate_2), std::abs(pointing),
                   std::abs(transversality), std::abs(hamiltonian_final)});
}

bool PlanningProblem::IsValid(std::string* error) const {
  auto fail = [&](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  const Model m = vehicle.model;
  if (m != Model::A && m != Model::B && m != Model::C && m != Model::D) {
    return fail("unknown model (enum value " + std::to_string(static_cast<int>(m)) +
                "; expected A, B, C or D)");
  }
  try {
    vehicle.Validate();
  } catch (const std::exception& e) {
    return fail(std::string("vehicle: ") + e.what());
  }
  const char* names[] = {"x1 (theta1)", "x2 (theta1 rate)", "x3 (theta2)", "x4 (theta2 rate)"};
  for (int i = 0; i < 4; ++i) {
    if (!std::isfinite(initial_state(i))) {
      return fail(std::string("initial state ") + names[i] + " is not finite: " +
                  Num(initial_state(i)));
    }
  }
  if (manoeuvre != core::Manoeuvre::kPoint && manoeuvre != core::Manoeuvre::kStop) {
    return fail("unknown manoeuvre (enum value " + std::to_string(static_cast<int>(manoeuvre)) +
                "; expected point or stop)");
  }
  if (manoeuvre == core::Manoeuvre::kPoint) {
    try {
      target.Validate();
    } catch (const std::exception& e) {
      return fail(std::string("target: ") + e.what());
    }
  }
  const int locked = core::LockedRateIndex(m);
  if (locked >= 0 && initial_state(locked) != 0.0) {
    const int joint = core::LockedJoint(m);
    return fail("model " + std::string(core::ModelName(m)) + " locks the " + (joint == 2 ? "elbow" : "shoulder") +
                ": initial x" + std::to_string(locked + 1) + " (theta" + std::to_string(joint) +
                " rate) must be 0, got " + Num(initial_state(locked)));
  }
  return true;
}

bool PlannerOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  auto in = [](double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; };
  if (!in(integration_tolerance, 1e-14, 1e-6)) {
    return fail("integration_tolerance must be in [1e-14, 1e-6], got " + Num(integration_tolerance));
  }
  if (!in(search_integration_tolerance, 1e-13, 1e-5)) {
    return fail("search_integration_tolerance must be in [1e-13, 1e-5], got " +
                Num(search_integration_tolerance));
  }
  if (max_switches < 1 || max_switches > 1000) {
    return fail("max_switches must be in [1, 1000], got " + std::to_string(max_switches));
  }
  if (!in(boundary_tolerance, 1e-14, 1e-2)) {
    return fail("boundary_tolerance must be in [1e-14, 1e-2], got " + Num(boundary_tolerance));
  }
  if (!(boundary_tolerance >= 10.0 * integration_tolerance)) {
    return fail("boundary_tolerance (" + Num(boundary_tolerance) +
                ") must be at least 10 times integration_tolerance (" +
                Num(integration_tolerance) + ")");
  }
  if (!in(hamiltonian_tolerance, 1e-14, 1e-2)) {
    return fail("hamiltonian_tolerance must be in [1e-14, 1e-2], got " + Num(hamiltonian_tolerance));
  }
  if (!in(switching_sign_tolerance, 0.0, 1e-2)) {
    return fail("switching_sign_tolerance must be in [0, 1e-2], got " +
                Num(switching_sign_tolerance));
  }
  if (!in(singular_arc_tolerance, 0.0, 1e-1)) {
    return fail("singular_arc_tolerance must be in [0, 0.1], got " + Num(singular_arc_tolerance));
  }
  if (!in(singular_arc_min_duration, 0.0, 1.0)) {
    return fail("singular_arc_min_duration must be in [0, 1], got " +
                Num(singular_arc_min_duration));
  }
  if (max_mbc_iterations < 1 || max_mbc_iterations > 100000) {
    return fail("max_mbc_iterations must be in [1, 100000], got " +
                std::to_string(max_mbc_iterations));
  }
  if (max_newton_iterations < 1 || max_newton_iterations > 10000) {
    return fail("max_newton_iterations must be in [1, 10000], got " +
                std::to_string(max_newton_iterations));
  }
  if (std::isnan(max_solve_time_ms)) return fail("max_solve_time_ms is NaN");
  if (!in(warm_start_max_angle_rad, 0.0, 2.0 * kPi)) {
    return fail("warm_start_max_angle_rad must be in [0, 2 pi], got " +
                Num(warm_start_max_angle_rad));
  }
  if (!in(warm_start_max_vehicle_difference, 0.0, 1.0)) {
    return fail("warm_start_max_vehicle_difference must be in [0, 1], got " + Num(warm_start_max_vehicle_difference));
  }
  // Not tied to boundary_tolerance (a config may tighten that alone): a merge that spoils a
  // plan is caught by the verification of the merged schedule (planner.hpp).
  if (!in(min_segment_duration, 1e-15, 1e-6)) {
    return fail("min_segment_duration must be in [1e-15, 1e-6], got " + Num(min_segment_duration));
  }
  if (trajectory_samples < 0 || trajectory_samples > 1000000) {
    return fail("trajectory_samples must be in [0, 1e6], got " + std::to_string(trajectory_samples));
  }
  return true;
}

bool MergeShortArcs(double min_duration, double final_time, double* u1_initial,
                    double* u2_initial, std::vector<double>* u1_switch_times,
                    std::vector<double>* u2_switch_times) {
  struct Boundary {
    double time;
    int flips[2];  // switches of u1, u2 at this time, mod 2
  };
  std::vector<double>* lists[2] = {u1_switch_times, u2_switch_times};
  double* initial[2] = {u1_initial, u2_initial};
  std::vector<std::pair<double, int>> all;
  for (int c = 0; c < 2; ++c) {
    for (double t : *lists[c]) all.emplace_back(t, c);
  }
  std::stable_sort(all.begin(), all.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<Boundary> b;
  for (const auto& [t, c] : all) {
    if (b.empty() || b.back().time != t) b.push_back({t, {0, 0}});
    b.back().flips[c] ^= 1;
  }
  bool changed = false;
  auto drop_empty = [&]() {
    const std::size_t before = b.size();
    b.erase(std::remove_if(b.begin(), b.end(),
                           [](const Boundary& x) { return x.flips[0] == 0 && x.flips[1] == 0; }),
            b.end());
    changed = changed || b.size() != before;
  };
  drop_empty();  // exactly coincident switches of one control
  while (!b.empty()) {
    // Arc j runs from boundary j - 1 (0 for j = 0) to boundary j (t_f for j = b.size()).
    std::size_t shortest = 0;
    double shortest_length = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j <= b.size(); ++j) {
      const double from = j == 0 ? 0.0 : b[j - 1].time;
      const double to = j == b.size() ? final_time : b[j].time;
      if (to - from < shortest_length) {
        shortest_length = to - from;
        shortest = j;
      }
    }
    if (!(shortest_length < min_duration)) break;
    changed = true;
    if (shortest == 0) {  // [0, t): its switches move to 0
      for (int c = 0; c < 2; ++c) {
        if (b[0].flips[c]) *initial[c] = -*initial[c];
      }
      b.erase(b.begin());
    } else if (shortest == b.size()) {  // [t, t_f): its switches are dropped
      b.pop_back();
    } else {  // [a, z): both ends at the midpoint
      Boundary& a = b[shortest - 1];
      const Boundary& z = b[shortest];
      a.time = 0.5 * (a.time + z.time);
      for (int c = 0; c < 2; ++c) a.flips[c] ^= z.flips[c];
      b.erase(b.begin() + static_cast<std::ptrdiff_t>(shortest));
      drop_empty();
    }
  }
  if (!changed) return false;
  for (int c = 0; c < 2; ++c) {
    lists[c]->clear();
    for (const Boundary& x : b) {
      if (x.flips[c]) lists[c]->push_back(x.time);
    }
  }
  return true;
}

// ------------------------------------------------------------------------------------------
// The pointing solve as the pipeline of pipeline.hpp: validate -> frame -> (A, B: closed
// form) warm candidates -> cold candidates -> fallbacks -> select -> plausibility -> summary
// -> cache. Every candidate is verified (verify.cpp) where it is made.
PlanSummary SolveWith(const PlanningProblem& problem, const PlannerOptions& options,
                      detail::WarmStartCache* cache) {
  const Deadline deadline(options.max_solve_time_ms);
  PlanSummary summary;
  summary.model = problem.vehicle.model;
  summary.manoeuvre = problem.manoeuvre;
  summary.target_angle_rad = std::isfinite(problem.target.angle_rad)
                                 ? core::WrapAngle(problem.target.angle_rad)
                                 : problem.target.angle_rad;
  summary.target_distance = problem.target.distance;
  summary.initial_state = problem.initial_state;
  summary.analytic_check_difference = std::numeric_limits<double>::quiet_NaN();
  auto finish = [&]() {
    summary.solve_time_ms = deadline.ElapsedMs();
    return summary;
  };
  // Validate.
  std::string error;
  if (!options.IsValid(&error)) {
    summary.status = PlanStatus::kInvalidProblem;
    summary.message = "invalid options: " + error;
    return finish();
  }
  if (!problem.IsValid(&error)) {
    summary.status = PlanStatus::kInvalidProblem;
    summary.message = "invalid problem: " + error;
    return finish();
  }
  if (problem.manoeuvre == core::Manoeuvre::kStop) return detail::SolveStop(problem, options);

  // Frame.
  const Frame frame = MakeFrame(problem);
  const ShootingProblem& P = frame.canonical;
  const SearchSettings settings = SettingsFrom(options);
  const bool one_axis = core::IsOneAxis(P.vehicle.model);
  WorkCounters counters;
  std::vector<Verified> candidates;
  detail::Failure failures;
  detail::Plausibility plausibility(frame, options, deadline);
  // Number of warm candidates when cold ones were added after them (see select).
  constexpr std::size_t kNoColdFallback = std::numeric_limits<std::size_t>::max();
  std::size_t warm_count = kNoColdFallback;

  if (one_axis) {
    candidates = OneAxisCandidates(frame, options, settings, &counters, deadline, &summary.analytic_check_difference,
                                   &failures);
  } else {
    // Warm candidates.
    if (cache && options.use_warm_start) {
      detail::WarmResult warm = WarmCandidates(problem, frame, options, settings, cache, &counters, deadline, &failures);
      candidates = std::move(warm.candidates);
      summary.warm_started = warm.warm_started;
      plausibility.SetRemainingOnCachedPlan(warm.remaining_on_cached_plan);
    }
    // Cold candidates. A warm start can land on a slow extremal (seen re-planning from a
    // state just off the end of an optimal trajectory): when no warm candidate is
    // plausible, search cold as well and compare.
    bool plausible_warm = false;
    for (const Verified& v : candidates) plausible_warm = plausible_warm || plausibility.Plausible(v.extremal.final_time);
    if (!plausible_warm && !deadline.Expired()) {
      warm_count = candidates.size();
      for (Verified& v : ColdSearch(frame, options, settings, &counters, deadline, &failures)) {
        candidates.push_back(std::move(v));
      }
    }
    // Fallbacks, when no plausible extremal was found.
    bool plausible_found = false;
    double fastest = std::numeric_limits<double>::infinity();
    for (const Verified& v : candidates) {
      if (v.status != PlanStatus::kOptimal) continue;
      plausible_found = plausible_found || plausibility.Plausible(v.extremal.final_time);
      fastest = std::min(fastest, v.extremal.final_time);
    }
    // From a moving state a cold solve can land on a local extremal that is not the fastest
    // (PlannerOptions::compare_moving_solves): the structure search is the comparison.
    if (plausible_found && options.compare_moving_solves && !AtRest(P.initial_state) && !summary.warm_started &&
        !deadline.Expired()) {
      plausibility.RunStructureSearch();
      if (plausibility.SearchIsFaster(fastest)) plausible_found = false;
    }
    if (!plausible_found && !deadline.Expired() && P.vehicle.model == Model::C &&
        core::ShoulderAngularMomentum(P.vehicle.mass, P.initial_state) != 0.0) {
      plausible_found = detail::MomentumBoundCandidate(P, options, deadline, &counters, &candidates, &failures);
    }
    if (!plausible_found && !deadline.Expired()) {
      plausibility.RunStructureSearch();
      if (plausibility.Search()) {
        detail::StructureSearchCandidates(P, options, settings, *plausibility.Search(), &counters, deadline,
                                          &candidates, &failures);
      }
    }
  }
  summary.iterations = counters.iterations;
  summary.integrations = counters.integrations;

  // Select: the fastest verified candidate; otherwise the one closest to the conditions.
  int optimal_count = 0;
  Verified* best = detail::SelectBest(&candidates, &optimal_count);
  summary.candidates_compared = optimal_count;
  if (warm_count != kNoColdFallback && best) {
    // Warm and cold candidates were compared: warm only if a warm one won.
    summary.warm_started = static_cast<std::size_t>(best - candidates.data()) < warm_count;
  }
  // Plausibility.
  if (!one_axis) plausibility.Judge(best);
  // The budget as a contract: a solve that ran out of time before it had an optimal plan says
  // so, whatever its last stage made of the best candidate (kept for the report).
  if (best && deadline.Expired() &&
      (best->status == PlanStatus::kNotConverged || best->status == PlanStatus::kConditionsViolated)) {
    best->message = "time budget of " + Num(options.max_solve_time_ms, 6) + " ms exhausted before an optimal plan (best " +
                    std::string(PlanStatusName(best->status)) + ": " + best->message + ")";
    best->status = PlanStatus::kTimeLimit;
  }
  // No verified extremal is optimal, but the structure search's fastest schedule meets (11),
  // (12) (integrated afresh): it is flown rather than none, not called optimal (as for a stop).
  // singular_arc when bang-bang chatters towards a singular arc (Eq. (21)), whose intermediate
  // torque is not computed, or a search step met one; feasible otherwise (the signs (18) fail
  // and a faster schedule may exist). Seen from rest with the elbow folded past about 2.1 rad
  // (docs/PLANNER_CONVERGENCE.md, "Plans not proven minimal are flown").
  const StructureSearchSummary* search = plausibility.Search();
  if (!one_axis && !(best && best->status == PlanStatus::kOptimal) && search && search->found &&
      search->best.sign_check.computed &&
      detail::FillSummaryFromSchedule(frame, search->best, options, &summary)) {
    const bool chatters = plausibility.Chatters();
    const bool singular = chatters || (!best && failures.SingularArc());
    summary.status = singular ? PlanStatus::kSingularArc : PlanStatus::kFeasible;
    summary.method = chatters ? "switching-time structure search: bang-bang approximation of a singular arc"
                              : "switching-time structure search: fastest bang-bang schedule found";
    const std::string why =
        chatters ? "bang-bang chatters towards a singular arc: the structure search's inserted switch pairs keep "
                   "shortening t_f"
        : singular ? "a search step met a singular arc (a switching function vanishing with its rate); no extremal "
                     "verified"
                   : "no extremal verified; " + std::to_string(search->refinements) +
                         " switch pairs tried by the structure search";
    summary.message = why + "; its fastest schedule (t_f " + Num(search->best.final_time, 10) +
                      ") meets the boundary conditions while Pontryagin's signs (18) fail by " +
                      Num(search->best.sign_check.violation, 3) +
                      ": flyable, not proven minimal (a faster schedule may exist)" +
                      (best ? " (the best extremal: " + std::string(PlanStatusName(best->status)) + ": " + best->message + ")"
                            : std::string());
    return finish();
  }
  if (!best) {
    summary.status = deadline.Expired() ? PlanStatus::kTimeLimit
                     : failures.SingularArc() || plausibility.Chatters() ? PlanStatus::kSingularArc
                                                                         : PlanStatus::kNotConverged;
    summary.message = (deadline.Expired() ? "time budget of " + Num(options.max_solve_time_ms, 6) +
                                                " ms exhausted; "
                                          : std::string()) +
                      "no extremal found: " + failures.text;
    return finish();
  }
  // Summary, cache.
  FillSummary(frame, *best, options, &summary);
  if (best->status == PlanStatus::kOptimal && cache && !one_axis) {
    cache->Insert(detail::CacheEntryOf(problem, frame, best->extremal));
  }
  return finish();
}

// ------------------------------------------------------------------------------------------

Planner::Planner(PlannerOptions options) : options_(std::move(options)) {
  std::string error;
  if (!options_.IsValid(&error)) throw std::invalid_argument("PlannerOptions: " + error);
  cache_ = std::make_unique<detail::WarmStartCache>(options_.cache_capacity);
}

Planner::~Planner() = default;

PlanSummary Planner::Solve(const PlanningProblem& problem) {
  return SolveWith(problem, options_, cache_.get());
}

PlanSummary Planner::SolveCold(const PlanningProblem& problem) const {
  return SolveWith(problem, options_, nullptr);
}

std::size_t Planner::CacheSize() const { return cache_->Size(); }

void Planner::ClearCache() { cache_->Clear(); }

PlanSummary Solve(const PlanningProblem& problem, const PlannerOptions& options) {
  return SolveWith(problem, options, nullptr);
}

// ------------------------------------------------------------------------------------------

std::string PlanSummary::BriefReport() const {
  std::ostringstream out;
  out << "model " << core::ModelName(model);
  if (manoeuvre == core::Manoeuvre::kStop) {
    out << ", stop (brake to rest, angles free): ";
  } else {
    out << ", Psi " << std::setprecision(6) << target_angle_rad * 180.0 / kPi << " deg, R " << target_distance
        << ": ";
  }
  out << PlanStatusName(status);
  if (final_time > 0.0) {
    out << ", t_f " << std::setprecision(10) << final_time << ", switches u1 "
        << u1_switch_times.size() << " u2 " << u2_switch_times.size() << std::setprecision(2)
        << std::scientific << ", residual " << boundary_residual << ", max|H| "
        << hamiltonian_max_abs << std::defaultfloat;
  }
  out << std::fixed << std::setprecision(3) << ", " << solve_time_ms << " ms, " << integrations
      << " integrations" << (warm_started ? " (warm)" : "");
  return out.str();
}

std::string PlanSummary::FullReport() const {
  std::ostringstream out;
  out << BriefReport() << "\n";
  out << "  " << message << "\n";
  if (final_time > 0.0) {
    auto list = [&](const std::vector<double>& v) {
      std::ostringstream l;
      l << std::setprecision(10);
      for (std::size_t i = 0; i < v.size(); ++i) {
        l << (i ? ", " : "") << v[i] << " (" << std::setprecision(4) << 100.0 * v[i] / final_time
          << " %)" << std::setprecision(10);
      }
      return l.str();
    };
    out << std::setprecision(10);
    out << "  u1: starts " << (u1_initial > 0 ? "+1" : u1_initial < 0 ? "-1" : "0 (locked)")
        << ", switches at [" << list(u1_switch_times) << "]\n";
    out << "  u2: starts " << (u2_initial > 0 ? "+1" : u2_initial < 0 ? "-1" : "0 (locked)")
        << ", switches at [" << list(u2_switch_times) << "]\n";
    out << "  lambda(0) = [" << initial_costate.transpose() << "]\n";
    out << "  x(t_f)    = [" << predicted_final_state.transpose() << "]\n";
    out << std::scientific << std::setprecision(2);
    out << "  residuals: x2(t_f) " << residuals.final_rate_1 << ", x4(t_f) " << residuals.final_rate_2
        << ", (12) " << residuals.pointing << ", (22) " << residuals.transversality << ", H(t_f) "
        << residuals.hamiltonian_final << "\n";
    out << "  max |H| " << hamiltonian_max_abs << ", sign violation " << switching_sign_violation
        << ", pointing error " << final_pointing_error_rad << " rad, "
        << (points_at_target ? "points at the target" : "POINTS AWAY") << "\n";
    if (core::IsOneAxis(model)) {
      out << std::defaultfloat << std::setprecision(4) << "  max holding torque / limit "
          << max_holding_torque_ratio << ", numerical check |dt_f|/t_f "
          << std::scientific << std::setprecision(2) << analytic_check_difference << "\n";
    }
    out << std::defaultfloat << "  " << iterations << " iterations, " << candidates_compared
        << " verified candidate(s) compared; method: " << method << "\n";
  }
  return out.str();
}

}  // namespace retarget::planner
