// Switching-time optimisation: see switching_time_optimizer.hpp for the method.
#include "retarget/planner/switching_time_optimizer.hpp"

#include <nlopt.h>

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace retarget::planner {
namespace {

using core::Control;
using core::Model;
using core::State;
using core::Vehicle;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMaxSwitchCount = 12;

[[noreturn]] void ThrowInvalid(const std::string& what) { throw std::invalid_argument(what); }

std::string Num(double v) {
  std::ostringstream out;
  out.precision(17);
  out << v;
  return out.str();
}

std::string Fixed(double v, int digits) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(digits);
  out << v;
  return out.str();
}

std::string Sci(double v, int digits) {
  std::ostringstream out;
  out.setf(std::ios::scientific);
  out.precision(digits);
  out << v;
  return out.str();
}

double Milliseconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

// ---------------------------------------------------------------------------------------
// Gragg-Bulirsch-Stoer extrapolation for an autonomous system y' = rhs(y) over one arc.
//
// Each big step H is taken with the modified midpoint rule at n = 2, 4, 6, ... substeps and
// the results are extrapolated to h -> 0 in powers of h^2 (Aitken-Neville). The difference
// of the last two diagonal entries estimates the error of the lower-order one; the step is
// accepted once it is below tolerance. The next step size and order follow the work-per-unit
// step rule of Hairer, Norsett & Wanner (Solving ODEs I, Sec. II.9), simplified.

constexpr int kColumns = 10;  // n = 2, 4, ..., 20: order up to 20

int Substeps(int column) { return 2 * (column + 1); }

// Function evaluations to build columns 0..column (one shared f(y) plus n per column).
double ColumnWork(int column) { return 1.0 + (column + 1.0) * (column + 2.0); }

template <class Vec, class Rhs, class ErrorNorm>
void IntegrateArc(const Rhs& rhs, const ErrorNorm& error_norm, Vec& y, double span,
                  double& step_suggestion, int max_steps, PropagationStats& stats) {
  if (!(span > 0.0)) return;
  double t = 0.0;
  double H = std::min(step_suggestion, span);
  const double min_step = 1e-14 * std::max(1.0, span);
  std::array<Vec, kColumns> prev_row;
  std::array<Vec, kColumns> row;
  std::array<double, kColumns> column_step{};
  while (t < span) {
    if (stats.steps + stats.rejected_steps >= max_steps) {
      throw std::runtime_error("switching-time propagation: more than " + std::to_string(max_steps) +
                               " steps (the trajectory spins up too fast to integrate cheaply)");
    }
    bool clipped = false;
    if (t + 1.0001 * H >= span) {
      H = span - t;
      clipped = true;
    }
    const Vec f_y = rhs(y);
    ++stats.function_evaluations;
    int converged_column = -1;
    int last_column = 0;
    for (int k = 0; k < kColumns; ++k) {
      const int n = Substeps(k);
      const double h = H / n;
      Vec z_prev = y;
      Vec z = y + h * f_y;
      for (int m = 1; m < n; ++m) {
        Vec z_next = z_prev + (2.0 * h) * rhs(z);
        z_prev = z;
        z = z_next;
      }
      row[0] = 0.5 * (z_prev + z + h * rhs(z));
      stats.function_evaluations += n;
      for (int j = 1; j <= k; ++j) {
        const double ratio = static_cast<double>(n) / Substeps(k - j);
        row[j] = row[j - 1] + (row[j - 1] - prev_row[j - 1]) / (ratio * ratio - 1.0);
      }
      last_column = k;
      if (k >= 1) {
        const double err = std::max(error_norm(row[k] - row[k - 1], y), 1e-300);
        // Step that would make column k's error 0.65 of tolerance: error ~ H^(2k+1).
        column_step[k] = H * std::min(4.0, std::max(0.02, 0.94 * std::pow(0.65 / err, 1.0 / (2 * k + 1))));
        if (err <= 1.0 && k >= 2) {
          converged_column = k;
          break;
        }
      }
      std::swap(prev_row, row);
      // After the swap the newest row is prev_row; the loop writes the next into row.
    }
    if (converged_column < 0) {
      ++stats.rejected_steps;
      double best = column_step[1];
      for (int k = 2; k <= last_column; ++k) best = std::max(best, column_step[k]);
      H = std::min(0.5 * H, best);
      if (H < min_step) {
        throw std::runtime_error("switching-time propagation: step size underflow (" + Num(H) +
                                 ") at arc time " + Num(t) + " of " + Num(span));
      }
      continue;
    }
    // The accepted row is `row` (we broke out before the swap).
    y = row[converged_column];
    t = clipped ? span : t + H;
    ++stats.steps;
    // Next step: the column with the least work per unit time; allow one order up.
    int best_column = 1;
    double best_rate = ColumnWork(1) / column_step[1];
    for (int k = 2; k <= converged_column; ++k) {
      const double rate = ColumnWork(k) / column_step[k];
      if (rate < best_rate) {
        best_rate = rate;
        best_column = k;
      }
    }
    double next = column_step[best_column];
    if (best_column == converged_column && converged_column + 1 < kColumns) {
      next *= ColumnWork(converged_column + 1) / ColumnWork(converged_column);
    }
    next = std::min(next, 4.0 * H);
    step_suggestion = clipped ? std::max(step_suggestion, next) : next;
    H = step_suggestion;
  }
}

// Scaled max-norm of the state part of an error estimate.
double StateErrorNorm(const State& diff, const State& y, double tol) {
  double err = 0.0;
  for (int i = 0; i < 4; ++i) err = std::max(err, std::abs(diff(i)) / (tol * (1.0 + std::abs(y(i)))));
  return err;
}

using Augmented = Eigen::Matrix<double, 4, 5>;  // [x | Phi]

// ---------------------------------------------------------------------------------------
// Arcs of a bang-bang schedule.

struct ArcBoundary {
  double time = 0.0;     // clamped to [0, t_f]
  int control = 0;       // 0: u1, 1: u2
  int variable = -1;     // index into the decision vector, -1 if none
  bool clamped = false;  // the raw time was outside [0, t_f]
};

struct Arc {
  double start = 0.0;
  double end = 0.0;
  Control u = Control::Zero();
};

// Events sorted by time (u1 before u2 at equal times), and the arcs between them: arc e ends
// at event e, arc e + 1 starts there; there is one more arc than events.
void BuildArcs(int sign1, const double* taus1, int n1, int sign2, const double* taus2, int n2,
               double final_time, int variable_offset2, std::vector<ArcBoundary>& events,
               std::vector<Arc>& arcs) {
  events.clear();
  arcs.clear();
  auto add = [&](const double* taus, int n, int control, int offset) {
    for (int i = 0; i < n; ++i) {
      ArcBoundary e;
      e.control = control;
      e.variable = offset + i;
      e.clamped = taus[i] < 0.0 || taus[i] > final_time;
      e.time = std::clamp(taus[i], 0.0, final_time);
      events.push_back(e);
    }
  };
  add(taus1, n1, 0, 0);
  add(taus2, n2, 1, variable_offset2);
  std::stable_sort(events.begin(), events.end(),
                   [](const ArcBoundary& a, const ArcBoundary& b) { return a.time < b.time; });
  Control u(sign1, sign2);
  double start = 0.0;
  for (const ArcBoundary& e : events) {
    arcs.push_back(Arc{start, e.time, u});
    u(e.control) = -u(e.control);
    start = e.time;
  }
  arcs.push_back(Arc{start, final_time, u});
}

State Propagate(const Vehicle& vehicle, const State& x0, const std::vector<Arc>& arcs, double tol,
                int max_steps, PropagationStats& stats) {
  State x = x0;
  double step = 0.25;
  for (const Arc& arc : arcs) {
    const Control u = arc.u;
    auto rhs = [&](const State& y) -> State { return core::StateDerivative(vehicle, y, u); };
    auto norm = [tol](const State& d, const State& y) { return StateErrorNorm(d, y, tol); };
    IntegrateArc(rhs, norm, x, arc.end - arc.start, step, max_steps, stats);
  }
  return x;
}

// Final state and d x(t_f) / d z for z = (u1 switch times, u2 switch times, t_f), in any
// order (the arcs are built from the sorted times). Each arc's transition matrix Phi_k is
// integrated with the state; d x(t_f)/d tau = Phi(t_f, tau) [f(x(tau), u-) - f(x(tau), u+)]
// for a switch at tau inside [0, t_f] (0 for one clamped outside), d x(t_f)/d t_f = f(x(t_f)).
struct SensitivityWorkspace {
  PropagationStats stats;
  std::vector<ArcBoundary> events;
  std::vector<Arc> arcs;
  std::vector<core::StateJacobian> transitions;
  std::vector<core::StateJacobian> after;
  std::vector<State> arc_end_states;
};

void ComputeSensitivity(const Vehicle& v, const State& x0, int sign1, const double* taus1, int n1, int sign2,
                        const double* taus2, int n2, double tf, double tol, int max_steps,
                        SensitivityWorkspace& w, State& final_state,
                        Eigen::Matrix<double, 4, Eigen::Dynamic>& sensitivity) {
  const int nz = n1 + n2 + 1;
  sensitivity.setZero(4, nz);
  BuildArcs(sign1, taus1, n1, sign2, taus2, n2, tf, n1, w.events, w.arcs);
  Augmented y;
  y.col(0) = x0;
  const size_t n_arcs = w.arcs.size();
  w.transitions.resize(n_arcs);
  w.arc_end_states.resize(n_arcs);
  double step = 0.25;
  for (size_t k = 0; k < n_arcs; ++k) {
    const Control u = w.arcs[k].u;
    y.rightCols<4>().setIdentity();
    auto rhs = [&](const Augmented& a) -> Augmented {
      Augmented d;
      const State x = a.col(0);
      d.col(0) = core::StateDerivative(v, x, u);
      d.rightCols<4>() = core::StateJacobianOf(v, x, u) * a.rightCols<4>();
      return d;
    };
    auto norm = [tol](const Augmented& d, const Augmented& a) { return StateErrorNorm(d.col(0), a.col(0), tol); };
    IntegrateArc(rhs, norm, y, w.arcs[k].end - w.arcs[k].start, step, max_steps, w.stats);
    w.transitions[k] = y.rightCols<4>();
    w.arc_end_states[k] = y.col(0);
  }
  final_state = y.col(0);
  // Suffix products: after[k] = Phi(t_f, end of arc k) = Phi_K ... Phi_{k+1}.
  w.after.resize(n_arcs);
  w.after[n_arcs - 1].setIdentity();
  for (size_t k = n_arcs - 1; k-- > 0;) w.after[k] = w.after[k + 1] * w.transitions[k + 1];
  for (size_t e = 0; e < w.events.size(); ++e) {
    const ArcBoundary& ev = w.events[e];
    if (ev.clamped) continue;
    const State& xs = w.arc_end_states[e];
    const State jump = core::StateDerivative(v, xs, w.arcs[e].u) - core::StateDerivative(v, xs, w.arcs[e + 1].u);
    sensitivity.col(ev.variable) = w.after[e] * jump;
  }
  sensitivity.col(nz - 1) = core::StateDerivative(v, final_state, w.arcs.back().u);
}

// ---------------------------------------------------------------------------------------
// Problem helpers.

void ValidateSign(int sign, const char* name) {
  if (sign != 1 && sign != -1) {
    ThrowInvalid(std::string(name) + " initial sign must be +1 or -1, got " + std::to_string(sign));
  }
}

void ValidateStructure(const BangBangStructure& s, Model model) {
  ValidateSign(s.u1.initial_sign, "u1");
  ValidateSign(s.u2.initial_sign, "u2");
  for (const auto& [c, name] : {std::pair{s.u1, "u1"}, std::pair{s.u2, "u2"}}) {
    if (c.switch_count < 0 || c.switch_count > kMaxSwitchCount) {
      ThrowInvalid(std::string(name) + " switch count must be in [0, " +
                   std::to_string(kMaxSwitchCount) + "], got " + std::to_string(c.switch_count));
    }
  }
  if (!core::DrivesControl(model, 1) && s.u2.switch_count != 0) {
    ThrowInvalid("model A locks the elbow: u2 is the holding torque, its switch count must be 0, got " +
                 std::to_string(s.u2.switch_count));
  }
  if (!core::DrivesControl(model, 0) && s.u1.switch_count != 0) {
    ThrowInvalid("model B locks the shoulder: u1 is the holding torque, its switch count must be 0, got " +
                 std::to_string(s.u1.switch_count));
  }
}

void ValidateInitialState(const State& x0, Model model) {
  for (int i = 0; i < 4; ++i) {
    if (!std::isfinite(x0(i))) {
      ThrowInvalid("initial state x" + std::to_string(i + 1) + " is not finite: " + Num(x0(i)));
    }
  }
  const int locked = core::LockedRateIndex(model);
  if (locked >= 0 && x0(locked) != 0.0) {
    const char* joint = core::LockedJoint(model) == 2 ? "elbow" : "shoulder";
    ThrowInvalid("model " + std::string(core::ModelName(model)) + " locks the " + joint + ": initial " + joint +
                 " rate x" + std::to_string(locked + 1) + " must be 0, got " + Num(x0(locked)));
  }
}

// Indices of the equality-constrained states for the model: Eq. (11) rates that can move.
std::vector<int> RateIndices(Model m) {
  if (m == Model::A) return {1};
  if (m == Model::B) return {3};
  return {1, 3};
}

// Shortest constant-sign arc of one control with ascending switch times.
double ShortestArc(const std::vector<double>& taus, double tf) {
  double shortest = tf;
  double prev = 0.0;
  for (double tau : taus) {
    shortest = std::min(shortest, tau - prev);
    prev = tau;
  }
  return std::min(shortest, tf - prev);
}

// Removes collapsed arcs (shorter than threshold) from one control. Returns true if changed.
bool RemoveCollapsedArcs(ControlSchedule& c, double tf, double threshold) {
  bool changed = false;
  for (;;) {
    auto& t = c.switch_times;
    const int n = static_cast<int>(t.size());
    if (n == 0) return changed;
    int worst = -1;
    double worst_len = threshold;
    for (int k = 0; k <= n; ++k) {
      const double a = k == 0 ? 0.0 : t[k - 1];
      const double b = k == n ? tf : t[k];
      if (b - a < worst_len) {
        worst_len = b - a;
        worst = k;
      }
    }
    if (worst < 0) return changed;
    changed = true;
    if (worst == 0) {
      t.erase(t.begin());
      c.initial_sign = -c.initial_sign;
    } else if (worst == n) {
      t.pop_back();
    } else {
      t.erase(t.begin() + (worst - 1), t.begin() + (worst + 1));
    }
  }
}

std::string TimesToString(const std::vector<double>& times) {
  std::string out = "[";
  for (size_t i = 0; i < times.size(); ++i) out += (i ? ", " : "") + Fixed(times[i], 9);
  return out + "]";
}

// ---------------------------------------------------------------------------------------
// NLopt callbacks. Decision vector z = (u1 switch times, u2 switch times, t_f).

struct Evaluation {
  State final_state = State::Zero();
  Eigen::Matrix<double, 4, Eigen::Dynamic> sensitivity;  // d x(t_f) / d z
  bool ok = false;
  std::string error;
};

class StoEvaluator {
 public:
  StoEvaluator(const SwitchingTimeProblem& problem, const SwitchingTimeOptions& options)
      : problem_(problem),
        options_(options),
        n1_(problem.structure.u1.switch_count),
        n2_(problem.structure.u2.switch_count),
        rates_(RateIndices(problem.vehicle.model)),
        points_(problem.manoeuvre == core::Manoeuvre::kPoint) {}

  int Dimension() const { return n1_ + n2_ + 1; }
  int EqualityCount() const { return static_cast<int>(rates_.size()) + (points_ ? 1 : 0); }
  int OrderingCount() const { return n1_ + n2_; }

  const Evaluation& Evaluate(const double* z) {
    const int nz = Dimension();
    if (static_cast<int>(last_z_.size()) == nz && std::equal(last_z_.begin(), last_z_.end(), z)) {
      return eval_;
    }
    last_z_.assign(z, z + nz);
    ++evaluations_;
    eval_.ok = false;
    eval_.sensitivity.setZero(4, nz);
    try {
      Compute(z);
      eval_.ok = true;
    } catch (const std::exception& e) {
      eval_.error = e.what();
    }
    return eval_;
  }

  // Equality constraints: the free rates of Eq. (11), and the pointing condition as the
  // continuous angle r = x1 + x3 - beta(x1) - 2 pi k, where beta is the bearing of the target
  // from the elbow (beta - Psi = atan2(-sin(x1 - Psi)/R, 1 - cos(x1 - Psi)/R), never wrapping
  // because R > 1) and k is fixed from the starting point (SetBranch). r = 0 is exactly (12)
  // with link 2 pointing at the target (r = pi would be pointing away). Unlike the residual of
  // (12), its gradient never vanishes (d r / d x3 = 1), so SLSQP's linearisation points the
  // right way even from a rough guess, and it stays on the branch nearest the guess instead of
  // jumping to an extra full turn.
  void Equalities(const Evaluation& ev, double* result, double* grad) const {
    const int nz = Dimension();
    const int m = EqualityCount();
    const int rate_rows = static_cast<int>(rates_.size());
    for (int r = 0; r < rate_rows; ++r) {
      const int i = rates_[r];
      result[r] = ev.final_state(i);
      if (grad) for (int j = 0; j < nz; ++j) grad[r * nz + j] = ev.sensitivity(i, j);
    }
    if (!points_) return;
    State g;
    result[m - 1] = PointingAngle(ev.final_state, grad ? &g : nullptr) - branch_offset_;
    if (grad) {
      for (int j = 0; j < nz; ++j) grad[(m - 1) * nz + j] = g.dot(ev.sensitivity.col(j));
    }
  }

  // x1 + x3 - beta(x1), unwrapped, and its gradient.
  double PointingAngle(const State& x, State* gradient) const {
    const double rho = problem_.target.InverseDistance();
    const double psi = problem_.target.angle_rad;
    const double s = std::sin(x(0) - psi), c = std::cos(x(0) - psi);
    const double bearing = psi + std::atan2(-rho * s, 1.0 - rho * c);
    if (gradient) {
      const double dbearing = (rho * rho - rho * c) / (1.0 - 2.0 * rho * c + rho * rho);
      *gradient = State(1.0 - dbearing, 0.0, 1.0, 0.0);
    }
    return x(0) + x(2) - bearing;
  }

  // Picks the branch k of the pointing angle nearest to the final state at z.
  void SetBranch(const double* z) {
    const Evaluation& ev = Evaluate(z);
    branch_offset_ = 0.0;
    if (!ev.ok || !points_) return;
    const double two_pi = 2.0 * 3.14159265358979323846;
    branch_offset_ = two_pi * std::round(PointingAngle(ev.final_state, nullptr) / two_pi);
  }

  // Ordering: tau_i - tau_{i+1} <= 0 and tau_n - t_f <= 0 for each control.
  void Ordering(double* result, const double* z, double* grad) const {
    const int nz = Dimension();
    if (grad) std::fill(grad, grad + OrderingCount() * nz, 0.0);
    int row = 0;
    auto add = [&](int offset, int n) {
      for (int i = 0; i < n; ++i, ++row) {
        const int next = i + 1 < n ? offset + i + 1 : nz - 1;
        result[row] = z[offset + i] - z[next];
        if (grad) {
          grad[row * nz + offset + i] = 1.0;
          grad[row * nz + next] = -1.0;
        }
      }
    };
    add(0, n1_);
    add(n1_, n2_);
  }

  int evaluations() const { return evaluations_; }

 private:
  void Compute(const double* z) {
    const int nz = Dimension();
    ComputeSensitivity(problem_.vehicle, problem_.initial_state, problem_.structure.u1.initial_sign, z, n1_,
                       problem_.structure.u2.initial_sign, z + n1_, n2_, z[nz - 1],
                       options_.integration_tolerance, options_.max_integration_steps, work_,
                       eval_.final_state, eval_.sensitivity);
  }

  const SwitchingTimeProblem& problem_;
  const SwitchingTimeOptions& options_;
  const int n1_;
  const int n2_;
  const std::vector<int> rates_;
  const bool points_;  // the pointing condition (12) is a constraint (not for a stop)
  std::vector<double> last_z_;
  Evaluation eval_;
  int evaluations_ = 0;
  SensitivityWorkspace work_;
  double branch_offset_ = 0.0;
};

struct CallbackData {
  StoEvaluator* evaluator = nullptr;
  nlopt_opt opt = nullptr;
  std::string failure;        // last propagation failure
  int failed_evaluations = 0;
};

double ObjectiveCallback(unsigned n, const double* z, double* grad, void* /*data*/) {
  if (grad) {
    std::fill(grad, grad + n, 0.0);
    grad[n - 1] = 1.0;
  }
  return z[n - 1];
}

// A propagation that fails (step budget: an iterate spinning the links up far from any
// solution) is answered with a large residual and a zero gradient, so that SLSQP's line search
// backtracks instead of stopping; after too many failures the run is stopped.
constexpr double kFailedResidual = 1e3;
constexpr int kMaxFailedEvaluations = 40;

const Evaluation* EvaluateOrBacktrack(CallbackData* d, const double* z) {
  const Evaluation& ev = d->evaluator->Evaluate(z);
  if (!ev.ok) {
    d->failure = ev.error;
    if (++d->failed_evaluations > kMaxFailedEvaluations) nlopt_force_stop(d->opt);
    return nullptr;
  }
  return &ev;
}

void EqualityCallback(unsigned m, double* result, unsigned n, const double* z, double* grad, void* data) {
  auto* d = static_cast<CallbackData*>(data);
  const Evaluation* ev = EvaluateOrBacktrack(d, z);
  if (!ev) {
    std::fill(result, result + m, kFailedResidual);
    if (grad) std::fill(grad, grad + m * n, 0.0);
    return;
  }
  d->evaluator->Equalities(*ev, result, grad);
}

void OrderingCallback(unsigned m, double* result, unsigned n, const double* z, double* grad, void* data) {
  auto* d = static_cast<CallbackData*>(data);
  (void)m;
  (void)n;
  d->evaluator->Ordering(result, z, grad);
}

struct NloptRun {
  nlopt_result code = NLOPT_FAILURE;
  std::vector<double> z;
  int evaluations = 0;
  std::string failure;  // last propagation failure text, if any
  int failed_evaluations = 0;
};

NloptRun RunSlsqp(const SwitchingTimeProblem& problem, const SwitchingTimeOptions& options,
                  std::vector<double> z0, double tf_max, double time_left_ms) {
  StoEvaluator evaluator(problem, options);
  const int nz = evaluator.Dimension();
  nlopt_opt opt = nlopt_create(NLOPT_LD_SLSQP, static_cast<unsigned>(nz));
  CallbackData data{&evaluator, opt, {}};
  std::vector<double> lower(nz, 0.0), upper(nz, tf_max);
  nlopt_set_lower_bounds(opt, lower.data());
  nlopt_set_upper_bounds(opt, upper.data());
  nlopt_set_min_objective(opt, ObjectiveCallback, nullptr);
  const std::vector<double> eq_tol(evaluator.EqualityCount(), options.solver_constraint_tolerance);
  nlopt_add_equality_mconstraint(opt, static_cast<unsigned>(eq_tol.size()), EqualityCallback, &data,
                                 eq_tol.data());
  if (evaluator.OrderingCount() > 0) {
    const std::vector<double> in_tol(evaluator.OrderingCount(), 0.0);
    nlopt_add_inequality_mconstraint(opt, static_cast<unsigned>(in_tol.size()), OrderingCallback, &data,
                                     in_tol.data());
  }
  std::vector<double> xtol(nz, options.time_tolerance);
  nlopt_set_xtol_abs(opt, xtol.data());
  nlopt_set_ftol_abs(opt, 0.1 * options.time_tolerance);
  nlopt_set_maxeval(opt, options.max_evaluations);
  if (std::isfinite(time_left_ms)) nlopt_set_maxtime(opt, std::max(time_left_ms, 1e-3) * 1e-3);
  for (int i = 0; i < nz; ++i) z0[i] = std::clamp(z0[i], 0.0, tf_max);
  evaluator.SetBranch(z0.data());
  double f = 0.0;
  NloptRun run;
  run.code = nlopt_optimize(opt, z0.data(), &f);
  nlopt_destroy(opt);
  run.z = std::move(z0);
  run.evaluations = evaluator.evaluations();
  run.failure = data.failure;
  run.failed_evaluations = data.failed_evaluations;
  return run;
}

BangBangSchedule ScheduleFromVector(const BangBangStructure& s, const std::vector<double>& z) {
  BangBangSchedule sched;
  const int n1 = s.u1.switch_count, n2 = s.u2.switch_count;
  sched.final_time = z.back();
  sched.u1.initial_sign = s.u1.initial_sign;
  sched.u2.initial_sign = s.u2.initial_sign;
  sched.u1.switch_times.assign(z.begin(), z.begin() + n1);
  sched.u2.switch_times.assign(z.begin() + n1, z.begin() + n1 + n2);
  for (auto* c : {&sched.u1, &sched.u2}) {
    auto& t = c->switch_times;
    std::sort(t.begin(), t.end());
    for (double& tau : t) tau = std::clamp(tau, 0.0, sched.final_time);
  }
  return sched;
}

std::vector<double> VectorFromSchedule(const BangBangSchedule& s) {
  std::vector<double> z(s.u1.switch_times);
  z.insert(z.end(), s.u2.switch_times.begin(), s.u2.switch_times.end());
  z.push_back(s.final_time);
  return z;
}

// Re-integrates the schedule and fills the residual fields of the summary.
void Recheck(const SwitchingTimeProblem& problem, const SwitchingTimeOptions& options,
             SwitchingTimeSummary& s) {
  PropagationStats stats;
  s.final_state = PropagateBangBang(problem.vehicle, problem.initial_state, s.schedule,
                                    options.integration_tolerance, &stats, options.max_integration_steps);
  ++s.integrations;
  const Model m = problem.vehicle.model;
  s.rate1_residual = m == Model::B ? 0.0 : s.final_state(1);
  s.rate2_residual = m == Model::A ? 0.0 : s.final_state(3);
  const bool points = problem.manoeuvre == core::Manoeuvre::kPoint;
  s.pointing_residual = points ? core::PointingResidual(problem.target, s.final_state) : 0.0;
  s.pointing_error_rad = points ? core::PointingError(problem.target, s.final_state) : 0.0;
  s.points_at_target = points ? core::PointsAtTarget(problem.target, s.final_state) : true;
  s.final_time = s.schedule.final_time;
  s.shortest_arc = std::min(ShortestArc(s.schedule.u1.switch_times, s.final_time),
                            ShortestArc(s.schedule.u2.switch_times, s.final_time));
}

// KKT multipliers nu of min t_f s.t. c(x(t_f)) = 0 (c: the free rates of (11) and (12)) at a
// feasible point with no active inequality, by least squares on grad t_f + J^T nu = 0
// (J = dc/dz, z = switch times and t_f, |grad t_f| = 1). Returns the residual norm and the
// implied final costate lambda(t_f) = (dc/dx)^T nu: for L = t_f + nu^T c, dL/d tau = 0 is
// H_ui(tau) = 0 at each switch and dL/d t_f = 0 is H(t_f) = 1 + lambda^T f = 0, Eq. (23).
struct Multipliers {
  double stationarity_residual = 0.0;
  State final_costate = State::Zero();
};

Multipliers KktMultipliers(const SwitchingTimeProblem& problem, const BangBangSchedule& schedule, double tol) {
  State xf;
  const Eigen::Matrix<double, 4, Eigen::Dynamic> S =
      FinalStateSensitivity(problem.vehicle, problem.initial_state, schedule, tol, &xf);
  const std::vector<int> rates = RateIndices(problem.vehicle.model);
  const int nz = static_cast<int>(S.cols());
  const int rate_rows = static_cast<int>(rates.size());
  const bool points = problem.manoeuvre == core::Manoeuvre::kPoint;
  const int m = rate_rows + (points ? 1 : 0);
  Eigen::Matrix<double, Eigen::Dynamic, 4> dc_dx = Eigen::Matrix<double, Eigen::Dynamic, 4>::Zero(m, 4);
  for (int r = 0; r < rate_rows; ++r) dc_dx(r, rates[r]) = 1.0;
  if (points) dc_dx.row(m - 1) = core::PointingResidualGradient(problem.target, xf).transpose();
  const Eigen::MatrixXd J = dc_dx * S;
  Eigen::VectorXd grad = Eigen::VectorXd::Zero(nz);
  grad(nz - 1) = 1.0;
  const Eigen::VectorXd nu = J.transpose().colPivHouseholderQr().solve(-grad);
  Multipliers out;
  out.stationarity_residual = (grad + J.transpose() * nu).norm();
  out.final_costate = dc_dx.transpose() * nu;
  return out;
}

// Fills summary.stationarity_residual; true when it exceeds the tolerance.
bool StationarityCheckFails(const SwitchingTimeProblem& problem, const BangBangSchedule& schedule,
                            const SwitchingTimeOptions& options, SwitchingTimeSummary& summary) {
  summary.stationarity_residual = KktMultipliers(problem, schedule, options.integration_tolerance).stationarity_residual;
  ++summary.integrations;
  return !(summary.stationarity_residual <= options.stationarity_tolerance);
}

// Newton's method on the KKT conditions of the fixed-structure problem, from where SLSQP
// stopped: unknowns z (switch times, t_f) and the multipliers nu of the equalities c(z) = 0,
//     F(z, nu) = (grad t_f + J(z)^T nu, c(z)) = 0,  J = dc/dz (the exact sensitivities),
// stepped with the KKT matrix [[W, J^T], [J, 0]], W = sum_k nu_k d^2 c_k / dz^2 by forward
// differences of J^T nu (one sensitivity integration per unknown). SLSQP's quasi-Newton model
// stalls on ill-conditioned structures (a narrow switch pair: a step that moves the pair's
// times by 1e-9 changes x(t_f) by 1e-3) and stops at FTOL with the constraints met to only
// 1e-5..1e-8; Newton converges quadratically there. It converges to any KKT point, so the
// answer is kept only as a minimum: the ordering holds, and the Hessian of the Lagrangian
// projected on the null space of J is positive semidefinite (second-order condition).
// Returns true with z polished; false (z unchanged) otherwise. `evaluations` counts the
// sensitivity integrations.
// SLSQP's stopping points farther than this from feasibility are not polished (Newton
// would wander to another structure's solution, or fail at a cost).
constexpr double kPolishResidual = 1e-3;

bool PolishKkt(const SwitchingTimeProblem& problem, const SwitchingTimeOptions& options,
               std::vector<double>& z_io, double time_left_ms, int* evaluations) {
  const auto start = std::chrono::steady_clock::now();
  StoEvaluator evaluator(problem, options);
  const int nz = evaluator.Dimension(), m = evaluator.EqualityCount();
  const int n1 = problem.structure.u1.switch_count;
  if (static_cast<int>(z_io.size()) != nz || m == 0) return false;
  evaluator.SetBranch(z_io.data());
  std::vector<double> res(m), grad(static_cast<size_t>(m) * nz);
  auto evaluate = [&](const std::vector<double>& z, Eigen::VectorXd& c, Eigen::MatrixXd& J) {
    const Evaluation& ev = evaluator.Evaluate(z.data());
    if (!ev.ok) return false;
    evaluator.Equalities(ev, res.data(), grad.data());
    c = Eigen::Map<const Eigen::VectorXd>(res.data(), m);
    J = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(grad.data(), m, nz);
    return true;
  };
  // Switch times ascending per control, in [0, t_f] (the STO's inequality constraints).
  auto ordered = [&](const std::vector<double>& z) {
    auto control_ok = [&](int offset, int n) {
      double prev = 0.0;
      for (int i = 0; i < n; ++i) {
        if (!(z[offset + i] >= prev)) return false;
        prev = z[offset + i];
      }
      return prev <= z[nz - 1];
    };
    return z[nz - 1] > 0.0 && control_ok(0, n1) && control_ok(n1, nz - 1 - n1);
  };
  Eigen::VectorXd e_tf = Eigen::VectorXd::Zero(nz);
  e_tf(nz - 1) = 1.0;
  std::vector<double> z = z_io;
  Eigen::VectorXd c;
  Eigen::MatrixXd J;
  const int before = evaluator.evaluations();
  auto done = [&](bool ok) {
    if (evaluations) *evaluations += evaluator.evaluations() - before;
    if (ok) z_io = z;
    return ok;
  };
  if (!ordered(z) || !evaluate(z, c, J)) return done(false);
  Eigen::VectorXd nu = J.transpose().colPivHouseholderQr().solve(-e_tf);
  auto residual_norm = [&](const Eigen::VectorXd& cc, const Eigen::MatrixXd& JJ, const Eigen::VectorXd& nn) {
    return std::sqrt((e_tf + JJ.transpose() * nn).squaredNorm() + cc.squaredNorm());
  };
  constexpr int kMaxIterations = 12;
  Eigen::MatrixXd W(nz, nz);
  for (int iteration = 0;; ++iteration) {
    const double stationarity = (e_tf + J.transpose() * nu).norm();
    // W by forward differences of J^T nu (needed for the step and the second-order check).
    const Eigen::VectorXd g0 = J.transpose() * nu;
    for (int j = 0; j < nz; ++j) {
      std::vector<double> zh = z;
      const double h = 1e-7 * std::max(1.0, z[nz - 1]);
      zh[j] += (j == nz - 1 || zh[j] + h <= z[nz - 1]) ? h : -h;
      Eigen::VectorXd ch;
      Eigen::MatrixXd Jh;
      if (!evaluate(zh, ch, Jh)) return done(false);
      W.col(j) = (Jh.transpose() * nu - g0) / (zh[j] - z[j]);
    }
    W = 0.5 * (W + W.transpose()).eval();
    if (c.lpNorm<Eigen::Infinity>() <= 0.01 * options.constraint_tolerance &&
        stationarity <= 1e-3 * options.stationarity_tolerance) {
      // Second-order condition on the null space of J (a minimum, not a saddle or maximum).
      const Eigen::FullPivLU<Eigen::MatrixXd> lu(J);
      if (lu.rank() < nz) {
        const Eigen::MatrixXd Z = lu.kernel();
        const Eigen::MatrixXd reduced = Z.transpose() * W * Z;
        const double smallest = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(0.5 * (reduced + reduced.transpose()))
                                    .eigenvalues()
                                    .minCoeff();
        if (smallest < -1e-6 * std::max(1.0, reduced.norm())) return done(false);
      }
      return done(true);
    }
    if (iteration >= kMaxIterations || Milliseconds(start) > time_left_ms) return done(false);
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(nz + m, nz + m);
    K.topLeftCorner(nz, nz) = W;
    K.topRightCorner(nz, m) = J.transpose();
    K.bottomLeftCorner(m, nz) = J;
    Eigen::VectorXd F(nz + m);
    F << e_tf + J.transpose() * nu, c;
    const Eigen::VectorXd step = K.colPivHouseholderQr().solve(-F);
    if (!step.allFinite()) return done(false);
    const double norm0 = residual_norm(c, J, nu);
    bool accepted = false;
    for (double alpha = 1.0; alpha >= 1.0 / 64.0 && !accepted; alpha *= 0.5) {
      std::vector<double> trial = z;
      for (int j = 0; j < nz; ++j) trial[j] += alpha * step(j);
      const Eigen::VectorXd nu_trial = nu + alpha * step.tail(m);
      Eigen::VectorXd c_trial;
      Eigen::MatrixXd J_trial;
      if (!ordered(trial) || !evaluate(trial, c_trial, J_trial)) continue;
      if (residual_norm(c_trial, J_trial, nu_trial) < (1.0 - 1e-4 * alpha) * norm0) {
        z = std::move(trial);
        nu = nu_trial;
        c = std::move(c_trial);
        J = std::move(J_trial);
        accepted = true;
      }
    }
    if (!accepted) return done(false);
  }
}

// Toggles the sign of a control on [a, b] within [0, tf].
void FlipInterval(ControlSchedule& c, double a, double b, double tf) {
  if (a <= 0.0) {
    c.initial_sign = -c.initial_sign;
  } else {
    c.switch_times.push_back(a);
  }
  if (b < tf) c.switch_times.push_back(b);
  std::sort(c.switch_times.begin(), c.switch_times.end());
}

}  // namespace

