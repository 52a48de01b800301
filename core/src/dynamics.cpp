#include "retarget/core/dynamics.hpp"

#include <cctype>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace retarget::core {
namespace {

constexpr double kPi = 3.14159265358979323846;

[[noreturn]] void ThrowInvalid(const std::string& what) { throw std::invalid_argument(what); }

std::string Num(double v) {
  std::ostringstream out;
  out.precision(17);
  out << v;
  return out.str();
}

// Terms of Eqs. (6) and (8) written as x2' = N2 / D, x4' = N4 / D with generalised
// forces Q = (T1 + (1 - alpha) T2, T2) and w = x2 + x4 (absolute rate of link 2).
struct Terms {
  double c, s, D, a, b;
};

Terms TermsAt(const MassProperties& m, double theta2) {
  Terms t{};
  t.c = std::cos(theta2);
  t.s = std::sin(theta2);
  t.D = m.I2 * m.I3 - m.I4 * m.I4 * t.c * t.c;
  t.a = m.I3 + m.I2 + 2.0 * m.I4 * t.c;
  t.b = m.I2 + m.I4 * t.c;
  return t;
}

Eigen::Vector2d GeneralisedForces(const Vehicle& v, const Control& u) {
  const double T1 = v.torque_limit_1 * u(0);
  const double T2 = v.torque_limit_2 * u(1);
  return {T1 + (1.0 - v.Alpha()) * T2, T2};
}

double ModelAInertia(const MassProperties& m, double theta2) {
  return m.I3 + m.I2 + 2.0 * m.I4 * std::cos(theta2);
}

}  // namespace

std::string_view ModelName(Model model) {
  switch (model) {
    case Model::A: return "A";
    case Model::B: return "B";
    case Model::C: return "C";
    case Model::D: return "D";
  }
  return "?";
}

std::string_view ManoeuvreName(Manoeuvre manoeuvre) {
  switch (manoeuvre) {
    case Manoeuvre::kPoint: return "point";
    case Manoeuvre::kStop: return "stop";
  }
  return "unknown";
}

Model ParseModel(std::string_view text) {
  if (text.size() == 1) {
    switch (std::toupper(static_cast<unsigned char>(text[0]))) {
      case 'A': return Model::A;
      case 'B': return Model::B;
      case 'C': return Model::C;
      case 'D': return Model::D;
      default: break;
    }
  }
  ThrowInvalid("unknown model '" + std::string(text) + "' (expected A, B, C or D)");
}

MassProperties MassProperties::Paper() { return MassProperties{0.25, 0.25, 1.0, 0.375}; }

MassProperties MassProperties::FromLinks(double m1, double L1, double r1, double Ic1, double m2,
                                         double r, double Ic2) {
  MassProperties p;
  p.I1 = Ic1 + m1 * r1 * r1;
  p.I2 = Ic2 + m2 * r * r;
  p.I3 = p.I1 + m2 * L1 * L1;
  p.I4 = m2 * r * L1;
  return p;
}

void MassProperties::Validate() const {
  const double values[] = {I1, I2, I3, I4};
  const char* names[] = {"I1", "I2", "I3", "I4"};
  for (int i = 0; i < 4; ++i) {
    if (!std::isfinite(values[i])) ThrowInvalid(std::string(names[i]) + " is not finite");
  }
  if (!(I1 > 0.0)) ThrowInvalid("I1 must be > 0, got " + Num(I1));
  if (!(I2 > 0.0)) ThrowInvalid("I2 must be > 0, got " + Num(I2));
  if (!(I3 >= I1)) ThrowInvalid("I3 = I1 + m2 L1^2 must be >= I1, got I3 = " + Num(I3));
  if (!(I4 >= 0.0)) ThrowInvalid("I4 = m2 r L1 must be >= 0, got " + Num(I4));
  if (!(I2 * I3 - I4 * I4 > 0.0)) {
    ThrowInvalid("mass matrix singular: I2 I3 - I4^2 must be > 0, got " + Num(I2 * I3 - I4 * I4));
  }
}

void Vehicle::Validate() const {
  mass.Validate();
  if (!(std::isfinite(torque_limit_1) && torque_limit_1 > 0.0)) {
    ThrowInvalid("torque_limit_1 must be finite and > 0, got " + Num(torque_limit_1));
  }
  if (!(std::isfinite(torque_limit_2) && torque_limit_2 > 0.0)) {
    ThrowInvalid("torque_limit_2 must be finite and > 0, got " + Num(torque_limit_2));
  }
}

bool IsOneAxis(Model model) { return model == Model::A || model == Model::B; }

bool DrivesControl(Model model, int control) {
  if (model == Model::A) return control == 0;
  if (model == Model::B) return control == 1;
  return control == 0 || control == 1;
}

int LockedJoint(Model model) {
  if (model == Model::A) return 2;
  if (model == Model::B) return 1;
  return 0;
}

