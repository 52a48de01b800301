#include "solver.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace retarget::planner::detail {
namespace {

constexpr int kMaxRepairRounds = 6;

struct SortedSwitch {
  double time;
  int control;
};

std::vector<SortedSwitch> Sorted(const SwitchStructure& s, const std::vector<double>& times) {
  std::vector<SortedSwitch> out(times.size());
  for (std::size_t k = 0; k < times.size(); ++k) out[k] = {times[k], s.switch_controls[k]};
  std::stable_sort(out.begin(), out.end(),
                   [](const SortedSwitch& a, const SortedSwitch& b) { return a.time < b.time; });
  return out;
}

bool SameStructure(const SwitchStructure& a, const SwitchStructure& b) {
  return a.initial_control == b.initial_control && a.switch_controls == b.switch_controls;
}

void StructureFromEvents(const ExtremalTrajectory& traj, SwitchStructure* s,
                         std::vector<double>* times) {
  s->initial_control = traj.initial_control;
  s->switch_controls.clear();
  times->clear();
  for (const SwitchEvent& e : traj.switches) {
    s->switch_controls.push_back(e.control);
    times->push_back(e.time);
  }
}

// Rescales lambda so that H(0) = 0 (lambda0 = 1); false if lambda^T f(x0, u0) >= 0.
bool NormaliseHamiltonian(const ShootingProblem& problem, Costate* lambda) {
  const core::Control u = BangBangControl(problem.vehicle, problem.initial_state, *lambda);
  const double lf = lambda->dot(core::StateDerivative(problem.vehicle, problem.initial_state, u));
  if (!(lf < 0.0)) return false;
  *lambda /= -lf;
  return true;
}

int CostateCount(core::Model model) {
  return (model == core::Model::A || model == core::Model::B) ? 2 : 4;
}

// Which lambda entries are unknowns (A: 0, 1; B: 2, 3; C, D: all).
int CostateEntry(core::Model model, int i) {
  if (model == core::Model::B) return i + 2;
  return i;
}

}  // namespace

void LinearGuess(const ShootingProblem& problem, double turn, Costate* lambda0,
                 double* final_time) {
  const core::ControlMatrix G = DrivenControlInput(problem.vehicle, problem.initial_state);
  const Eigen::Vector2d c(1.0, 1.0);
  double sum = 0.0;
  for (int i = 0; i < 2; ++i) sum += std::abs(c(0) * G(1, i) + c(1) * G(3, i));
  if (!(sum > 0.0)) sum = G.norm();  // degenerate geometry: any positive scale will do
  const double magnitude = std::max(std::abs(turn), 1e-6);
  const double tf = 2.0 * std::sqrt(magnitude / sum);
  const double nu = (turn >= 0.0 ? -1.0 : 1.0) * 2.0 / (tf * sum);
  Costate lambda;
  lambda << nu * c(0), nu * c(0) * tf / 2.0, nu * c(1), nu * c(1) * tf / 2.0;
  if (problem.vehicle.model == core::Model::A) lambda.tail<2>().setZero();
  if (problem.vehicle.model == core::Model::B) lambda.head<2>().setZero();
  // With initial rates H(0) is no longer 0: restore the scale.
  NormaliseHamiltonian(problem, &lambda);
  *lambda0 = lambda;
  *final_time = tf;
}