// ---------------------------------------------------------------------------------------
// Public types.

std::string BangBangStructure::ToString() const {
  auto one = [](const ControlStructure& c) {
    return std::string(c.initial_sign > 0 ? "+1" : "-1") + " x" + std::to_string(c.switch_count);
  };
  return "u1 " + one(u1) + ", u2 " + one(u2);
}

bool BangBangStructure::operator==(const BangBangStructure& o) const {
  return u1.initial_sign == o.u1.initial_sign && u1.switch_count == o.u1.switch_count &&
         u2.initial_sign == o.u2.initial_sign && u2.switch_count == o.u2.switch_count;
}

double ControlSchedule::ValueAt(double t) const {
  int count = 0;
  for (double tau : switch_times) count += tau <= t ? 1 : 0;
  return (count % 2 == 0) ? initial_sign : -initial_sign;
}

Control BangBangSchedule::ControlAt(double t) const { return Control(u1.ValueAt(t), u2.ValueAt(t)); }

BangBangStructure BangBangSchedule::Structure() const {
  BangBangStructure s;
  s.u1 = {u1.initial_sign, static_cast<int>(u1.switch_times.size())};
  s.u2 = {u2.initial_sign, static_cast<int>(u2.switch_times.size())};
  return s;
}

void BangBangSchedule::Validate() const {
  if (!std::isfinite(final_time) || final_time < 0.0) {
    ThrowInvalid("schedule final_time must be finite and >= 0, got " + Num(final_time));
  }
  ValidateSign(u1.initial_sign, "u1");
  ValidateSign(u2.initial_sign, "u2");
  for (const auto& [c, name] : {std::pair{&u1, "u1"}, std::pair{&u2, "u2"}}) {
    double prev = 0.0;
    for (size_t i = 0; i < c->switch_times.size(); ++i) {
      const double tau = c->switch_times[i];
      if (!std::isfinite(tau) || tau < prev || tau > final_time) {
        ThrowInvalid(std::string(name) + " switch time #" + std::to_string(i + 1) + " = " + Num(tau) +
                     " must be finite, ascending and in [0, final_time = " + Num(final_time) + "]");
      }
      prev = tau;
    }
  }
}

