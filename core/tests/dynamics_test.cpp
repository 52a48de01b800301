// Unit tests of the dynamics core: invariants (energy, angular momentum), the analytic
// Jacobian against finite differences, the paper's constants and its closed-form slews.
#include "retarget/core/dynamics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>

namespace retarget::core {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Classical RK4, fixed step: enough to test invariants to tight tolerances.
State Rk4(const std::function<State(const State&)>& f, State x, double t_end, int steps) {
  const double h = t_end / steps;
  for (int i = 0; i < steps; ++i) {
    const State k1 = f(x);
    const State k2 = f(x + 0.5 * h * k1);
    const State k3 = f(x + 0.5 * h * k2);
    const State k4 = f(x + h * k3);
    x += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return x;
}

Vehicle MakeVehicle(Model model) {
  Vehicle v;
  v.model = model;
  return v;
}

TEST(MassProperties, PaperConstantsFromUniformIdenticalLinks) {
  // Two identical uniform links: m = 3, L = 1 gives I1 = m L^2 / 3 = 1 ... scale to I1 = 0.25:
  // m L^2 / 3 = 0.25 with L = 1 -> m = 0.75; r = L / 2; Ic = m L^2 / 12.
  const double m = 0.75, L = 1.0;
  const MassProperties p = MassProperties::FromLinks(m, L, L / 2, m * L * L / 12, m, L / 2, m * L * L / 12);
  EXPECT_NEAR(p.I1, 0.25, 1e-15);
  EXPECT_NEAR(p.I2, 0.25, 1e-15);
  EXPECT_NEAR(p.I3, 1.0, 1e-15);
  EXPECT_NEAR(p.I4, 0.375, 1e-15);
  const MassProperties paper = MassProperties::Paper();
  EXPECT_EQ(paper.I3, 1.0);
  EXPECT_EQ(paper.I4, 0.375);
}

TEST(MassProperties, RejectsBadValuesByName) {
  MassProperties p = MassProperties::Paper();
  p.I2 = 0.0;
  EXPECT_THROW(
      {
        try {
          p.Validate();
        } catch (const std::invalid_argument& e) {
          EXPECT_NE(std::string(e.what()).find("I2"), std::string::npos) << e.what();
          throw;
        }
      },
      std::invalid_argument);
  p = MassProperties::Paper();
  p.I4 = 0.6;  // I2 I3 - I4^2 = 0.25 - 0.36 < 0
  EXPECT_THROW(p.Validate(), std::invalid_argument);
  p = MassProperties::Paper();
  p.I1 = std::nan("");
  EXPECT_THROW(p.Validate(), std::invalid_argument);
  Vehicle v;
  v.torque_limit_2 = -1.0;
  try {
    v.Validate();
    FAIL() << "negative torque limit accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("torque_limit_2"), std::string::npos);
  }
}

TEST(Models, ParseAndName) {
  EXPECT_EQ(ParseModel("c"), Model::C);
  EXPECT_EQ(ParseModel("D"), Model::D);
  EXPECT_EQ(ModelName(Model::B), "B");
  EXPECT_THROW(ParseModel("E"), std::invalid_argument);
  EXPECT_THROW(ParseModel(""), std::invalid_argument);
}

TEST(Models, TraitsAgreeWithTheDynamics) {
  // What each model drives and locks (the paper's Sec. II), and the dynamics agree with it:
  // an undriven control moves nothing, and a locked joint's rate stays zero.
  EXPECT_TRUE(IsOneAxis(Model::A));
  EXPECT_TRUE(IsOneAxis(Model::B));
  EXPECT_FALSE(IsOneAxis(Model::C));
  EXPECT_FALSE(IsOneAxis(Model::D));
  EXPECT_EQ(LockedJoint(Model::A), 2);
  EXPECT_EQ(LockedJoint(Model::B), 1);
  EXPECT_EQ(LockedJoint(Model::C), 0);
  EXPECT_EQ(LockedRateIndex(Model::A), 3);
  EXPECT_EQ(LockedRateIndex(Model::B), 1);
  EXPECT_EQ(LockedRateIndex(Model::D), -1);
  for (Model model : {Model::A, Model::B, Model::C, Model::D}) {
    Vehicle v;
    v.model = model;
    const State x(0.3, LockedRateIndex(model) == 1 ? 0.0 : 0.2, 0.7, LockedRateIndex(model) == 3 ? 0.0 : -0.1);
    for (int control = 0; control < 2; ++control) {
      Control u = Control::Zero(), du = Control::Zero();
      du(control) = 1.0;
      const State change = StateDerivative(v, x, u + du) - StateDerivative(v, x, u);
      EXPECT_EQ(DrivesControl(model, control), change.norm() > 0.0) << ModelName(model) << " u" << control + 1;
    }
    if (LockedRateIndex(model) >= 0) {
      EXPECT_EQ(StateDerivative(v, x, Control(1.0, 1.0))(LockedRateIndex(model)), 0.0) << ModelName(model);
    }
  }
}

TEST(Dynamics, MatchesPrintedEquations6And8) {
  // Eqs. (6) and (8) transcribed literally, for alpha = 1 and alpha = 0.
  const MassProperties m = MassProperties::Paper();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-2.0, 2.0);
  for (Model model : {Model::C, Model::D}) {
    const Vehicle v = MakeVehicle(model);
    const double alpha = v.Alpha();
    for (int trial = 0; trial < 50; ++trial) {
      const State x(U(rng), U(rng), U(rng), U(rng));
      const Control u(U(rng) / 2, U(rng) / 2);
      const double c = std::cos(x(2)), s = std::sin(x(2));
      const double D = m.I2 * m.I3 - m.I4 * m.I4 * c * c;
      const double w = x(1) + x(3);
      const double x2dot = (m.I2 * u(0) - (alpha * m.I2 + m.I4 * c) * u(1) +
                            m.I2 * m.I4 * w * w * s + m.I4 * m.I4 * x(1) * x(1) * s * c) / D;
      const double x4dot = (-(m.I2 + m.I4 * c) * u(0) +
                            (alpha * m.I2 + m.I3 + (1 + alpha) * m.I4 * c) * u(1) -
                            m.I4 * (m.I3 + m.I4 * c) * x(1) * x(1) * s -
                            m.I4 * (m.I2 + m.I4 * c) * w * w * s) / D;
      const State f = StateDerivative(v, x, u);
      EXPECT_NEAR(f(0), x(1), 1e-14);
      EXPECT_NEAR(f(1), x2dot, 1e-12);
      EXPECT_NEAR(f(2), x(3), 1e-14);
      EXPECT_NEAR(f(3), x4dot, 1e-12);
      // f = f0 + G u
      const State split = Drift(v, x) + ControlInput(v, x) * u;
      EXPECT_LT((split - f).norm(), 1e-12);
    }
  }
}

TEST(Dynamics, EnergyConservedAtZeroTorque) {
  for (Model model : {Model::C, Model::D}) {
    const Vehicle v = MakeVehicle(model);
    const State x0(0.3, 1.2, -0.7, -2.1);
    const State x1 = Rk4([&](const State& x) { return StateDerivative(v, x, Control::Zero()); },
                         x0, 10.0, 20000);
    const double e0 = KineticEnergy(v.mass, x0);
    EXPECT_NEAR(KineticEnergy(v.mass, x1), e0, 1e-9 * e0) << ModelName(model);
    // The motion is not trivial: the elbow angle moved by a lot.
    EXPECT_GT(std::abs(x1(2) - x0(2)), 1.0);
  }
}

TEST(Dynamics, ShoulderMomentumConservedInModelCWhenU1IsZero) {
  const Vehicle v = MakeVehicle(Model::C);
  const State x0(0.0, 0.4, 0.2, -0.3);
  // u2 varies in time through the state: any u2 law is fine, u1 = 0.
  auto f = [&](const State& x) { return StateDerivative(v, x, Control(0.0, std::sin(3 * x(2)) * 0.9)); };
  const State x1 = Rk4(f, x0, 8.0, 16000);
  const double h0 = ShoulderAngularMomentum(v.mass, x0);
  EXPECT_NEAR(ShoulderAngularMomentum(v.mass, x1), h0, 1e-9);
  // But not in model D, where the direct torque on link 2 acts about the shoulder too.
  const Vehicle d = MakeVehicle(Model::D);
  auto fd = [&](const State& x) { return StateDerivative(d, x, Control(0.0, 0.5)); };
  const State xd = Rk4(fd, x0, 2.0, 4000);
  EXPECT_NEAR(ShoulderAngularMomentum(d.mass, xd) - h0, 0.5 * 2.0, 1e-8);
}

TEST(Dynamics, JacobianMatchesFiniteDifferences) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-3.0, 3.0);
  for (Model model : {Model::A, Model::B, Model::C, Model::D}) {
    Vehicle v = MakeVehicle(model);
    v.torque_limit_1 = 1.7;  // unequal limits exercise the per-joint scaling
    v.torque_limit_2 = 0.6;
    for (int trial = 0; trial < 40; ++trial) {
      const State x(U(rng), U(rng), U(rng), U(rng));
      const Control u(U(rng) / 3, U(rng) / 3);
      const StateJacobian J = StateJacobianOf(v, x, u);
      for (int j = 0; j < 4; ++j) {
        const double h = 1e-6;
        State xp = x, xm = x;
        xp(j) += h;
        xm(j) -= h;
        const State col = (StateDerivative(v, xp, u) - StateDerivative(v, xm, u)) / (2 * h);
        EXPECT_LT((col - J.col(j)).norm(), 1e-7 * (1 + col.norm()))
            << "model " << ModelName(model) << " column " << j;
      }
      if (model == Model::C || model == Model::D) {
        const double h = 1e-6;
        State xp = x, xm = x;
        xp(2) += h;
        xm(2) -= h;
        const ControlMatrix dG = (ControlInput(v, xp) - ControlInput(v, xm)) / (2 * h);
        EXPECT_LT((dG - ControlInputDerivative(v, x)).norm(), 1e-7);
      }
    }
  }
}

