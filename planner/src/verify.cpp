// Verification of candidate extremals (pipeline.hpp).
#include "pipeline.hpp"

#include "from_switching_times.hpp"
#include "momentum_bound.hpp"

#include <algorithm>
#include <cmath>

namespace retarget::planner::detail {

using core::Model;

namespace {

// The short-arc rule (MergeShortArcs, planner.hpp) on an extremal's schedule: its switches
// as the two lists of PlanSummary, merged, and back (at one time u1's switch before u2's).
// Returns whether the schedule changed (the trajectory is then stale: see the next function).
bool MergeShortArcsOfSchedule(double tol, Extremal* e) {
  double u1 = e->structure.initial_control(0), u2 = e->structure.initial_control(1);
  std::vector<double> t1, t2;
  for (std::size_t k = 0; k < e->switch_times.size(); ++k) {
    (e->structure.switch_controls[k] == 0 ? t1 : t2).push_back(e->switch_times[k]);
  }
  if (!MergeShortArcs(tol, e->final_time, &u1, &u2, &t1, &t2)) return false;
  e->structure.initial_control = core::Control(u1, u2);
  e->structure.switch_controls.clear();
  e->switch_times.clear();
  std::size_t i1 = 0, i2 = 0;
  while (i1 < t1.size() || i2 < t2.size()) {
    const bool first = i2 == t2.size() || (i1 < t1.size() && t1[i1] <= t2[i2]);
    e->structure.switch_controls.push_back(first ? 0 : 1);
    e->switch_times.push_back(first ? t1[i1++] : t2[i2++]);
  }
  return true;
}

// Applies the short-arc rule to `e` and, when it changed the schedule, re-integrates it
// (dense output, at the extremal's own tolerance) so that what is verified and published is
// the merged schedule. False (with *why) when that integration fails.
bool MergeShortArcsAndReintegrate(const ShootingProblem& P, const PlannerOptions& o,
                                  Extremal* e, std::string* why) {
  if (!MergeShortArcsOfSchedule(o.min_segment_duration, e)) return true;
  // The structured system's Jacobian (a warm start's Broyden start) was for the old
  // unknowns (their number or order changed).
  e->jacobian.resize(0, 0);
  e->origin += " (arcs < " + Num(o.min_segment_duration, 3) + " merged)";
  std::vector<ScheduledSwitch> schedule;
  for (std::size_t k = 0; k < e->switch_times.size(); ++k) {
    schedule.push_back({e->switch_times[k], e->structure.switch_controls[k]});
  }
  const double tolerance = e->tolerance > 0.0 ? e->tolerance : o.integration_tolerance;
  e->trajectory = IntegrateScheduled(P.vehicle, P.initial_state, e->initial_costate,
                                     e->structure.initial_control, schedule, e->final_time,
                                     tolerance, 20000, true);
  if (!e->trajectory.ok) {
    *why = "integration of the schedule with short arcs merged failed: " + e->trajectory.failure;
    return false;
  }
  return true;
}

}  // namespace

// Checks every necessary condition on the extremal's own dense trajectory (the schedule
// that will be published, after MergeShortArcsAndReintegrate): residuals of (11), (12),
// (22), (23); |H| along the trajectory; the controls against the signs of the switching
// functions (18); singular arcs (21); pointing at (not away from) the target.
Verified Verify(const ShootingProblem& P, const Extremal& candidate, const PlannerOptions& o) {
  Verified v;
  v.extremal = candidate;
  std::string merge_failure;
  if (!MergeShortArcsAndReintegrate(P, o, &v.extremal, &merge_failure)) {
    v.status = PlanStatus::kNotConverged;
    v.message = merge_failure;
    return v;
  }
  const Extremal& e = v.extremal;
  const core::Vehicle& vehicle = P.vehicle;
  const ScheduledTrajectory& traj = e.trajectory;
  if (!traj.ok || traj.pieces.empty()) {
    v.status = PlanStatus::kNotConverged;
    v.message = "no trajectory to verify";
    return v;
  }
  const core::State& xf = traj.final_state;
  const Costate& lf = traj.final_costate;
  v.residuals.final_rate_1 = xf(1);
  v.residuals.final_rate_2 = xf(3);
  v.residuals.pointing = core::PointingResidual(P.target, xf);
  v.residuals.transversality = (vehicle.model == Model::C || vehicle.model == Model::D)
                                   ? core::TransversalityResidual(P.target, xf, lf)
                                   : 0.0;
  v.residuals.hamiltonian_final = Hamiltonian(vehicle, xf, lf, traj.final_control);
  v.points_at_target = core::PointsAtTarget(P.target, xf);
  v.pointing_error = core::PointingError(P.target, xf);

  // Sample every piece: H, switching functions and their rates.
  constexpr int kPerPiece = 6;
  struct Sample {
    double t;
    core::Control u;
    Eigen::Vector2d S;
  };
  std::vector<Sample> samples;
  samples.reserve(traj.pieces.size() * (kPerPiece + 1));
  Eigen::Vector2d scale = Eigen::Vector2d::Zero();
  for (const DensePiece& piece : traj.pieces) {
    std::vector<DensePiece> one{piece};
    for (int k = 0; k <= kPerPiece; ++k) {
      const double t = piece.t0 + (piece.t1 - piece.t0) * k / kPerPiece;
      const Eigen::Matrix<double, 8, 1> z = EvaluatePieces(one, t);
      const core::State x = z.head<4>();
      const Costate l = z.tail<4>();
      v.hamiltonian_max_abs =
          std::max(v.hamiltonian_max_abs, std::abs(Hamiltonian(vehicle, x, l, piece.control)));
      Sample s{t, piece.control, SwitchingFunctions(vehicle, x, l)};
      scale = scale.cwiseMax(s.S.cwiseAbs());
      samples.push_back(s);
    }
  }
  // Sign agreement (18) and singular arcs (21): the time during which |H_ui| stays below
  // the sign tolerance, in contiguous stretches.
  double longest_near_zero[2] = {0.0, 0.0};
  for (int i = 0; i < 2; ++i) {
    if (!core::DrivesControl(vehicle.model, i) || !(scale(i) > 0.0)) continue;
    double run_start = -1.0;
    for (const Sample& s : samples) {
      const double rel = s.S(i) / scale(i);
      v.sign_violation = std::max(v.sign_violation, s.u(i) * rel);
      if (std::abs(rel) < o.switching_sign_tolerance) {
        if (run_start < 0.0) run_start = s.t;
        longest_near_zero[i] = std::max(longest_near_zero[i], s.t - run_start);
      } else {
        run_start = -1.0;
      }
    }
  }
  const double tf = e.final_time;
  std::ostringstream msg;
  msg.precision(3);
  const double worst = v.residuals.MaxAbs();
  if (!(worst <= o.boundary_tolerance)) {
    v.status = PlanStatus::kNotConverged;
    msg << "boundary residual " << worst << " exceeds boundary_tolerance "
        << o.boundary_tolerance;
  } else if (!(v.hamiltonian_max_abs <= o.hamiltonian_tolerance)) {
    v.status = PlanStatus::kConditionsViolated;
    msg << "max |H| along the trajectory " << v.hamiltonian_max_abs
        << " exceeds hamiltonian_tolerance " << o.hamiltonian_tolerance << " (Eq. (23))";
  } else if (!(v.sign_violation <= o.switching_sign_tolerance)) {
    v.status = PlanStatus::kConditionsViolated;
    msg << "a control disagrees with the sign of its switching function (Eq. (18)) by "
        << v.sign_violation << " of its scale";
  } else if (std::max(longest_near_zero[0], longest_near_zero[1]) >
             o.singular_arc_min_duration * tf) {
    v.status = PlanStatus::kSingularArc;
    const int i = longest_near_zero[0] >= longest_near_zero[1] ? 0 : 1;
    msg << "switching function H_u" << (i + 1) << " stays within "
        << o.switching_sign_tolerance << " of 0 for " << longest_near_zero[i] / tf
        << " t_f: a singular arc (Eq. (21)), bang-bang is not optimal there";
  } else if (!v.points_at_target) {
    v.status = PlanStatus::kConditionsViolated;
    msg << "link 2 points away from the target (Eq. (12) holds with the wrong sign)";
  } else {
    v.status = PlanStatus::kOptimal;
    msg << "every necessary condition holds (residual " << worst << ", max |H| "
        << v.hamiltonian_max_abs << ")";
  }
  v.message = msg.str();
  return v;
}

// A model C plan at the shoulder-momentum bound (momentum_bound.hpp) as a candidate: the
// schedule integrated and merged like any other, then checked on what needs no costate, the
// boundary conditions (11), (12) and pointing at the target. Its minimality is the bound's;
// u2 is singular there, so no costate is reported (zero) and |H| and the signs (18) are not
// checked (reported as 0).
Verified VerifyAtMomentumBound(const ShootingProblem& P, const BangBangSchedule& schedule, const PlannerOptions& o) {
  Verified v;
  Extremal& e = v.extremal;
  const detail::Guess g = detail::GuessFromSchedule(schedule, SwitchingSignCheck{});
  e.initial_costate = Costate::Zero();
  e.final_time = g.final_time;
  e.structure = g.structure;
  e.switch_times = g.switch_times;
  e.tolerance = o.integration_tolerance;
  e.origin = "shoulder-momentum bound (switching-time search, u1 held against p1)";
  std::vector<ScheduledSwitch> switches;
  for (std::size_t k = 0; k < e.switch_times.size(); ++k) switches.push_back({e.switch_times[k], e.structure.switch_controls[k]});
  e.trajectory = IntegrateScheduled(P.vehicle, P.initial_state, e.initial_costate, e.structure.initial_control, switches,
                                    e.final_time, o.integration_tolerance, 20000, true);
  std::string why;
  if (!e.trajectory.ok || !MergeShortArcsAndReintegrate(P, o, &e, &why) || e.trajectory.pieces.empty()) {
    v.status = PlanStatus::kNotConverged;
    v.message = "momentum bound: integration of the schedule failed " + why + e.trajectory.failure;
    return v;
  }
  const core::State& xf = e.trajectory.final_state;
  v.residuals.final_rate_1 = xf(1);
  v.residuals.final_rate_2 = xf(3);
  v.residuals.pointing = core::PointingResidual(P.target, xf);
  v.points_at_target = core::PointsAtTarget(P.target, xf);
  v.pointing_error = core::PointingError(P.target, xf);
  const double bound = detail::MomentumLowerBound(P.vehicle, P.initial_state);
  if (!(v.residuals.MaxAbs() <= o.boundary_tolerance) || !v.points_at_target ||
      !(e.final_time <= bound * (1.0 + detail::kMomentumBoundMatch))) {
    v.status = PlanStatus::kConditionsViolated;
    v.message = "momentum bound: the schedule ends with residual " + Num(v.residuals.MaxAbs(), 3) +
                (v.points_at_target ? "" : ", pointing away") + ", t_f " + Num(e.final_time, 12) + " against the bound " +
                Num(bound, 12);
    return v;
  }
  v.status = PlanStatus::kOptimal;
  v.at_momentum_bound = true;
  v.message = "minimal by the shoulder-momentum bound: t_f = |p1(0)| / T1 = " + Num(bound, 10) +
              ", u1 at its limit throughout; u2 is not unique there (a singular arc of u2), so no costate is "
              "verified; residual " + Num(v.residuals.MaxAbs(), 3);
  return v;
}

Verified* SelectBest(std::vector<Verified>* candidates, int* optimal_count) {
  Verified* best = nullptr;
  *optimal_count = 0;
  for (Verified& v : *candidates) {
    if (v.status == PlanStatus::kOptimal) {
      ++*optimal_count;
      if (!best || best->status != PlanStatus::kOptimal ||
          v.extremal.final_time < best->extremal.final_time * (1.0 - 1e-9)) {
        best = &v;
      }
    } else if (!best || (best->status != PlanStatus::kOptimal && v.residuals.MaxAbs() < best->residuals.MaxAbs())) {
      best = &v;
    }
  }
  return best;
}

}  // namespace retarget::planner::detail
