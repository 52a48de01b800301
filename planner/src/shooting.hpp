// Shooting function of the two-point boundary-value problem of Sec. III, its Newton solver
// and the minimizing-boundary-condition method of Sec. IV (NLopt SLSQP). Internal to
// retarget_planner.
//
// Unknowns p: the costates of the driven joints at t = 0 and t_f (C, D: lambda1..4, t_f;
// A: lambda1, lambda2, t_f; B: lambda3, lambda4, t_f). Residual r(p), from one integration:
//   C, D: (x2(t_f), x4(t_f), e(t_f), (22) at t_f, H(0))
//   A:    (x2(t_f), e(t_f), H(0));   B: (x4(t_f), e(t_f), H(0))
// where e = core::PointingError is the signed pointing angle. Its zeros are the zeros of (12)
// at which link 2 points at the target (not away), and its gradient is parallel to that of
// (12) there, so the transversality condition (22) derived from (12) is unchanged; using e
// keeps the solver off the pointing-away extremals, which can be faster (a turn the other
// way) and satisfy every other condition. H(0) = 0 fixes the scale of lambda (lambda0 = 1);
// H is constant along the extremal, so H(t_f) = 0, Eq. (23), follows.
#pragma once

#include "retarget/planner/extremal.hpp"

#include <Eigen/Core>

#include <chrono>
#include <string>
#include <vector>

namespace retarget::planner::detail {

/// The problem as the solver sees it.
struct ShootingProblem {
  core::Vehicle vehicle;
  core::State initial_state = core::State::Zero();
  core::Target target;
};

/// Why a step of the search failed: the kind the pipeline decides by, and the text that
/// reports it. Failures of several steps are joined: the texts with "; ", the kinds by
/// Worst (a singular arc seen anywhere is a singular arc).
struct Failure {
  FailureKind kind = FailureKind::kNone;
  std::string text;

  /// The more telling of two kinds: singular arc, then time limit, then numerical.
  static FailureKind Worst(FailureKind a, FailureKind b) {
    auto rank = [](FailureKind k) {
      switch (k) {
        case FailureKind::kSingularArc: return 3;
        case FailureKind::kTimeLimit: return 2;
        case FailureKind::kNumerical: return 1;
        case FailureKind::kNone: break;
      }
      return 0;
    };
    return rank(a) >= rank(b) ? a : b;
  }
  /// Replaces this failure.
  void Set(FailureKind k, std::string t) {
    kind = k;
    text = std::move(t);
  }
  /// Appends another step's failure, its text after `prefix`.
  void Add(const std::string& prefix, const Failure& other) { Add(other.kind, prefix + other.text); }
  /// Appends a failure of kind k with text t.
  void Add(FailureKind k, const std::string& t) {
    if (!text.empty()) text += "; ";
    text += t;
    kind = Worst(kind, k);
  }
  /// Prefixes the text (the kind is kept).
  void Prefix(const std::string& p) { text = p + text; }
  bool SingularArc() const { return kind == FailureKind::kSingularArc; }
};

/// Work counters shared by everything one Solve does.
struct WorkCounters {
  int integrations = 0;
  int iterations = 0;
};

/// Wall-clock budget of one Solve.
class Deadline {
 public:
  explicit Deadline(double budget_ms)
      : start_(std::chrono::steady_clock::now()), budget_ms_(budget_ms) {}
  double ElapsedMs() const {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_)
        .count();
  }
  bool Expired() const { return budget_ms_ > 0.0 && ElapsedMs() > budget_ms_; }

 private:
  std::chrono::steady_clock::time_point start_;
  double budget_ms_;
};

/// A square system r(p) = 0 solved by SolveNewton.
class ResidualFunction {
 public:
  virtual ~ResidualFunction() = default;
  virtual int size() const = 0;
  /// False when r cannot be evaluated at p (integration failure, inadmissible p).
  virtual bool Evaluate(const Eigen::VectorXd& p, Eigen::VectorXd* r) = 0;
  /// Jacobian at p, where r = r(p) was the latest successful Evaluate.
  virtual bool Jacobian(const Eigen::VectorXd& p, const Eigen::VectorXd& r, Eigen::MatrixXd* J) = 0;
  /// t_f inside p (the last unknown), used to limit steps.
  double FinalTimeOf(const Eigen::VectorXd& p) const { return p(p.size() - 1); }
};

/// The event-located shooting map: r(p) and its finite-difference Jacobian.
class ShootingFunction : public ResidualFunction {
 public:
  ShootingFunction(const ShootingProblem& problem, double tolerance, int max_switches,
                   WorkCounters* counters);

  /// 3 for models A and B, 5 for C and D.
  int size() const override { return n_; }
  const ShootingProblem& problem() const { return problem_; }
  void set_tolerance(double tolerance) { tolerance_ = tolerance; }
  double tolerance() const { return tolerance_; }

  Eigen::VectorXd Pack(const Costate& lambda0, double final_time) const;
  Costate CostateOf(const Eigen::VectorXd& p) const;
  /// Which entry of lambda the i-th unknown is.
  int CostateIndex(int i) const { return costate_index_[i]; }

