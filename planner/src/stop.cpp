// Brake to rest: see stop.hpp for the method.
#include "stop.hpp"

#include "from_switching_times.hpp"
#include "momentum_bound.hpp"

#include "retarget/planner/extremal.hpp"
#include "retarget/planner/switching_time_optimizer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace retarget::planner::detail {
namespace {

using core::Model;

// The costate extremal integrated from the recovered lambda(0) must put each switch within
// this fraction of t_f of the schedule's, and end with both rates within this fraction of the
// initial rates' size. lambda(0) carries the search's round-off (the transition matrices at
// 1e-12) through an unstable costate system, so these are looser than the schedule's own
// residuals, which are re-integrated from the schedule itself.
constexpr double kExtremalAgreement = 1e-6;

std::string Sci(double v) {
  std::ostringstream out;
  out.setf(std::ios::scientific);
  out.precision(2);
  out << v;
  return out.str();
}

double Milliseconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

// Closed form for the one-axis models: the driven joint at full torque against its rate.
BangBangSchedule OneAxisStop(const core::Vehicle& v, const core::State& x) {
  BangBangSchedule s;
  if (v.model == Model::A) {
    const double inertia = v.mass.I3 + v.mass.I2 + 2.0 * v.mass.I4 * std::cos(x(2));
    s.final_time = inertia * std::abs(x(1)) / v.torque_limit_1;
    s.u1.initial_sign = x(1) > 0.0 ? -1 : +1;
  } else {
    s.final_time = v.mass.I2 * std::abs(x(3)) / v.torque_limit_2;
    s.u2.initial_sign = x(3) > 0.0 ? -1 : +1;
  }
  return s;
}

}  // namespace

