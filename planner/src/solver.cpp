#include "solver.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <utility>

namespace retarget::planner::detail {
namespace {

constexpr int kMaxRepairRounds = 6;

// The kind of a Newton solve that did not converge.
FailureKind NotConverged(const SolveOutcome& o) {
  return o.failure_kind == FailureKind::kNone ? FailureKind::kNumerical : o.failure_kind;
}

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
  return core::IsOneAxis(model) ? 2 : 4;
}

// Which lambda entries are unknowns (A: 0, 1; B: 2, 3; C, D: all).
int CostateEntry(core::Model model, int i) {
  if (model == core::Model::B) return i + 2;
  return i;
}

}  // namespace

DoubleIntegratorSlew MinimumTimeSlew(double d, double v0, double a) {
  const double stopping = v0 * std::abs(v0) / (2.0 * a);
  const double sign = (d >= stopping) ? 1.0 : -1.0;
  // Mirrored so that the first arc accelerates: peak rate sqrt(a d + v0^2 / 2).
  const double dm = sign * d, vm = sign * v0;
  const double vpeak = std::sqrt(std::max(a * dm + 0.5 * vm * vm, 0.0));
  const double t1 = std::max((vpeak - vm) / a, 0.0);
  const double t2 = vpeak / a;
  return {t1 + t2, t1, sign};
}