TEST(Dynamics, ModelAHoldingTorqueIsPaperEq29) {
  const Vehicle v = MakeVehicle(Model::A);
  EXPECT_NEAR(HoldingTorque(v, State::Zero(), Control(1.0, 0.0)), 0.3125, 1e-15);
  EXPECT_NEAR(HoldingTorque(v, State(0.5, 2.0, 0.0, 0.0), Control(-1.0, 0.0)), -0.3125, 1e-15);
}

TEST(Dynamics, ModelBHoldingTorqueIsPaperEq32AndExceedsLimit) {
  const Vehicle v = MakeVehicle(Model::B);
  for (double x3 : {0.0, 0.4, 1.3, 2.5}) {
    for (double x4 : {0.0, 0.8, -1.5}) {
      for (double u2 : {1.0, -1.0}) {
        const double expected = (1 + 1.5 * std::cos(x3)) * u2 - 0.375 * x4 * x4 * std::sin(x3);
        EXPECT_NEAR(HoldingTorque(v, State(0, 0, x3, x4), Control(0, u2)), expected, 1e-14);
      }
    }
  }
  EXPECT_GT(std::abs(HoldingTorque(v, State::Zero(), Control(0, 1.0))), 1.0);
}

// Bang-bang slew of a double integrator with inertia J and limit T over angle theta:
// accelerate to the half-way time, decelerate to rest.
State BangBangSlew(const Vehicle& v, double tf, int steps) {
  auto f_acc = [&](const State& x) { return StateDerivative(v, x, Control(1, 1)); };
  auto f_dec = [&](const State& x) { return StateDerivative(v, x, Control(-1, -1)); };
  const State mid = Rk4(f_acc, State::Zero(), tf / 2, steps);
  return Rk4(f_dec, mid, tf / 2, steps);
}

