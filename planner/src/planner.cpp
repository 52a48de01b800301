#include "retarget/planner/planner.hpp"
#include "retarget/planner/switching_time_optimizer.hpp"

#include "retarget/planner/extremal.hpp"
#include "from_switching_times.hpp"
#include "momentum_bound.hpp"
#include "solver.hpp"
#include "stop.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <optional>
#include <iomanip>
#include <limits>
#include <list>
#include <mutex>
#include <sstream>
#include <stdexcept>

namespace retarget::planner {
namespace {

using core::Model;
using detail::Deadline;
using detail::Extremal;
using detail::SearchSettings;
using detail::ShootingProblem;
using detail::WorkCounters;

constexpr double kPi = 3.14159265358979323846;
// An answer slower than this many times the linearised minimum time is rejected (see
// SolveWith); the largest ratio over the paper's sweep and random targets is about 1.5.
constexpr double kSlowFactor = 3.0;

std::string Num(double v, int precision = 17) {
  std::ostringstream out;
  out.precision(precision);
  out << v;
  return out.str();
}

bool AtRest(const core::State& x) { return x(1) == 0.0 && x(3) == 0.0; }

// ------------------------------------------------------------------------------------------
// Canonical frame: shoulder angle shifted to 0 (the dynamics do not depend on x1, the
// pointing condition only on Psi - x1), and mirrored so that the turn is >= 0 (the dynamics
// are odd in (x, u): a negative turn mirrors a positive one).
struct Frame {
  double shoulder_offset = 0.0;  // x1(0) of the original problem
  double sign = 1.0;             // -1 when mirrored
  double turn = 0.0;             // estimated turn of link 2 in the canonical frame, [0, pi]
  ShootingProblem canonical;

