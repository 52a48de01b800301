// The plan summary from a verified extremal (pipeline.hpp).
#include "pipeline.hpp"

#include "from_switching_times.hpp"

#include <algorithm>
#include <cmath>
#include <exception>

namespace retarget::planner::detail {

using core::Model;

namespace {

// (x, lambda, u, H_u, H) on `pieces` (canonical frame) at `samples` uniform times plus the
// switch times, mapped to the original frame; empty without samples or pieces.
std::vector<TrajectorySample> SampleTrajectory(const Frame& frame, const std::vector<DensePiece>& pieces,
                                               double final_time, const std::vector<double>& switch_times,
                                               int samples) {
  std::vector<TrajectorySample> out;
  if (samples <= 0 || pieces.empty()) return out;
  const core::Vehicle& vehicle = frame.canonical.vehicle;
  const double sign = frame.sign;
  std::vector<double> times;
  for (int i = 0; i < samples; ++i) times.push_back(samples == 1 ? 0.0 : final_time * i / (samples - 1));
  times.insert(times.end(), switch_times.begin(), switch_times.end());
  std::sort(times.begin(), times.end());
  for (double t : times) {
    core::Control uc;
    const Eigen::Matrix<double, 8, 1> z = EvaluatePieces(pieces, t, &uc);
    const core::State x = z.head<4>();
    const Costate l = z.tail<4>();
    TrajectorySample sample;
    sample.time = t;
    sample.state = frame.StateOut(x);
    sample.costate = sign * l;
    sample.control = sign * uc;
    sample.switching = sign * SwitchingFunctions(vehicle, x, l);
    sample.switching_rate = sign * SwitchingFunctionDerivatives(vehicle, x, l, uc);
    sample.hamiltonian = Hamiltonian(vehicle, x, l, uc);
    out.push_back(sample);
  }
  return out;
}

}  // namespace

void FillSummary(const Frame& frame, const Verified& v, const PlannerOptions& o,
                 PlanSummary* s) {
  const Extremal& e = v.extremal;
  const ShootingProblem& P = frame.canonical;
  const core::Vehicle& vehicle = P.vehicle;
  const double sign = frame.sign;
  s->status = v.status;
  s->message = v.message;
  s->method = e.origin;
  s->at_momentum_bound = v.at_momentum_bound;
  s->final_time = e.final_time;
  s->initial_costate = sign * e.initial_costate;
  s->final_costate = sign * e.trajectory.final_costate;
  s->predicted_final_state = frame.StateOut(e.trajectory.final_state);
  s->residuals = v.residuals;
  s->residuals.final_rate_1 *= sign;
  s->residuals.final_rate_2 *= sign;
  s->residuals.pointing *= sign;
  s->residuals.transversality *= sign;
  s->boundary_residual = v.residuals.MaxAbs();
  s->hamiltonian_max_abs = v.hamiltonian_max_abs;
  s->switching_sign_violation = v.sign_violation;
  s->points_at_target = v.points_at_target;
  s->final_pointing_error_rad = sign * v.pointing_error;
  s->u1_initial = sign * e.structure.initial_control(0);
  s->u2_initial = sign * e.structure.initial_control(1);
  s->u1_switch_times.clear();
  s->u2_switch_times.clear();
  for (std::size_t k = 0; k < e.switch_times.size(); ++k) {
    (e.structure.switch_controls[k] == 0 ? s->u1_switch_times : s->u2_switch_times)
        .push_back(e.switch_times[k]);
  }
  // Segments: constant controls between consecutive distinct switching times. Verify merged
  // every arc shorter than min_segment_duration (MergeShortArcs), so none is shorter here.
  s->segments.clear();
  core::Control u = e.structure.initial_control;
  double start = 0.0;
  std::size_t k = 0;
  while (k <= e.switch_times.size()) {
    const double end = k < e.switch_times.size() ? e.switch_times[k] : e.final_time;
    if (end > start) {
      core::TorqueSegment seg;
      seg.start_time = start;
      seg.end_time = end;
      seg.u1 = sign * u(0);
      seg.u2 = sign * u(1);
      s->segments.push_back(seg);
      start = end;
    }
    if (k == e.switch_times.size()) break;
    // Apply every switch at this time (simultaneous switches give one boundary).
    const double t = e.switch_times[k];
    while (k < e.switch_times.size() && e.switch_times[k] == t) {
      u(e.structure.switch_controls[k]) = -u(e.structure.switch_controls[k]);
      ++k;
    }
  }
  // Sampled trajectory: uniform samples plus every switching time.
  s->trajectory = SampleTrajectory(frame, e.trajectory.pieces, e.final_time, e.switch_times, o.trajectory_samples);
  // Holding torque of a locked joint along the trajectory (Eqs. (29), (32)).
  s->max_holding_torque_ratio = 0.0;
  if (core::IsOneAxis(vehicle.model)) {
    const double limit =
        vehicle.model == Model::A ? vehicle.torque_limit_2 : vehicle.torque_limit_1;
    for (const DensePiece& piece : e.trajectory.pieces) {
      std::vector<DensePiece> one{piece};
      for (int i = 0; i <= 4; ++i) {
        const double t = piece.t0 + (piece.t1 - piece.t0) * i / 4;
        const core::State x = EvaluatePieces(one, t).head<4>();
        s->max_holding_torque_ratio = std::max(
            s->max_holding_torque_ratio, std::abs(core::HoldingTorque(vehicle, x, piece.control)) / limit);
      }
    }
  }
}

bool FillSummaryFromSchedule(const Frame& frame, const SwitchingTimeSummary& sto, const PlannerOptions& o,
                             PlanSummary* s) {
  if (!sto.IsConverged()) return false;
  const ShootingProblem& P = frame.canonical;
  const core::Vehicle& vehicle = P.vehicle;
  const double sign = frame.sign;
  BangBangSchedule schedule = sto.schedule;
  double u1_initial = schedule.u1.initial_sign, u2_initial = schedule.u2.initial_sign;
  MergeShortArcs(o.min_segment_duration, schedule.final_time, &u1_initial, &u2_initial, &schedule.u1.switch_times,
                 &schedule.u2.switch_times);
  schedule.u1.initial_sign = u1_initial > 0.0 ? +1 : -1;
  schedule.u2.initial_sign = u2_initial > 0.0 ? +1 : -1;
  // The flown schedule's own end state, integrated afresh, and the costate recovered from the
  // search's multipliers carried along it (for the residuals and the trajectory samples).
  std::vector<ScheduledSwitch> switches;
  for (double t : schedule.u1.switch_times) switches.push_back({t, 0});
  for (double t : schedule.u2.switch_times) switches.push_back({t, 1});
  std::stable_sort(switches.begin(), switches.end(),
                   [](const ScheduledSwitch& a, const ScheduledSwitch& b) { return a.time < b.time; });
  const core::Control u0(schedule.u1.initial_sign, schedule.u2.initial_sign);
  core::State xf;
  try {
    xf = PropagateBangBang(vehicle, P.initial_state, schedule, o.integration_tolerance);
  } catch (const std::exception&) {
    return false;
  }
  BoundaryResiduals r;
  r.final_rate_1 = xf(1);
  r.final_rate_2 = xf(3);
  r.pointing = core::PointingResidual(P.target, xf);
  r.hamiltonian_final = sto.sign_check.hamiltonian_final;
  const bool points = core::PointsAtTarget(P.target, xf);
  if (!points || !(std::max({std::abs(r.final_rate_1), std::abs(r.final_rate_2), std::abs(r.pointing)}) <=
                   o.boundary_tolerance)) {
    return false;
  }
  const ScheduledTrajectory flown = IntegrateScheduled(vehicle, P.initial_state, sto.sign_check.initial_costate, u0,
                                                       switches, schedule.final_time, o.integration_tolerance, 20000,
                                                       o.trajectory_samples > 0);
  s->final_time = schedule.final_time;
  s->initial_costate = sign * sto.sign_check.initial_costate;
  s->final_costate = sign * sto.sign_check.final_costate;
  s->predicted_final_state = frame.StateOut(xf);
  s->residuals = r;
  s->residuals.final_rate_1 *= sign;
  s->residuals.final_rate_2 *= sign;
  s->residuals.pointing *= sign;
  s->boundary_residual = r.MaxAbs();
  s->hamiltonian_max_abs = std::abs(r.hamiltonian_final);
  s->switching_sign_violation = std::max(0.0, sto.sign_check.violation);
  s->points_at_target = true;
  s->final_pointing_error_rad = sign * core::PointingError(P.target, xf);
  s->u1_initial = sign * schedule.u1.initial_sign;
  s->u2_initial = sign * schedule.u2.initial_sign;
  s->u1_switch_times = schedule.u1.switch_times;
  s->u2_switch_times = schedule.u2.switch_times;
  s->segments = SegmentsOf(schedule, vehicle.model, sign);
  std::vector<double> times;
  for (const ScheduledSwitch& w : switches) times.push_back(w.time);
  s->trajectory = flown.ok ? SampleTrajectory(frame, flown.pieces, schedule.final_time, times, o.trajectory_samples)
                           : std::vector<TrajectorySample>{};
  for (const TrajectorySample& sample : s->trajectory) {
    s->hamiltonian_max_abs = std::max(s->hamiltonian_max_abs, std::abs(sample.hamiltonian));
  }
  s->max_holding_torque_ratio = 0.0;
  return true;
}

}  // namespace retarget::planner::detail