int LockedRateIndex(Model model) {
  const int joint = LockedJoint(model);
  return joint == 0 ? -1 : 2 * joint - 1;
}

Eigen::Matrix2d MassMatrix(const MassProperties& mass, double theta2) {
  const Terms t = TermsAt(mass, theta2);
  Eigen::Matrix2d M;
  M << t.a, t.b, t.b, mass.I2;
  return M;
}

State Drift(const Vehicle& v, const State& x) {
  const MassProperties& m = v.mass;
  const Terms t = TermsAt(m, x(2));
  const double w = x(1) + x(3);
  const double N2 = m.I2 * m.I4 * t.s * w * w + m.I4 * m.I4 * t.s * t.c * x(1) * x(1);
  const double N4 = -m.I4 * (m.I3 + m.I4 * t.c) * x(1) * x(1) * t.s - m.I4 * t.b * w * w * t.s;
  return State(x(1), N2 / t.D, x(3), N4 / t.D);
}

ControlMatrix ControlInput(const Vehicle& v, const State& x) {
  const MassProperties& m = v.mass;
  const Terms t = TermsAt(m, x(2));
  const double k = 1.0 - v.Alpha();
  ControlMatrix G = ControlMatrix::Zero();
  // M^-1 = [[I2, -b], [-b, a]] / D applied to dQ/du.
  G(1, 0) = v.torque_limit_1 * m.I2 / t.D;
  G(3, 0) = -v.torque_limit_1 * t.b / t.D;
  G(1, 1) = v.torque_limit_2 * (m.I2 * k - t.b) / t.D;
  G(3, 1) = v.torque_limit_2 * (-t.b * k + t.a) / t.D;
  return G;
}

ControlMatrix ControlInputDerivative(const Vehicle& v, const State& x) {
  const MassProperties& m = v.mass;
  const Terms t = TermsAt(m, x(2));
  const double k = 1.0 - v.Alpha();
  const double dD = 2.0 * m.I4 * m.I4 * t.c * t.s;
  const double db = -m.I4 * t.s;
  const double da = -2.0 * m.I4 * t.s;
  // d(n / D) = (dn D - n dD) / D^2
  auto quot = [&](double n, double dn) { return (dn * t.D - n * dD) / (t.D * t.D); };
  ControlMatrix dG = ControlMatrix::Zero();
  dG(1, 0) = v.torque_limit_1 * quot(m.I2, 0.0);
  dG(3, 0) = -v.torque_limit_1 * quot(t.b, db);
  dG(1, 1) = v.torque_limit_2 * quot(m.I2 * k - t.b, -db);
  dG(3, 1) = v.torque_limit_2 * quot(-t.b * k + t.a, -db * k + da);
  return dG;
}

State StateDerivative(const Vehicle& v, const State& x, const Control& u) {
  const MassProperties& m = v.mass;
  switch (v.model) {
    case Model::A:
      return State(x(1), v.torque_limit_1 * u(0) / ModelAInertia(m, x(2)), 0.0, 0.0);
    case Model::B:
      return State(0.0, 0.0, x(3), v.torque_limit_2 * u(1) / m.I2);
    case Model::C:
    case Model::D:
      break;
  }
  return Drift(v, x) + ControlInput(v, x) * u;
}

StateJacobian StateJacobianOf(const Vehicle& v, const State& x, const Control& u) {
  const MassProperties& m = v.mass;
  StateJacobian J = StateJacobian::Zero();
  if (v.model == Model::A) {
    const double inertia = ModelAInertia(m, x(2));
    J(0, 1) = 1.0;
    J(1, 2) = v.torque_limit_1 * u(0) * 2.0 * m.I4 * std::sin(x(2)) / (inertia * inertia);
    return J;
  }
  if (v.model == Model::B) {
    J(2, 3) = 1.0;
    return J;
  }
  const Terms t = TermsAt(m, x(2));
  const Eigen::Vector2d Q = GeneralisedForces(v, u);
  const double x2 = x(1), w = x(1) + x(3);
  const double cos2 = t.c * t.c - t.s * t.s;
  const double N2 = m.I2 * Q(0) - t.b * Q(1) + m.I2 * m.I4 * t.s * w * w +
                    m.I4 * m.I4 * t.s * t.c * x2 * x2;
  const double N4 = -t.b * Q(0) + t.a * Q(1) - m.I4 * (m.I3 + m.I4 * t.c) * x2 * x2 * t.s -
                    m.I4 * t.b * w * w * t.s;
  const double dD3 = 2.0 * m.I4 * m.I4 * t.c * t.s;
  const double dN2_3 = m.I4 * t.s * Q(1) + m.I2 * m.I4 * t.c * w * w + m.I4 * m.I4 * cos2 * x2 * x2;
  const double dN4_3 = m.I4 * t.s * Q(0) - 2.0 * m.I4 * t.s * Q(1) -
                       m.I4 * (m.I3 * t.c + m.I4 * cos2) * x2 * x2 -
                       m.I4 * (m.I2 * t.c + m.I4 * cos2) * w * w;
  const double dN2_2 = 2.0 * m.I2 * m.I4 * t.s * w + 2.0 * m.I4 * m.I4 * t.s * t.c * x2;
  const double dN2_4 = 2.0 * m.I2 * m.I4 * t.s * w;
  const double dN4_2 = -2.0 * m.I4 * (m.I3 + m.I4 * t.c) * t.s * x2 - 2.0 * m.I4 * t.b * t.s * w;
  const double dN4_4 = -2.0 * m.I4 * t.b * t.s * w;
  J(0, 1) = 1.0;
  J(2, 3) = 1.0;
  J(1, 1) = dN2_2 / t.D;
  J(1, 2) = (dN2_3 * t.D - N2 * dD3) / (t.D * t.D);
  J(1, 3) = dN2_4 / t.D;
  J(3, 1) = dN4_2 / t.D;
  J(3, 2) = (dN4_3 * t.D - N4 * dD3) / (t.D * t.D);
  J(3, 3) = dN4_4 / t.D;
  return J;
}