  core::State StateOut(const core::State& x) const {
    core::State y = sign * x;
    y(0) += shoulder_offset;
    return y;
  }
};

// Bearing of the target from the elbow, minus link 2's absolute angle, in the shifted frame:
// the turn link 2 would make if the shoulder stayed put.
double EstimatedTurn(const core::Target& target, const core::State& x_shifted) {
  const double inv_r = target.InverseDistance();
  const double bearing = std::atan2(std::sin(target.angle_rad) - inv_r * std::sin(x_shifted(0)),
                                    std::cos(target.angle_rad) - inv_r * std::cos(x_shifted(0)));
  return core::WrapAngle(bearing - x_shifted(0) - x_shifted(2));
}

Frame MakeFrame(const PlanningProblem& problem) {
  Frame f;
  f.shoulder_offset = problem.initial_state(0);
  core::State x = problem.initial_state;
  x(0) = 0.0;
  core::Target target = problem.target;
  target.angle_rad = core::WrapAngle(problem.target.angle_rad - f.shoulder_offset);
  double turn = EstimatedTurn(target, x);
  if (turn < 0.0) {
    f.sign = -1.0;
    x = -x;
    target.angle_rad = -target.angle_rad;
    turn = -turn;
  }
  f.turn = turn;
  f.canonical.vehicle = problem.vehicle;
  f.canonical.initial_state = x;
  f.canonical.target = target;
  return f;
}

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

// ------------------------------------------------------------------------------------------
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
  if (m == Model::A && initial_state(3) != 0.0) {
    return fail("model A locks the elbow: initial x4 (theta2 rate) must be 0, got " +
                Num(initial_state(3)));
  }
  if (m == Model::B && initial_state(1) != 0.0) {
    return fail("model B locks the shoulder: initial x2 (theta1 rate) must be 0, got " +
                Num(initial_state(1)));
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
namespace {

// One candidate extremal after verification, in the canonical frame.
struct Verified {
  PlanStatus status = PlanStatus::kNotConverged;
  std::string message;
  Extremal extremal;
  BoundaryResiduals residuals;
  double hamiltonian_max_abs = 0.0;
  double sign_violation = 0.0;
  bool points_at_target = false;
  double pointing_error = 0.0;
  bool at_momentum_bound = false;  // minimal by the bound, no costate (VerifyAtMomentumBound)
};

bool Drives(Model model, int control) {
  if (model == Model::A) return control == 0;
  if (model == Model::B) return control == 1;
  return true;
}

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
    if (!Drives(vehicle.model, i) || !(scale(i) > 0.0)) continue;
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

// A solved problem kept for warm starts (canonical frame).
struct CacheEntry {
  core::Vehicle vehicle;
  core::State initial_state;  // canonical frame
  double inverse_distance;
  double turn;
  Extremal extremal;          // canonical frame
  std::uint64_t last_used;
  // The same plan in the original frame, for re-planning from a state along it.
  double target_angle = 0.0;  // wrapped Psi
  double target_distance = 0.0;
  core::State x0_original = core::State::Zero();
  Costate lambda0_original = Costate::Zero();
  core::Control u0_original = core::Control::Zero();
  std::vector<ScheduledSwitch> switches_original;
  std::vector<core::State> path;  // x at uniform times k t_f / (path.size() - 1)
};

bool SameVehicle(const core::Vehicle& a, const core::Vehicle& b) {
  return a.model == b.model && a.mass.I1 == b.mass.I1 && a.mass.I2 == b.mass.I2 &&
         a.mass.I3 == b.mass.I3 && a.mass.I4 == b.mass.I4 &&
         a.torque_limit_1 == b.torque_limit_1 && a.torque_limit_2 == b.torque_limit_2;
}

}  // namespace

namespace detail {

// Solved problems for warm starts, guarded by a mutex (Solve runs unlocked).
class WarmStartCache {
 public:
  explicit WarmStartCache(std::size_t capacity) : capacity_(capacity) {}

  // The nearest entry of the same vehicle within max_distance (turn difference + 1/R
  // difference + initial-state difference, canonical frame).
  bool FindNeighbour(const Frame& f, double max_distance, CacheEntry* found) {
    std::lock_guard<std::mutex> lock(mutex_);
    double best = std::numeric_limits<double>::infinity();
    auto best_it = entries_.end();
    for (auto it = entries_.begin(); it != entries_.end(); ++it) {
      if (!SameVehicle(it->vehicle, f.canonical.vehicle)) continue;
      const double d = std::abs(it->turn - f.turn) +
                       std::abs(it->inverse_distance - f.canonical.target.InverseDistance()) +
                       (it->initial_state - f.canonical.initial_state).norm();
      if (d < best) {
        best = d;
        best_it = it;
      }
    }
    if (best_it == entries_.end() || !(best <= max_distance)) return false;
    best_it->last_used = ++clock_;
    *found = *best_it;
    return true;
  }

  // The plan for the same vehicle and target whose trajectory passes closest to x0 (within
  // max_distance in the state norm), and the time of that closest sample.
  bool FindOnPath(const core::Vehicle& vehicle, const core::Target& target, const core::State& x0,
                  double max_distance, CacheEntry* found, double* time) {
    std::lock_guard<std::mutex> lock(mutex_);
    const double psi = core::WrapAngle(target.angle_rad);
    double best = std::numeric_limits<double>::infinity();
    auto best_it = entries_.end();
    double best_time = 0.0;
    for (auto it = entries_.begin(); it != entries_.end(); ++it) {
      if (!SameVehicle(it->vehicle, vehicle) || it->path.size() < 2 ||
          std::abs(core::WrapAngle(it->target_angle - psi)) > 1e-12 ||
          !(it->target_distance == target.distance)) {
        continue;
      }
      const double dt = it->extremal.final_time / static_cast<double>(it->path.size() - 1);
      // Distance to the polyline through the samples (projection onto each chord).
      for (std::size_t k = 0; k + 1 < it->path.size(); ++k) {
        const core::State a = it->path[k], chord = it->path[k + 1] - a;
        const double len2 = chord.squaredNorm();
        const double u = len2 > 0.0 ? std::clamp((x0 - a).dot(chord) / len2, 0.0, 1.0) : 0.0;
        const double d = (a + u * chord - x0).norm();
        const double t = (k + u) * dt;
        // Interior only: at t = 0 it is the same problem (handled by FindNeighbour).
        if (d < best && t > 1e-9 * it->extremal.final_time &&
            t < it->extremal.final_time * (1.0 - 1e-9)) {
          best = d;
          best_it = it;
          best_time = t;
        }
      }
    }
    if (std::getenv("RETARGET_PLANNER_DEBUG")) {
      std::fprintf(stderr, "[planner] on-path lookup: %zu entries, nearest state distance %g at t %g\n",
                   entries_.size(), best, best_time);
    }
    if (best_it == entries_.end() || !(best <= max_distance)) return false;
    best_it->last_used = ++clock_;
    *found = *best_it;
    *time = best_time;
    return true;
  }

  void Insert(CacheEntry entry) {
    std::lock_guard<std::mutex> lock(mutex_);
    entry.last_used = ++clock_;
    entry.extremal.trajectory.pieces.clear();  // keep entries small
    // Replace an entry for the same problem.
    for (auto it = entries_.begin(); it != entries_.end(); ++it) {
      if (SameVehicle(it->vehicle, entry.vehicle) && it->turn == entry.turn &&
          it->inverse_distance == entry.inverse_distance &&
          it->initial_state == entry.initial_state) {
        *it = std::move(entry);
        return;
      }
    }
    entries_.push_back(std::move(entry));
    while (entries_.size() > capacity_) {
      auto oldest = std::min_element(entries_.begin(), entries_.end(),
                                     [](const CacheEntry& a, const CacheEntry& b) {
                                       return a.last_used < b.last_used;
                                     });
      entries_.erase(oldest);
    }
  }

  std::size_t Size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return entries_.size();
  }
  void Clear() {
    std::lock_guard<std::mutex> lock(mutex_);
    entries_.clear();
  }

 private:
  mutable std::mutex mutex_;
  std::list<CacheEntry> entries_;
  std::uint64_t clock_ = 0;
  std::size_t capacity_;
};

}  // namespace detail
}  // namespace retarget::planner

namespace retarget::planner {
namespace {

// Failures that reveal a singular arc: a switching function vanishing with its rate, or
// bang-bang chattering (more switches than max_switches).
bool IsChattering(const std::string& why) { return why.find("singular arc") != std::string::npos; }

// Cold search of models C and D (and the numerical check of A and B): the linear guess for
// each turn direction, every strategy from it, continuation when they fail; every
// converged extremal is polished and verified; all are returned.
std::vector<Verified> ColdSearch(const Frame& frame, const PlannerOptions& o,
                                 const SearchSettings& settings, WorkCounters* counters,
                                 const Deadline& deadline, std::string* failures) {
  std::vector<Verified> found;
  const ShootingProblem& P = frame.canonical;
  const bool at_rest = AtRest(P.initial_state);
  std::vector<double> turns{frame.turn};
  if (o.search_all_candidates && (std::abs(frame.turn) > 150.0 * kPi / 180.0 || !at_rest)) {
    turns.push_back(frame.turn - std::copysign(2.0 * kPi, frame.turn));  // the other way round
  }
  auto note = [&](const std::string& what) {
    if (!failures->empty()) *failures += "; ";
    *failures += what;
  };
  auto accept = [&](Extremal e) {
    std::string why;
    if (!detail::Polish(P, settings, counters, deadline, &e, &why)) {
      note("polish: " + why);
      return false;
    }
    found.push_back(Verify(P, e, o));
    return true;
  };
  // Solves problem_at(0) directly (rest, small turn) for continuation starts.
  auto direct = [&](const ShootingProblem& problem, double turn, Extremal* e, std::string* why) {
    Costate l0;
    double tf;
    detail::LinearGuess(problem, turn, &l0, &tf);
    return detail::SolveFromGuess(problem, l0, tf, settings, counters, deadline, e, why);
  };

  const bool two_axis = P.vehicle.model == Model::C || P.vehicle.model == Model::D;
  for (double turn : turns) {
    if (deadline.Expired()) break;
    Extremal e;
    std::string why;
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
          std::string reason;
          if (detail::SolveFromStructuredGuess(P, g, settings, counters, deadline, &e, &reason)) {
            solved_here = accept(e) || solved_here;
          } else {
            note("linearised extremal: " + reason);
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
    note("turn " + Num(turn * 180.0 / kPi, 4) + " deg from the linear guess: " + why);
    if (IsChattering(why) || deadline.Expired()) continue;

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
    std::string start_why;
    if (!direct(rest_at(0.0), small, &start, &start_why)) {
      note("continuation start: " + start_why);
      continue;
    }
    start.origin = "small-turn start";
    Extremal rest_solution;
    if (std::abs(small - turn) > 0.0) {
      if (!detail::Continue(rest_at, turn_at, start, settings, counters, deadline, &rest_solution,
                            &why)) {
        note("continuation in Psi: " + why);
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
      note("continuation in the initial rates: " + why);
    }
  }
  return found;
}

// Fills the summary (original frame) from a verified extremal.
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
  if (vehicle.model == Model::A || vehicle.model == Model::B) {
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

}  // namespace

namespace {

// The tail of a cached plan from the time its trajectory passes closest to x0: costates
// and remaining switches there, expressed in the new problem's canonical frame.
bool TailGuess(const CacheEntry& planned, const core::State& x0, double t_near, const Frame& frame,
               const PlannerOptions& o, Extremal* guess) {
  const double tf = planned.extremal.final_time;
  const ScheduledTrajectory traj =
      IntegrateScheduled(planned.vehicle, planned.x0_original, planned.lambda0_original,
                         planned.u0_original, planned.switches_original, tf,
                         o.search_integration_tolerance, 20000, true);
  if (!traj.ok) return false;
  // Golden-section refinement of the closest time around the coarse sample.
  const double h = tf / static_cast<double>(planned.path.size() - 1);
  double a = std::max(0.0, t_near - h), b = std::min(tf, t_near + h);
  auto distance = [&](double t) { return (EvaluatePieces(traj.pieces, t).head<4>() - x0).norm(); };
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - g * (b - a), d = a + g * (b - a);
  for (int i = 0; i < 40; ++i) {
    if (distance(c) < distance(d)) {
      b = d;
    } else {
      a = c;
    }
    c = b - g * (b - a);
    d = a + g * (b - a);
  }
  const double t_star = 0.5 * (a + b);
  if (!(t_star > 0.0 && t_star < tf)) return false;
  core::Control u;
  const Eigen::Matrix<double, 8, 1> z = EvaluatePieces(traj.pieces, t_star, &u);
  guess->initial_costate = frame.sign * z.tail<4>();
  guess->final_time = tf - t_star;
  guess->structure.initial_control = frame.sign * u;
  guess->structure.switch_controls.clear();
  guess->switch_times.clear();
  const double eps = 1e-9 * tf;
  for (const ScheduledSwitch& s : planned.switches_original) {
    if (s.time > t_star + eps) {
      guess->structure.switch_controls.push_back(s.control);
      guess->switch_times.push_back(s.time - t_star);
    }
  }
  return guess->final_time > 0.0;
}

}  // namespace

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
  const Frame frame = MakeFrame(problem);
  const ShootingProblem& P = frame.canonical;
  const SearchSettings settings = SettingsFrom(options);
  WorkCounters counters;
  std::vector<Verified> candidates;
  std::string failures;
  double remaining_on_cached_plan = std::numeric_limits<double>::infinity();
  // Number of warm candidates when a cold search was added after them (see below).
  constexpr std::size_t kNoColdFallback = std::numeric_limits<std::size_t>::max();
  std::size_t warm_candidates = kNoColdFallback;
  // Plausibility of a minimum (models C, D): the linearised problem's minimum time is a
  // rough estimate; an answer far slower than it may mean only slow extremals were found
  // (seen re-planning from a state just off the end of an optimal trajectory). But far
  // from rest the estimate itself can be far too low, so a slow-looking answer is put to
  // the independent switching-time optimisation (switching_time_optimizer.hpp): it stands
  // when no bang-bang schedule of the usual structures is faster.
  double estimate = std::numeric_limits<double>::infinity();
  std::optional<StructureSearchSummary> sto;  // the structure search, once run
  std::optional<double> sto_best;  // fastest t_f of the structure search, once run
  std::string plausibility_note;
  bool plausibility_cut_short = false;  // the check did not try every structure
  // Runs the structure search once, under what is left of the solve's budget (issue 8's
  // contract): a search cut short proves nothing (plausibility_cut_short).
  auto run_structure_search = [&]() {
    if (sto_best) return;
    sto_best = std::numeric_limits<double>::infinity();
    StructureSearchOptions check;
    if (options.max_solve_time_ms > 0.0) {
      check.max_solve_time_ms = std::max(options.max_solve_time_ms - deadline.ElapsedMs(), 1e-3);
    }
    try {
      sto = SearchSwitchingStructures(P.vehicle, P.initial_state, P.target, check);
      if (sto->found) sto_best = sto->best.final_time;
      plausibility_cut_short = sto->timed_out;
    } catch (const std::exception& e) {
      // Fails closed: an answer the check could not judge is not called optimal.
      plausibility_note = std::string("; switching-time check failed: ") + e.what();
      plausibility_cut_short = true;
    }
  };
  // The structure search's best needed switch pairs beyond its default structures and its
  // signs (18) still fail: bang-bang chattering towards a singular arc (as for a stop).
  auto structure_search_chatters = [&]() {
    if (!sto || !sto->found || !sto->best.sign_check.computed) return false;
    const BangBangStructure b = sto->best.effective_structure;
    return (b.u1.switch_count > 3 || b.u2.switch_count > 2) &&
           sto->best.sign_check.violation > options.switching_sign_tolerance;
  };
  auto plausible = [&](double final_time) {
    if (!(P.vehicle.model == Model::C || P.vehicle.model == Model::D)) return true;
    if (!std::isfinite(estimate)) {
      for (const detail::Guess& g : detail::LinearExtremalGuesses(P, frame.turn)) {
        estimate = std::min(estimate, g.final_time);
      }
      if (std::isfinite(remaining_on_cached_plan)) estimate = std::min(estimate, remaining_on_cached_plan);
    }
    if (!(final_time > kSlowFactor * estimate) && !(sto_best && *sto_best < final_time * (1.0 - 1e-6))) return true;
    run_structure_search();
    if (plausibility_cut_short && *sto_best >= final_time * (1.0 - 1e-6)) return false;
    return *sto_best >= final_time * (1.0 - 1e-6);
  };

  if (P.vehicle.model == Model::A || P.vehicle.model == Model::B) {
    Extremal closed;
    AnalyticSlew slew;
    if (ClosedFormExtremal(P, options, &closed, &slew)) {
      candidates.push_back(Verify(P, closed, options));
    } else {
      failures = "closed form: integration of the closed-form plan failed";
    }
    if (options.check_analytic_numerically) {
      // The numerical search starts from the closed form's turn of the driven joint (model A
      // turns link 2 with the shoulder, so the elbow's bearing of the target, frame.turn, can
      // point the other way round); a faster extremal it finds still shows as a difference.
      Frame check = frame;
      const int driven = (P.vehicle.model == Model::A) ? 0 : 2;
      if (std::isfinite(slew.final_time)) check.turn = slew.final_angle_rad - P.initial_state(driven);
      std::string why;
      const std::vector<Verified> numeric =
          ColdSearch(check, options, settings, &counters, deadline, &why);
      double best = std::numeric_limits<double>::infinity();
      for (const Verified& n : numeric) {
        if (n.status == PlanStatus::kOptimal) best = std::min(best, n.extremal.final_time);
      }
      summary.analytic_check_difference = std::abs(best - slew.final_time) / slew.final_time;
      if (!candidates.empty() && candidates[0].status == PlanStatus::kOptimal &&
          !(summary.analytic_check_difference <= 1e-6)) {
        candidates[0].status = PlanStatus::kConditionsViolated;
        candidates[0].message =
            "the numerical solution disagrees with the closed form: relative t_f difference " +
            Num(summary.analytic_check_difference, 3) + (why.empty() ? "" : " (" + why + ")");
      }
    }
  } else {
    if (cache && options.use_warm_start) {
      // Re-planning from a state along a cached plan (principle of optimality: its tail is
      // optimal, so the costates there are the guess).
      CacheEntry planned;
      double t_near = 0.0;
      if (cache->FindOnPath(problem.vehicle, problem.target, problem.initial_state,
                            options.warm_start_max_angle_rad, &planned, &t_near)) {
        remaining_on_cached_plan = planned.extremal.final_time - t_near;
        Extremal guess;
        if (TailGuess(planned, problem.initial_state, t_near, frame, options, &guess)) {
          // The tail itself, and (off the path, where the tail's structure lacks the
          // freedom to end at rest on target) the tail with a short extra first arc.
          detail::Guess tail;
          tail.lambda0 = guess.initial_costate;
          tail.final_time = guess.final_time;
          tail.structure = guess.structure;
          tail.switch_times = guess.switch_times;
          Extremal warm;
          std::string why;
          if (detail::SolveWarm(P, guess, settings, &counters, deadline, &warm, &why)) {
            Verified v = Verify(P, warm, options);
            if (v.status == PlanStatus::kOptimal) candidates.push_back(std::move(v));
          } else {
            failures = "warm start along a cached plan: " + why;
          }
          if (candidates.empty()) {
            // Off the path the costates jump (the tail's structure lacks the freedom to end
            // at rest on target): the variants with a short extra first arc, each solved
            // states first, costates second.
            const std::vector<detail::Guess> variants =
                detail::StructureVariants(tail, P.vehicle.model);
            for (std::size_t k = 1; k < variants.size() && !deadline.Expired(); ++k) {
              Extremal e;
              std::string reason;
              if (detail::SolveStatesThenCostates(P, variants[k], settings, &counters, deadline, &e,
                                                  &reason) &&
                  detail::Polish(P, settings, &counters, deadline, &e, &reason)) {
                Verified v = Verify(P, e, options);
                if (v.status == PlanStatus::kOptimal) candidates.push_back(std::move(v));
              } else {
                failures += "; variant " + std::to_string(k) + ": " + reason;
              }
            }
          }
          summary.warm_started = !candidates.empty();
        }
      }
      if (std::getenv("RETARGET_PLANNER_DEBUG") && !failures.empty()) {
        std::fprintf(stderr, "[planner] %s\n", failures.c_str());
      }
      CacheEntry neighbour;
      if (candidates.empty() &&
          cache->FindNeighbour(frame, options.warm_start_max_angle_rad, &neighbour)) {
        const Eigen::VectorXd scaled =
            detail::ScaleExtremal(P.vehicle.model, neighbour.extremal, neighbour.turn);
        Extremal guess = detail::UnscaleExtremal(P.vehicle.model, scaled,
                                                 neighbour.extremal.structure, frame.turn);
        guess.jacobian = neighbour.extremal.jacobian;
        Extremal warm;
        std::string why;
        if (detail::SolveWarm(P, guess, settings, &counters, deadline, &warm, &why)) {
          Verified v = Verify(P, warm, options);
          if (v.status == PlanStatus::kOptimal) {
            candidates.push_back(std::move(v));
            summary.warm_started = true;
          }
        }
      }
    }
    // A warm start can land on a slow extremal (seen re-planning from a state just off the
    // end of an optimal trajectory): when every warm candidate is implausibly slow (see
    // Plausible below), search cold as well and compare.
    bool plausible_warm = false;
    for (const Verified& v : candidates) plausible_warm = plausible_warm || plausible(v.extremal.final_time);
    if (!plausible_warm && !deadline.Expired()) {
      warm_candidates = candidates.size();
      std::vector<Verified> cold = ColdSearch(frame, options, settings, &counters, deadline, &failures);
      for (Verified& v : cold) candidates.push_back(std::move(v));
    }
    // Last, when no plausible extremal was found: the structure search's schedules as
    // guesses (from_switching_times.hpp), fastest first, each verified like any other.
    bool plausible_found = false;
    double fastest = std::numeric_limits<double>::infinity();
    for (const Verified& v : candidates) {
      plausible_found = plausible_found || (v.status == PlanStatus::kOptimal && plausible(v.extremal.final_time));
      if (v.status == PlanStatus::kOptimal) fastest = std::min(fastest, v.extremal.final_time);
    }
    // From a moving state a cold solve can land on a local extremal that is not the fastest
    // (PlannerOptions::compare_moving_solves): the structure search is the comparison.
    if (plausible_found && options.compare_moving_solves && !AtRest(P.initial_state) && !summary.warm_started &&
        !deadline.Expired()) {
      run_structure_search();
      if (sto_best && *sto_best < fastest * (1.0 - 1e-6)) plausible_found = false;
    }
    if (!plausible_found && !deadline.Expired() && P.vehicle.model == Model::C &&
        core::ShoulderAngularMomentum(P.vehicle.mass, P.initial_state) != 0.0) {
      // Model C with shoulder momentum: the plan may be the momentum bound, where u2 is
      // singular and the costate search cannot converge (momentum_bound.hpp).
      BangBangSchedule at_bound;
      std::string why;
      const double remaining = options.max_solve_time_ms > 0.0
                                   ? std::max(options.max_solve_time_ms - deadline.ElapsedMs(), 1e-3)
                                   : std::numeric_limits<double>::infinity();
      if (detail::SearchPointingAtMomentumBound(P.vehicle, P.initial_state, P.target, options.integration_tolerance,
                                                remaining, &at_bound, &counters.integrations, &why)) {
        Verified v = VerifyAtMomentumBound(P, at_bound, options);
        plausible_found = v.status == PlanStatus::kOptimal;
        if (!plausible_found) failures += "; " + v.message;
        candidates.push_back(std::move(v));
      } else {
        failures += "; " + why;
      }
    }
    if (!plausible_found && !deadline.Expired()) {
      run_structure_search();
      if (sto) {
        constexpr int kStructureSearchGuesses = 4;
        for (const detail::Guess& g :
             detail::GuessesFromStructureSearch(P.vehicle, P.initial_state, P.target, *sto, kStructureSearchGuesses)) {
          if (deadline.Expired()) break;
          Extremal e;
          std::string why;
          if (detail::SolveFromStructuredGuess(P, g, settings, &counters, deadline, &e, &why) &&
              detail::Polish(P, settings, &counters, deadline, &e, &why)) {
            e.origin = "structure search (switching-time optimisation) + " + e.origin;
            Verified v = Verify(P, e, options);
            const bool done = v.status == PlanStatus::kOptimal;
            candidates.push_back(std::move(v));
            if (done) break;  // fastest first: the next ones are slower
          } else {
            failures += "; from the structure search's schedule: " + why;
          }
        }
      }
    }
  }

  summary.iterations = counters.iterations;
  summary.integrations = counters.integrations;
  // The fastest verified candidate; otherwise the one closest to meeting the conditions.
  const Verified* best = nullptr;
  int optimal_count = 0;
  for (const Verified& v : candidates) {
    if (v.status == PlanStatus::kOptimal) {
      ++optimal_count;
      // Ties (e.g. Psi = 180 deg, both turns equally fast) keep the earlier candidate: the
      // turn the shorter way first.
      if (!best || best->status != PlanStatus::kOptimal ||
          v.extremal.final_time < best->extremal.final_time * (1.0 - 1e-9)) {
        best = &v;
      }
    } else if (!best || (best->status != PlanStatus::kOptimal &&
                         v.residuals.MaxAbs() < best->residuals.MaxAbs())) {
      best = &v;
    }
  }
  summary.candidates_compared = optimal_count;
  if (warm_candidates != kNoColdFallback && best) {
    // Warm and cold candidates were compared: warm only if a warm one won.
    summary.warm_started = static_cast<std::size_t>(best - candidates.data()) < warm_candidates;
  }
  if (best && best->status == PlanStatus::kOptimal && !plausible(best->extremal.final_time) &&
      plausibility_cut_short && !(sto_best && *sto_best < best->extremal.final_time * (1.0 - 1e-6))) {
    Verified* unchecked = const_cast<Verified*>(best);
    unchecked->status = deadline.Expired() ? PlanStatus::kTimeLimit : PlanStatus::kConditionsViolated;
    unchecked->message = "t_f " + Num(best->extremal.final_time, 6) + " is " + Num(best->extremal.final_time / estimate, 3) +
                         " times the linearised estimate and its check by the switching-time optimisation " +
                         (deadline.Expired() ? "ran out of the time budget of " + Num(options.max_solve_time_ms, 6) + " ms"
                                             : std::string("could not finish")) +
                         plausibility_note + ": not returned as optimal";
  } else if (best && best->status == PlanStatus::kOptimal && !plausible(best->extremal.final_time) &&
             structure_search_chatters()) {
    Verified* slow = const_cast<Verified*>(best);
    slow->status = PlanStatus::kSingularArc;
    slow->message = "the structure search's inserted switch pairs keep shortening t_f (to " + Num(*sto_best, 8) +
                    ", the fastest verified bang-bang extremal takes " + Num(best->extremal.final_time, 8) +
                    ") while the signs (18) still fail by " + Num(sto->best.sign_check.violation, 3) +
                    ": bang-bang chatters towards a singular arc, and no bang-bang plan is minimal";
  } else if (best && best->status == PlanStatus::kOptimal && !plausible(best->extremal.final_time)) {
    Verified* slow = const_cast<Verified*>(best);
    slow->status = PlanStatus::kNotConverged;
    slow->message = "only a slow extremal was found (t_f " + Num(best->extremal.final_time, 6) + ", " +
                    Num(best->extremal.final_time / estimate, 3) + " times the linearised estimate " +
                    Num(estimate, 6) + "; the switching-time optimisation reaches " +
                    (sto_best && std::isfinite(*sto_best) ? Num(*sto_best, 6) : std::string("no solution")) +
                    plausibility_note + "): a faster one exists and was missed, so this is not returned as optimal";
  }
  if (!best) {
    summary.status = deadline.Expired() ? PlanStatus::kTimeLimit
                     : IsChattering(failures) || structure_search_chatters() ? PlanStatus::kSingularArc
                                              : PlanStatus::kNotConverged;
    summary.message = (deadline.Expired() ? "time budget of " + Num(options.max_solve_time_ms, 6) +
                                                " ms exhausted; "
                                          : std::string()) +
                      "no extremal found: " + failures;
    return finish();
  }
  FillSummary(frame, *best, options, &summary);
  if (best->status == PlanStatus::kOptimal && cache && P.vehicle.model != Model::A &&
      P.vehicle.model != Model::B) {
    CacheEntry entry;
    entry.vehicle = P.vehicle;
    entry.initial_state = P.initial_state;
    entry.inverse_distance = P.target.InverseDistance();
    entry.turn = frame.turn;
    entry.extremal = best->extremal;
    entry.target_angle = core::WrapAngle(problem.target.angle_rad);
    entry.target_distance = problem.target.distance;
    entry.x0_original = problem.initial_state;
    entry.lambda0_original = frame.sign * best->extremal.initial_costate;
    entry.u0_original = frame.sign * best->extremal.structure.initial_control;
    for (std::size_t k = 0; k < best->extremal.switch_times.size(); ++k) {
      entry.switches_original.push_back(
          {best->extremal.switch_times[k], best->extremal.structure.switch_controls[k]});
    }
    constexpr int kPathSamples = 65;
    for (int k = 0; k < kPathSamples; ++k) {
      const double t = best->extremal.final_time * k / (kPathSamples - 1);
      entry.path.push_back(
          frame.StateOut(EvaluatePieces(best->extremal.trajectory.pieces, t).head<4>()));
    }
    cache->Insert(std::move(entry));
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
    if (model == Model::A || model == Model::B) {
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