State PropagateBangBang(const Vehicle& vehicle, const State& x0, const BangBangSchedule& schedule,
                        double tolerance, PropagationStats* stats, int max_steps) {
  vehicle.Validate();
  if (max_steps < 1) ThrowInvalid("propagation max_steps must be >= 1, got " + std::to_string(max_steps));
  for (int i = 0; i < 4; ++i) {
    if (!std::isfinite(x0(i))) ThrowInvalid("initial state x" + std::to_string(i + 1) + " is not finite");
  }
  schedule.Validate();
  if (!(tolerance > 0.0 && tolerance <= 1e-3)) {
    ThrowInvalid("propagation tolerance must be in (0, 1e-3], got " + Num(tolerance));
  }
  std::vector<ArcBoundary> events;
  std::vector<Arc> arcs;
  BuildArcs(schedule.u1.initial_sign, schedule.u1.switch_times.data(),
            static_cast<int>(schedule.u1.switch_times.size()), schedule.u2.initial_sign,
            schedule.u2.switch_times.data(), static_cast<int>(schedule.u2.switch_times.size()),
            schedule.final_time, 0, events, arcs);
  PropagationStats local;
  const State x = Propagate(vehicle, x0, arcs, tolerance, max_steps, local);
  if (stats) {
    stats->steps += local.steps;
    stats->rejected_steps += local.rejected_steps;
    stats->function_evaluations += local.function_evaluations;
  }
  return x;
}

