// Closed forms of models A and B (Eqs. (27)-(32)): the public SolveOneAxisAnalytic and the
// closed-form extremal the pointing solve verifies (pipeline.hpp).
#include "pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace retarget::planner::detail {

using core::Model;

// Closed forms of models A and B.

using detail::DoubleIntegratorSlew;
using detail::MinimumTimeSlew;

// The driven joint's acceleration per unit control, and its target angles (one per turn).
void OneAxisGeometry(const PlanningProblem& p, double* accel, double* q0, double* v0,
                     std::vector<double>* targets) {
  const core::MassProperties& m = p.vehicle.mass;
  const core::State& x = p.initial_state;
  const double inv_r = p.target.InverseDistance();
  targets->clear();
  double base;
  if (p.vehicle.model == Model::A) {
    *accel = p.vehicle.torque_limit_1 / (m.I3 + m.I2 + 2.0 * m.I4 * std::cos(x(2)));
    *q0 = x(0);
    *v0 = x(1);
    // Eq. (12) with x3 fixed, pointing at the target: Psi - x1 - x3 = -asin(sin(x3) / R).
    base = p.target.angle_rad - x(2) + std::asin(std::sin(x(2)) * inv_r);
  } else {
    *accel = p.vehicle.torque_limit_2 / m.I2;
    *q0 = x(2);
    *v0 = x(3);
    // Link 2 along the bearing of the target from the elbow.
    const double bearing = std::atan2(std::sin(p.target.angle_rad) - inv_r * std::sin(x(0)),
                                      std::cos(p.target.angle_rad) - inv_r * std::cos(x(0)));
    base = bearing - x(0);
  }
  const double nearest = *q0 + core::WrapAngle(base - *q0);
  for (int k = -1; k <= 1; ++k) targets->push_back(nearest + 2.0 * kPi * k);
}

// The closed-form extremal of models A and B in the canonical frame (Eqs. (27)-(32)).
bool ClosedFormExtremal(const ShootingProblem& P, const PlannerOptions& o, Extremal* e,
                        AnalyticSlew* slew_out) {
  PlanningProblem p;
  p.vehicle = P.vehicle;
  p.initial_state = P.initial_state;
  p.target = P.target;
  const AnalyticSlew slew = SolveOneAxisAnalytic(p);
  *slew_out = slew;
  double accel, q0, v0;
  std::vector<double> targets;
  OneAxisGeometry(p, &accel, &q0, &v0, &targets);
  const double v_switch = v0 + accel * slew.initial_sign * slew.switch_time;
  if (!(std::abs(v_switch) > 0.0) || !(slew.final_time > 0.0)) return false;
  const double nu = -1.0 / v_switch;
  const int q = (P.vehicle.model == Model::A) ? 0 : 2;
  const int c = (P.vehicle.model == Model::A) ? 0 : 1;
  e->initial_costate = Costate::Zero();
  e->initial_costate(q) = nu;
  e->initial_costate(q + 1) = nu * slew.switch_time;
  e->final_time = slew.final_time;
  e->structure.initial_control = core::Control::Zero();
  e->structure.initial_control(c) = slew.initial_sign;
  e->structure.switch_controls.clear();
  e->switch_times.clear();
  if (slew.switch_time > 0.0) {
    e->structure.switch_controls.push_back(c);
    e->switch_times.push_back(slew.switch_time);
  }
  e->origin = "closed form (Eqs. (27)-(32))";
  e->tolerance = o.integration_tolerance;
  std::vector<ScheduledSwitch> schedule;
  for (std::size_t k = 0; k < e->switch_times.size(); ++k) {
    schedule.push_back({e->switch_times[k], e->structure.switch_controls[k]});
  }
  e->trajectory = IntegrateScheduled(P.vehicle, P.initial_state, e->initial_costate,
                                     e->structure.initial_control, schedule, e->final_time,
                                     o.integration_tolerance, 20000, true);
  return e->trajectory.ok;
}

std::vector<Verified> OneAxisCandidates(const Frame& frame, const PlannerOptions& o, const SearchSettings& settings,
                                        WorkCounters* counters, const Deadline& deadline, double* check_difference,
                                        Failure* failures) {
  const ShootingProblem& P = frame.canonical;
  std::vector<Verified> candidates;
  Extremal closed;
  AnalyticSlew slew;
  if (ClosedFormExtremal(P, o, &closed, &slew)) {
    candidates.push_back(Verify(P, closed, o));
  } else {
    failures->Add(FailureKind::kNumerical, "closed form: integration of the closed-form plan failed");
  }
  if (!o.check_analytic_numerically) return candidates;
  // The numerical search starts from the closed form's turn of the driven joint (model A
  // turns link 2 with the shoulder, so the elbow's bearing of the target, frame.turn, can
  // point the other way round); a faster extremal it finds still shows as a difference.
  Frame check = frame;
  const int driven = (P.vehicle.model == Model::A) ? 0 : 2;
  if (std::isfinite(slew.final_time)) check.turn = slew.final_angle_rad - P.initial_state(driven);
  Failure why;
  const std::vector<Verified> numeric = ColdSearch(check, o, settings, counters, deadline, &why);
  double best = std::numeric_limits<double>::infinity();
  for (const Verified& n : numeric) {
    if (n.status == PlanStatus::kOptimal) best = std::min(best, n.extremal.final_time);
  }
  *check_difference = std::abs(best - slew.final_time) / slew.final_time;
  if (!candidates.empty() && candidates[0].status == PlanStatus::kOptimal && !(*check_difference <= 1e-6)) {
    candidates[0].status = PlanStatus::kConditionsViolated;
    candidates[0].message = "the numerical solution disagrees with the closed form: relative t_f difference " +
                            Num(*check_difference, 3) + (why.text.empty() ? "" : " (" + why.text + ")");
  }
  return candidates;
}

}  // namespace retarget::planner::detail

namespace retarget::planner {

using core::Model;
using detail::DoubleIntegratorSlew;
using detail::MinimumTimeSlew;
using detail::OneAxisGeometry;

AnalyticSlew SolveOneAxisAnalytic(const PlanningProblem& problem) {
  std::string error;
  if (!problem.IsValid(&error)) throw std::invalid_argument(error);
  if (problem.vehicle.model != Model::A && problem.vehicle.model != Model::B) {
    throw std::invalid_argument("SolveOneAxisAnalytic: model " +
                                std::string(core::ModelName(problem.vehicle.model)) +
                                " has no closed form (only A and B)");
  }
  double accel, q0, v0;
  std::vector<double> targets;
  OneAxisGeometry(problem, &accel, &q0, &v0, &targets);
  AnalyticSlew best;
  best.final_time = std::numeric_limits<double>::infinity();
  for (double qf : targets) {
    const DoubleIntegratorSlew s = MinimumTimeSlew(qf - q0, v0, accel);
    if (s.final_time < best.final_time) {
      best.final_time = s.final_time;
      best.switch_time = s.switch_time;
      best.initial_sign = s.initial_sign;
      best.final_angle_rad = qf;
    }
  }
  return best;
}

}  // namespace retarget::planner
