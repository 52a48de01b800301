#include "shooting.hpp"

#include <nlopt.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <limits>
#include <memory>

namespace retarget::planner::detail {
namespace {

using core::Model;

// Gradient of the signed pointing error e = atan2(cross, dot) (core::PointingError).
core::State PointingErrorGradient(const core::Target& target, const core::State& x) {
  const double inv_r = target.InverseDistance();
  const double phi = target.angle_rad - x(0) - x(2);
  const double sp = std::sin(phi), cp = std::cos(phi);
  const double s3 = std::sin(x(2)), c3 = std::cos(x(2));
  const double cross = sp + s3 * inv_r;
  const double dot = cp - c3 * inv_r;
  const double d1_cross = -cp, d3_cross = -cp + c3 * inv_r;
  const double d1_dot = sp, d3_dot = sp + s3 * inv_r;
  const double denom = cross * cross + dot * dot;
  core::State g = core::State::Zero();
  g(0) = (dot * d1_cross - cross * d1_dot) / denom;
  g(2) = (dot * d3_cross - cross * d3_dot) / denom;
  return g;
}

// d(22)/dx and d(22)/dlambda.
void TransversalityGradients(const core::Target& target, const core::State& x,
                             const Costate& lambda, core::State* dx, Costate* dlambda) {
  const double inv_r = target.InverseDistance();
  const double phi = target.angle_rad - x(0) - x(2);
  const double sp = std::sin(phi), cp = std::cos(phi);
  *dx = core::State::Zero();
  (*dx)(0) = (lambda(2) - lambda(0)) * sp;
  (*dx)(2) = -lambda(0) * std::sin(x(2)) * inv_r + (lambda(2) - lambda(0)) * sp;
  *dlambda = Costate::Zero();
  (*dlambda)(0) = std::cos(x(2)) * inv_r - cp;
  (*dlambda)(2) = cp;
}

double MaxAbs(const Eigen::VectorXd& v) { return v.size() ? v.cwiseAbs().maxCoeff() : 0.0; }

std::string Short(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g", v);
  return buffer;
}

// The costates that are unknowns of the shooting problem: lambda1, lambda2 of the free
// shoulder (model A), lambda3, lambda4 of the free elbow (model B), all four (C, D). Writes
// their indices into `index` and returns how many there are.
int FreeCostates(Model model, int index[4]) {
  switch (model) {
    case Model::A:
      index[0] = 0;
      index[1] = 1;
      return 2;
    case Model::B:
      index[0] = 2;
      index[1] = 3;
      return 2;
    case Model::C:
    case Model::D:
    default:
      for (int i = 0; i < 4; ++i) index[i] = i;
      return 4;
  }
}

}  // namespace

ShootingFunction::ShootingFunction(const ShootingProblem& problem, double tolerance,
                                   int max_switches, WorkCounters* counters)
    : problem_(problem), tolerance_(tolerance), max_switches_(max_switches), counters_(counters) {
  n_ = FreeCostates(problem.vehicle.model, costate_index_) + 1;  // + t_f
}

Eigen::VectorXd ShootingFunction::Pack(const Costate& lambda0, double final_time) const {
  Eigen::VectorXd p(n_);
  for (int i = 0; i < n_ - 1; ++i) p(i) = lambda0(costate_index_[i]);
  p(n_ - 1) = final_time;
  return p;
}

Costate ShootingFunction::CostateOf(const Eigen::VectorXd& p) const {
  Costate lambda = Costate::Zero();
  for (int i = 0; i < n_ - 1; ++i) lambda(costate_index_[i]) = p(i);
  return lambda;
}

void ShootingFunction::ResidualFrom(const Eigen::VectorXd& p, const ExtremalTrajectory& traj,
                                    Eigen::VectorXd* r) const {
  const core::State& xf = traj.final_state;
  const core::Vehicle& v = problem_.vehicle;
  r->resize(n_);
  const double h0 = Hamiltonian(v, problem_.initial_state, CostateOf(p), traj.initial_control);
  const double e = core::PointingError(problem_.target, xf);
  if (v.model == Model::A) {
    *r << xf(1), e, h0;
  } else if (v.model == Model::B) {
    *r << xf(3), e, h0;
  } else {
    *r << xf(1), xf(3), e, core::TransversalityResidual(problem_.target, xf, traj.final_costate),
        h0;
  }
}

bool ShootingFunction::Evaluate(const Eigen::VectorXd& p, Eigen::VectorXd* r,
                                ExtremalTrajectory* traj, bool keep_dense) {
  if (!(FinalTimeOf(p) > 0.0) || !p.allFinite()) {
    traj->ok = false;
    traj->failure = "t_f must be > 0";
    traj->failure_kind = FailureKind::kNumerical;
    return false;
  }
  ExtremalIntegrationOptions options;
  options.tolerance = tolerance_;
  options.max_switches = max_switches_;
  options.keep_dense_output = keep_dense;
  // Keep runaway iterates cheap: a sane slew needs tens of steps.
  options.max_steps = 4000;
  if (counters_) ++counters_->integrations;
  *traj = IntegrateExtremal(problem_.vehicle, problem_.initial_state, CostateOf(p),
                            FinalTimeOf(p), options);
  if (!traj->ok) return false;
  ResidualFrom(p, *traj, r);
  if (!r->allFinite()) return false;
  last_ = *traj;
  last_.pieces.clear();
  last_p_ = p;
  return true;
}

bool ShootingFunction::Evaluate(const Eigen::VectorXd& p, Eigen::VectorXd* r) {
  ExtremalTrajectory traj;
  return Evaluate(p, r, &traj);
}

bool ShootingFunction::Jacobian(const Eigen::VectorXd& p, const Eigen::VectorXd& r,
                                Eigen::MatrixXd* J) {
  if (last_p_.size() != p.size() || last_p_ != p) {
    Eigen::VectorXd r_again;
    if (!Evaluate(p, &r_again)) return false;
  }
  const ExtremalTrajectory traj = last_;
  J->setZero(n_, n_);
  const core::Vehicle& v = problem_.vehicle;
  const double lambda_scale = std::max(p.head(n_ - 1).cwiseAbs().maxCoeff(), 1e-12);
  const double step_rel = std::max(std::sqrt(tolerance_), 1e-8);
  for (int j = 0; j < n_ - 1; ++j) {
    Eigen::VectorXd q = p;
    q(j) += step_rel * lambda_scale;
    Eigen::VectorXd rq;
    ExtremalTrajectory tq;
    if (!Evaluate(q, &rq, &tq)) return false;
    J->col(j) = (rq - r) / (q(j) - p(j));
  }
  last_ = traj;
  last_p_ = p;
  // H(0) row, analytic: dH(0)/dlambda = f(x0, u0); it does not depend on t_f.
  const core::State f0 = core::StateDerivative(v, problem_.initial_state, traj.initial_control);
  for (int j = 0; j < n_ - 1; ++j) (*J)(n_ - 1, j) = f0(costate_index_[j]);
  (*J)(n_ - 1, n_ - 1) = 0.0;
  // t_f column, analytic: the final conditions move with the final rates.
  const core::State& xf = traj.final_state;
  const Costate& lf = traj.final_costate;
  const core::State xdot = core::StateDerivative(v, xf, traj.final_control);
  const Costate ldot = CostateDerivative(v, xf, lf, traj.final_control);
  const double de = PointingErrorGradient(problem_.target, xf).dot(xdot);
  if (v.model == Model::A) {
    (*J)(0, 2) = xdot(1);
    (*J)(1, 2) = de;
  } else if (v.model == Model::B) {
    (*J)(0, 2) = xdot(3);
    (*J)(1, 2) = de;
  } else {
    core::State dT_dx;
    Costate dT_dl;
    TransversalityGradients(problem_.target, xf, lf, &dT_dx, &dT_dl);
    (*J)(0, 4) = xdot(1);
    (*J)(1, 4) = xdot(3);
    (*J)(2, 4) = de;
    (*J)(3, 4) = dT_dx.dot(xdot) + dT_dl.dot(ldot);
  }
  return J->allFinite();
}

// ---------------------------------------------------------------------------------------------

StructuredShooting::StructuredShooting(const ShootingProblem& problem, SwitchStructure structure,
                                       double tolerance, WorkCounters* counters)
    : problem_(problem), structure_(std::move(structure)), tolerance_(tolerance),
      counters_(counters) {
  n_costates_ = FreeCostates(problem.vehicle.model, costate_index_);
  n_ = n_costates_ + static_cast<int>(structure_.switch_controls.size()) + 1;
}

Eigen::VectorXd StructuredShooting::Pack(const Costate& lambda0,
                                         const std::vector<double>& switch_times,
                                         double final_time) const {
  Eigen::VectorXd p(n_);
  for (int i = 0; i < n_costates_; ++i) p(i) = lambda0(costate_index_[i]);
  for (std::size_t k = 0; k < switch_times.size(); ++k) p(n_costates_ + k) = switch_times[k];
  p(n_ - 1) = final_time;
  return p;
}

Costate StructuredShooting::CostateOf(const Eigen::VectorXd& p) const {
  Costate lambda = Costate::Zero();
  for (int i = 0; i < n_costates_; ++i) lambda(costate_index_[i]) = p(i);
  return lambda;
}

std::vector<double> StructuredShooting::SwitchTimesOf(const Eigen::VectorXd& p) const {
  std::vector<double> times(structure_.switch_controls.size());
  for (std::size_t k = 0; k < times.size(); ++k) times[k] = p(n_costates_ + k);
  return times;
}

bool StructuredShooting::Integrate(const Eigen::VectorXd& p, ScheduledTrajectory* traj) {
  if (!p.allFinite() || !(FinalTimeOf(p) > 0.0)) return false;
  std::vector<ScheduledSwitch> switches(structure_.switch_controls.size());
  for (std::size_t k = 0; k < switches.size(); ++k) {
    switches[k].time = p(n_costates_ + k);
    switches[k].control = structure_.switch_controls[k];
  }
  if (counters_) ++counters_->integrations;
  *traj = IntegrateScheduled(problem_.vehicle, problem_.initial_state, CostateOf(p),
                             structure_.initial_control, switches, FinalTimeOf(p), tolerance_,
                             4000);
  return traj->ok;
}

bool StructuredShooting::Evaluate(const Eigen::VectorXd& p, Eigen::VectorXd* r) {
  ScheduledTrajectory traj;
  if (!Integrate(p, &traj)) return false;
  const core::Vehicle& v = problem_.vehicle;
  const core::State& xf = traj.final_state;
  const int boundary = n_costates_ + 1;
  r->resize(n_);
  const double h0 = Hamiltonian(v, problem_.initial_state, CostateOf(p), structure_.initial_control);
  const double e = core::PointingError(problem_.target, xf);
  if (v.model == Model::A) {
    r->head(3) << xf(1), e, h0;
  } else if (v.model == Model::B) {
    r->head(3) << xf(3), e, h0;
  } else {
    r->head(5) << xf(1), xf(3), e,
        core::TransversalityResidual(problem_.target, xf, traj.final_costate), h0;
  }
  for (std::size_t k = 0; k < traj.switching_at_switch.size(); ++k) {
    (*r)(boundary + k) = traj.switching_at_switch[k];
  }
  for (const auto& [a, b] : pairs_) {
    const double sa = traj.switching_at_switch[a], sb = traj.switching_at_switch[b];
    double gap = p(n_costates_ + b) - p(n_costates_ + a);
    const double floor = 1e-12 * FinalTimeOf(p);
    if (std::abs(gap) < floor) gap = gap < 0.0 ? -floor : floor;
    (*r)(boundary + a) = 0.5 * (sa + sb);
    (*r)(boundary + b) = (sb - sa) / gap * FinalTimeOf(p);
  }
  if (!r->allFinite()) return false;
  last_ = traj;
  last_p_ = p;
  return true;
}

void StructuredShooting::DesingularisePairs(const std::vector<double>& switch_times,
                                            double final_time, double fraction) {
  pairs_.clear();
  std::vector<bool> used(switch_times.size(), false);
  for (std::size_t a = 0; a < switch_times.size(); ++a) {
    if (used[a]) continue;
    // The nearest later switch of the same control.
    int best = -1;
    double gap = fraction * final_time;
    for (std::size_t b = 0; b < switch_times.size(); ++b) {
      if (b == a || used[b] || structure_.switch_controls[b] != structure_.switch_controls[a]) continue;
      const double d = switch_times[b] - switch_times[a];
      if (d >= 0.0 && d < gap) {
        gap = d;
        best = static_cast<int>(b);
      }
    }
    if (best >= 0) {
      pairs_.push_back({static_cast<int>(a), best});
      used[a] = used[best] = true;
    }
  }
}

bool StructuredShooting::Jacobian(const Eigen::VectorXd& p, const Eigen::VectorXd& r,
                                  Eigen::MatrixXd* J) {
  if (last_p_.size() != p.size() || last_p_ != p) {
    Eigen::VectorXd r_again;
    if (!Evaluate(p, &r_again)) return false;
  }
  const ScheduledTrajectory traj = last_;
  const core::Vehicle& v = problem_.vehicle;
  J->setZero(n_, n_);
  const int boundary = n_costates_ + 1;
  const double step_rel = std::max(std::sqrt(tolerance_), 1e-8);
  const double lambda_scale = std::max(p.head(n_costates_).cwiseAbs().maxCoeff(), 1e-12);
  const double tf = FinalTimeOf(p);
  for (int j = 0; j < n_ - 1; ++j) {
    Eigen::VectorXd q = p;
    double h;
    if (j < n_costates_) {
      h = step_rel * lambda_scale;
    } else {
      // Switching time: step forward unless that would pass t_f.
      h = step_rel * tf;
      if (p(j) + h > tf) h = -h;
    }
    q(j) += h;
    Eigen::VectorXd rq;
    if (!Evaluate(q, &rq)) return false;
    J->col(j) = (rq - r) / (q(j) - p(j));
  }
  last_ = traj;
  last_p_ = p;
  // H(0) row: analytic in the costates; independent of the times.
  const core::State f0 =
      core::StateDerivative(v, problem_.initial_state, structure_.initial_control);
  J->row(boundary - 1).setZero();
  for (int j = 0; j < n_costates_; ++j) (*J)(boundary - 1, j) = f0(costate_index_[j]);
  // t_f column: analytic for the final conditions; the switching rows do not depend on t_f.
  const core::State& xf = traj.final_state;
  const Costate& lf = traj.final_costate;
  const core::State xdot = core::StateDerivative(v, xf, traj.final_control);
  const Costate ldot = CostateDerivative(v, xf, lf, traj.final_control);
  const double de = PointingErrorGradient(problem_.target, xf).dot(xdot);
  J->col(n_ - 1).setZero();
  if (v.model == Model::A) {
    (*J)(0, n_ - 1) = xdot(1);
    (*J)(1, n_ - 1) = de;
  } else if (v.model == Model::B) {
    (*J)(0, n_ - 1) = xdot(3);
    (*J)(1, n_ - 1) = de;
  } else {
    core::State dT_dx;
    Costate dT_dl;
    TransversalityGradients(problem_.target, xf, lf, &dT_dx, &dT_dl);
    (*J)(0, n_ - 1) = xdot(1);
    (*J)(1, n_ - 1) = xdot(3);
    (*J)(2, n_ - 1) = de;
    (*J)(3, n_ - 1) = dT_dx.dot(xdot) + dT_dl.dot(ldot);
  }
  return J->allFinite();
}

// ---------------------------------------------------------------------------------------------

SolveOutcome SolveNewton(ResidualFunction& F, const Eigen::VectorXd& p0,
                         const NewtonOptions& options, const Deadline& deadline,
                         WorkCounters* counters) {
  SolveOutcome out;
  out.p = p0;
  const int n = F.size();
  if (!F.Evaluate(out.p, &out.r)) {
    out.failure = "initial guess does not integrate";
    return out;
  }
  Eigen::MatrixXd J;
  bool jacobian_fresh = false;
  bool have_jacobian = false;
  if (options.initial_jacobian && options.initial_jacobian->rows() == n &&
      options.initial_jacobian->cols() == n && options.allow_broyden) {
    J = *options.initial_jacobian;
    have_jacobian = true;
  }
  int stalls = 0;
  for (int iter = 0; iter < options.max_iterations; ++iter) {
    if (MaxAbs(out.r) <= options.residual_tolerance) {
      out.converged = true;
      out.jacobian = J;
      return out;
    }
    if (deadline.Expired()) {
      out.failure = "time budget exhausted";
      out.failure_kind = FailureKind::kTimeLimit;
      return out;
    }
    if (!have_jacobian || !options.allow_broyden) {
      if (!F.Jacobian(out.p, out.r, &J)) {
        out.failure = "Jacobian: a perturbed integration failed";
        return out;
      }
      have_jacobian = true;
      jacobian_fresh = true;
    }
    ++out.iterations;
    if (counters) ++counters->iterations;
    const double norm0 = out.r.norm();
    const double tf = F.FinalTimeOf(out.p);
    auto limited = [&](Eigen::VectorXd dp) {
      // t_f may change by at most half its value per step.
      const double dtf = std::abs(dp(n - 1));
      if (dtf > 0.5 * tf) dp *= 0.5 * tf / dtf;
      return dp;
    };
    Eigen::VectorXd p_new, r_new;
    bool accepted = false;
    auto line_search = [&](const Eigen::VectorXd& direction) {
      if (!direction.allFinite()) return false;
      const Eigen::VectorXd dp = limited(direction);
      double alpha = 1.0;
      for (int ls = 0; ls < 8; ++ls) {
        p_new = out.p + alpha * dp;
        if (F.Evaluate(p_new, &r_new) && r_new.norm() < (1.0 - 1e-4 * alpha) * norm0) return true;
        alpha *= 0.5;
      }
      return false;
    };
    accepted = line_search(J.colPivHouseholderQr().solve(-out.r));
    if (!accepted && jacobian_fresh) {
      // Minimum-norm step: where the system is rank-deficient (e.g. no switch left, so some
      // costate directions do not affect the residual) it takes the smallest correction.
      // The threshold is set before the decomposition: set after it, it changes rank() but not
      // the factors, and solve() then applies Householder coefficients that were never
      // computed (uninitialised memory, seen by valgrind: the same solve gave different
      // iteration counts from call to call).
      Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(J.rows(), J.cols());
      cod.setThreshold(1e-10);
      cod.compute(J);
      accepted = line_search(cod.solve(-out.r));
    }
    if (!accepted && jacobian_fresh) {
      // Levenberg-Marquardt steps of growing damping.
      const Eigen::MatrixXd JtJ = J.transpose() * J;
      const Eigen::VectorXd g = J.transpose() * out.r;
      const Eigen::VectorXd d = JtJ.diagonal().cwiseMax(1e-12 * JtJ.diagonal().maxCoeff());
      for (double mu : {1e-3, 1e-2, 1e-1, 1.0, 10.0}) {
        Eigen::MatrixXd A = JtJ;
        A.diagonal() += mu * d;
        const Eigen::VectorXd dp = limited(A.ldlt().solve(-g));
        if (!dp.allFinite()) continue;
        p_new = out.p + dp;
        if (F.Evaluate(p_new, &r_new) && r_new.norm() < (1.0 - 1e-4) * norm0) {
          accepted = true;
          break;
        }
      }
    }
    if (!accepted) {
      if (!jacobian_fresh) {  // the Broyden matrix misled the search: rebuild and retry
        have_jacobian = false;
        continue;
      }
      out.failure = "no descent step (residual " + Short(MaxAbs(out.r)) + ")";
      return out;
    }
    const double ratio = r_new.norm() / norm0;
    stalls = ratio > 0.9 ? stalls + 1 : 0;
    if (stalls >= 4) {
      out.p = p_new;
      out.r = r_new;
      out.failure = "stalled (residual " + Short(MaxAbs(out.r)) + ")";
      return out;
    }
    // Broyden update for the next iteration (rebuild when progress is slow).
    const Eigen::VectorXd s = p_new - out.p;
    if (options.allow_broyden && ratio < 0.5 && s.squaredNorm() > 0.0) {
      const Eigen::VectorXd y = r_new - out.r;
      J += ((y - J * s) * s.transpose()) / s.squaredNorm();
      jacobian_fresh = false;
    } else {
      have_jacobian = false;
    }
    out.p = p_new;
    out.r = r_new;
  }
  out.converged = MaxAbs(out.r) <= options.residual_tolerance;
  out.jacobian = J;
  if (!out.converged) {
    out.failure = "Newton iteration limit (residual " + Short(MaxAbs(out.r)) + ")";
  }
  return out;
}

namespace {

// Evaluation cache shared by the NLopt objective and constraint callbacks (SLSQP asks for
// both at the same point).
struct MbcContext {
  ShootingFunction* F = nullptr;
  const Deadline* deadline = nullptr;
  nlopt_opt opt = nullptr;
  int n = 0;
  int constraints = 0;  // leading residual rows used as equality constraints
  Eigen::VectorXd p;
  Eigen::VectorXd r;
  Eigen::MatrixXd J;
  bool valid = false;
  bool have_jacobian = false;
  bool ok = false;
  int evaluations = 0;