double HoldingTorque(const Vehicle& v, const State& x, const Control& u) {
  const MassProperties& m = v.mass;
  const Terms t = TermsAt(m, x(2));
  if (v.model == Model::A) {
    // Row 2 of M q'' = Q + h with q2'' = q2' = 0: T2 = b q1'' + I4 s q1'^2, Eq. (29).
    const double q1dd = v.torque_limit_1 * u(0) / t.a;
    return t.b * q1dd + m.I4 * t.s * x(1) * x(1);
  }
  if (v.model == Model::B) {
    // Row 1 with q1'' = q1' = 0: T1 = b q2'' - I4 s q2'^2, Eq. (32).
    const double q2dd = v.torque_limit_2 * u(1) / m.I2;
    return t.b * q2dd - m.I4 * t.s * x(3) * x(3);
  }
  return 0.0;
}

double KineticEnergy(const MassProperties& mass, const State& x) {
  const Eigen::Vector2d qd(x(1), x(3));
  return 0.5 * qd.dot(MassMatrix(mass, x(2)) * qd);
}

double ShoulderAngularMomentum(const MassProperties& mass, const State& x) {
  const Eigen::Matrix2d M = MassMatrix(mass, x(2));
  return M(0, 0) * x(1) + M(0, 1) * x(3);
}

double Target::InverseDistance() const { return std::isinf(distance) ? 0.0 : 1.0 / distance; }

void Target::Validate() const {
  if (!std::isfinite(angle_rad)) ThrowInvalid("target angle is not finite: " + Num(angle_rad));
  if (std::abs(angle_rad) > kMaxTargetAngleMagnitudeRad) {
    ThrowInvalid("target angle " + Num(angle_rad) + " rad is too large to wrap meaningfully: |Psi| must be <= " +
                 Num(kMaxTargetAngleMagnitudeRad) + " rad");
  }
  if (std::isnan(distance) || !(distance > 1.0)) {
    ThrowInvalid("target distance R must be > 1 (in units of L1) or infinity, got " + Num(distance));
  }
  if (std::isinf(distance) && distance < 0) ThrowInvalid("target distance R is -infinity");
}

double PointingResidual(const Target& target, const State& x) {
  return std::sin(x(2)) * target.InverseDistance() + std::sin(target.angle_rad - x(0) - x(2));
}

State PointingResidualGradient(const Target& target, const State& x) {
  const double C = std::cos(target.angle_rad - x(0) - x(2));
  return State(-C, 0.0, std::cos(x(2)) * target.InverseDistance() - C, 0.0);
}

double PointingError(const Target& target, const State& x) {
  // Elbow-to-target vector in link 2's frame, divided by R: (dot, cross).
  const double inv_r = target.InverseDistance();
  const double phi = target.angle_rad - x(0) - x(2);
  const double cross = std::sin(phi) + std::sin(x(2)) * inv_r;
  const double dot = std::cos(phi) - std::cos(x(2)) * inv_r;
  return std::atan2(cross, dot);
}

bool PointsAtTarget(const Target& target, const State& x) {
  return std::cos(target.angle_rad - x(0) - x(2)) > std::cos(x(2)) * target.InverseDistance();
}

double TransversalityResidual(const Target& target, const State& x, const Eigen::Vector4d& lambda) {
  const double C = std::cos(target.angle_rad - x(0) - x(2));
  return lambda(0) * std::cos(x(2)) * target.InverseDistance() + (lambda(2) - lambda(0)) * C;
}

double WrapAngle(double angle_rad) {
  double wrapped = std::remainder(angle_rad, 2.0 * kPi);  // in [-pi, pi]
  if (wrapped <= -kPi) wrapped += 2.0 * kPi;
  return wrapped;
}

}  // namespace retarget::core