  bool Evaluate(const Eigen::VectorXd& p, Eigen::VectorXd* r) override;
  /// Integrates once; false when the integration fails (traj->failure says why).
  bool Evaluate(const Eigen::VectorXd& p, Eigen::VectorXd* r, ExtremalTrajectory* traj,
                bool keep_dense = false);
  /// Forward differences in the costates (one integration each), analytic in t_f (the rates
  /// of the final conditions) and in the H(0) row. False if a perturbed integration fails.
  bool Jacobian(const Eigen::VectorXd& p, const Eigen::VectorXd& r, Eigen::MatrixXd* J) override;
  /// The trajectory of the latest successful Evaluate.
  const ExtremalTrajectory& last_trajectory() const { return last_; }

 private:
  void ResidualFrom(const Eigen::VectorXd& p, const ExtremalTrajectory& traj,
                    Eigen::VectorXd* r) const;

  ShootingProblem problem_;
  double tolerance_;
  int max_switches_;
  WorkCounters* counters_;
  int n_;
  int costate_index_[4];  // which lambda entries the first n-1 unknowns are
  ExtremalTrajectory last_;
  Eigen::VectorXd last_p_;
};

/// A bang-bang structure: the control on the first arc and which control flips at each
/// switch, in time order.
struct SwitchStructure {
  core::Control initial_control = core::Control::Zero();
  std::vector<int> switch_controls;
};

/// The structure-fixed shooting map: unknowns (costates, switching times tau_k, t_f),
/// residuals (the boundary rows of ShootingFunction, then H_{c_k}(tau_k) for each switch).
/// Smooth in p for a fixed structure, so Newton converges also where switches are being
/// born or are very close together.
class StructuredShooting : public ResidualFunction {
 public:
  StructuredShooting(const ShootingProblem& problem, SwitchStructure structure, double tolerance,
                     WorkCounters* counters);
  int size() const override { return n_; }
  const SwitchStructure& structure() const { return structure_; }
  Eigen::VectorXd Pack(const Costate& lambda0, const std::vector<double>& switch_times,
                       double final_time) const;
  Costate CostateOf(const Eigen::VectorXd& p) const;
  std::vector<double> SwitchTimesOf(const Eigen::VectorXd& p) const;
  bool Evaluate(const Eigen::VectorXd& p, Eigen::VectorXd* r) override;
  bool Jacobian(const Eigen::VectorXd& p, const Eigen::VectorXd& r, Eigen::MatrixXd* J) override;
  /// Rewrites the equations of close pairs of switches of one control (closer than
  /// `fraction` t_f in `switch_times`): H(tau_a) = H(tau_b) = 0 becomes their mean and their
  /// divided difference, which stays well conditioned as the pair shrinks (at the birth of a
  /// pair from a tangential zero both equations tend to the same one).
  void DesingularisePairs(const std::vector<double>& switch_times, double final_time,
                          double fraction = 0.1);

 private:
  bool Integrate(const Eigen::VectorXd& p, ScheduledTrajectory* traj);
  std::vector<std::pair<int, int>> pairs_;  // indices (a, b) into the switches
  ShootingProblem problem_;
  SwitchStructure structure_;
  double tolerance_;
  WorkCounters* counters_;
  int n_costates_;
  int n_;
  int costate_index_[4];
  ScheduledTrajectory last_;
  Eigen::VectorXd last_p_;
};

struct NewtonOptions {
  int max_iterations = 25;
  double residual_tolerance = 1e-11;  ///< stop when max |r_i| is below this
  bool allow_broyden = true;          ///< rank-one updates between finite-difference Jacobians
  const Eigen::MatrixXd* initial_jacobian = nullptr;  ///< start Broyden from this (warm start)
};

struct SolveOutcome {
  bool converged = false;
  Eigen::VectorXd p;
  Eigen::VectorXd r;
  Eigen::MatrixXd jacobian;  ///< the latest Jacobian (finite-difference or Broyden)
  int iterations = 0;
  std::string failure;
  FailureKind failure_kind = FailureKind::kNone;  ///< kNumerical or kTimeLimit when not converged
};

/// Damped Newton on r(p) = 0 from p0, with backtracking on |r| and Broyden updates.
SolveOutcome SolveNewton(ResidualFunction& F, const Eigen::VectorXd& p0,
                         const NewtonOptions& options, const Deadline& deadline,
                         WorkCounters* counters);

struct MbcOptions {
  int max_iterations = 60;
  double constraint_tolerance = 1e-10;
};

/// The minimizing-boundary-condition method of Sec. IV: step one minimises H(0)^2 subject
/// to (26) (the final rates and the pointing condition), step two adds (22); both with
/// NLopt's LD_SLSQP and the finite-difference Jacobian as gradients. Returns the final
/// iterate (converged = the constraints of step two hold to constraint_tolerance and
/// |H(0)| is below it: SLSQP's own success code is not trusted).
SolveOutcome SolveMinimizingBoundaryCondition(ShootingFunction& F, const Eigen::VectorXd& p0,
                                              const MbcOptions& options,
                                              const Deadline& deadline);

}  // namespace retarget::planner::detail