Eigen::Matrix<double, 4, Eigen::Dynamic> FinalStateSensitivity(const Vehicle& vehicle, const State& x0,
                                                               const BangBangSchedule& schedule, double tolerance,
                                                               State* final_state) {
  vehicle.Validate();
  for (int i = 0; i < 4; ++i) {
    if (!std::isfinite(x0(i))) ThrowInvalid("initial state x" + std::to_string(i + 1) + " is not finite");
  }
  schedule.Validate();
  if (!(tolerance > 0.0 && tolerance <= 1e-3)) {
    ThrowInvalid("propagation tolerance must be in (0, 1e-3], got " + Num(tolerance));
  }
  SensitivityWorkspace work;
  State x;
  Eigen::Matrix<double, 4, Eigen::Dynamic> sensitivity;
  ComputeSensitivity(vehicle, x0, schedule.u1.initial_sign, schedule.u1.switch_times.data(),
                     static_cast<int>(schedule.u1.switch_times.size()), schedule.u2.initial_sign,
                     schedule.u2.switch_times.data(), static_cast<int>(schedule.u2.switch_times.size()),
                     schedule.final_time, tolerance, 100000, work, x, sensitivity);
  if (final_state) *final_state = x;
  return sensitivity;
}

std::vector<State> SampleBangBang(const Vehicle& vehicle, const State& x0, const BangBangSchedule& schedule,
                                  const std::vector<double>& sample_times, double tolerance) {
  schedule.Validate();
  double prev = 0.0;
  for (size_t i = 0; i < sample_times.size(); ++i) {
    const double t = sample_times[i];
    if (!std::isfinite(t) || t < prev || t > schedule.final_time) {
      ThrowInvalid("sample time #" + std::to_string(i + 1) + " = " + Num(t) +
                   " must be finite, ascending and in [0, final_time = " + Num(schedule.final_time) + "]");
    }
    prev = t;
  }
  std::vector<State> out;
  out.reserve(sample_times.size());
  // Each sample is the end of a truncated schedule: arcs stay whole up to the sample time.
  State x = x0;
  double t_prev = 0.0;
  for (double t : sample_times) {
    BangBangSchedule piece;
    piece.final_time = t - t_prev;
    piece.u1.initial_sign = static_cast<int>(schedule.u1.ValueAt(t_prev));
    piece.u2.initial_sign = static_cast<int>(schedule.u2.ValueAt(t_prev));
    for (const auto& [src, dst] : {std::pair{&schedule.u1, &piece.u1}, std::pair{&schedule.u2, &piece.u2}}) {
      for (double tau : src->switch_times) {
        if (tau > t_prev && tau < t) dst->switch_times.push_back(tau - t_prev);
      }
    }
    x = PropagateBangBang(vehicle, x, piece, tolerance);
    out.push_back(x);
    t_prev = t;
  }
  return out;
}