PlanSummary SolveStop(const PlanningProblem& problem, const PlannerOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const core::Vehicle& v = problem.vehicle;
  const core::State& x0 = problem.initial_state;
  PlanSummary out;
  out.model = v.model;
  out.manoeuvre = core::Manoeuvre::kStop;
  // The target plays no part; a valid one is reported as given, any other as (0, infinity).
  bool valid_target = true;
  try {
    problem.target.Validate();
  } catch (const std::invalid_argument&) {
    valid_target = false;
  }
  out.target_angle_rad = valid_target ? core::WrapAngle(problem.target.angle_rad) : 0.0;
  out.target_distance = valid_target ? problem.target.distance : std::numeric_limits<double>::infinity();
  out.initial_state = x0;
  out.analytic_check_difference = std::numeric_limits<double>::quiet_NaN();
  out.points_at_target = true;  // nothing to point at
  auto finish = [&](PlanStatus status, const std::string& message) {
    out.status = status;
    out.message = message;
    out.solve_time_ms = Milliseconds(start);
    return out;
  };

  // 1. At rest already.
  if (std::abs(x0(1)) <= options.boundary_tolerance && std::abs(x0(3)) <= options.boundary_tolerance) {
    out.final_time = 0.0;
    out.predicted_final_state = x0;
    out.residuals.final_rate_1 = x0(1);
    out.residuals.final_rate_2 = x0(3);
    out.boundary_residual = out.residuals.MaxAbs();
    out.method = "at rest";
    return finish(PlanStatus::kOptimal, "already at rest: no torque needed");
  }

  // 2. A candidate schedule.
  SwitchingTimeProblem sto;
  sto.vehicle = v;
  sto.initial_state = x0;
  sto.manoeuvre = core::Manoeuvre::kStop;
  BangBangSchedule schedule;
  bool timed_out = false;
  bool refined = false;  // the search inserted switch pairs after a failed sign check and gained
  if (core::IsOneAxis(v.model)) {
    schedule = OneAxisStop(v, x0);
    out.method = "closed form (one-axis stop)";
  } else {
    // The search in stages, each cheaper than the next and each ending the search when its
    // answer is proven enough:
    //   1. model C: u1 = -sign(p1) throughout, u2 with one or two switches. A schedule that
    //      meets the momentum bound is minimal (most of model C's stops from random states);
    //   2. each control with at most one switch (12 structures, 2 starts), pairs inserted where
    //      (18) fails: kept when its signs satisfy (18);
    //   3. otherwise every structure of DefaultStructures(kStop), 3 starts.
    // Stage 2 finds what stage 3 finds on every case of Stop.TheStagedSearchFindsWhatTheExhaustiveOneFinds.
    StructureSearchSummary found;
    int integrations = 0, solves = 0;
    auto stage = [&](StructureSearchOptions search) {
      search.solver.integration_tolerance = options.integration_tolerance;
      search.sign_violation_tolerance = std::min(search.sign_violation_tolerance, options.switching_sign_tolerance);
      if (options.max_solve_time_ms > 0.0) {
        search.max_solve_time_ms = std::max(options.max_solve_time_ms - Milliseconds(start), 1e-3);
      }
      found = SearchStopStructures(v, x0, search);
      integrations += found.integrations;
      solves += found.solves;
      timed_out = timed_out || found.timed_out;
    };
    auto structures = [](std::initializer_list<int> u1_counts, std::initializer_list<int> u2_counts,
                         std::initializer_list<int> u1_signs) {
      std::vector<BangBangStructure> list;
      for (int sign1 : u1_signs) {
        for (int sign2 : {-1, +1}) {
          for (int n1 : u1_counts) {
            for (int n2 : u2_counts) {
              if (n1 == 0 && n2 == 0) continue;
              BangBangStructure b;
              b.u1 = {sign1, n1};
              b.u2 = {sign2, n2};
              list.push_back(b);
            }
          }
        }
      }
      return list;
    };
    try {
      const double p1 = core::ShoulderAngularMomentum(v.mass, x0);
      bool done = false;
      if (v.model == Model::C && p1 != 0.0) {
        StructureSearchOptions at_bound;
        at_bound.structures = structures({0}, {1, 2}, {p1 > 0.0 ? -1 : +1});
        at_bound.starts_per_structure = 3;
        at_bound.max_refinements = 0;
        stage(at_bound);
        done = found.found && found.best.final_time <= MomentumLowerBound(v, x0) * (1.0 + kMomentumBoundMatch);
      }
      if (!done && !timed_out) {
        StructureSearchOptions simple;
        simple.structures = structures({0, 1}, {0, 1}, {-1, +1});
        stage(simple);
        done = found.found && found.best.sign_check.computed &&
               found.best.sign_check.violation <= options.switching_sign_tolerance;
      }
      if (!done && !timed_out) {
        StructureSearchOptions every;
        every.starts_per_structure = 3;
        stage(every);
      }
      found.integrations = integrations;
      found.solves = solves;
    } catch (const std::exception& e) {
      return finish(PlanStatus::kNotConverged, std::string("stop: structure search failed: ") + e.what());
    }
    out.integrations += found.integrations;
    out.iterations += found.solves;
    out.candidates_compared = static_cast<int>(found.candidates.size());
    if (!found.found) {
      return finish(timed_out ? PlanStatus::kTimeLimit : PlanStatus::kNotConverged,
                    timed_out ? "stop: time budget spent before any structure converged"
                              : "stop: no bang-bang structure brought both rates to zero");
    }
    schedule = found.best.schedule;
    const BangBangStructure b = found.best.effective_structure;
    refined = b.u1.switch_count > 2 || b.u2.switch_count > 2;  // more than DefaultStructures has
    out.method = "switching-time structure search (stop)";
  }
  double u1_initial = schedule.u1.initial_sign, u2_initial = schedule.u2.initial_sign;
  MergeShortArcs(options.min_segment_duration, schedule.final_time, &u1_initial, &u2_initial,
                 &schedule.u1.switch_times, &schedule.u2.switch_times);
  schedule.u1.initial_sign = u1_initial > 0.0 ? +1 : -1;
  schedule.u2.initial_sign = u2_initial > 0.0 ? +1 : -1;
  sto.structure = schedule.Structure();

  out.final_time = schedule.final_time;
  out.u1_initial = core::DrivesControl(v.model, 0) ? schedule.u1.initial_sign : 0.0;
  out.u2_initial = core::DrivesControl(v.model, 1) ? schedule.u2.initial_sign : 0.0;
  if (core::DrivesControl(v.model, 0)) out.u1_switch_times = schedule.u1.switch_times;
  if (core::DrivesControl(v.model, 1)) out.u2_switch_times = schedule.u2.switch_times;
  out.segments = SegmentsOf(schedule, v.model);

  // The schedule's own residuals, re-integrated.
  try {
    out.predicted_final_state = PropagateBangBang(v, x0, schedule, options.integration_tolerance);
  } catch (const std::exception& e) {
    return finish(PlanStatus::kNotConverged, std::string("stop: propagation of the schedule failed: ") + e.what());
  }
  ++out.integrations;
  out.residuals.final_rate_1 = core::DrivesControl(v.model, 0) ? out.predicted_final_state(1) : 0.0;
  out.residuals.final_rate_2 = core::DrivesControl(v.model, 1) ? out.predicted_final_state(3) : 0.0;

  // A schedule that meets the momentum bound is minimal whatever the costates
  // say: the shoulder torque is then at its limit throughout and the elbow's control is not
  // unique (any profile that also stops the elbow in that time is as fast), so its switching
  // function vanishes (a singular arc of u2 in Pontryagin's terms) and is not checked.
  const double bound = MomentumLowerBound(v, x0);
  const bool meets_bound = v.model == Model::C && schedule.final_time <= bound * (1.0 + kMomentumBoundMatch);
  if (std::max(std::abs(out.residuals.final_rate_1), std::abs(out.residuals.final_rate_2)) <=
          options.boundary_tolerance &&
      meets_bound) {
    out.boundary_residual = out.residuals.MaxAbs();
    out.method += ", minimal by the shoulder-momentum bound";
    out.at_momentum_bound = true;
    if (timed_out) out.method += " (search cut by the time budget)";
    return finish(PlanStatus::kOptimal, "stop: rates to zero in |p1(0)|/T1 = " + Sci(bound) +
                                            ", the shoulder-momentum lower bound: minimal");
  }
  // 3. Verification by the costate equations.
  SwitchingSignCheck signs;
  try {
    signs = CheckSwitchingSigns(sto, schedule, 1024, options.integration_tolerance);
  } catch (const std::exception& e) {
    return finish(PlanStatus::kNotConverged, std::string("stop: sign check failed: ") + e.what());
  }
  out.switching_sign_violation = std::max(0.0, signs.violation);
  out.initial_costate = signs.initial_costate;
  ExtremalIntegrationOptions xo;
  xo.tolerance = options.integration_tolerance;
  xo.max_switches = options.max_switches;
  xo.keep_dense_output = options.trajectory_samples > 0;
  const ExtremalTrajectory extremal = IntegrateExtremal(v, x0, signs.initial_costate, schedule.final_time, xo);
  ++out.integrations;
  if (!extremal.ok) {
    return finish(PlanStatus::kConditionsViolated, "stop: the costate extremal from the recovered lambda(0) failed: " +
                                                       extremal.failure);
  }
  out.final_costate = extremal.final_costate;
  out.hamiltonian_max_abs = extremal.hamiltonian_max_abs;
  out.residuals.transversality = extremal.final_costate(2);  // lambda3(t_f): theta2 is free
  out.residuals.hamiltonian_final =
      Hamiltonian(v, extremal.final_state, extremal.final_costate, extremal.final_control);
  out.boundary_residual = out.residuals.MaxAbs();
  out.points_at_target = true;

  // Trajectory samples from the extremal.
  if (options.trajectory_samples > 0 && !extremal.pieces.empty()) {
    std::vector<double> times;
    const int n = options.trajectory_samples;
    for (int i = 0; i < n; ++i) times.push_back(n == 1 ? 0.0 : schedule.final_time * i / (n - 1));
    for (const SwitchEvent& e : extremal.switches) times.push_back(e.time);
    std::sort(times.begin(), times.end());
    for (double t : times) {
      core::Control u;
      const Eigen::Matrix<double, 8, 1> z = EvaluatePieces(extremal.pieces, t, &u);
      TrajectorySample sample;
      sample.time = t;
      sample.state = z.head<4>();
      sample.costate = z.tail<4>();
      sample.control = u;
      sample.switching = SwitchingFunctions(v, sample.state, sample.costate);
      sample.switching_rate = SwitchingFunctionDerivatives(v, sample.state, sample.costate, u);
      sample.hamiltonian = Hamiltonian(v, sample.state, sample.costate, u);
      out.trajectory.push_back(sample);
    }
  }

  // The verdict.
  const double tf = schedule.final_time;
  std::vector<double> extremal_u1, extremal_u2;
  for (const SwitchEvent& e : extremal.switches) (e.control == 0 ? extremal_u1 : extremal_u2).push_back(e.time);
  auto same_switches = [&](const std::vector<double>& a, const std::vector<double>& b) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!(std::abs(a[i] - b[i]) <= kExtremalAgreement * tf)) return false;
    }
    return true;
  };
  const double rate_scale = std::max({1.0, std::abs(x0(1)), std::abs(x0(3))});
  const double extremal_rate = std::max(std::abs(extremal.final_state(1)), std::abs(extremal.final_state(3)));
  const core::Control first = extremal.initial_control;
  const bool same_first = (!core::DrivesControl(v.model, 0) || first(0) == schedule.u1.initial_sign) &&
                          (!core::DrivesControl(v.model, 1) || first(1) == schedule.u2.initial_sign);
  if (std::max(std::abs(out.residuals.final_rate_1), std::abs(out.residuals.final_rate_2)) >
      options.boundary_tolerance) {
    return finish(PlanStatus::kNotConverged, "stop: the schedule ends with rates " +
                                                 Sci(out.residuals.final_rate_1) + ", " +
                                                 Sci(out.residuals.final_rate_2) + " (tolerance " +
                                                 Sci(options.boundary_tolerance) + ")");
  }
  if (out.switching_sign_violation > options.switching_sign_tolerance && refined) {
    // Each switch pair the search inserted shortened t_f a little and the signs still
    // disagree: bang-bang chattering towards a singular arc (Eq. (21)), whose intermediate
    // torque this planner does not fly. The schedule still stops the vehicle.
    return finish(PlanStatus::kSingularArc,
                  "stop: the switch pairs inserted keep shortening t_f and (18) still fails by " +
                      Sci(out.switching_sign_violation) +
                      ": bang-bang chatters towards a singular arc; the schedule stops the vehicle but is not "
                      "minimal");
  }
  if (out.switching_sign_violation > options.switching_sign_tolerance) {
    return finish(PlanStatus::kConditionsViolated,
                  "stop: the controls disagree with the switching functions (18) by " +
                      Sci(out.switching_sign_violation) + ": a faster schedule exists");
  }
  if (!same_first || !same_switches(extremal_u1, schedule.u1.switch_times) ||
      !same_switches(extremal_u2, schedule.u2.switch_times)) {
    return finish(PlanStatus::kConditionsViolated,
                  "stop: the costate extremal switches " + std::to_string(extremal_u1.size()) + "+" +
                      std::to_string(extremal_u2.size()) + " times, the schedule " +
                      std::to_string(schedule.u1.switch_times.size()) + "+" +
                      std::to_string(schedule.u2.switch_times.size()) + " (or not at the same times)");
  }
  if (!(extremal_rate <= kExtremalAgreement * rate_scale) ||
      !(std::abs(out.residuals.transversality) <= kExtremalAgreement * std::max(1.0, out.final_costate.norm())) ||
      !(out.hamiltonian_max_abs <= options.hamiltonian_tolerance * 10.0)) {
    return finish(PlanStatus::kConditionsViolated,
                  "stop: the costate extremal ends with rate " + Sci(extremal_rate) + ", lambda3 " +
                      Sci(out.residuals.transversality) + ", max |H| " + Sci(out.hamiltonian_max_abs));
  }
  if (timed_out) {
    return finish(PlanStatus::kTimeLimit,
                  "stop: time budget spent before every structure was tried (a schedule was found, not proven fastest)");
  }
  return finish(PlanStatus::kOptimal, "stop: rates to zero in minimum time, Pontryagin's conditions verified");
}

}  // namespace retarget::planner::detail
