// The state-costate (Euler-Lagrange) system of the minimum-time pointing problem and its
// integration with the bang-bang control law, Secs. II-III of the paper.
//
//   H(x, u, lambda) = lambda0 + lambda^T f(x, u),  lambda0 = 1,                    Eq. (13)
//   f(x, u) = f0(x) + G(x) u  (core::Drift, core::ControlInput),                   Eqs. (5)-(8)
//   lambda' = -(df/dx)^T lambda  (core::StateJacobianOf, analytic),                Eq. (14)
//   H_ui = lambda^T g_i(x)  (g_i = column i of G: the paper's (16)-(17) times the positive
//          factor T_max_i / det M, so the signs, hence (18), are the same),
//   u_i = -sign(H_ui),                                                             Eq. (18)
//   d/dt H_ui = lambda^T (dg_i/dtheta2 * x4 - (df/dx) g_i)   (derived here; it replaces
//          the misprinted (19)-(20), ERRATA.md). It is continuous across switches of u_i
//          and jumps when the other control switches.
//
// Models A and B use the same code with one control: the locked joint's state and costate
// stay constant (its rate is zero) and only the driven joint's switching function is used.
#pragma once

#include "retarget/core/dynamics.hpp"
#include "retarget/planner/planner.hpp"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace retarget::planner {

/// Control matrix of the driven controls: core::ControlInput for C and D; for model A only
/// column 1 (shoulder torque on the locked-elbow inertia I3 + I2 + 2 I4 cos x3), for model B
/// only column 2 (elbow torque on I2). Columns of locked controls are zero.
core::ControlMatrix DrivenControlInput(const core::Vehicle& vehicle, const core::State& x);

/// Hamiltonian H = 1 + lambda^T f(x, u), Eq. (13) with lambda0 = 1.
double Hamiltonian(const core::Vehicle& vehicle, const core::State& x, const Costate& lambda,
                   const core::Control& u);

/// Costate rate lambda' = -(df/dx)^T lambda, Eq. (14) (locked joints' entries are zero).
Costate CostateDerivative(const core::Vehicle& vehicle, const core::State& x,
                          const Costate& lambda, const core::Control& u);

/// Switching functions (H_u1, H_u2) = lambda^T g_i(x), Eqs. (16)-(17) up to T_max_i / det M.
/// The entry of a control that model A or B does not drive is 0.
Eigen::Vector2d SwitchingFunctions(const core::Vehicle& vehicle, const core::State& x,
                                   const Costate& lambda);

/// Time derivatives of the switching functions along the extremal under control u:
/// lambda^T (dg_i/dtheta2 x4 - (df/dx) g_i), the corrected Eqs. (19)-(20).
Eigen::Vector2d SwitchingFunctionDerivatives(const core::Vehicle& vehicle, const core::State& x,
                                             const Costate& lambda, const core::Control& u);

/// Bang-bang control of Eq. (18): u_i = -sign(H_ui). Where H_ui is exactly 0 the sign of its
/// derivative decides (the control the function is about to demand); 0 if both vanish.
/// Controls a model does not drive are 0.
core::Control BangBangControl(const core::Vehicle& vehicle, const core::State& x,
                              const Costate& lambda);

/// The 7th-order interpolant of (x, lambda) over one integration step, with the control
/// applied on it.
struct DensePiece {
  double t0 = 0.0, t1 = 0.0;  ///< the part of the step used: [t0, t1] (t1 < t0 + h at a switch)
  double h = 0.0;             ///< the full step the interpolant was built on
  core::Control control = core::Control::Zero();
  Eigen::Matrix<double, 8, 1> y0;
  Eigen::Matrix<double, 8, 1> F[7];
};

/// (x, lambda) at t from a list of pieces covering [0, t_f] (clamped to the ends), and the
/// control of the piece containing t. Throws std::logic_error when `pieces` is empty.
Eigen::Matrix<double, 8, 1> EvaluatePieces(const std::vector<DensePiece>& pieces, double t,
                                           core::Control* control = nullptr);

/// One switch of a control found by event location.
struct SwitchEvent {
  double time = 0.0;     ///< plan time of the zero of H_ui
  int control = 0;       ///< 0 for u1, 1 for u2
  double new_sign = 0.0; ///< the control's value after the switch
  double rate = 0.0;     ///< d/dt H_ui at the switch (0 would be a tangential zero)
};

