// Multibody dynamics of the planar two-link pointing vehicle, models A-D of the paper
// (minimum-time-pointing-two-link.md, Eqs. (5)-(8), (12), (22), (29), (32)).
//
// This library knows nothing of DDS, CVODE or NLopt: it is the one model of the physics,
// shared by the planner's state/costate equations and the simulator's right-hand side.
//
// Conventions. State x = (x1, x2, x3, x4) = (theta1, theta1', theta2, theta2'), Eq. (2),
// theta2 relative to link 1. Controls u = (u1, u2) in [-1, 1] are the torques divided by
// each joint's limit, Eq. (3); unlike the paper the two limits may differ. Time is in the
// vehicle's unit: seconds for SI inertias (kg m^2) and torques (N m); for the paper's
// constants (inertias already scaled by T_max) the unit is nondimensional.
//
// Equations of motion (derived from the Lagrangian; ERRATA.md):
//   M(q) q'' = Q(u) + h(q, q'),
//   M = [[I3 + I2 + 2 I4 c, I2 + I4 c], [I2 + I4 c, I2]],  det M = I2 I3 - I4^2 c^2,
//   h = (I4 s (2 q1' q2' + q2'^2), -I4 s q1'^2),
//   Q = (T1 + (1 - alpha) T2, T2)   (alpha = 1: joint torque at the elbow, model C;
//                                     alpha = 0: direct torque on link 2, model D).
#pragma once

#include <Eigen/Core>

#include <string>
#include <string_view>

namespace retarget::core {

using State = Eigen::Vector4d;    ///< (theta1, theta1', theta2, theta2')
using Control = Eigen::Vector2d;  ///< (u1, u2), each in [-1, 1]
using StateJacobian = Eigen::Matrix4d;
using ControlMatrix = Eigen::Matrix<double, 4, 2>;

/// The four pointing-system models of the paper (Sec. II, Fig. 2).
enum class Model {
  A,  ///< elbow locked (theta2 fixed), shoulder torque only: a one-link system
  B,  ///< shoulder locked (theta1 fixed), elbow joint torque only
  C,  ///< both joints free; joint torques at shoulder and elbow (alpha = 1)
  D,  ///< both joints free; shoulder torque and a direct torque on link 2 (alpha = 0)
};

/// "A".."D".
std::string_view ModelName(Model model);

// --- Model traits: what each model drives and locks, one function each, so that a new model
// --- is a change here (plus its dynamics and the planner's closed form or search).

/// Models A and B: one joint driven, the other held by a lock.
bool IsOneAxis(Model model);
/// Whether `model` drives control `control` (0: u1, the shoulder; 1: u2, the elbow / link 2):
/// A only u1, B only u2, C and D both.
bool DrivesControl(Model model, int control);
/// The joint a lock holds, paper numbering (1: shoulder, 2: elbow): 2 for A, 1 for B, 0 for C
/// and D (none). Its angle stays put and its rate must be zero.
int LockedJoint(Model model);
/// Index in State of the locked joint's rate (x4 for A, x2 for B); -1 for C and D.
int LockedRateIndex(Model model);
/// Parses "A".."D" (case-insensitive). Throws std::invalid_argument naming the text.
Model ParseModel(std::string_view text);

/// Mass properties in the paper's lumped form (Sec. II):
/// I1 = inertia of link 1 about the shoulder, I2 = inertia of link 2 about the elbow,
/// I3 = I1 + m2 L1^2, I4 = m2 r L1 (r = elbow to link 2's centre of mass).
struct MassProperties {
  double I1 = 0.25;
  double I2 = 0.25;
  double I3 = 1.0;
  double I4 = 0.375;

  /// The paper's nondimensional constants (two identical uniform links, I1 = 0.25).
  static MassProperties Paper();

  /// From link geometry: masses m1, m2, lengths L1, L2, link-2 centre of mass at r from
  /// the elbow, and each link's inertia about its own centre of mass (Ic1, Ic2).
  /// Link 1's centre of mass is at r1 from the shoulder.
  static MassProperties FromLinks(double m1, double L1, double r1, double Ic1, double m2,
                                  double r, double Ic2);

  /// Throws std::invalid_argument unless every inertia is finite, I1, I2 > 0, I3 >= I1,
  /// I4 >= 0 and det M = I2 I3 - I4^2 > 0 at every elbow angle.
  void Validate() const;
};

/// One vehicle: its model, mass properties and per-joint torque limits.
struct Vehicle {
  Model model = Model::C;
  MassProperties mass = MassProperties::Paper();
  double torque_limit_1 = 1.0;  ///< shoulder torque limit T1max, torque unit, > 0
  double torque_limit_2 = 1.0;  ///< elbow / link-2 torque limit T2max, torque unit, > 0