namespace {

// Structure-fixed Newton with repair, at a given integration tolerance and residual target.
bool SolveStructuredAt(const ShootingProblem& problem, Costate lambda0, double final_time,
                       SwitchStructure structure, std::vector<double> switch_times,
                       double tolerance, double residual_target, const SearchSettings& settings,
                       WorkCounters* counters, const Deadline& deadline, Extremal* out,
                       std::string* why, const Eigen::MatrixXd* initial_jacobian = nullptr) {
  std::vector<SwitchStructure> tried;
  for (int round = 0; round < kMaxRepairRounds; ++round) {
    if (deadline.Expired()) {
      *why = "time budget exhausted";
      return false;
    }
    if (static_cast<int>(structure.switch_controls.size()) > settings.max_switches) {
      *why = "more than " + std::to_string(settings.max_switches) +
             " switches (chattering: a singular arc approximated by bang-bang)";
      return false;
    }
    for (const SwitchStructure& t : tried) {
      if (SameStructure(t, structure)) {
        *why = "structure repair cycles";
        return false;
      }
    }
    tried.push_back(structure);
    StructuredShooting F(problem, structure, tolerance, counters);
    NewtonOptions newton;
    newton.max_iterations = settings.max_newton_iterations;
    newton.residual_tolerance = residual_target;
    if (round == 0) newton.initial_jacobian = initial_jacobian;
    const SolveOutcome solved =
        SolveNewton(F, F.Pack(lambda0, switch_times, final_time), newton, deadline, counters);
    if (!solved.converged) {
      *why = "structure-fixed Newton: " + solved.failure;
      return false;
    }
    lambda0 = F.CostateOf(solved.p);
    final_time = F.FinalTimeOf(solved.p);
    switch_times = F.SwitchTimesOf(solved.p);

    // Scan the switching functions of the solution for zeros the structure does not have.
    std::vector<ScheduledSwitch> schedule(switch_times.size());
    for (std::size_t k = 0; k < schedule.size(); ++k) {
      schedule[k] = {switch_times[k], structure.switch_controls[k]};
    }
    if (counters) ++counters->integrations;
    ScheduledTrajectory traj =
        IntegrateScheduled(problem.vehicle, problem.initial_state, lambda0,
                           structure.initial_control, schedule, final_time, tolerance, 20000, true);
    if (!traj.ok) {
      *why = "re-integration failed: " + traj.failure;
      return false;
    }
    const std::vector<SwitchEvent> zeros = FindSwitchingZeros(problem.vehicle, traj.pieces, 8);
    const Eigen::Matrix<double, 8, 1> z0 = EvaluatePieces(traj.pieces, 0.0);
    const Eigen::Vector2d S0 = SwitchingFunctions(problem.vehicle, z0.head<4>(), z0.tail<4>());
    const core::ControlMatrix G0 = DrivenControlInput(problem.vehicle, problem.initial_state);
    core::Control u0 = structure.initial_control;
    for (int i = 0; i < 2; ++i) {
      const double scale = lambda0.norm() * G0.col(i).norm();
      if (std::abs(S0(i)) > 1e-9 * scale) u0(i) = S0(i) > 0.0 ? -1.0 : 1.0;
    }
    const std::vector<SortedSwitch> sorted = Sorted(structure, switch_times);
    // Same structure: same first-arc controls and the same sequence of zeros (their times
    // agree with the switching times to the Newton residual over the rate; 1e-3 t_f is a
    // sanity bound, not the accuracy).
    bool consistent = zeros.size() == sorted.size() && u0 == structure.initial_control;
    for (std::size_t k = 0; consistent && k < sorted.size(); ++k) {
      consistent = zeros[k].control == sorted[k].control &&
                   std::abs(zeros[k].time - sorted[k].time) <= 1e-3 * final_time;
    }
    if (consistent) {
      out->initial_costate = lambda0;
      out->final_time = final_time;
      out->structure.initial_control = structure.initial_control;
      out->structure.switch_controls.clear();
      out->switch_times.clear();
      for (const SortedSwitch& s : sorted) {
        out->structure.switch_controls.push_back(s.control);
        out->switch_times.push_back(s.time);
      }
      out->residual = solved.r.cwiseAbs().maxCoeff();
      out->tolerance = tolerance;
      out->jacobian = solved.jacobian;
      // Keep the schedule in the listed order of the solve (sorted) for the trajectory.
      out->trajectory = std::move(traj);
      if (!std::is_sorted(switch_times.begin(), switch_times.end())) {
        // The Jacobian's columns follow the unsorted order: drop it rather than mislead.
        out->jacobian.resize(0, 0);
      }
      return true;
    }
    // Rebuild the structure from the zeros actually found.
    structure.initial_control = u0;
    structure.switch_controls.clear();
    switch_times.clear();
    for (const SwitchEvent& z : zeros) {
      structure.switch_controls.push_back(z.control);
      switch_times.push_back(z.time);
    }
  }
  *why = "structure repair did not settle";
  return false;
}

}  // namespace