void SwitchingTimeProblem::Validate() const {
  vehicle.Validate();
  if (manoeuvre != core::Manoeuvre::kPoint && manoeuvre != core::Manoeuvre::kStop) {
    ThrowInvalid("unknown manoeuvre (enum value " + std::to_string(static_cast<int>(manoeuvre)) + ")");
  }
  if (manoeuvre == core::Manoeuvre::kPoint) target.Validate();
  ValidateInitialState(initial_state, vehicle.model);
  ValidateStructure(structure, vehicle.model);
}

bool SwitchingTimeOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (!(integration_tolerance > 0.0 && integration_tolerance <= 1e-6)) {
    return fail("integration_tolerance must be in (0, 1e-6], got " + Num(integration_tolerance));
  }
  if (!(constraint_tolerance > 0.0 && constraint_tolerance < 1e-2)) {
    return fail("constraint_tolerance must be in (0, 1e-2), got " + Num(constraint_tolerance));
  }
  if (!(solver_constraint_tolerance > 0.0 && solver_constraint_tolerance <= constraint_tolerance)) {
    return fail("solver_constraint_tolerance must be in (0, constraint_tolerance], got " +
                Num(solver_constraint_tolerance));
  }
  if (!(time_tolerance > 0.0 && time_tolerance < 1e-3)) {
    return fail("time_tolerance must be in (0, 1e-3), got " + Num(time_tolerance));
  }
  if (!(stationarity_tolerance > 0.0 && stationarity_tolerance < 1.0)) {
    return fail("stationarity_tolerance must be in (0, 1), got " + Num(stationarity_tolerance));
  }
  if (max_evaluations < 1) return fail("max_evaluations must be >= 1, got " + std::to_string(max_evaluations));
  if (!(max_time_ms > 0.0)) return fail("max_time_ms must be > 0 (+inf: none), got " + Num(max_time_ms));
  if (max_integration_steps < 10) {
    return fail("max_integration_steps must be >= 10, got " + std::to_string(max_integration_steps));
  }
  if (!(collapsed_arc_fraction >= 0.0 && collapsed_arc_fraction < 0.1)) {
    return fail("collapsed_arc_fraction must be in [0, 0.1), got " + Num(collapsed_arc_fraction));
  }
  if (!(max_final_time_factor > 1.0 && std::isfinite(max_final_time_factor))) {
    return fail("max_final_time_factor must be finite and > 1, got " + Num(max_final_time_factor));
  }
  return true;
}

std::string_view SwitchingTimeStatusName(SwitchingTimeStatus status) {
  switch (status) {
    case SwitchingTimeStatus::kConverged: return "converged";
    case SwitchingTimeStatus::kConstraintsViolated: return "constraints_violated";
    case SwitchingTimeStatus::kPointsAway: return "points_away";
    case SwitchingTimeStatus::kNotStationary: return "not_stationary";
    case SwitchingTimeStatus::kEvaluationLimit: return "evaluation_limit";
    case SwitchingTimeStatus::kSolverFailure: return "solver_failure";
    case SwitchingTimeStatus::kIntegrationFailure: return "integration_failure";
    case SwitchingTimeStatus::kTimeLimit: return "time_limit";
  }
  return "unknown";
}

double SwitchingTimeSummary::MaxResidual() const {
  return std::max({std::abs(rate1_residual), std::abs(rate2_residual), std::abs(pointing_residual)});
}

std::string SwitchingTimeSummary::BriefReport() const {
  std::ostringstream out;
  out << SwitchingTimeStatusName(status) << ": " << effective_structure.ToString()
      << " tf=" << Fixed(final_time, 12) << " u1=" << TimesToString(schedule.u1.switch_times)
      << " u2=" << TimesToString(schedule.u2.switch_times) << " residual=" << Sci(MaxResidual(), 1)
      << " kkt=" << Sci(stationarity_residual, 1) << " evals=" << evaluations << " restarts=" << restarts << " " << Fixed(solve_time_ms, 2) << " ms";
  if (sign_check.computed) out << " sign_violation=" << Sci(sign_check.violation, 1);
  if (requested_structure != effective_structure) out << " (asked " << requested_structure.ToString() << ")";
  if (!IsConverged()) out << " -- " << message;
  return out.str();
}