TEST(Dynamics, ModelAAnalyticSlewReachesPsiAtRest) {
  const Vehicle v = MakeVehicle(Model::A);
  const double psi = kPi / 2;
  const double tf = 2 * std::sqrt(2 * psi);  // Eq. (27): inertia about the shoulder is 2
  const State xf = BangBangSlew(v, tf, 1000);
  EXPECT_NEAR(xf(0), psi, 1e-12);
  EXPECT_NEAR(xf(1), 0.0, 1e-12);
  EXPECT_EQ(xf(2), 0.0);
  const Target target{psi, 100.0};
  EXPECT_NEAR(PointingResidual(target, xf), 0.0, 1e-12);
  EXPECT_NEAR(PointingError(target, xf), 0.0, 1e-12);
}

TEST(Dynamics, ModelBAnalyticSlewTimeFromPointingCondition) {
  const Vehicle v = MakeVehicle(Model::B);
  const Target target{kPi / 2, 100.0};
  // x3(tf) solves sin(x3)/R + sin(Psi - x3) = 0 near Psi: Newton on the core's residual.
  double x3 = target.angle_rad;
  for (int i = 0; i < 20; ++i) {
    const State x(0, 0, x3, 0);
    x3 -= PointingResidual(target, x) / PointingResidualGradient(target, x)(2);
  }
  EXPECT_GT(x3, target.angle_rad);  // the elbow offset means link 2 turns a little further
  EXPECT_LT(x3 - target.angle_rad, 0.02);
  const double tf = 2 * std::sqrt(0.25 * x3);  // Eq. (30) with the exact x3(tf)
  const State xf = BangBangSlew(v, tf, 1000);
  EXPECT_NEAR(xf(2), x3, 1e-12);
  EXPECT_NEAR(xf(3), 0.0, 1e-12);
  EXPECT_NEAR(PointingError(target, xf), 0.0, 1e-12);
  EXPECT_TRUE(PointsAtTarget(target, xf));
}