void LinearGuess(const ShootingProblem& problem, double turn, Costate* lambda0,
                 double* final_time) {
  const core::ControlMatrix G = DrivenControlInput(problem.vehicle, problem.initial_state);
  const core::State& x0 = problem.initial_state;
  const Eigen::Vector2d c(1.0, 1.0);
  double sum = 0.0;
  for (int i = 0; i < 2; ++i) sum += std::abs(c(0) * G(1, i) + c(1) * G(3, i));
  if (!(sum > 0.0)) sum = G.norm();  // degenerate geometry: any positive scale will do
  const double rate = c(0) * x0(1) + c(1) * x0(3);
  DoubleIntegratorSlew slew = MinimumTimeSlew(turn, rate, sum);
  if (!(slew.final_time > 1e-9)) {  // already there: aim for a tiny slew
    slew = MinimumTimeSlew(std::copysign(1e-6, turn), 0.0, sum);
  }
  const double ts = slew.switch_time;
  double nu = -1.0 / (rate + sum * slew.initial_sign * ts);
  if (!std::isfinite(nu)) nu = -slew.initial_sign;
  Costate lambda;
  lambda << nu * c(0), nu * c(0) * ts, nu * c(1), nu * c(1) * ts;
  const double tf = slew.final_time;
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
                       double tolerance, double residual_target, double residual_acceptable,
                       const SearchSettings& settings, WorkCounters* counters,
                       const Deadline& deadline, Extremal* out, Failure* why,
                       const Eigen::MatrixXd* initial_jacobian = nullptr) {
  std::vector<SwitchStructure> tried;
  for (int round = 0; round < kMaxRepairRounds; ++round) {
    if (deadline.Expired()) {
      why->Set(FailureKind::kTimeLimit, "time budget exhausted");
      return false;
    }
    if (static_cast<int>(structure.switch_controls.size()) > settings.max_switches) {
      why->Set(FailureKind::kSingularArc, "more than " + std::to_string(settings.max_switches) +
                                              " switches (chattering: a singular arc approximated by bang-bang)");
      return false;
    }
    for (const SwitchStructure& t : tried) {
      if (SameStructure(t, structure)) {
        why->Set(FailureKind::kNumerical, "structure repair cycles");
        return false;
      }
    }
    tried.push_back(structure);
    StructuredShooting F(problem, structure, tolerance, counters);
    F.DesingularisePairs(switch_times, final_time);
    NewtonOptions newton;
    newton.max_iterations = settings.max_newton_iterations;
    newton.residual_tolerance = residual_target;
    if (round == 0) newton.initial_jacobian = initial_jacobian;
    const SolveOutcome solved =
        SolveNewton(F, F.Pack(lambda0, switch_times, final_time), newton, deadline, counters);
    if (std::getenv("RETARGET_PLANNER_DEBUG")) {
      std::fprintf(stderr, "[structured] round %d tol %.0e: %s residual %.3g, t_f %.9g, switches", round,
                   tolerance, solved.converged ? "converged" : "failed",
                   solved.r.size() ? solved.r.cwiseAbs().maxCoeff() : -1.0, F.FinalTimeOf(solved.p));
      const std::vector<double> times = F.SwitchTimesOf(solved.p);
      for (std::size_t k = 0; k < times.size(); ++k) {
        std::fprintf(stderr, " u%d@%.9g", structure.switch_controls[k] + 1, times[k]);
      }
      std::fprintf(stderr, "\n");
    }
    // A Newton that stalls at the integration's noise floor, below the acceptable residual,
    // has converged as far as this tolerance allows.
    const bool close_enough = solved.r.size() && solved.p.allFinite() &&
                              solved.r.cwiseAbs().maxCoeff() <= residual_acceptable;
    if (!solved.converged && !close_enough) {
      // A pair of switches of one control collapsing onto each other (the solution sits at
      // the birth of the pair): drop the pair and solve without it.
      const std::vector<double> times = F.SwitchTimesOf(solved.p);
      int drop_a = -1, drop_b = -1;
      double closest = 1e-3 * F.FinalTimeOf(solved.p);
      for (std::size_t a = 0; a < times.size(); ++a) {
        for (std::size_t b = a + 1; b < times.size(); ++b) {
          if (structure.switch_controls[a] == structure.switch_controls[b] &&
              std::abs(times[b] - times[a]) < closest) {
            closest = std::abs(times[b] - times[a]);
            drop_a = static_cast<int>(a);
            drop_b = static_cast<int>(b);
          }
        }
      }
      if (drop_a >= 0) {
        lambda0 = F.CostateOf(solved.p);
        final_time = F.FinalTimeOf(solved.p);
        switch_times = times;
        switch_times.erase(switch_times.begin() + drop_b);
        switch_times.erase(switch_times.begin() + drop_a);
        structure.switch_controls.erase(structure.switch_controls.begin() + drop_b);
        structure.switch_controls.erase(structure.switch_controls.begin() + drop_a);
        continue;
      }
      why->Set(NotConverged(solved), "structure-fixed Newton: " + solved.failure);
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
      why->Set(FailureKind::kNumerical, "re-integration failed: " + traj.failure);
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
  why->Set(FailureKind::kNumerical, "structure repair did not settle");
  return false;
}

}  // namespace

bool SolveStructured(const ShootingProblem& problem, Costate lambda0, double final_time,
                     SwitchStructure structure, std::vector<double> switch_times,
                     const SearchSettings& settings, WorkCounters* counters,
                     const Deadline& deadline, Extremal* out, Failure* why) {
  return SolveStructuredAt(problem, lambda0, final_time, std::move(structure),
                           std::move(switch_times), settings.search_tolerance, 1e-8, 1e-8,
                           settings, counters, deadline, out, why);
}

bool Polish(const ShootingProblem& problem, const SearchSettings& settings,
            WorkCounters* counters, const Deadline& deadline, Extremal* extremal,
            Failure* why) {
  Extremal polished;
  if (SolveStructuredAt(problem, extremal->initial_costate, extremal->final_time,
                        extremal->structure, extremal->switch_times, settings.final_tolerance,
                        settings.polish_residual, settings.polish_acceptable, settings, counters,
                        deadline, &polished, why)) {
    polished.origin = extremal->origin;
    *extremal = polished;
    return true;
  }
  // Fallback: event-located Newton at the final tolerance (the signs of the switching
  // functions are then enforced by construction, which matters where the structured system
  // is rank-deficient, e.g. no switch left near the end of a manoeuvre), then adopt the
  // structure it produces.
  ShootingFunction events(problem, settings.final_tolerance, settings.max_switches, counters);
  NewtonOptions newton;
  newton.max_iterations = settings.max_newton_iterations;
  newton.residual_tolerance = settings.polish_residual;
  const SolveOutcome o = SolveNewton(events, events.Pack(extremal->initial_costate, extremal->final_time),
                                     newton, deadline, counters);
  if (!(o.r.size() && o.r.cwiseAbs().maxCoeff() <= settings.polish_acceptable)) {
    why->Add(NotConverged(o), "event-located polish: " + o.failure);
    return false;
  }
  Eigen::VectorXd r;
  ExtremalTrajectory traj;
  if (!events.Evaluate(o.p, &r, &traj)) return false;
  SwitchStructure s;
  std::vector<double> times;
  StructureFromEvents(traj, &s, &times);
  // The structured system at this point already meets the acceptable residual: this adopts
  // the point with its structure and dense trajectory (Newton only if it can improve it).
  if (!SolveStructuredAt(problem, events.CostateOf(o.p), events.FinalTimeOf(o.p), s, times,
                         settings.final_tolerance, settings.polish_acceptable,
                         settings.polish_acceptable, settings, counters, deadline, &polished,
                         why)) {
    return false;
  }
  polished.origin = extremal->origin + " (event-located polish)";
  *extremal = polished;
  return true;
}

std::vector<Guess> LinearExtremalGuesses(const ShootingProblem& problem, double turn) {
  std::vector<Guess> guesses;
  const core::ControlMatrix G = DrivenControlInput(problem.vehicle, problem.initial_state);
  Eigen::Matrix2d B;
  B << G(1, 0), G(1, 1), G(3, 0), G(3, 1);
  if (!(std::abs(B.determinant()) > 1e-14 * B.squaredNorm())) return guesses;
  const Eigen::Vector2d c(1.0, 1.0);
  const Eigen::Vector2d v0(problem.initial_state(1), problem.initial_state(3));
  const Eigen::Vector2d k = B.transpose() * c;  // k_i = c^T b_i
  const Eigen::Vector2d w = B.inverse() * v0;
  const double cv0 = c.dot(v0);
  for (double sigma : {turn >= 0.0 ? 1.0 : -1.0, turn >= 0.0 ? -1.0 : 1.0}) {
    const Eigen::Vector2d s(sigma * (k(0) >= 0.0 ? 1.0 : -1.0), sigma * (k(1) >= 0.0 ? 1.0 : -1.0));
    // c^T q(t_f) - turn = a2 t_f^2 + a1 t_f + a0 with t_i = (t_f - s_i w_i) / 2.
    const double a2 = (k(0) * s(0) + k(1) * s(1)) / 4.0;
    const double a1 = (k(0) * w(0) + k(1) * w(1)) / 2.0;
    const double a0 = -(k(0) * s(0) * w(0) * w(0) + k(1) * s(1) * w(1) * w(1)) / 4.0 - turn;
    const double floor_tf = std::max(std::abs(w(0)), std::abs(w(1)));
    std::vector<double> roots;
    if (std::abs(a2) > 1e-300) {
      const double disc = a1 * a1 - 4.0 * a2 * a0;
      if (disc >= 0.0) {
        const double sq = std::sqrt(disc);
        roots = {(-a1 - sq) / (2.0 * a2), (-a1 + sq) / (2.0 * a2)};
      }
    }
    std::sort(roots.begin(), roots.end());
    for (double tf : roots) {
      if (!(tf >= floor_tf && tf > 1e-9)) continue;
      const double t1 = 0.5 * (tf - s(0) * w(0)), t2 = 0.5 * (tf - s(1) * w(1));
      const double nu = -1.0 / (cv0 + k(0) * s(0) * t1 + k(1) * s(1) * t2);
      // An extremal only if the switching functions have the signs the controls need.
      if (!std::isfinite(nu) || (nu > 0.0) == (sigma > 0.0)) continue;
      const Eigen::Vector2d lv = B.transpose().inverse() * Eigen::Vector2d(nu * k(0) * t1, nu * k(1) * t2);
      Guess g;
      g.lambda0 << nu * c(0), lv(0), nu * c(1), lv(1);
      g.final_time = tf;
      g.structure.initial_control = core::Control(s(0), s(1));
      // Switches at the ends of the interval are no switches.
      std::vector<std::pair<double, int>> sw;
      if (t1 > 1e-12 * tf && t1 < tf * (1.0 - 1e-12)) sw.push_back({t1, 0});
      if (t2 > 1e-12 * tf && t2 < tf * (1.0 - 1e-12)) sw.push_back({t2, 1});
      std::sort(sw.begin(), sw.end());
      for (const auto& [t, control] : sw) {
        g.structure.switch_controls.push_back(control);
        g.switch_times.push_back(t);
      }
      if (t1 <= 1e-12 * tf) g.structure.initial_control(0) = -s(0);
      if (t2 <= 1e-12 * tf) g.structure.initial_control(1) = -s(1);
      guesses.push_back(g);
      break;  // the smallest admissible root
    }
  }
  return guesses;
}

std::vector<Guess> StructureVariants(const Guess& guess, core::Model model) {
  std::vector<Guess> out{guess};
  std::vector<int> driven;
  for (int i = 0; i < 2; ++i) {
    if (core::DrivesControl(model, i)) {
      driven.push_back(i);
    }
  }
  const double tf = guess.final_time;
  auto sorted = [](Guess g) {
    std::vector<std::pair<double, int>> sw;
    for (std::size_t k = 0; k < g.switch_times.size(); ++k) {
      sw.push_back({g.switch_times[k], g.structure.switch_controls[k]});
    }
    std::stable_sort(sw.begin(), sw.end());
    for (std::size_t k = 0; k < sw.size(); ++k) {
      g.switch_times[k] = sw[k].first;
      g.structure.switch_controls[k] = sw[k].second;
    }
    return g;
  };
  // A short first arc of the opposite sign (the switch it ends at is at 2 % of t_f).
  auto first_arc = [&](const std::vector<int>& controls) {
    Guess g = guess;
    double delta = 0.02 * tf;
    for (int i : controls) {
      g.structure.initial_control(i) = -g.structure.initial_control(i);
      g.switch_times.push_back(delta);
      g.structure.switch_controls.push_back(i);
      delta *= 1.5;
    }
    out.push_back(sorted(g));
  };
  // A short last arc of the opposite sign (the switch it starts at is at 98 % of t_f).
  auto last_arc = [&](int i) {
    Guess g = guess;
    g.switch_times.push_back(0.98 * tf);
    g.structure.switch_controls.push_back(i);
    out.push_back(sorted(g));
  };
  for (int i : driven) first_arc({i});
  for (int i : driven) last_arc(i);
  if (driven.size() == 2) first_arc(driven);
  return out;
}

namespace {

// Terminal conditions of the state alone under a prescribed schedule.
class TerminalStateFunction : public ResidualFunction {
 public:
  TerminalStateFunction(const ShootingProblem& problem, const SwitchStructure& structure,
                        double tolerance, WorkCounters* counters)
      : problem_(problem), structure_(structure), tolerance_(tolerance), counters_(counters) {}
  int size() const override { return static_cast<int>(structure_.switch_controls.size()) + 1; }
  bool Evaluate(const Eigen::VectorXd& p, Eigen::VectorXd* r) override {
    const int k = size() - 1;
    if (!p.allFinite() || !(p(k) > 0.0)) return false;
    std::vector<ScheduledSwitch> schedule(k);
    for (int i = 0; i < k; ++i) schedule[i] = {p(i), structure_.switch_controls[i]};
    if (counters_) ++counters_->integrations;
    const ScheduledTrajectory t =
        IntegrateScheduled(problem_.vehicle, problem_.initial_state, Costate::Zero(),
                           structure_.initial_control, schedule, p(k), tolerance_, 4000);
    if (!t.ok) return false;
    r->resize(3);
    *r << t.final_state(1), t.final_state(3), core::PointingError(problem_.target, t.final_state);
    return r->allFinite();
  }
  bool Jacobian(const Eigen::VectorXd& p, const Eigen::VectorXd& r, Eigen::MatrixXd* J) override {
    const int n = size();
    J->resize(3, n);
    const double tf = p(n - 1);
    for (int j = 0; j < n; ++j) {
      Eigen::VectorXd q = p;
      double h = std::max(std::sqrt(tolerance_), 1e-8) * tf;
      if (j < n - 1 && q(j) + h > tf) h = -h;
      q(j) += h;
      Eigen::VectorXd rq;
      if (!Evaluate(q, &rq)) return false;
      J->col(j) = (rq - r) / h;
    }
    return J->allFinite();
  }

 private:
  ShootingProblem problem_;
  SwitchStructure structure_;
  double tolerance_;
  WorkCounters* counters_;
};

// Gauss-Newton (minimum norm) on a non-square ResidualFunction.
bool SolveGaussNewton(ResidualFunction& F, Eigen::VectorXd* p, double target, int max_iterations,
                      const Deadline& deadline) {
  Eigen::VectorXd r;
  if (!F.Evaluate(*p, &r)) return false;
  for (int it = 0; it < max_iterations; ++it) {
    if (r.cwiseAbs().maxCoeff() <= target) return true;
    if (deadline.Expired()) return false;
    Eigen::MatrixXd J;
    if (!F.Jacobian(*p, r, &J)) return false;
    Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(J);
    Eigen::VectorXd dp = cod.solve(-r);
    if (!dp.allFinite()) return false;
    const double tf = (*p)(p->size() - 1);
    const double limit = 0.3 * tf;
    if (dp.cwiseAbs().maxCoeff() > limit) dp *= limit / dp.cwiseAbs().maxCoeff();
    bool accepted = false;
    double alpha = 1.0;
    for (int ls = 0; ls < 10; ++ls) {
      Eigen::VectorXd q = *p + alpha * dp;
      Eigen::VectorXd rq;
      if (F.Evaluate(q, &rq) && rq.norm() < (1.0 - 1e-4 * alpha) * r.norm()) {
        *p = q;
        r = rq;
        accepted = true;
        break;
      }
      alpha *= 0.5;
    }
    if (!accepted) return false;
  }
  return r.cwiseAbs().maxCoeff() <= target;
}

}  // namespace

bool SolveStatesThenCostates(const ShootingProblem& problem, const Guess& guess,
                             const SearchSettings& settings, WorkCounters* counters,
                             const Deadline& deadline, Extremal* out, Failure* why) {
  const core::Model model = problem.vehicle.model;
  if (model != core::Model::C && model != core::Model::D) {
    why->Set(FailureKind::kNumerical, "states-first: models C and D only");
    return false;
  }
  const int K = static_cast<int>(guess.switch_times.size());
  if (K + 1 < 3) {
    why->Set(FailureKind::kNumerical, "states-first: fewer than two switches cannot meet the three terminal conditions");
    return false;
  }
  TerminalStateFunction terminal(problem, guess.structure, settings.search_tolerance, counters);
  Eigen::VectorXd p(K + 1);
  for (int k = 0; k < K; ++k) p(k) = guess.switch_times[k];
  p(K) = guess.final_time;
  if (!SolveGaussNewton(terminal, &p, 1e-9, settings.max_newton_iterations, deadline)) {
    why->Set(FailureKind::kNumerical, "states-first: the terminal conditions were not met by the switching times");
    return false;
  }
  // Costate transition along the fixed trajectory: lambda0 = e_j, j = 1..4.
  std::vector<ScheduledSwitch> schedule(K);
  for (int k = 0; k < K; ++k) schedule[k] = {p(k), guess.structure.switch_controls[k]};
  const double tf = p(K);
  Eigen::MatrixXd A(K + 2, 4);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(K + 2);
  for (int j = 0; j < 4; ++j) {
    if (counters) ++counters->integrations;
    const ScheduledTrajectory t =
        IntegrateScheduled(problem.vehicle, problem.initial_state, Costate::Unit(j),
                           guess.structure.initial_control, schedule, tf, settings.search_tolerance,
                           4000);
    if (!t.ok) {
      why->Set(FailureKind::kNumerical, "states-first: costate transition failed: " + t.failure);
      return false;
    }
    for (int k = 0; k < K; ++k) A(k, j) = t.switching_at_switch[k];
    A(K, j) = core::TransversalityResidual(problem.target, t.final_state, t.final_costate);
  }
  const core::State f0 =
      core::StateDerivative(problem.vehicle, problem.initial_state, guess.structure.initial_control);
  A.row(K + 1) = f0.transpose();
  b(K + 1) = -1.0;  // H(0) = 1 + lambda^T f = 0
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(A);
  const Eigen::VectorXd lambda = cod.solve(b);
  if (!lambda.allFinite()) {
    why->Set(FailureKind::kNumerical, "states-first: costate system singular");
    return false;
  }
  std::vector<double> times(p.data(), p.data() + K);
  if (SolveStructured(problem, Costate(lambda), tf, guess.structure, times, settings, counters,
                      deadline, out, why)) {
    out->origin = "states first, costates second";
    return true;
  }
  why->Prefix("states-first: ");
  return false;
}

bool SolveFromStructuredGuess(const ShootingProblem& problem, const Guess& guess,
                              const SearchSettings& settings, WorkCounters* counters,
                              const Deadline& deadline, Extremal* out, Failure* why) {
  if (SolveStructured(problem, guess.lambda0, guess.final_time, guess.structure,
                      guess.switch_times, settings, counters, deadline, out, why)) {
    out->origin = "structure-fixed Newton from the linearised extremal";
    return true;
  }
  Failure second;
  if (!deadline.Expired() &&
      SolveStatesThenCostates(problem, guess, settings, counters, deadline, out, &second)) {
    return true;
  }
  why->Add("", second);
  return false;
}

bool SolveWarm(const ShootingProblem& problem, const Extremal& guess, const SearchSettings& settings,
               WorkCounters* counters, const Deadline& deadline, Extremal* out, Failure* why) {
  Costate l0 = guess.initial_costate;
  NormaliseHamiltonian(problem, &l0);
  const Eigen::MatrixXd* jacobian = guess.jacobian.size() ? &guess.jacobian : nullptr;
  if (!SolveStructuredAt(problem, l0, guess.final_time, guess.structure, guess.switch_times,
                         settings.final_tolerance, settings.polish_residual,
                         settings.polish_acceptable, settings, counters, deadline, out, why,
                         jacobian)) {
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
                    const Deadline& deadline, Extremal* out, Failure* why) {
  Failure reasons;
  auto note = [&](const std::string& stage, const Failure& reason) { reasons.Add(stage + ": ", reason); };
  ShootingFunction events(problem, settings.search_tolerance, settings.max_switches, counters);

  // Structure-fixed Newton from the structure the guess itself produces.
  auto structured_from = [&](const Costate& l0, double tf, const std::string& origin) {
    Eigen::VectorXd r;
    ExtremalTrajectory traj;
    if (!events.Evaluate(events.Pack(l0, tf), &r, &traj)) {
      note(origin, Failure{traj.failure_kind, "guess does not integrate: " + traj.failure});
      return false;
    }
    SwitchStructure s;
    std::vector<double> times;
    StructureFromEvents(traj, &s, &times);
    Failure reason;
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
      note("event-located Newton", Failure{NotConverged(o), o.failure});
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
              Extremal* out, Failure* why) {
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
      why->Set(FailureKind::kTimeLimit, "continuation: time budget exhausted at s = " + std::to_string(s));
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
    Failure reason;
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
        why->Set(reason.kind, "continuation stalled at s = " + std::to_string(s) + ": " + reason.text);
        return false;
      }
    }
  }
  *out = previous;
  out->origin = start.origin + " + continuation";
  return true;
}

}  // namespace retarget::planner::detail