double ReferenceFinalTime(const SwitchingTimeProblem& problem) {
  problem.Validate();
  const Vehicle& v = problem.vehicle;
  const State& x = problem.initial_state;
  const core::MassProperties& m = v.mass;
  if (problem.manoeuvre == core::Manoeuvre::kStop) {
    // Momentum to take out of each joint over the torque that takes it out: |p_i| / Q_i
    // with p = M(theta2) q' (p1 changes only by Q1, p2 also by dT/dtheta2). Summed, not
    // maxed: a scale for guesses and the bound on t_f, not a bound itself.
    const Eigen::Vector2d p = core::MassMatrix(m, x(2)) * Eigen::Vector2d(x(1), x(3));
    double t = 0.0;
    if (v.model == Model::A) {
      t = std::abs(p(0)) / v.torque_limit_1;
    } else if (v.model == Model::B) {
      t = m.I2 * std::abs(x(3)) / v.torque_limit_2;
    } else {
      t = std::abs(p(0)) / (v.torque_limit_1 + (1.0 - v.Alpha()) * v.torque_limit_2) +
          std::abs(p(1)) / v.torque_limit_2;
    }
    return std::max(t, 1e-3);
  }
  double inertia, torque, rate, pointing;
  if (v.model == Model::A) {
    inertia = m.I3 + m.I2 + 2.0 * m.I4 * std::cos(x(2));
    torque = v.torque_limit_1;
    rate = x(1);
  } else {
    inertia = m.I2;
    torque = v.torque_limit_2;
    rate = x(1) + x(3);
  }
  pointing = x(0) + x(2);
  const double turn = std::abs(core::WrapAngle(problem.target.angle_rad - pointing));
  const double t = 2.0 * std::sqrt(inertia * turn / torque) + inertia * std::abs(rate) / torque;
  return std::max(t, 1e-3);
}

SwitchingTimeSummary SolveSwitchingTimes(const SwitchingTimeProblem& problem, const SwitchingTimeGuess& guess,
                                         const SwitchingTimeOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  problem.Validate();
  std::string error;
  if (!options.IsValid(&error)) ThrowInvalid("invalid SwitchingTimeOptions: " + error);
  if (!(std::isfinite(guess.final_time) && guess.final_time > 0.0)) {
    ThrowInvalid("guess final_time must be finite and > 0, got " + Num(guess.final_time));
  }
  const BangBangStructure& s = problem.structure;
  if (static_cast<int>(guess.u1_switch_times.size()) != s.u1.switch_count ||
      static_cast<int>(guess.u2_switch_times.size()) != s.u2.switch_count) {
    ThrowInvalid("guess has " + std::to_string(guess.u1_switch_times.size()) + " u1 and " +
                 std::to_string(guess.u2_switch_times.size()) + " u2 switch times; the structure " +
                 s.ToString() + " needs " + std::to_string(s.u1.switch_count) + " and " +
                 std::to_string(s.u2.switch_count));
  }
  BangBangSchedule initial;
  initial.final_time = guess.final_time;
  initial.u1 = {s.u1.initial_sign, guess.u1_switch_times};
  initial.u2 = {s.u2.initial_sign, guess.u2_switch_times};
  try {
    initial.Validate();
  } catch (const std::invalid_argument& e) {
    ThrowInvalid(std::string("bad guess: ") + e.what());
  }

  const double tf_max = std::max(options.max_final_time_factor * ReferenceFinalTime(problem),
                                 2.0 * guess.final_time);
  SwitchingTimeSummary summary;
  summary.requested_structure = s;
  SwitchingTimeProblem current = problem;
  BangBangSchedule schedule = initial;
  constexpr int kMaxRestarts = 6;
  int loose_restarts = 0;
  // Fallback if a simpler structure fails after an arc collapsed.
  bool have_fallback = false;
  SwitchingTimeSummary fallback;

  for (;;) {
    const double time_left_ms = options.max_time_ms - Milliseconds(start);
    if (!(time_left_ms > 0.0)) {
      summary.status = SwitchingTimeStatus::kTimeLimit;
      summary.message = "max_time_ms of " + Num(options.max_time_ms) + " ms ran out after " +
                        std::to_string(summary.restarts) + " restart(s)";
      break;
    }
    NloptRun run = RunSlsqp(current, options, VectorFromSchedule(schedule), tf_max, time_left_ms);
    summary.evaluations += run.evaluations;
    summary.integrations += run.evaluations;
    summary.nlopt_result = nlopt_result_to_string(run.code);
    schedule = ScheduleFromVector(current.structure, run.z);
    summary.schedule = schedule;
    summary.final_time = schedule.final_time;
    summary.effective_structure = current.structure;
    if (run.failed_evaluations > kMaxFailedEvaluations) {
      summary.status = SwitchingTimeStatus::kIntegrationFailure;
      summary.message = "stopped after " + std::to_string(run.failed_evaluations) +
                        " failed propagations during SLSQP; last: " + run.failure;
      break;
    }
    try {
      Recheck(current, options, summary);
    } catch (const std::exception& e) {
      summary.status = SwitchingTimeStatus::kIntegrationFailure;
      summary.message = std::string("re-check propagation failed: ") + e.what();
      break;
    }
    if (run.code < 0 && run.code != NLOPT_ROUNDOFF_LIMITED) {
      summary.status = SwitchingTimeStatus::kSolverFailure;
      summary.message = std::string("NLopt SLSQP returned ") + summary.nlopt_result;
      break;
    }
    const bool feasible = summary.MaxResidual() <= options.constraint_tolerance;
    // Collapsed arcs: solve the simpler structure from here (the point is feasible for it).
    const double threshold = options.collapsed_arc_fraction * schedule.final_time;
    BangBangSchedule reduced = schedule;
    const bool c1 = RemoveCollapsedArcs(reduced.u1, reduced.final_time, threshold);
    const bool c2 = RemoveCollapsedArcs(reduced.u2, reduced.final_time, threshold);
    if ((c1 || c2) && summary.restarts < kMaxRestarts) {
      if (feasible && summary.points_at_target) {
        fallback = summary;
        fallback.status = SwitchingTimeStatus::kConverged;
        have_fallback = true;
      }
      ++summary.restarts;
      current.structure = reduced.Structure();
      schedule = reduced;
      continue;
    }
    const bool stopped = run.code > 0 || run.code == NLOPT_ROUNDOFF_LIMITED;
    if (stopped && !feasible && loose_restarts < 2 && summary.restarts < kMaxRestarts) {
      // SLSQP stopped short of the tolerance (or on roundoff): restart its quasi-Newton model.
      ++loose_restarts;
      ++summary.restarts;
      continue;
    }
    if (run.code == NLOPT_MAXTIME_REACHED) {
      summary.status = SwitchingTimeStatus::kTimeLimit;
      summary.message = "SLSQP stopped at max_time_ms (" + Num(options.max_time_ms) + " ms); residual " +
                        Sci(summary.MaxResidual(), 2);
    } else if (run.code == NLOPT_MAXEVAL_REACHED) {
      summary.status = SwitchingTimeStatus::kEvaluationLimit;
      summary.message = "SLSQP used all " + std::to_string(options.max_evaluations) +
                        " evaluations; residual " + Sci(summary.MaxResidual(), 2);
    } else if (!feasible) {
      summary.status = SwitchingTimeStatus::kConstraintsViolated;
      summary.message = "SLSQP stopped (" + summary.nlopt_result + ") but the re-integrated residual " +
                        Sci(summary.MaxResidual(), 2) + " exceeds " + Sci(options.constraint_tolerance, 1);
    } else if (!summary.points_at_target) {
      summary.status = SwitchingTimeStatus::kPointsAway;
      summary.message = "constraints met but link 2 points away from the target (pointing error " +
                        Fixed(summary.pointing_error_rad, 3) + " rad)";
    } else if (StationarityCheckFails(current, schedule, options, summary)) {
      summary.status = SwitchingTimeStatus::kNotStationary;
      summary.message = "feasible, but grad t_f is not in the span of the constraint gradients (residual " +
                        Sci(summary.stationarity_residual, 2) + " > " + Sci(options.stationarity_tolerance, 1) +
                        "): not a local minimum";
    } else {
      summary.status = SwitchingTimeStatus::kConverged;
      summary.message = "feasible local minimum (" + summary.nlopt_result + ")";
    }
    break;
  }
  // SLSQP stopped near a solution without meeting the tolerances: Newton on the KKT conditions.
  const bool near = summary.MaxResidual() <= kPolishResidual;
  if (near && (summary.status == SwitchingTimeStatus::kConstraintsViolated ||
               summary.status == SwitchingTimeStatus::kNotStationary ||
               summary.status == SwitchingTimeStatus::kEvaluationLimit)) {
    std::vector<double> z = VectorFromSchedule(schedule);
    int evaluations = 0;
    const bool polished_ok = PolishKkt(current, options, z, options.max_time_ms - Milliseconds(start), &evaluations);
    summary.evaluations += evaluations;
    summary.integrations += evaluations;
    if (polished_ok) {
      SwitchingTimeSummary polished = summary;
      polished.schedule = ScheduleFromVector(current.structure, z);
      try {
        Recheck(current, options, polished);
        const bool collapsed = polished.shortest_arc < options.collapsed_arc_fraction * polished.final_time;
        if (!collapsed && polished.MaxResidual() <= options.constraint_tolerance && polished.points_at_target &&
            !StationarityCheckFails(current, polished.schedule, options, polished)) {
          polished.status = SwitchingTimeStatus::kConverged;
          polished.message = "feasible local minimum (SLSQP stopped at " + Sci(summary.MaxResidual(), 2) +
                             " (" + summary.nlopt_result + "); Newton on the KKT conditions from there)";
          summary = polished;
        }
      } catch (const std::exception&) {
        // The polished point does not integrate: keep SLSQP's verdict.
      }
    }
  }
  if (!summary.IsConverged() && have_fallback) {
    const int evaluations = summary.evaluations, integrations = summary.integrations, restarts = summary.restarts;
    summary = fallback;
    summary.evaluations = evaluations;
    summary.integrations = integrations;
    summary.restarts = restarts;
    summary.message = "feasible local minimum with a collapsed arc; the simpler structure did not converge";
  }
  summary.solve_time_ms = Milliseconds(start);
  return summary;
}

