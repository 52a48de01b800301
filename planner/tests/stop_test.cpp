// Brake to rest (PlanningProblem::manoeuvre = kStop): the minimum-time stop, angles free.
#include "retarget/planner/planner.hpp"
#include "retarget/planner/switching_time_optimizer.hpp"

#include "retarget/core/propagate.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <limits>
#include <random>

namespace retarget::planner {
namespace {

using core::Manoeuvre;
using core::Model;
using core::State;

// No wall-time budget: what these tests check must not depend on the machine's speed (under
// AddressSanitizer a stop solve of model D takes 1-2 s, near the default budget of 2 s).
PlanSummary SolveUnbounded(const PlanningProblem& p) {
  PlannerOptions o;
  o.max_solve_time_ms = 0.0;
  return Solve(p, o);
}

PlanningProblem Stop(Model model, const State& x0) {
  PlanningProblem p;
  p.vehicle.model = model;
  p.initial_state = x0;
  p.manoeuvre = Manoeuvre::kStop;
  return p;
}

// A vehicle unlike the paper's: two uniform rods of random masses (0.5-2) and lengths
// (0.7-1.3), and torque limits in a ratio of 0.2 to 5.
core::Vehicle RandomVehicle(Model model, std::mt19937& rng) {
  std::uniform_real_distribution<double> mass(0.5, 2.0), length(0.7, 1.3), log_ratio(std::log(0.2), std::log(5.0));
  core::Vehicle v;
  v.model = model;
  const double m1 = mass(rng), L1 = length(rng), m2 = mass(rng), L2 = length(rng);
  v.mass = core::MassProperties::FromLinks(m1, L1, 0.5 * L1, m1 * L1 * L1 / 12.0, m2, 0.5 * L2, m2 * L2 * L2 / 12.0);
  v.torque_limit_1 = 1.0;
  v.torque_limit_2 = std::exp(log_ratio(rng));
  return v;
}

// The shoulder's generalised momentum p1 = dT/dtheta1' changes only by the shoulder
// generalised force (T does not depend on theta1): |dp1/dt| <= T1 + (1 - alpha) T2. So no
// control stops the vehicle sooner than |p1(0)| / that: a bound independent of the search.
double MomentumLowerBound(const core::Vehicle& v, const State& x) {
  const double q1_max = v.torque_limit_1 + (1.0 - v.Alpha()) * v.torque_limit_2;
  return std::abs(core::ShoulderAngularMomentum(v.mass, x)) / q1_max;
}

TEST(Stop, AVehicleAtRestNeedsNoTorque) {
  const PlanSummary s = Solve(Stop(Model::C, State(0.3, 0.0, -1.2, 0.0)));
  ASSERT_TRUE(s.IsOptimal()) << s.message;
  EXPECT_EQ(s.final_time, 0.0);
  EXPECT_TRUE(s.segments.empty());
  EXPECT_EQ(s.manoeuvre, Manoeuvre::kStop);
}

TEST(Stop, TheTargetPlaysNoPart) {
  PlanningProblem p = Stop(Model::D, State(0.0, 0.8, 0.5, -0.4));
  p.target.angle_rad = std::numeric_limits<double>::quiet_NaN();  // would be refused for a pointing
  const PlanSummary a = SolveUnbounded(p);
  p.target.angle_rad = 1.0;
  p.target.distance = 3.0;
  const PlanSummary b = SolveUnbounded(p);
  ASSERT_TRUE(a.IsOptimal()) << a.message;
  ASSERT_TRUE(b.IsOptimal()) << b.message;
  EXPECT_EQ(a.final_time, b.final_time);
}

TEST(Stop, ALockedJointThatMovesIsRefused) {
  const PlanSummary s = Solve(Stop(Model::A, State(0.0, 1.0, 0.2, 0.5)));
  EXPECT_EQ(s.status, PlanStatus::kInvalidProblem);
  EXPECT_NE(s.message.find("x4"), std::string::npos) << s.message;
}

// Models A and B: the closed form against the switching-time search (the other method).
TEST(Stop, OneAxisClosedFormAgreesWithTheStructureSearch) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> rate(-3.0, 3.0), angle(-3.0, 3.0);
  for (Model model : {Model::A, Model::B}) {
    for (int i = 0; i < 10; ++i) {
      const core::Vehicle v = RandomVehicle(model, rng);
      State x0(angle(rng), model == Model::A ? rate(rng) : 0.0, angle(rng), model == Model::B ? rate(rng) : 0.0);
      PlanningProblem p = Stop(model, x0);
      p.vehicle = v;
      const PlanSummary s = SolveUnbounded(p);
      ASSERT_TRUE(s.IsOptimal()) << ModelName(model) << " " << x0.transpose() << ": " << s.message;
      const StructureSearchSummary sto = SearchStopStructures(v, x0);
      ASSERT_TRUE(sto.found);
      EXPECT_NEAR(s.final_time, sto.best.final_time, 1e-10 * s.final_time) << ModelName(model) << " " << i;
      ASSERT_EQ(s.segments.size(), 1u);  // one constant arc against the rate
    }
  }
}

// Models C and D from random moving states of random vehicles. Each plan is optimal by its
// own checks, or (model D) reported as a singular arc; flown by an independent integrator
// (core::Propagate, RK4) it leaves the vehicle at rest; and it is never faster than the
// momentum bound. Model C's stop mostly meets the bound (the shoulder at full torque
// throughout): then the bound itself proves it minimal.
TEST(Stop, RandomMovingStatesOfRandomVehiclesStopAtRestNoFasterThanTheMomentumBound) {
  std::mt19937 rng(20261217);
  // Rates up to about the peak rates of a 180 deg slew of the paper's vehicle (~2.5 rad/time).
  std::uniform_real_distribution<double> rate(-2.5, 2.5), angle(-3.1, 3.1);
  int at_bound = 0, singular = 0, cases = 0;
  for (Model model : {Model::C, Model::D}) {
    for (int i = 0; i < 8; ++i) {
      const core::Vehicle v = RandomVehicle(model, rng);
      const State x0(angle(rng), rate(rng), angle(rng), rate(rng));
      PlanningProblem p = Stop(model, x0);
      p.vehicle = v;
      const PlanSummary s = SolveUnbounded(p);
      ++cases;
      std::printf("%s case %2d: %-13s t_f %.6f bound %.6f %7.1f ms %s\n", std::string(ModelName(model)).c_str(), i,
                  std::string(PlanStatusName(s.status)).c_str(), s.final_time, MomentumLowerBound(v, x0),
                  s.solve_time_ms, s.method.c_str());
      const bool chatters = model == Model::D && s.status == PlanStatus::kSingularArc;
      singular += chatters ? 1 : 0;
      ASSERT_TRUE(s.IsOptimal() || chatters)
          << ModelName(model) << " case " << i << " x0 " << x0.transpose() << " I " << v.mass.I1 << ","
          << v.mass.I2 << "," << v.mass.I3 << "," << v.mass.I4 << " T2 " << v.torque_limit_2 << ": " << s.message;
      const State xf = core::Propagate(v, x0, 0.0, s.final_time, s.segments, 1e-4);
      EXPECT_LT(std::abs(xf(1)), 1e-7) << ModelName(model) << " case " << i;
      EXPECT_LT(std::abs(xf(3)), 1e-7) << ModelName(model) << " case " << i;
      const double bound = MomentumLowerBound(v, x0);
      EXPECT_GE(s.final_time, bound * (1.0 - 1e-9)) << ModelName(model) << " case " << i;
      if (s.final_time <= bound * (1.0 + 1e-9)) ++at_bound;
      EXPECT_LE(std::max(std::abs(s.residuals.final_rate_1), std::abs(s.residuals.final_rate_2)), 1e-8)
          << s.BriefReport();
    }
  }
  // Figures, not requirements: with these seeds every C case meets the bound, and about half
  // of the D cases chatter towards a singular arc of u2 (docs/CLOSED_LOOP.md).
  RecordProperty("at_momentum_bound", at_bound);
  RecordProperty("singular_arc", singular);
}

// The planner's staged search (stop.hpp) stops early when an answer is proven enough; the
// exhaustive search (every structure of DefaultStructures(kStop), 3 starts) is never faster.
TEST(Stop, TheStagedSearchFindsWhatTheExhaustiveOneFinds) {
  std::mt19937 rng(4242);
  std::uniform_real_distribution<double> rate(-2.5, 2.5), angle(-3.1, 3.1);
  for (Model model : {Model::C, Model::D}) {
    for (int i = 0; i < 4; ++i) {
      const core::Vehicle v = i < 2 ? core::Vehicle{model} : RandomVehicle(model, rng);
      const State x0(angle(rng), rate(rng), angle(rng), rate(rng));
      PlanningProblem p = Stop(model, x0);
      p.vehicle = v;
      const PlanSummary s = SolveUnbounded(p);
      ASSERT_TRUE(s.IsFlyable()) << ModelName(model) << " case " << i << ": " << s.message;
      StructureSearchOptions every;
      every.starts_per_structure = 3;
      const StructureSearchSummary exhaustive = SearchStopStructures(v, x0, every);
      ASSERT_TRUE(exhaustive.found);
      EXPECT_LE(s.final_time, exhaustive.best.final_time * (1.0 + 1e-9))
          << ModelName(model) << " case " << i << " x0 " << x0.transpose() << ": staged " << s.BriefReport()
          << "\nexhaustive " << exhaustive.best.BriefReport();
    }
  }
}

// A budget too small for the search: time_limit, never a plan called optimal.
TEST(Stop, ABudgetTooSmallGivesTimeLimit) {
  PlannerOptions o;
  o.max_solve_time_ms = 1e-3;
  const PlanSummary s = Solve(Stop(Model::C, State(0.0, 1.5, 0.4, -2.0)), o);
  EXPECT_EQ(s.status, PlanStatus::kTimeLimit) << s.message;
}

}  // namespace
}  // namespace retarget::planner