  bool Ensure(const double* x, bool need_jacobian) {
    Eigen::Map<const Eigen::VectorXd> xv(x, n);
    if (!valid || xv != p) {
      p = xv;
      valid = true;
      have_jacobian = false;
      ++evaluations;
      ok = F->Evaluate(p, &r);
    }
    if (ok && need_jacobian && !have_jacobian) {
      ok = F->Jacobian(p, r, &J);
      have_jacobian = true;
    }
    if (deadline->Expired()) nlopt_force_stop(opt);
    return ok;
  }
};

double MbcObjective(unsigned n, const double* x, double* grad, void* data) {
  auto* c = static_cast<MbcContext*>(data);
  if (!c->Ensure(x, grad != nullptr)) {
    if (grad) std::fill(grad, grad + n, 0.0);
    return 1e10;  // an iterate that does not integrate: steer away
  }
  const double h0 = c->r(c->n - 1);
  if (grad) {
    for (unsigned j = 0; j < n; ++j) grad[j] = 2.0 * h0 * c->J(c->n - 1, j);
  }
  return h0 * h0;
}

void MbcConstraints(unsigned m, double* result, unsigned n, const double* x, double* grad,
                    void* data) {
  auto* c = static_cast<MbcContext*>(data);
  if (!c->Ensure(x, grad != nullptr)) {
    for (unsigned i = 0; i < m; ++i) result[i] = 1e5;
    if (grad) std::fill(grad, grad + m * n, 0.0);
    return;
  }
  for (unsigned i = 0; i < m; ++i) {
    result[i] = c->r(i);
    if (grad) {
      for (unsigned j = 0; j < n; ++j) grad[i * n + j] = c->J(i, j);
    }
  }
}

}  // namespace

SolveOutcome SolveMinimizingBoundaryCondition(ShootingFunction& F, const Eigen::VectorXd& p0,
                                              const MbcOptions& options,
                                              const Deadline& deadline) {
  SolveOutcome out;
  out.p = p0;
  const int n = F.size();
  // Step one: the constraints (26) = every residual row but (22) and H(0); step two adds (22).
  // Models A and B have no (22): a single step.
  const bool one_axis = (n == 3);
  const int step_constraints[2] = {one_axis ? 2 : 3, one_axis ? 2 : 4};
  const int steps = one_axis ? 1 : 2;
  const double tf0 = F.FinalTimeOf(p0);

  for (int step = 0; step < steps; ++step) {
    if (deadline.Expired()) break;
    std::unique_ptr<nlopt_opt_s, decltype(&nlopt_destroy)> opt(
        nlopt_create(NLOPT_LD_SLSQP, static_cast<unsigned>(n)), &nlopt_destroy);
    MbcContext ctx;
    ctx.F = &F;
    ctx.deadline = &deadline;
    ctx.opt = opt.get();
    ctx.n = n;
    ctx.constraints = step_constraints[step];
    std::vector<double> lower(n, -HUGE_VAL), upper(n, HUGE_VAL);
    lower[n - 1] = tf0 / 50.0;
    upper[n - 1] = tf0 * 50.0;
    nlopt_set_lower_bounds(opt.get(), lower.data());
    nlopt_set_upper_bounds(opt.get(), upper.data());
    nlopt_set_min_objective(opt.get(), &MbcObjective, &ctx);
    std::vector<double> tol(ctx.constraints, options.constraint_tolerance);
    nlopt_add_equality_mconstraint(opt.get(), ctx.constraints, &MbcConstraints, &ctx, tol.data());
    nlopt_set_xtol_rel(opt.get(), 1e-13);
    nlopt_set_ftol_abs(opt.get(), 1e-24);
    nlopt_set_maxeval(opt.get(), options.max_iterations);
    std::vector<double> x(out.p.data(), out.p.data() + n);
    double value = 0.0;
    nlopt_optimize(opt.get(), x.data(), &value);  // its code is not trusted: re-checked below
    out.iterations += ctx.evaluations;
    Eigen::Map<Eigen::VectorXd> xv(x.data(), n);
    if (xv.allFinite() && xv(n - 1) > 0.0) out.p = xv;
  }
  if (F.Evaluate(out.p, &out.r)) {
    out.converged = MaxAbs(out.r) <= options.constraint_tolerance;
    if (!out.converged) out.failure = "SLSQP stopped with residual " + Short(MaxAbs(out.r));
  } else {
    out.failure = "SLSQP iterate does not integrate: " + F.last_trajectory().failure;
  }
  return out;
}

}  // namespace retarget::planner::detail