SwitchingSignCheck CheckSwitchingSigns(const SwitchingTimeProblem& problem, const BangBangSchedule& schedule,
                                       int samples, double tolerance) {
  problem.Validate();
  schedule.Validate();
  if (samples < 2) ThrowInvalid("sign check needs at least 2 samples, got " + std::to_string(samples));
  if (!(tolerance > 0.0 && tolerance <= 1e-3)) {
    ThrowInvalid("sign check tolerance must be in (0, 1e-3], got " + Num(tolerance));
  }
  const Vehicle& v = problem.vehicle;
  const Multipliers mult = KktMultipliers(problem, schedule, tolerance);
  // Arcs of the schedule, cut further at the sample times.
  std::vector<ArcBoundary> events;
  std::vector<Arc> arcs;
  BuildArcs(schedule.u1.initial_sign, schedule.u1.switch_times.data(),
            static_cast<int>(schedule.u1.switch_times.size()), schedule.u2.initial_sign,
            schedule.u2.switch_times.data(), static_cast<int>(schedule.u2.switch_times.size()),
            schedule.final_time, 0, events, arcs);
  const double tf = schedule.final_time;
  // Pieces: the arcs cut at the sample times. A piece end that is a switch of control i is
  // not a sample for i (H_ui = 0 there by the KKT conditions; its sign is round-off).
  std::vector<Arc> pieces;
  std::vector<std::array<bool, 2>> start_is_switch, end_is_switch;
  for (size_t a = 0; a < arcs.size(); ++a) {
    const Arc& arc = arcs[a];
    std::array<bool, 2> at_start{false, false}, at_end{false, false};
    for (const ArcBoundary& e : events) {
      if (e.time == arc.start && arc.start > 0.0) at_start[e.control] = true;
      if (e.time == arc.end && arc.end < tf) at_end[e.control] = true;
    }
    double start = arc.start;
    std::array<bool, 2> first_flags = at_start;
    const int first = static_cast<int>(std::ceil(arc.start / tf * (samples - 1)));
    for (int k = std::max(first, 0); k < samples; ++k) {
      const double t = tf * k / (samples - 1);
      if (t <= start) continue;
      if (t >= arc.end) break;
      pieces.push_back(Arc{start, t, arc.u});
      start_is_switch.push_back(first_flags);
      end_is_switch.push_back({false, false});
      first_flags = {false, false};
      start = t;
    }
    pieces.push_back(Arc{start, arc.end, arc.u});
    start_is_switch.push_back(first_flags);
    end_is_switch.push_back(at_end);
  }
  const size_t n = pieces.size();
  std::vector<core::StateJacobian> transitions(n);
  std::vector<State> starts(n), ends(n);
  Augmented y;
  y.col(0) = problem.initial_state;
  double step = 0.25;
  PropagationStats stats;
  for (size_t k = 0; k < n; ++k) {
    starts[k] = y.col(0);
    const Control u = pieces[k].u;
    y.rightCols<4>().setIdentity();
    auto rhs = [&](const Augmented& a) -> Augmented {
      Augmented d;
      const State x = a.col(0);
      d.col(0) = core::StateDerivative(v, x, u);
      d.rightCols<4>() = core::StateJacobianOf(v, x, u) * a.rightCols<4>();
      return d;
    };
    auto norm = [tolerance](const Augmented& d, const Augmented& a) {
      return StateErrorNorm(d.col(0), a.col(0), tolerance);
    };
    IntegrateArc(rhs, norm, y, pieces[k].end - pieces[k].start, step, 100000, stats);
    transitions[k] = y.rightCols<4>();
    ends[k] = y.col(0);
  }
  const State xf = y.col(0);
  // lambda at both ends of each piece: lambda(end_k) = Phi(t_f, end_k)^T lambda(t_f) and
  // lambda(start_k) = Phi_k^T lambda(end_k), walking back from t_f. Both ends are checked with
  // the piece's control, so a wrong sign on a short last (or first) arc is seen at t_f (or 0).
  const bool drives[2] = {core::DrivesControl(v.model, 0), core::DrivesControl(v.model, 1)};
  std::vector<Eigen::Vector2d> switching_start(n), switching_end(n);
  auto switching_at = [&](const State& x, const State& lam) {
    Eigen::Vector2d h;
    for (int i = 0; i < 2; ++i) {
      Control plus = Control::Zero(), minus = Control::Zero();
      plus(i) = 1.0;
      minus(i) = -1.0;
      const State g = 0.5 * (core::StateDerivative(v, x, plus) - core::StateDerivative(v, x, minus));
      h(i) = drives[i] ? lam.dot(g) : 0.0;
    }
    return h;
  };
  State lambda = mult.final_costate;
  for (size_t k = n; k-- > 0;) {
    switching_end[k] = switching_at(ends[k], lambda);
    lambda = transitions[k].transpose() * lambda;
    switching_start[k] = switching_at(starts[k], lambda);
  }
  SwitchingSignCheck out;
  out.computed = true;
  out.final_costate = mult.final_costate;
  out.initial_costate = lambda;
  out.stationarity_residual = mult.stationarity_residual;
  out.hamiltonian_final = 1.0 + mult.final_costate.dot(core::StateDerivative(v, xf, arcs.back().u));
  out.violation = -kInf;
  for (int i = 0; i < 2; ++i) {
    if (!drives[i]) continue;
    double scale = 0.0;
    for (size_t k = 0; k < n; ++k) {
      scale = std::max({scale, std::abs(switching_start[k](i)), std::abs(switching_end[k](i))});
    }
    if (!(scale > 0.0)) continue;
    for (size_t k = 0; k < n; ++k) {
      if (pieces[k].end <= pieces[k].start) continue;  // zero-length piece at a coincident switch
      const double start_value = start_is_switch[k][i] ? -kInf : pieces[k].u(i) * switching_start[k](i) / scale;
      const double end_value = end_is_switch[k][i] ? -kInf : pieces[k].u(i) * switching_end[k](i) / scale;
      for (const auto& [value, time] : {std::pair{start_value, pieces[k].start}, std::pair{end_value, pieces[k].end}}) {
        if (value > out.violation) {
          out.violation = value;
          out.control = i;
          out.time = time;
        }
      }
    }
  }
  return out;
}

std::vector<BangBangStructure> DefaultStructures(Model model, core::Manoeuvre manoeuvre) {
  std::vector<BangBangStructure> out;
  if (manoeuvre == core::Manoeuvre::kStop) {
    // A stop has one (A, B) or two (C, D) terminal conditions and t_f free: a constant
    // control stops a one-axis model; C and D need at least one switch between them.
    for (int sign1 : {-1, +1}) {
      for (int sign2 : {-1, +1}) {
        for (int n1 = 0; n1 <= 2; ++n1) {
          for (int n2 = 0; n2 <= 2; ++n2) {
            const bool one_axis = core::IsOneAxis(model);
            if (one_axis ? (n1 != 0 || n2 != 0) : (n1 == 0 && n2 == 0)) continue;
            if (model == Model::A && sign2 != +1) continue;  // u2: the lock's, not a control
            if (model == Model::B && sign1 != +1) continue;
            BangBangStructure s;
            s.u1 = {sign1, n1};
            s.u2 = {sign2, n2};
            out.push_back(s);
          }
        }
      }
    }
    return out;
  }
  if (core::IsOneAxis(model)) {
    for (int n = 1; n <= 3; ++n) {
      for (int sign : {+1, -1}) {
        BangBangStructure s;
        if (model == Model::A) {
          s.u1 = {sign, n};
          s.u2 = {+1, 0};
        } else {
          s.u1 = {+1, 0};
          s.u2 = {sign, n};
        }
        out.push_back(s);
      }
    }
    return out;
  }
  for (int n1 = 1; n1 <= 3; ++n1) {
    for (int n2 = 1; n2 <= 2; ++n2) {
      for (int sign2 : {+1, -1}) {
        for (int sign1 : {-1, +1}) {
          BangBangStructure s;
          s.u1 = {sign1, n1};
          s.u2 = {sign2, n2};
          out.push_back(s);
        }
      }
    }
  }
  return out;
}