bool SolveStructured(const ShootingProblem& problem, Costate lambda0, double final_time,
                     SwitchStructure structure, std::vector<double> switch_times,
                     const SearchSettings& settings, WorkCounters* counters,
                     const Deadline& deadline, Extremal* out, std::string* why) {
  return SolveStructuredAt(problem, lambda0, final_time, std::move(structure),
                           std::move(switch_times), settings.search_tolerance, 1e-8, settings,
                           counters, deadline, out, why);
}

bool Polish(const ShootingProblem& problem, const SearchSettings& settings,
            WorkCounters* counters, const Deadline& deadline, Extremal* extremal,
            std::string* why) {
  Extremal polished;
  if (!SolveStructuredAt(problem, extremal->initial_costate, extremal->final_time,
                         extremal->structure, extremal->switch_times, settings.final_tolerance,
                         settings.polish_residual, settings, counters, deadline, &polished, why)) {
    return false;
  }
  polished.origin = extremal->origin;
  *extremal = polished;
  return true;
}

bool SolveWarm(const ShootingProblem& problem, const Extremal& guess, const SearchSettings& settings,
               WorkCounters* counters, const Deadline& deadline, Extremal* out, std::string* why) {
  Costate l0 = guess.initial_costate;
  NormaliseHamiltonian(problem, &l0);
  const Eigen::MatrixXd* jacobian = guess.jacobian.size() ? &guess.jacobian : nullptr;
  if (!SolveStructuredAt(problem, l0, guess.final_time, guess.structure, guess.switch_times,
                         settings.final_tolerance, settings.polish_residual, settings, counters,
                         deadline, out, why, jacobian)) {
    return false;
  }
  out->origin = "warm start from a cached neighbour";
  return true;
}

Eigen::VectorXd ScaleExtremal(core::Model model, const Extremal& e, double turn) {
  const int nc = CostateCount(model);
  Eigen::VectorXd v(nc + e.switch_times.size() + 1);
  for (int i = 0; i < nc; ++i) {
    const int entry = CostateEntry(model, i);
    v(i) = e.initial_costate(entry) * ((entry % 2 == 0) ? e.final_time : 1.0);
  }
  for (std::size_t k = 0; k < e.switch_times.size(); ++k) v(nc + k) = e.switch_times[k] / e.final_time;
  v(v.size() - 1) = e.final_time / std::sqrt(std::max(std::abs(turn), 1e-9));
  return v;
}

Extremal UnscaleExtremal(core::Model model, const Eigen::VectorXd& v, const SwitchStructure& s,
                         double turn) {
  const int nc = CostateCount(model);
  Extremal e;
  e.structure = s;
  e.final_time = v(v.size() - 1) * std::sqrt(std::max(std::abs(turn), 1e-9));
  for (int i = 0; i < nc; ++i) {
    const int entry = CostateEntry(model, i);
    e.initial_costate(entry) = v(i) / ((entry % 2 == 0) ? e.final_time : 1.0);
  }
  e.switch_times.resize(s.switch_controls.size());
  for (std::size_t k = 0; k < e.switch_times.size(); ++k) {
    e.switch_times[k] = std::clamp(v(nc + k), 0.0, 1.0) * e.final_time;
  }
  return e;
}

