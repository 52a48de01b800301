// State-costate system of Sec. III checked against finite differences of the Hamiltonian
// (13), and the integrator's event location checked against closed forms.
#include "retarget/planner/extremal.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace retarget::planner {
namespace {

using core::Control;
using core::Model;
using core::State;
using core::Vehicle;

Vehicle MakeVehicle(Model model) {
  Vehicle v;
  v.model = model;
  return v;
}

// A vehicle unlike the paper's: other inertias and unequal torque limits.
Vehicle OddVehicle(Model model) {
  Vehicle v;
  v.model = model;
  v.mass = core::MassProperties::FromLinks(3.0, 1.2, 0.5, 0.4, 1.5, 0.7, 0.2);
  v.torque_limit_1 = 4.0;
  v.torque_limit_2 = 1.5;
  return v;
}

struct Point {
  State x;
  Costate lambda;
  Control u;
};

Point RandomPoint(std::mt19937* rng, Model model) {
  std::uniform_real_distribution<double> U(-2.0, 2.0);
  Point p;
  for (int i = 0; i < 4; ++i) {
    p.x(i) = U(*rng);
    p.lambda(i) = U(*rng);
  }
  p.u = Control(U(*rng) > 0 ? 1.0 : -1.0, U(*rng) > 0 ? 1.0 : -1.0);
  if (model == Model::A) {
    p.x(3) = 0.0;
    p.lambda(2) = p.lambda(3) = 0.0;
    p.u(1) = 0.0;
  }
  if (model == Model::B) {
    p.x(1) = 0.0;
    p.lambda(0) = p.lambda(1) = 0.0;
    p.u(0) = 0.0;
  }
  return p;
}

// Central differences of H with respect to x, lambda and u.
State DHDx(const Vehicle& v, const Point& p) {
  State g;
  const double h = 1e-6;
  for (int j = 0; j < 4; ++j) {
    State xp = p.x, xm = p.x;
    xp(j) += h;
    xm(j) -= h;
    g(j) = (Hamiltonian(v, xp, p.lambda, p.u) - Hamiltonian(v, xm, p.lambda, p.u)) / (2 * h);
  }
  return g;
}
State DHDlambda(const Vehicle& v, const Point& p) {
  State g;
  const double h = 1e-6;
  for (int j = 0; j < 4; ++j) {
    Costate lp = p.lambda, lm = p.lambda;
    lp(j) += h;
    lm(j) -= h;
    g(j) = (Hamiltonian(v, p.x, lp, p.u) - Hamiltonian(v, p.x, lm, p.u)) / (2 * h);
  }
  return g;
}
Eigen::Vector2d DHDu(const Vehicle& v, const State& x, const Costate& lambda) {
  // H is affine in u: the difference quotient is exact up to round-off.
  Eigen::Vector2d g;
  for (int i = 0; i < 2; ++i) {
    Control up = Control::Zero(), um = Control::Zero();
    up(i) = 1.0;
    um(i) = -1.0;
    g(i) = (Hamiltonian(v, x, lambda, up) - Hamiltonian(v, x, lambda, um)) / 2.0;
  }
  return g;
}

TEST(Extremal, CostateEquationIsMinusGradientOfHamiltonian) {
  // Eq. (14): lambda' = -dH/dx, for every model, paper and non-paper vehicles.
  std::mt19937 rng(3);
  for (Model model : {Model::C, Model::D, Model::A, Model::B}) {
    for (const Vehicle& v : {MakeVehicle(model), OddVehicle(model)}) {
      for (int k = 0; k < 50; ++k) {
        const Point p = RandomPoint(&rng, model);
        State expected = -DHDx(v, p);
        // Locked joints carry no costate dynamics (their angle is not a state).
        if (model == Model::A) expected(2) = expected(3) = 0.0;
        if (model == Model::B) expected(0) = expected(1) = 0.0;
        const Costate got = CostateDerivative(v, p.x, p.lambda, p.u);
        for (int j = 0; j < 4; ++j) {
          EXPECT_NEAR(got(j), expected(j), 1e-7 * (1.0 + std::abs(expected(j))))
              << "model " << core::ModelName(model) << " entry " << j;
        }
      }
    }
  }
}

TEST(Extremal, StateEquationIsGradientOfHamiltonianInCostate) {
  std::mt19937 rng(4);
  for (Model model : {Model::C, Model::D}) {
    const Vehicle v = OddVehicle(model);
    for (int k = 0; k < 50; ++k) {
      const Point p = RandomPoint(&rng, model);
      const State f = core::StateDerivative(v, p.x, p.u);
      const State dH = DHDlambda(v, p);
      for (int j = 0; j < 4; ++j) EXPECT_NEAR(dH(j), f(j), 1e-7 * (1.0 + std::abs(f(j))));
    }
  }
}

TEST(Extremal, SwitchingFunctionsAreDerivativesOfHamiltonianInControl) {
  // (16)-(17): H_ui = dH/du_i (here with the positive factor T_max_i / det M).
  std::mt19937 rng(5);
  for (Model model : {Model::C, Model::D, Model::A, Model::B}) {
    const Vehicle v = OddVehicle(model);
    for (int k = 0; k < 50; ++k) {
      const Point p = RandomPoint(&rng, model);
      const Eigen::Vector2d S = SwitchingFunctions(v, p.x, p.lambda);
      const Eigen::Vector2d dH = DHDu(v, p.x, p.lambda);
      for (int i = 0; i < 2; ++i) EXPECT_NEAR(S(i), dH(i), 1e-12 * (1.0 + std::abs(dH(i))));
    }
  }
}

TEST(Extremal, PaperSwitchingFunctionsDifferByPositiveFactor) {
  // Eqs. (16), (17) for the paper's constants: lambda^T g_i = H_ui * T_max / det M.
  std::mt19937 rng(6);
  for (Model model : {Model::C, Model::D}) {
    const Vehicle v = MakeVehicle(model);
    const double alpha = v.Alpha();
    const core::MassProperties m = v.mass;
    for (int k = 0; k < 20; ++k) {
      const Point p = RandomPoint(&rng, model);
      const double c = std::cos(p.x(2));
      const double det = m.I2 * m.I3 - m.I4 * m.I4 * c * c;
      const double h1 = p.lambda(1) * m.I2 - p.lambda(3) * (m.I2 + m.I4 * c);
      const double h2 = -p.lambda(1) * (alpha * m.I2 + m.I4 * c) +
                        p.lambda(3) * (alpha * m.I2 + m.I3 + (1 + alpha) * m.I4 * c);
      const Eigen::Vector2d S = SwitchingFunctions(v, p.x, p.lambda);
      EXPECT_NEAR(S(0), h1 / det, 1e-12 * (1 + std::abs(h1 / det)));
      EXPECT_NEAR(S(1), h2 / det, 1e-12 * (1 + std::abs(h2 / det)));
    }
  }
}

TEST(Extremal, SwitchingFunctionRatesMatchDerivativeAlongTheFlow) {
  // d/dt H_ui along (x' = dH/dlambda, lambda' = -dH/dx), every ingredient from finite
  // differences of H, against the analytic lambda^T (dg_i/dtheta2 x4 - (df/dx) g_i).
  std::mt19937 rng(7);
  for (Model model : {Model::C, Model::D, Model::A, Model::B}) {
    for (const Vehicle& v : {MakeVehicle(model), OddVehicle(model)}) {
      for (int k = 0; k < 40; ++k) {
        const Point p = RandomPoint(&rng, model);
        State xdot = DHDlambda(v, p);
        State ldot = -DHDx(v, p);
        if (model == Model::A) xdot(2) = xdot(3) = ldot(2) = ldot(3) = 0.0;
        if (model == Model::B) xdot(0) = xdot(1) = ldot(0) = ldot(1) = 0.0;
        const double h = 1e-5;
        const Eigen::Vector2d Sp = DHDu(v, p.x + h * xdot, p.lambda + h * ldot);
        const Eigen::Vector2d Sm = DHDu(v, p.x - h * xdot, p.lambda - h * ldot);
        const Eigen::Vector2d expected = (Sp - Sm) / (2 * h);
        const Eigen::Vector2d got = SwitchingFunctionDerivatives(v, p.x, p.lambda, p.u);
        for (int i = 0; i < 2; ++i) {
          EXPECT_NEAR(got(i), expected(i), 1e-6 * (1.0 + std::abs(expected(i))))
              << "model " << core::ModelName(model) << " control " << i;
        }
      }
    }
  }
}

TEST(Extremal, SwitchingRateIsContinuousAcrossOwnSwitchOnly) {
  // d/dt H_ui does not depend on u_i (the bracket of g_i with itself vanishes) but does
  // depend on the other control.
  std::mt19937 rng(8);
  const Vehicle v = MakeVehicle(Model::C);
  for (int k = 0; k < 20; ++k) {
    const Point p = RandomPoint(&rng, Model::C);
    const Control a(1.0, 1.0), b(-1.0, 1.0), c(1.0, -1.0);
    const Eigen::Vector2d ra = SwitchingFunctionDerivatives(v, p.x, p.lambda, a);
    const Eigen::Vector2d rb = SwitchingFunctionDerivatives(v, p.x, p.lambda, b);
    const Eigen::Vector2d rc = SwitchingFunctionDerivatives(v, p.x, p.lambda, c);
    EXPECT_NEAR(ra(0), rb(0), 1e-12 * (1 + std::abs(ra(0))));  // u1 flipped: H_u1' unchanged
    EXPECT_NEAR(ra(1), rc(1), 1e-12 * (1 + std::abs(ra(1))));  // u2 flipped: H_u2' unchanged
  }
}

TEST(Extremal, BangBangControlFollowsSigns) {
  // Eq. (18): u_i = -sign(H_ui).
  std::mt19937 rng(9);
  const Vehicle v = MakeVehicle(Model::D);
  for (int k = 0; k < 50; ++k) {
    const Point p = RandomPoint(&rng, Model::D);
    const Eigen::Vector2d S = SwitchingFunctions(v, p.x, p.lambda);
    const Control u = BangBangControl(v, p.x, p.lambda);
    for (int i = 0; i < 2; ++i) EXPECT_EQ(u(i), S(i) > 0 ? -1.0 : 1.0);
  }
  // Model A drives only u1, model B only u2.
  const Point p = RandomPoint(&rng, Model::A);
  EXPECT_EQ(BangBangControl(MakeVehicle(Model::A), p.x, p.lambda)(1), 0.0);
}

TEST(Extremal, EventLocationFindsTheDoubleIntegratorSwitchExactly) {
  // Model B from rest with the closed-form costates: lambda3 = nu, lambda4 = nu t_s; the
  // switch is at t_s = t_f / 2 exactly (Eq. (31)). Event location must find it to ~1e-13.
  const Vehicle v = MakeVehicle(Model::B);
  const double psi = 1.3;
  const double tf = 2.0 * std::sqrt(v.mass.I2 * psi);  // Eq. (30) with R = inf
  const double ts = tf / 2.0;
  const double accel = v.torque_limit_2 / v.mass.I2;
  const double nu = -1.0 / (accel * ts);
  Costate lambda0(0.0, 0.0, nu, nu * ts);
  ExtremalIntegrationOptions options;
  options.tolerance = 1e-12;
  const ExtremalTrajectory traj = IntegrateExtremal(v, State::Zero(), lambda0, tf, options);
  ASSERT_TRUE(traj.ok) << traj.failure;
  ASSERT_EQ(traj.switches.size(), 1u);
  EXPECT_EQ(traj.switches[0].control, 1);
  EXPECT_NEAR(traj.switches[0].time, ts, 1e-13);
  EXPECT_EQ(traj.initial_control(1), 1.0);
  EXPECT_NEAR(traj.final_state(2), psi, 1e-12);
  EXPECT_NEAR(traj.final_state(3), 0.0, 1e-12);
  EXPECT_LT(traj.hamiltonian_max_abs, 1e-12);
}

TEST(Extremal, HamiltonianIsConstantAlongAnExtremal) {
  // The system is autonomous: H is a constant of motion (Sec. III), also across switches.
  const Vehicle v = OddVehicle(Model::C);
  Costate lambda0(-0.3, -0.2, -0.25, -0.1);
  ExtremalIntegrationOptions options;
  options.tolerance = 1e-12;
  options.keep_dense_output = true;
  const ExtremalTrajectory traj = IntegrateExtremal(v, State::Zero(), lambda0, 2.0, options);
  ASSERT_TRUE(traj.ok) << traj.failure;
  ASSERT_GE(traj.switches.size(), 1u);
  const double h0 = Hamiltonian(v, State::Zero(), lambda0, traj.initial_control);
  for (int k = 0; k <= 100; ++k) {
    const double t = 2.0 * k / 100;
    Control u;
    const Eigen::Matrix<double, 8, 1> z = traj.StateCostateAt(t, &u);
    EXPECT_NEAR(Hamiltonian(v, z.head<4>(), z.tail<4>(), u), h0, 1e-10) << "t = " << t;
  }
  // Each located switch is a zero of its switching function, crossed with the right sign.
  for (const SwitchEvent& s : traj.switches) {
    const Eigen::Matrix<double, 8, 1> z = traj.StateCostateAt(s.time);
    const Eigen::Vector2d S = SwitchingFunctions(v, z.head<4>(), z.tail<4>());
    EXPECT_NEAR(S(s.control), 0.0, 1e-12);
    EXPECT_EQ(s.new_sign, s.rate > 0 ? -1.0 : 1.0);
  }
}

TEST(Extremal, ScheduledIntegrationAgreesWithEventLocation) {
  // The same extremal integrated with its switching times prescribed.
  const Vehicle v = MakeVehicle(Model::D);
  Costate lambda0(-0.3, -0.08, -0.3, -0.08);
  ExtremalIntegrationOptions options;
  options.tolerance = 1e-12;
  const ExtremalTrajectory traj = IntegrateExtremal(v, State::Zero(), lambda0, 0.9, options);
  ASSERT_TRUE(traj.ok);
  std::vector<ScheduledSwitch> schedule;
  for (const SwitchEvent& s : traj.switches) schedule.push_back({s.time, s.control});
  const ScheduledTrajectory scheduled = IntegrateScheduled(
      v, State::Zero(), lambda0, traj.initial_control, schedule, 0.9, 1e-12);
  ASSERT_TRUE(scheduled.ok) << scheduled.failure;
  EXPECT_LT((scheduled.final_state - traj.final_state).norm(), 1e-10);
  EXPECT_LT((scheduled.final_costate - traj.final_costate).norm(), 1e-10);
  for (double s : scheduled.switching_at_switch) EXPECT_NEAR(s, 0.0, 1e-11);
}

TEST(Extremal, VanishingSwitchingFunctionIsReportedAsSingular) {
  // A balanced link 2 (I4 = 0) and lambda with lambda_v^T g_1 = 0 and its rate 0: the
  // first control is undetermined by (18) -- a singular arc, Eq. (21).
  Vehicle v = MakeVehicle(Model::C);
  v.mass.I4 = 0.0;
  const Costate lambda0(-1.0, -0.5, -1.0, -0.5);
  const ExtremalTrajectory traj = IntegrateExtremal(v, State::Zero(), lambda0, 1.0);
  EXPECT_FALSE(traj.ok);
  EXPECT_NE(traj.failure.find("H_u1 and its rate both vanish"), std::string::npos) << traj.failure;
  EXPECT_NE(traj.failure.find("singular arc"), std::string::npos);
  EXPECT_EQ(traj.failure_kind, FailureKind::kSingularArc);
}

TEST(Extremal, ChatteringIsReportedAsSingularByItsKind) {
  // The same singular problem started off the singular surface: lambda_v^T g_1 is small, so
  // u1 flips at every crossing; with room for only one switch the integration stops there.
  Vehicle v = MakeVehicle(Model::C);
  ExtremalIntegrationOptions o;
  o.max_switches = 0;
  const ExtremalTrajectory traj = IntegrateExtremal(v, State::Zero(), Costate(-1.0, -0.5, -1.0, -0.5), 3.0, o);
  ASSERT_FALSE(traj.ok);
  EXPECT_NE(traj.failure.find("chattering"), std::string::npos) << traj.failure;
  EXPECT_EQ(traj.failure_kind, FailureKind::kSingularArc);
}

TEST(Extremal, BadIntegrationInputIsRefused) {
  const Vehicle v = MakeVehicle(Model::C);
  EXPECT_FALSE(IntegrateExtremal(v, State::Zero(), Costate::Ones(), -1.0).ok);
  EXPECT_FALSE(IntegrateExtremal(v, State::Zero(), Costate::Ones(), NAN).ok);
  const ExtremalTrajectory t = IntegrateExtremal(v, State::Constant(NAN), Costate::Ones(), 1.0);
  EXPECT_FALSE(t.ok);
  EXPECT_NE(t.failure.find("not finite"), std::string::npos);
  EXPECT_EQ(t.failure_kind, FailureKind::kNumerical);
}

}  // namespace
}  // namespace retarget::planner