bool StructureSearchOptions::IsValid(std::string* error) const {
  if (starts_per_structure < 1 || starts_per_structure > 100) {
    if (error) *error = "starts_per_structure must be in [1, 100], got " + std::to_string(starts_per_structure);
    return false;
  }
  if (max_refinements < 0 || max_refinements > 20) {
    if (error) *error = "max_refinements must be in [0, 20], got " + std::to_string(max_refinements);
    return false;
  }
  if (!(sign_violation_tolerance > 0.0)) {
    if (error) *error = "sign_violation_tolerance must be > 0, got " + Num(sign_violation_tolerance);
    return false;
  }
  if (sign_check_samples < 2) {
    if (error) *error = "sign_check_samples must be >= 2, got " + std::to_string(sign_check_samples);
    return false;
  }
  if (!(max_solve_time_ms > 0.0)) {
    if (error) *error = "max_solve_time_ms must be > 0, got " + Num(max_solve_time_ms);
    return false;
  }
  for (const BangBangStructure& s : structures) {
    if (std::abs(s.u1.initial_sign) != 1 || std::abs(s.u2.initial_sign) != 1 || s.u1.switch_count < 0 ||
        s.u2.switch_count < 0 || s.u1.switch_count > kMaxSwitchCount || s.u2.switch_count > kMaxSwitchCount) {
      if (error) *error = "malformed structure " + s.ToString();
      return false;
    }
  }
  return solver.IsValid(error);
}

std::string StructureSearchSummary::BriefReport() const {
  std::ostringstream out;
  if (found) {
    out << "best " << best.BriefReport() << "\n";
    out << "runner-up relative gap " << Sci(runner_up_relative_gap, 2) << "\n";
  } else {
    out << "no structure converged\n";
  }
  out << solves << " solves, " << integrations << " integrations, " << Fixed(solve_time_ms, 1) << " ms\n";
  for (const SwitchingTimeSummary& c : candidates) out << "  " << c.requested_structure.ToString() << ": " << c.BriefReport() << "\n";
  return out.str();
}

namespace {

// The search of SearchSwitchingStructures / SearchStopStructures for `base` (its structure
// is ignored: every structure of the options is tried).
StructureSearchSummary SearchStructures(const SwitchingTimeProblem& base, const StructureSearchOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  std::string error;
  if (!options.IsValid(&error)) ThrowInvalid("invalid StructureSearchOptions: " + error);
  const std::vector<BangBangStructure> structures =
      options.structures.empty() ? DefaultStructures(base.vehicle.model, base.manoeuvre) : options.structures;
  SwitchingTimeProblem problem = base;
  problem.structure = structures.front();
  // The sign check's problem: `base` with the structure of the schedule checked.
  auto with_structure = [&base](const BangBangStructure& s) {
    SwitchingTimeProblem p = base;
    p.structure = s;
    return p;
  };
  for (const BangBangStructure& s : structures) {
    problem.structure = s;
    problem.Validate();  // throws with the reason
  }
  const double t_ref = ReferenceFinalTime(problem);

  StructureSearchSummary out;
  std::mt19937 rng(options.seed);
  std::uniform_real_distribution<double> jitter(-0.4, 0.4);
  std::uniform_real_distribution<double> scale(0.4, 2.0);
  const double fixed_scales[] = {1.0, 0.7, 1.4, 0.5, 2.0};
  auto out_of_time = [&] {
    if (!(Milliseconds(start) > options.max_solve_time_ms)) return false;
    out.timed_out = true;
    return true;
  };
  // Each solve gets at most what is left of the search's budget.
  auto solver_options = [&] {
    SwitchingTimeOptions o = options.solver;
    o.max_time_ms = std::min(o.max_time_ms, std::max(options.max_solve_time_ms - Milliseconds(start), 1e-3));
    return o;
  };
  for (const BangBangStructure& s : structures) {
    if (out_of_time()) break;
    problem.structure = s;
    SwitchingTimeSummary best_of_structure;
    bool have = false;
    for (int k = 0; k < options.starts_per_structure; ++k) {
      if (k > 0 && out_of_time()) break;
      SwitchingTimeGuess guess;
      guess.final_time = t_ref * (k < 5 ? fixed_scales[k] : scale(rng));
      auto spread = [&](int n, std::vector<double>& times) {
        for (int i = 0; i < n; ++i) {
          double fraction = (i + 1.0) / (n + 1.0);
          if (k > 0) fraction += jitter(rng) / (n + 1.0);
          times.push_back(std::clamp(fraction, 0.02, 0.98) * guess.final_time);
        }
        std::sort(times.begin(), times.end());
      };
      spread(s.u1.switch_count, guess.u1_switch_times);
      spread(s.u2.switch_count, guess.u2_switch_times);
      SwitchingTimeSummary r = SolveSwitchingTimes(problem, guess, solver_options());
      if (r.status == SwitchingTimeStatus::kTimeLimit) out.timed_out = true;
      ++out.solves;
      out.integrations += r.integrations;
      const bool better = !have || (r.IsConverged() && (!best_of_structure.IsConverged() ||
                                                         r.final_time < best_of_structure.final_time));
      if (better) {
        best_of_structure = r;
        have = true;
      }
    }
    out.candidates.push_back(best_of_structure);
  }
  for (const SwitchingTimeSummary& c : out.candidates) {
    if (!c.IsConverged()) continue;
    // Prefer the faster; on a tie to 1e-12 relative prefer fewer switches.
    const auto switches = [](const SwitchingTimeSummary& x) {
      return x.effective_structure.u1.switch_count + x.effective_structure.u2.switch_count;
    };
    if (!out.found || c.final_time < out.best.final_time * (1.0 - 1e-12) ||
        (c.final_time <= out.best.final_time * (1.0 + 1e-12) && switches(c) < switches(out.best))) {
      out.best = c;
      out.found = true;
    }
  }
  // Pontryagin sign check of the best; where (18) is violated, add a switch pair there.
  if (out.found && options.max_refinements > 0) {
    out.best.sign_check = CheckSwitchingSigns(with_structure(out.best.effective_structure),
                                              out.best.schedule, options.sign_check_samples,
                                              options.solver.integration_tolerance);
    for (int round = 0; round < options.max_refinements; ++round) {
      if (out_of_time()) break;
      const SwitchingSignCheck check = out.best.sign_check;
      if (!(check.violation > options.sign_violation_tolerance)) break;
      // Flip the violating control around the worst time, on a sub-interval of its arc there:
      // at t_f (or 0) the flip covers the end of the last (start of the first) arc; inside an
      // arc it is a new pair. A wide and a narrow pair are tried (new pairs are born narrow).
      bool improved = false;
      for (double width_fraction : {1e-3, 1e-5}) {
        BangBangSchedule refined = out.best.schedule;
        const double tf = refined.final_time;
        ControlSchedule& c = check.control == 0 ? refined.u1 : refined.u2;
        double arc_start = 0.0, arc_end = tf;
        for (double tau : c.switch_times) {
          if (tau <= check.time) arc_start = tau;
          if (tau > check.time) {
            arc_end = tau;
            break;
          }
        }
        const double w = width_fraction * tf;
        if (check.time >= tf * (1.0 - 1e-12)) {
          FlipInterval(c, std::max(check.time - std::min(w, 0.5 * (arc_end - arc_start)), arc_start), tf, tf);
        } else if (check.time <= tf * 1e-12) {
          FlipInterval(c, 0.0, std::min(std::min(w, 0.5 * (arc_end - arc_start)), arc_end), tf);
        } else {
          const double half = std::min(w, 0.25 * std::min(check.time - arc_start, arc_end - check.time));
          if (!(half > 0.0)) continue;
          FlipInterval(c, check.time - half, check.time + half, tf);
        }
        problem.structure = refined.Structure();
        SwitchingTimeGuess guess{tf, refined.u1.switch_times, refined.u2.switch_times};
        SwitchingTimeSummary r = SolveSwitchingTimes(problem, guess, solver_options());
        if (r.status == SwitchingTimeStatus::kTimeLimit) out.timed_out = true;
        ++out.solves;
        ++out.refinements;
        out.integrations += r.integrations;
        if (r.IsConverged()) {
          r.sign_check = CheckSwitchingSigns(with_structure(r.effective_structure), r.schedule,
                                             options.sign_check_samples, options.solver.integration_tolerance);
        }
        out.candidates.push_back(r);
        if (r.IsConverged() && r.final_time < out.best.final_time) {
          out.best = r;
          improved = true;
          break;
        }
      }
      if (!improved) break;
    }
  }
  out.runner_up_relative_gap = kInf;
  if (out.found) {
    for (const SwitchingTimeSummary& c : out.candidates) {
      if (!c.IsConverged() || c.effective_structure == out.best.effective_structure) continue;
      out.runner_up_relative_gap =
          std::min(out.runner_up_relative_gap, (c.final_time - out.best.final_time) / out.best.final_time);
    }
  }
  out.solve_time_ms = Milliseconds(start);
  return out;
}

}  // namespace

StructureSearchSummary SearchSwitchingStructures(const Vehicle& vehicle, const State& initial_state,
                                                 const core::Target& target, const StructureSearchOptions& options) {
  SwitchingTimeProblem problem;
  problem.vehicle = vehicle;
  problem.initial_state = initial_state;
  problem.target = target;
  return SearchStructures(problem, options);
}

StructureSearchSummary SearchStopStructures(const Vehicle& vehicle, const State& initial_state,
                                            const StructureSearchOptions& options) {
  SwitchingTimeProblem problem;
  problem.vehicle = vehicle;
  problem.initial_state = initial_state;
  problem.manoeuvre = core::Manoeuvre::kStop;
  return SearchStructures(problem, options);
}

}  // namespace retarget::planner