bool SolveFromGuess(const ShootingProblem& problem, const Costate& lambda0, double final_time,
                    const SearchSettings& settings, WorkCounters* counters,
                    const Deadline& deadline, Extremal* out, std::string* why) {
  std::string reasons;
  auto note = [&](const std::string& stage, const std::string& reason) {
    if (!reasons.empty()) reasons += "; ";
    reasons += stage + ": " + reason;
  };
  ShootingFunction events(problem, settings.search_tolerance, settings.max_switches, counters);

  // Structure-fixed Newton from the structure the guess itself produces.
  auto structured_from = [&](const Costate& l0, double tf, const std::string& origin) {
    Eigen::VectorXd r;
    ExtremalTrajectory traj;
    if (!events.Evaluate(events.Pack(l0, tf), &r, &traj)) {
      note(origin, "guess does not integrate: " + traj.failure);
      return false;
    }
    SwitchStructure s;
    std::vector<double> times;
    StructureFromEvents(traj, &s, &times);
    std::string reason;
    if (SolveStructured(problem, l0, tf, s, times, settings, counters, deadline, out, &reason)) {
      out->origin = origin;
      return true;
    }
    note(origin, reason);
    return false;
  };
  auto minimizing_boundary_condition = [&]() {
    MbcOptions mbc;
    mbc.max_iterations = settings.max_mbc_iterations;
    const SolveOutcome o = SolveMinimizingBoundaryCondition(events, events.Pack(lambda0, final_time),
                                                            mbc, deadline);
    if (counters) counters->iterations += o.iterations;
    if (o.p.size() == 0) return false;
    return structured_from(events.CostateOf(o.p), events.FinalTimeOf(o.p),
                           "minimizing-boundary-condition (Sec. IV) + structure-fixed Newton");
  };

  if (settings.mbc_first && settings.use_mbc && minimizing_boundary_condition()) return true;
  if (structured_from(lambda0, final_time, "structure-fixed Newton")) return true;
  if (deadline.Expired()) {
    *why = reasons;
    return false;
  }
  {
    NewtonOptions newton;
    newton.max_iterations = settings.max_newton_iterations;
    newton.residual_tolerance = 1e-8;
    const SolveOutcome o =
        SolveNewton(events, events.Pack(lambda0, final_time), newton, deadline, counters);
    if (o.converged) {
      if (structured_from(events.CostateOf(o.p), events.FinalTimeOf(o.p),
                          "event-located Newton")) {
        return true;
      }
    } else {
      note("event-located Newton", o.failure);
    }
  }
  if (!settings.mbc_first && settings.use_mbc && !deadline.Expired() &&
      minimizing_boundary_condition()) {
    return true;
  }
  *why = reasons;
  return false;
}

bool Continue(const std::function<ShootingProblem(double)>& problem_at,
              const std::function<double(double)>& turn_at, const Extremal& start,
              const SearchSettings& settings, WorkCounters* counters, const Deadline& deadline,
              Extremal* out, std::string* why) {
  const core::Model model = problem_at(0.0).vehicle.model;
  auto scale = [&](const Extremal& e, double turn) { return ScaleExtremal(model, e, turn); };
  auto unscale = [&](const Eigen::VectorXd& v, const SwitchStructure& st, double turn) {
    return UnscaleExtremal(model, v, st, turn);
  };

  Extremal previous = start;
  double s_previous = 0.0;
  Extremal before_previous;
  double s_before = -1.0;
  double s = 0.0;
  double ds = 0.5;
  while (s < 1.0) {
    if (deadline.Expired()) {
      *why = "continuation: time budget exhausted at s = " + std::to_string(s);
      return false;
    }
    const double s_next = std::min(1.0, s + ds);
    const double turn = turn_at(s_next);
    Eigen::VectorXd v = scale(previous, turn_at(s_previous));
    if (s_before >= 0.0 && SameStructure(before_previous.structure, previous.structure)) {
      const Eigen::VectorXd w = scale(before_previous, turn_at(s_before));
      v += (v - w) * (s_next - s_previous) / (s_previous - s_before);
    }
    const Extremal guess = unscale(v, previous.structure, turn);
    Extremal solved;
    std::string reason;
    const ShootingProblem problem = problem_at(s_next);
    Costate l0 = guess.initial_costate;
    NormaliseHamiltonian(problem, &l0);
    if (SolveStructured(problem, l0, guess.final_time, guess.structure, guess.switch_times,
                        settings, counters, deadline, &solved, &reason)) {
      before_previous = previous;
      s_before = s_previous;
      previous = solved;
      s_previous = s_next;
      s = s_next;
      ds = std::min(0.5, ds * 1.5);
    } else {
      ds *= 0.4;
      if (ds < 2e-3) {
        *why = "continuation stalled at s = " + std::to_string(s) + ": " + reason;
        return false;
      }
    }
  }
  *out = previous;
  out->origin = start.origin + " + continuation";
  return true;
}

}  // namespace retarget::planner::detail