/// Every sign change of the driven switching functions along the pieces (scanned at
/// `samples_per_piece` points per piece, then located by Brent's method), in time order;
/// SwitchEvent::new_sign is the control (18) demands after the zero.
std::vector<SwitchEvent> FindSwitchingZeros(const core::Vehicle& vehicle,
                                                   const std::vector<DensePiece>& pieces,
                                                   int samples_per_piece = 8);

/// Options of one integration of the state-costate system.
struct ExtremalIntegrationOptions {
  double tolerance = 1e-12;  ///< relative and absolute local error tolerance (DOP853)
  int max_switches = 24;     ///< more switches than this stops the integration (chattering)
  int max_steps = 20000;     ///< step budget; exceeding it is a failure
  bool keep_dense_output = false;  ///< keep every step's interpolant (for sampling / checks)
};

/// What kind of failure an integration or a step of the search met. The planner decides by
/// the kind (a singular arc is reported as PlanStatus::kSingularArc), never by the text.
enum class FailureKind {
  kNone,         ///< no failure
  kNumerical,    ///< did not converge, the integration failed, an inadmissible guess, ...
  kSingularArc,  ///< a switching function and its rate vanish together, or bang-bang
                 ///< chatters (more switches than allowed): a singular arc, Eq. (21)
  kTimeLimit,    ///< the solve's wall-time budget ran out
};

/// Result of integrating the state-costate system from (x(0), lambda(0)) over [0, t_f].
struct ExtremalTrajectory {
  bool ok = false;          ///< false: the integration failed (see failure)
  std::string failure;      ///< why it failed
  FailureKind failure_kind = FailureKind::kNone;  ///< its kind (kNone when ok)
  double final_time = 0.0;  ///< t_f integrated to
  core::State final_state = core::State::Zero();
  Costate final_costate = Costate::Zero();
  core::Control initial_control = core::Control::Zero();  ///< control on the first arc
  core::Control final_control = core::Control::Zero();    ///< control on the last arc
  std::vector<SwitchEvent> switches;                      ///< in time order
  double hamiltonian_max_abs = 0.0;  ///< max |H| over the step end points
  int steps = 0;                     ///< accepted steps
  int rhs_evaluations = 0;           ///< right-hand side evaluations

  /// The kept interpolants (keep_dense_output), one per accepted step, with their controls.
  std::vector<DensePiece> pieces;

  /// (x, lambda) at time t in [0, t_f] from the kept interpolants (keep_dense_output),
  /// with the control of the arc containing t. Throws std::logic_error without them.
  Eigen::Matrix<double, 8, 1> StateCostateAt(double t, core::Control* control = nullptr) const;
};

/// Integrates Eqs. (5)-(8), (14) with the control law (18) from x0, lambda0 over [0, t_f],
/// locating every zero of the switching functions on the dense output (Brent's method on
/// the 7th-order interpolant, then restarting the integration exactly at the switch).
ExtremalTrajectory IntegrateExtremal(const core::Vehicle& vehicle, const core::State& x0,
                                     const Costate& lambda0, double final_time,
                                     const ExtremalIntegrationOptions& options = {});

/// A switch of a prescribed bang-bang structure: at `time`, control `control` flips sign.
struct ScheduledSwitch {
  double time = 0.0;
  int control = 0;  ///< 0 for u1, 1 for u2
};

/// Result of integrating under a prescribed structure (IntegrateScheduled).
struct ScheduledTrajectory {
  bool ok = false;
  std::string failure;
  core::State final_state = core::State::Zero();
  Costate final_costate = Costate::Zero();
  core::Control final_control = core::Control::Zero();
  /// H_{c_k}(tau_k): the switching function of the control that flips at each switch,
  /// evaluated there (zero for a structure consistent with (18)).
  std::vector<double> switching_at_switch;
  int steps = 0;
  std::vector<DensePiece> pieces;  ///< interpolants, when asked for
};

/// Integrates Eqs. (5)-(8), (14) from x0, lambda0 with the control prescribed: u =
/// initial_control, flipped at each switch (times in [0, final_time], in any order: flips
/// commute); no event location. With the switching times as unknowns and H_{c_k}(tau_k) = 0 as
/// equations, this gives a shooting map that is smooth for a fixed structure, also where
/// the event-located map is not (where a pair of switches is born at a tangential zero).
ScheduledTrajectory IntegrateScheduled(const core::Vehicle& vehicle, const core::State& x0,
                                       const Costate& lambda0, const core::Control& initial_control,
                                       const std::vector<ScheduledSwitch>& switches,
                                       double final_time, double tolerance, int max_steps = 20000,
                                       bool keep_dense_output = false);

}  // namespace retarget::planner