TEST(Pointing, SignedErrorTellsAtFromAway) {
  const Target target{1.0, 100.0};
  // Link 2 straight along Psi with the elbow folded to zero: pointing at the target.
  EXPECT_NEAR(PointingError(target, State(1.0, 0, 0, 0)), 0.0, 1e-12);
  EXPECT_TRUE(PointsAtTarget(target, State(1.0, 0, 0, 0)));
  // Link 2 turned half a turn: the pointing condition holds, but it points away.
  const State away(1.0, 0, kPi, 0);
  EXPECT_NEAR(PointingResidual(target, away), 0.0, 1e-12);
  EXPECT_FALSE(PointsAtTarget(target, away));
  EXPECT_NEAR(std::abs(PointingError(target, away)), kPi, 1e-12);
  // A small positive residual turn: target counter-clockwise of link 2 gives a positive error.
  EXPECT_GT(PointingError(target, State(0.9, 0, 0, 0)), 0.0);
  EXPECT_LT(PointingError(target, State(1.1, 0, 0, 0)), 0.0);
}

TEST(Pointing, InfiniteDistanceIsPureDirection) {
  const Target target{0.7, std::numeric_limits<double>::infinity()};
  EXPECT_EQ(target.InverseDistance(), 0.0);
  EXPECT_NEAR(PointingError(target, State(0.2, 0, 0.5, 0)), 0.0, 1e-15);
  EXPECT_NEAR(PointingError(target, State(0.0, 0, 0.6, 0)), 0.1, 1e-12);
  EXPECT_NO_THROW(target.Validate());
}

TEST(Pointing, GradientAndTransversality) {
  const Target target{2.0, 5.0};
  const State x(0.4, 0.0, 1.1, 0.0);
  const State g = PointingResidualGradient(target, x);
  for (int j : {0, 2}) {
    State xp = x, xm = x;
    xp(j) += 1e-6;
    xm(j) -= 1e-6;
    EXPECT_NEAR(g(j), (PointingResidual(target, xp) - PointingResidual(target, xm)) / 2e-6, 1e-8);
  }
  // Transversality (22) holds exactly when (lambda1, lambda3) is parallel to the gradient.
  const Eigen::Vector4d lambda(3.0 * g(0), 0.7, 3.0 * g(2), -0.2);
  EXPECT_NEAR(TransversalityResidual(target, x, lambda), 0.0, 1e-14);
  const Eigen::Vector4d off(3.0 * g(0), 0.7, 3.0 * g(2) + 0.1, -0.2);
  EXPECT_GT(std::abs(TransversalityResidual(target, x, off)), 1e-3);
}

TEST(Target, RejectsBadTargets) {
  EXPECT_THROW((Target{std::nan(""), 10.0}.Validate()), std::invalid_argument);
  EXPECT_THROW((Target{std::numeric_limits<double>::infinity(), 10.0}.Validate()), std::invalid_argument);
  EXPECT_THROW((Target{0.5, 1.0}.Validate()), std::invalid_argument);
  EXPECT_THROW((Target{0.5, std::nan("")}.Validate()), std::invalid_argument);
  EXPECT_THROW((Target{0.5, -std::numeric_limits<double>::infinity()}.Validate()), std::invalid_argument);
  EXPECT_NO_THROW((Target{-7.0, 1.5}.Validate()));
}

// |Psi| beyond 1e6 rad: wrapping it would fly a meaningless angle (1e300 deg became 29.1 deg).
TEST(Target, RejectsAnglesTooLargeToWrap) {
  const double big = 1e300 * kPi / 180.0;
  try {
    Target{big, 10.0}.Validate();
    FAIL() << "accepted Psi = 1e300 deg";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("too large to wrap meaningfully: |Psi| must be <= 1000000 rad"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW((Target{-1.0000001e6, 10.0}.Validate()), std::invalid_argument);
  EXPECT_NO_THROW((Target{kMaxTargetAngleMagnitudeRad, 10.0}.Validate()));
  EXPECT_NO_THROW((Target{-kMaxTargetAngleMagnitudeRad, std::numeric_limits<double>::infinity()}.Validate()));
  // At the bound the wrap still keeps the angle to far better than any pointing tolerance.
  const double psi = 0.3 + 2 * kPi * 159154.0;  // about 1e6 rad
  EXPECT_NEAR(WrapAngle(psi), 0.3, 1e-9);
}

TEST(Angles, WrapToShorterTurn) {
  EXPECT_NEAR(WrapAngle(3 * kPi / 2), -kPi / 2, 1e-15);
  EXPECT_NEAR(WrapAngle(-3 * kPi / 2), kPi / 2, 1e-15);
  EXPECT_NEAR(WrapAngle(kPi), kPi, 1e-15);
  EXPECT_NEAR(WrapAngle(-kPi), kPi, 1e-15);
  EXPECT_NEAR(WrapAngle(0.3 + 4 * kPi), 0.3, 1e-14);
}

}  // namespace
}  // namespace retarget::core
