// The energy lower bound of a turn of link 2 (planner/src/turn_bound.hpp), the turn direction
// it lets the cold search skip, and the planner's determinism.
#include "retarget/planner/planner.hpp"

#include "../src/turn_bound.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace retarget::planner {
namespace {

using core::Model;
constexpr double kPi = 3.14159265358979323846;

PlannerOptions Unbounded() {
  PlannerOptions o;
  o.max_solve_time_ms = 0.0;  // nothing here depends on the machine's speed
  o.compare_moving_solves = false;
  return o;
}

TEST(TurnLowerBound, NoVerifiedPlanBeatsTheBoundOfItsOwnTurn) {
  // Random vehicles' plans from rest at random angles and from moving states: the link-2 turn
  // each plan makes, bounded from below by the energy argument, never takes less than the bound.
  // The bound is also not vacuous: it is a sizeable fraction of t_f from rest.
  std::mt19937 rng(20261217u);
  std::uniform_real_distribution<double> angle(-kPi, kPi), unit(-1.0, 1.0), scale(0.7, 1.4);
  int checked = 0;
  double tightest = 0.0;  // largest bound / t_f seen
  for (Model model : {Model::C, Model::D}) {
    for (int k = 0; k < 24; ++k) {
      PlanningProblem p;
      p.vehicle.model = model;
      p.vehicle.mass.I1 *= scale(rng);
      p.vehicle.mass.I2 *= scale(rng);
      p.vehicle.mass.I3 = std::max(p.vehicle.mass.I3 * scale(rng), 1.05 * p.vehicle.mass.I1);
      p.vehicle.mass.I4 *= scale(rng);
      p.vehicle.torque_limit_1 = scale(rng);
      p.vehicle.torque_limit_2 = scale(rng);
      try {
        p.vehicle.Validate();
      } catch (const std::invalid_argument&) {
        continue;
      }
      p.target.angle_rad = angle(rng);
      p.target.distance = k % 3 == 0 ? std::numeric_limits<double>::infinity() : 3.0 + 50.0 * (1.0 + unit(rng));
      p.initial_state << angle(rng), (k % 2 ? 0.8 * unit(rng) : 0.0), angle(rng), (k % 2 ? 2.0 * unit(rng) : 0.0);
      const PlanSummary s = Solve(p, Unbounded());
      if (!s.IsOptimal()) continue;
      const double turn = std::abs((s.predicted_final_state(0) + s.predicted_final_state(2)) -
                                   (p.initial_state(0) + p.initial_state(2)));
      const double bound = detail::TurnLowerBound(p.vehicle, p.initial_state, turn);
      SCOPED_TRACE(::testing::Message() << s.BriefReport() << ", turn " << turn << ", bound " << bound);
      EXPECT_LE(bound, s.final_time * (1.0 + 1e-9));
      if (k % 2 == 0) tightest = std::max(tightest, bound / s.final_time);
      ++checked;
    }
  }
  EXPECT_GE(checked, 30);
  EXPECT_GT(tightest, 0.4) << "the bound is vacuous";
  RecordProperty("tightest_bound_over_tf_from_rest", std::to_string(tightest));
}

TEST(TurnLowerBound, ZeroForNoTurnAndForTheOneAxisModels) {
  core::Vehicle v;
  v.model = Model::C;
  EXPECT_EQ(detail::TurnLowerBound(v, core::State::Zero(), 0.0), 0.0);
  EXPECT_GT(detail::TurnLowerBound(v, core::State::Zero(), kPi), 0.0);
  v.model = Model::A;
  EXPECT_EQ(detail::TurnLowerBound(v, core::State::Zero(), kPi), 0.0);
}

TEST(ColdSearch, ASmallCorrectionSkipsTheFullTurnTheOtherWayRound) {
  // The executor's end correction: nearly at rest, nearly on target. The other way round is a
  // full revolution, which the bound shows slower than the small correction found first; the
  // search of both directions then costs what the search of one does, and finds the same plan.
  std::mt19937 rng(7u);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (Model model : {Model::C, Model::D}) {
    for (int k = 0; k < 4; ++k) {
      PlanningProblem p;
      p.vehicle.model = model;
      p.target = core::Target{kPi / 2.0, std::numeric_limits<double>::infinity()};
      const double x1 = 0.3 + 0.5 * unit(rng);
      p.initial_state << x1, 5e-4 * unit(rng), kPi / 2.0 - x1 + 2e-4 * unit(rng), 5e-4 * unit(rng);
      PlannerOptions one = Unbounded();
      one.search_all_candidates = false;
      const PlanSummary both = Solve(p, Unbounded());
      const PlanSummary single = Solve(p, one);
      SCOPED_TRACE(both.BriefReport());
      ASSERT_TRUE(both.IsOptimal()) << both.FullReport();
      ASSERT_TRUE(single.IsOptimal()) << single.FullReport();
      EXPECT_NEAR(both.final_time, single.final_time, 1e-12);
      EXPECT_EQ(both.integrations, single.integrations) << "the other way round was searched";
    }
  }
}

TEST(Determinism, TheSameSolveTwiceDoesTheSameWork) {
  // A small correction of model D whose Newton iterations take the minimum-norm step of a
  // rank-deficient Jacobian (shooting.cpp). That step's decomposition had its threshold set
  // after the factorisation, so solve() read Householder coefficients never computed: the same
  // solve gave 1738, 1714, 1714, 1738 integrations in four calls (valgrind: uninitialised
  // heap). Now every call repeats the first.
  PlanningProblem p;
  p.vehicle.model = Model::D;
  p.target = core::Target{kPi / 2.0, std::numeric_limits<double>::infinity()};
  std::mt19937 rng(7u);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int k = 0; k < 6 * 4; ++k) unit(rng);  // C's four cases and D's first two, then D's third
  const double x1 = 0.3 + 0.5 * unit(rng);
  p.initial_state << x1, 5e-4 * unit(rng), kPi / 2.0 - x1 + 2e-4 * unit(rng), 5e-4 * unit(rng);
  PlannerOptions o = Unbounded();
  o.search_all_candidates = false;  // the shorter turn only: the path that met the bug
  const PlanSummary first = Solve(p, o);
  ASSERT_TRUE(first.IsOptimal()) << first.FullReport();
  for (int call = 0; call < 4; ++call) {
    const PlanSummary again = Solve(p, o);
    EXPECT_EQ(again.integrations, first.integrations) << "call " << call;
    EXPECT_EQ(again.iterations, first.iterations) << "call " << call;
    EXPECT_EQ(again.final_time, first.final_time) << "call " << call;
  }
}

}  // namespace
}  // namespace retarget::planner