  /// alpha of Eqs. (6), (8): 0 for model D, 1 otherwise (model B uses alpha = 1, ERRATA.md).
  double Alpha() const { return model == Model::D ? 0.0 : 1.0; }
  /// Throws std::invalid_argument naming the bad field.
  void Validate() const;
};

/// The mass matrix M(theta2).
Eigen::Matrix2d MassMatrix(const MassProperties& mass, double theta2);

/// Time derivative x' = f(x, u) of Eqs. (5)-(8) for models C and D (both joints free).
/// Models A and B: the locked joint's angle is held at its value in x and its rate is
/// taken as zero; the free joint obeys the reduced one-axis equation (Sec. V).
State StateDerivative(const Vehicle& vehicle, const State& x, const Control& u);

/// Drift f0(x) = f(x, 0) and control matrix G(x), so that f(x, u) = f0(x) + G(x) u.
/// Defined for models C and D (the planner's state/costate system).
State Drift(const Vehicle& vehicle, const State& x);
ControlMatrix ControlInput(const Vehicle& vehicle, const State& x);

/// d f / d x at (x, u), analytic (the planner's costate equations, Eq. (14)).
/// For models A and B, the Jacobian of the reduced locked-joint equations.
StateJacobian StateJacobianOf(const Vehicle& vehicle, const State& x, const Control& u);

/// d G / d theta2 (the only state G depends on), for the switching-function derivatives.
ControlMatrix ControlInputDerivative(const Vehicle& vehicle, const State& x);

/// Torque (torque unit) that a locked joint's lock must supply to hold it, Eqs. (29), (32):
/// model A returns the elbow torque holding theta2 fixed, model B the shoulder torque
/// holding theta1 fixed; models C and D return 0 (nothing is locked). Lock torques are joint
/// torques, whatever alpha.
double HoldingTorque(const Vehicle& vehicle, const State& x, const Control& u);

/// Kinetic energy 0.5 q'^T M q' (conserved at zero torque).
double KineticEnergy(const MassProperties& mass, const State& x);

/// Angular momentum of the whole vehicle about the shoulder axis, dT/dtheta1'
/// (conserved in model C when u1 = 0, whatever u2 does).
double ShoulderAngularMomentum(const MassProperties& mass, const State& x);

/// Largest |Psi| accepted, rad (about 159 000 turns). Psi is wrapped to the shorter turn,
/// and wrapping a larger double loses the digits that matter: at 1e6 rad the spacing of
/// doubles is 1.2e-10 rad, far below every pointing tolerance, while at 1e300 deg nothing of
/// the intended angle is left (it was flown as 29.1 deg). Target::Validate refuses more.
inline constexpr double kMaxTargetAngleMagnitudeRad = 1e6;

/// What a manoeuvre must end in. Both end at rest (Eq. (11)) in minimum time (Eq. (9)).
enum class Manoeuvre {
  kPoint,  ///< link 2 pointing at the target, Eq. (12): the paper's problem
  kStop,   ///< rest only, the angles free (brake to rest; the target plays no part)
};

/// "point", "stop".
std::string_view ManoeuvreName(Manoeuvre manoeuvre);

/// A target: angle Psi (rad) seen from the shoulder and distance R in units of L1.
/// R = +infinity is a pure direction.
struct Target {
  double angle_rad = 0.0;
  double distance = 100.0;

  /// 1 / R, 0 for a pure direction.
  double InverseDistance() const;
  /// Throws std::invalid_argument unless the angle is finite with |Psi| <=
  /// kMaxTargetAngleMagnitudeRad and R > 1 (R may be +inf).
  void Validate() const;
};

/// Pointing condition (12): sin(x3)/R + sin(Psi - x1 - x3); zero when link 2's line passes
/// through the target (pointing at it or away from it).
double PointingResidual(const Target& target, const State& x);

/// d(PointingResidual)/dx (only the x1 and x3 entries are non-zero).
State PointingResidualGradient(const Target& target, const State& x);

/// Signed angle (rad, in (-pi, pi]) from link 2's direction to the line from the elbow to
/// the target: 0 on target, +-pi pointing away, positive when the target lies
/// counter-clockwise of link 2. Its sine, scaled by the elbow-target distance, is (12).
double PointingError(const Target& target, const State& x);

/// True when link 2 points at the target (not away): R cos(Psi - x1 - x3) > cos x3.
bool PointsAtTarget(const Target& target, const State& x);

/// Transversality condition (22): lambda1 cos(x3)/R + (lambda3 - lambda1) cos(Psi - x1 - x3).
double TransversalityResidual(const Target& target, const State& x,
                              const Eigen::Vector4d& costate);

/// Wraps an angle to (-pi, pi].
double WrapAngle(double angle_rad);

}  // namespace retarget::core
