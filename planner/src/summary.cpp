// The plan summary from a verified extremal (pipeline.hpp).
#include "pipeline.hpp"

#include <algorithm>
#include <cmath>

namespace retarget::planner::detail {

using core::Model;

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
  s->trajectory.clear();
  if (o.trajectory_samples > 0 && !e.trajectory.pieces.empty()) {
    std::vector<double> times;
    const int n = o.trajectory_samples;
    for (int i = 0; i < n; ++i) times.push_back(n == 1 ? 0.0 : e.final_time * i / (n - 1));
    times.insert(times.end(), e.switch_times.begin(), e.switch_times.end());
    std::sort(times.begin(), times.end());
    for (double t : times) {
      core::Control uc;
      const Eigen::Matrix<double, 8, 1> z = EvaluatePieces(e.trajectory.pieces, t, &uc);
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
      s->trajectory.push_back(sample);
    }
  }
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

}  // namespace retarget::planner::detail
