// The planner end to end: closed forms of models A and B against the numerical path, every
// necessary condition of models C and D checked independently of the planner's own
// verification, bad input, options, warm starts, re-planning, thread safety.
#include "retarget/planner/planner.hpp"

#include "necessary_conditions.hpp"
#include "retarget/core/propagate.hpp"
#include "retarget/planner/extremal.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <regex>
#include <thread>

namespace retarget::planner {
namespace {

using core::Model;
using core::State;
using testing_support::ExpectNecessaryConditions;
using testing_support::kInf;
using testing_support::kPi;
using testing_support::Problem;

double Deg(double d) { return d * kPi / 180.0; }


// ---------------------------------------------------------------------------------------------
// Models A and B: closed form and numerical path.

TEST(OneAxis, PaperClosedForms) {
  // Eq. (27): t_f = 2 sqrt(2 Psi) for model A (R = inf: x1(t_f) = Psi exactly).
  for (double deg : {10.0, 45.0, 90.0, 180.0}) {
    const AnalyticSlew a = SolveOneAxisAnalytic(Problem(Model::A, deg, kInf));
    EXPECT_NEAR(a.final_time, 2.0 * std::sqrt(2.0 * Deg(deg)), 1e-12);
    EXPECT_NEAR(a.switch_time, a.final_time / 2.0, 1e-12);
    if (deg < 180.0) {
      EXPECT_EQ(a.initial_sign, 1.0);  // at 180 deg both turns tie
    }
  }
  // Eq. (30) with the exact x3(t_f) of the pointing condition for R = 100.
  for (double deg : {10.0, 45.0, 90.0, 180.0}) {
    const AnalyticSlew b = SolveOneAxisAnalytic(Problem(Model::B, deg, 100.0));
    const double x3f = b.final_angle_rad;
    EXPECT_NEAR(std::sin(x3f) / 100.0 + std::sin(Deg(deg) - x3f), 0.0, 1e-14);
    EXPECT_NEAR(b.final_time, 2.0 * std::sqrt(0.25 * std::abs(x3f)), 1e-12);
  }
  EXPECT_THROW(SolveOneAxisAnalytic(Problem(Model::C, 45)), std::invalid_argument);
}

TEST(OneAxis, NumericalMatchesClosedFormToOneInABillion) {
  std::vector<PlanningProblem> problems;
  for (Model model : {Model::A, Model::B}) {
    for (double deg : {1.0, 30.0, 57.3, 120.0, 179.0, -75.0}) {
      for (double r : {1.5, 100.0, kInf}) problems.push_back(Problem(model, deg, r));
    }
  }
  // Not from rest, other inertias and torque limits.
  PlanningProblem moving = Problem(Model::A, 40.0, 3.0);
  moving.initial_state = State(0.2, -0.7, 0.5, 0.0);
  moving.vehicle.torque_limit_1 = 3.0;
  problems.push_back(moving);
  PlanningProblem moving_b = Problem(Model::B, -100.0, 5.0);
  moving_b.initial_state = State(0.4, 0.0, -0.3, 1.1);
  moving_b.vehicle.mass = core::MassProperties::FromLinks(2.0, 1.0, 0.5, 0.2, 1.0, 0.6, 0.05);
  moving_b.vehicle.torque_limit_2 = 0.4;
  problems.push_back(moving_b);
  for (const PlanningProblem& p : problems) {
    const PlanSummary s = Solve(p);
    ExpectNecessaryConditions(p, s);
    const AnalyticSlew a = SolveOneAxisAnalytic(p);
    EXPECT_NEAR(s.final_time, a.final_time, 1e-12 * a.final_time);
    ASSERT_TRUE(std::isfinite(s.analytic_check_difference)) << s.FullReport();
    EXPECT_LE(s.analytic_check_difference, 1e-9) << s.FullReport();
    const auto& driven = p.vehicle.model == Model::A ? s.u1_switch_times : s.u2_switch_times;
    const auto& locked = p.vehicle.model == Model::A ? s.u2_switch_times : s.u1_switch_times;
    ASSERT_EQ(driven.size(), 1u);
    EXPECT_NEAR(driven[0], a.switch_time, 1e-12);
    EXPECT_TRUE(locked.empty());
  }
}

TEST(OneAxis, HoldingTorques) {
  // Eq. (29): the elbow lock of model A holds 0.3125 u1 (well inside the limit);
  // Eq. (32): the shoulder lock of model B needs more than the torque limit.
  const PlanSummary a = Solve(Problem(Model::A, 90.0));
  ASSERT_TRUE(a.IsOptimal());
  EXPECT_NEAR(a.max_holding_torque_ratio, 0.3125, 1e-9);
  const PlanSummary b = Solve(Problem(Model::B, 90.0));
  ASSERT_TRUE(b.IsOptimal());
  EXPECT_GT(b.max_holding_torque_ratio, 1.0);
  // B against A: sqrt(I2 / (I3 + I2 + 2 I4)) = sqrt(0.25 / 2) = 0.354 for R = inf.
  const double ratio = Solve(Problem(Model::B, 90.0, kInf)).final_time /
                       Solve(Problem(Model::A, 90.0, kInf)).final_time;
  EXPECT_NEAR(ratio, std::sqrt(0.125), 1e-10);
}

// ---------------------------------------------------------------------------------------------
// Models C and D.

class TwoAxis : public ::testing::TestWithParam<std::tuple<Model, double>> {};

TEST_P(TwoAxis, EveryNecessaryConditionHolds) {
  const auto [model, deg] = GetParam();
  const PlanningProblem p = Problem(model, deg);
  const PlanSummary s = Solve(p);
  ExpectNecessaryConditions(p, s);
}

INSTANTIATE_TEST_SUITE_P(PaperAngles, TwoAxis,
                         ::testing::Combine(::testing::Values(Model::C, Model::D),
                                            ::testing::Values(45.0, 57.3, 90.0, 135.0, 180.0)));

TEST(TwoAxisRandom, TwentyRandomTargetsEach) {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> angle(-180.0, 180.0), log_r(std::log(1.5), std::log(1000.0));
  for (Model model : {Model::C, Model::D}) {
    for (int k = 0; k < 20; ++k) {
      const double r = (k % 5 == 4) ? kInf : std::exp(log_r(rng));
      const PlanningProblem p = Problem(model, angle(rng), r);
      SCOPED_TRACE(std::string(core::ModelName(model)) + " Psi " +
                   std::to_string(p.target.angle_rad * 180 / kPi) + " R " + std::to_string(r));
      ExpectNecessaryConditions(p, Solve(p));
    }
  }
}

TEST(TwoAxisRandom, OtherVehiclesAndInitialStates) {
  // Any mass properties and per-joint torque limits, any initial state.
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (Model model : {Model::C, Model::D}) {
    for (int k = 0; k < 6; ++k) {
      PlanningProblem p = Problem(model, -180.0 + 360.0 * U(rng), 1.5 + 50.0 * U(rng));
      p.vehicle.mass = core::MassProperties::FromLinks(
          0.5 + 3 * U(rng), 0.5 + U(rng), 0.2 + 0.3 * U(rng), 0.05 + 0.2 * U(rng),
          0.3 + 2 * U(rng), 0.1 + 0.6 * U(rng), 0.02 + 0.1 * U(rng));
      p.vehicle.torque_limit_1 = 0.5 + 5 * U(rng);
      p.vehicle.torque_limit_2 = 0.5 + 5 * U(rng);
      if (k % 2 == 1) p.initial_state = State(U(rng) - 0.5, 0.6 * (U(rng) - 0.5), U(rng) - 0.5,
                                              0.6 * (U(rng) - 0.5));
      SCOPED_TRACE(::testing::Message() << "model " << core::ModelName(model) << " case " << k);
      ExpectNecessaryConditions(p, Solve(p));
    }
  }
}

TEST(TwoAxis, PaperSwitchingStructure) {
  // ERRATA.md "Facts to test against", as this project computes them (the angles where the
  // structure changes are in docs; here well inside each regime).
  for (double deg : {20.0, 45.0}) {
    const PlanSummary s = Solve(Problem(Model::C, deg));
    ASSERT_TRUE(s.IsOptimal());
    EXPECT_EQ(s.u1_switch_times.size(), 1u);
    EXPECT_EQ(s.u2_switch_times.size(), 1u);
    EXPECT_LT(s.u2_switch_times[0], s.u1_switch_times[0]);  // u2 switches earlier below ~55 deg
    EXPECT_EQ(s.u1_initial, -1.0);
    EXPECT_EQ(s.u2_initial, 1.0);
  }
  {
    const PlanSummary s = Solve(Problem(Model::C, 57.3));
    ASSERT_TRUE(s.IsOptimal());
    EXPECT_EQ(s.u1_switch_times.size(), 3u) << s.FullReport();
    EXPECT_EQ(s.u2_switch_times.size(), 1u);
  }
  for (double deg : {90.0, 135.0, 180.0}) {
    const PlanSummary s = Solve(Problem(Model::C, deg));
    ASSERT_TRUE(s.IsOptimal());
    EXPECT_EQ(s.u1_switch_times.size(), 2u);
    EXPECT_EQ(s.u2_switch_times.size(), 1u);
    EXPECT_GT(s.u2_switch_times[0], s.u1_switch_times[0]);  // u2 switches later than u1
    EXPECT_EQ(s.u1_initial, -1.0);
    EXPECT_EQ(s.u2_initial, 1.0);
  }
  // Model D: both controls switch together at small angles, u1 twice at large ones.
  for (double deg : {20.0, 45.0}) {
    const PlanSummary s = Solve(Problem(Model::D, deg));
    ASSERT_TRUE(s.IsOptimal());
    ASSERT_EQ(s.u1_switch_times.size(), 1u);
    ASSERT_EQ(s.u2_switch_times.size(), 1u);
    EXPECT_NEAR(s.u1_switch_times[0], s.u2_switch_times[0], 1e-9);
  }
  for (double deg : {90.0, 180.0}) {
    const PlanSummary s = Solve(Problem(Model::D, deg));
    ASSERT_TRUE(s.IsOptimal());
    EXPECT_EQ(s.u1_switch_times.size(), 2u);
    EXPECT_EQ(s.u2_switch_times.size(), 1u);
  }
  // C and D close, both far below B.
  for (double deg : {45.0, 90.0, 180.0}) {
    const double c = Solve(Problem(Model::C, deg)).final_time;
    const double d = Solve(Problem(Model::D, deg)).final_time;
    const double b = Solve(Problem(Model::B, deg)).final_time;
    EXPECT_LT(std::abs(c - d) / c, 0.1);
    EXPECT_LT(c, 0.85 * b);
    EXPECT_LT(d, 0.85 * b);
  }
}

TEST(TwoAxis, ShoulderAngularMomentumBalance) {
  // Model C from rest to rest: the shoulder torque is the only external torque on the whole
  // vehicle, so its integral vanishes (angular momentum about the shoulder starts and ends
  // at 0): with one switch u1 switches at exactly t_f / 2, with two the middle arc is t_f/2.
  for (double deg : {30.0, 57.3, 100.0, 170.0}) {
    const PlanSummary s = Solve(Problem(Model::C, deg));
    ASSERT_TRUE(s.IsOptimal());
    double impulse = 0.0;
    for (const core::TorqueSegment& seg : s.segments) impulse += seg.u1 * (seg.end_time - seg.start_time);
    EXPECT_NEAR(impulse, 0.0, 1e-9) << deg;
  }
}

TEST(TwoAxis, MirrorAndWrap) {
  // A negative turn mirrors a positive one; Psi and Psi + 2 pi are the same target.
  for (Model model : {Model::C, Model::D}) {
    const PlanSummary pos = Solve(Problem(model, 70.0));
    const PlanSummary neg = Solve(Problem(model, -70.0));
    const PlanSummary wrapped = Solve(Problem(model, 70.0 + 720.0));
    ASSERT_TRUE(pos.IsOptimal() && neg.IsOptimal() && wrapped.IsOptimal());
    EXPECT_NEAR(pos.final_time, neg.final_time, 1e-12);
    EXPECT_NEAR(pos.final_time, wrapped.final_time, 1e-12);
    EXPECT_EQ(pos.u1_initial, -neg.u1_initial);
    EXPECT_EQ(pos.u2_initial, -neg.u2_initial);
    EXPECT_NEAR(pos.predicted_final_state(2), -neg.predicted_final_state(2), 1e-10);
    EXPECT_NEAR(wrapped.target_angle_rad, Deg(70.0), 1e-12);
  }
}

TEST(TwoAxis, ReplanningMidManoeuvreKeepsTheRemainingTime) {
  // Principle of optimality: from a state on an optimal trajectory, the optimal remaining
  // time is t_f minus the time already flown. Cold starts (no cache). Before the last
  // switches this holds to 1e-7. After them (no switch of some control left) the costates
  // are not unique and the cold search, which knows nothing of the original plan, finds a
  // neighbouring extremal with tiny extra arcs, measured up to 2.2e-5 slower: a known
  // limitation (the planner's cache solves these exactly, see ReplanningAlongACachedPlan).
  for (Model model : {Model::C, Model::D}) {
    const PlanningProblem p = Problem(model, 120.0);
    const PlanSummary full = Solve(p);
    ASSERT_TRUE(full.IsOptimal());
    for (double fraction : {0.1, 0.3, 0.45, 0.8, 0.97}) {
      const double t = fraction * full.final_time;
      PlanningProblem again = p;
      again.initial_state = core::Propagate(p.vehicle, p.initial_state, 0.0, t, full.segments, 1e-4);
      const PlanSummary rest = Solve(again);
      SCOPED_TRACE(::testing::Message() << core::ModelName(model) << " fraction " << fraction);
      if (fraction < 0.5) {
        ExpectNecessaryConditions(again, rest);
      }
      if (rest.IsOptimal()) {
        EXPECT_NEAR(rest.final_time, full.final_time - t, fraction < 0.5 ? 1e-7 : 5e-5);
        EXPECT_GE(rest.final_time, full.final_time - t - 1e-9);  // never faster than optimal
      }
    }
  }
}

TEST(PlannerCache, ReplanningAlongACachedPlan) {
  // The executor's case: re-plan from the measured state part-way through a plan. On the
  // path the cached plan's tail is the answer; off the path (a small drift) the answer
  // differs by little, never by a slow detour, and is never a wrong `optimal`.
  for (Model model : {Model::C, Model::D}) {
    Planner planner;
    const PlanningProblem p = Problem(model, 120.0);
    const PlanSummary full = planner.Solve(p);
    ASSERT_TRUE(full.IsOptimal());
    int optimal_off_path = 0;
    for (double fraction : {0.1, 0.3, 0.45, 0.65, 0.75, 0.8, 0.9, 0.97}) {
      const double t = fraction * full.final_time;
      const State on_path = core::Propagate(p.vehicle, p.initial_state, 0.0, t, full.segments, 1e-4);
      SCOPED_TRACE(::testing::Message() << core::ModelName(model) << " fraction " << fraction);
      PlanningProblem again = p;
      again.initial_state = on_path;
      const PlanSummary exact = planner.Solve(again);
      ExpectNecessaryConditions(again, exact);
      EXPECT_TRUE(exact.warm_started);
      EXPECT_NEAR(exact.final_time, full.final_time - t, 1e-7);
      for (double drift : {1e-4, -1e-3}) {
        again.initial_state = on_path + drift * State(1.0, -1.0, 0.5, 0.7);
        const PlanSummary off = planner.Solve(again);
        if (off.IsOptimal()) {
          ++optimal_off_path;
          ExpectNecessaryConditions(again, off);
          // Off the path by d the time changes by O(sqrt(d)) at most (a small extra slew).
          EXPECT_NEAR(off.final_time, full.final_time - t, 0.05) << off.FullReport();
        } else {
          EXPECT_NE(off.status, PlanStatus::kInvalidProblem);
        }
      }
    }
    EXPECT_GE(optimal_off_path, 12);  // most drifted re-plans are solved
  }
}

TEST(PlannerCache, ReplanningForANearVehicleStartsAlongTheModelsPlan) {
  // Issue 13's re-plan for an identified vehicle: the plan was solved for the model, the true
  // vehicle (inertias +-10 %, shoulder 10 % weaker) flew part of it, and the re-plan is for the
  // true vehicle from where it is. The model's cached plan gives the tail guess; the answer
  // is the cold solve's, verified for the vehicle asked. With the vehicle match off
  // (warm_start_max_vehicle_difference = 0) the same re-plan is cold.
  PlannerOptions o;
  o.max_solve_time_ms = 0.0;  // no result here depends on the machine's speed
  o.compare_moving_solves = false;
  PlannerOptions same_only = o;
  same_only.warm_start_max_vehicle_difference = 0.0;
  int warm = 0, cases = 0;
  for (Model model : {Model::C, Model::D}) {
    for (double deg : {40.0, 110.0, 170.0}) {
      SCOPED_TRACE(::testing::Message() << core::ModelName(model) << " Psi " << deg);
      const PlanningProblem p = Problem(model, deg);
      core::Vehicle truth = p.vehicle;
      truth.mass.I1 *= 1.1;
      truth.mass.I2 *= 0.9;
      truth.mass.I3 *= 1.1;
      truth.mass.I4 *= 0.9;
      truth.torque_limit_1 *= 0.9;
      Planner planner(o), strict(same_only);
      const PlanSummary model_plan = planner.Solve(p);
      ASSERT_TRUE(model_plan.IsOptimal()) << model_plan.FullReport();
      ASSERT_TRUE(strict.Solve(p).IsOptimal());
      PlanningProblem replan = p;
      replan.vehicle = truth;
      replan.initial_state =
          core::Propagate(truth, p.initial_state, 0.0, 0.4 * model_plan.final_time, model_plan.segments, 1e-4);
      const PlanSummary near = planner.Solve(replan);
      const PlanSummary cold = planner.SolveCold(replan);
      const PlanSummary without = strict.Solve(replan);
      ExpectNecessaryConditions(replan, near);
      ASSERT_TRUE(cold.IsOptimal()) << cold.FullReport();
      EXPECT_NEAR(near.final_time, cold.final_time, 1e-9);
      EXPECT_FALSE(without.warm_started);
      ++cases;
      warm += near.warm_started ? 1 : 0;
    }
  }
  RecordProperty("warm", warm);
  EXPECT_GE(warm, cases - 1) << "re-plans for the near vehicle that started warm";
}

TEST(TwoAxis, PureDirectionAndNearTarget) {
  for (Model model : {Model::C, Model::D}) {
    for (double r : {kInf, 1.5, 1.01}) {
      const PlanningProblem p = Problem(model, 100.0, r);
      ExpectNecessaryConditions(p, Solve(p));
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Warm starts and the cache.

TEST(PlannerCache, ContinuationAlongPsiAgreesWithColdStarts) {
  // A warm planner sweeping Psi follows the branch from its neighbours; a cold start at each
  // angle searches on its own. They must find the same extremal (t_f and structure).
  for (Model model : {Model::C, Model::D}) {
    Planner warm;
    int warm_hits = 0;
    for (double deg = 2.0; deg <= 180.0; deg += 2.0) {
      const PlanningProblem p = Problem(model, deg);
      const PlanSummary w = warm.Solve(p);
      const PlanSummary c = warm.SolveCold(p);
      ASSERT_TRUE(w.IsOptimal()) << w.FullReport();
      ASSERT_TRUE(c.IsOptimal()) << c.FullReport();
      warm_hits += w.warm_started ? 1 : 0;
      EXPECT_NEAR(w.final_time, c.final_time, 1e-9 * c.final_time) << deg;
      EXPECT_EQ(w.u1_switch_times.size(), c.u1_switch_times.size()) << deg;
      EXPECT_EQ(w.u2_switch_times.size(), c.u2_switch_times.size()) << deg;
    }
    EXPECT_GT(warm_hits, 80);  // nearly every request after the first is warm
    EXPECT_GT(warm.CacheSize(), 0u);
    warm.ClearCache();
    EXPECT_EQ(warm.CacheSize(), 0u);
  }
}

TEST(PlannerCache, ConcurrentSolvesOnOnePlanner) {
  Planner planner;
  std::vector<std::thread> threads;
  std::vector<int> optimal(4, 0);
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int k = 0; k < 8; ++k) {
        const PlanSummary s = planner.Solve(Problem(t % 2 ? Model::C : Model::D, 10.0 + 20.0 * k + t));
        optimal[t] += s.IsOptimal() ? 1 : 0;
      }
    });
  }
  for (std::thread& th : threads) th.join();
  for (int t = 0; t < 4; ++t) EXPECT_EQ(optimal[t], 8);
}

// ---------------------------------------------------------------------------------------------
// Bad input: a clear message, never `optimal`.

void ExpectInvalid(const PlanningProblem& p, const std::string& pattern) {
  const PlanSummary s = Solve(p);
  EXPECT_EQ(s.status, PlanStatus::kInvalidProblem);
  EXPECT_FALSE(s.IsOptimal());
  EXPECT_TRUE(std::regex_search(s.message, std::regex(pattern))) << s.message;
}

TEST(BadInput, ProblemsAreRejectedWithTheirReason) {
  PlanningProblem p = Problem(Model::C, 45.0);
  p.target.angle_rad = std::numeric_limits<double>::quiet_NaN();
  ExpectInvalid(p, "target angle is not finite");
  p.target.angle_rad = kInf;
  ExpectInvalid(p, "target angle is not finite");
  p = Problem(Model::D, 45.0, 1.0);
  ExpectInvalid(p, "distance R must be > 1");
  p = Problem(Model::D, 45.0, 0.5);
  ExpectInvalid(p, "distance R must be > 1");
  p = Problem(Model::D, 45.0, std::numeric_limits<double>::quiet_NaN());
  ExpectInvalid(p, "distance R must be > 1");
  p = Problem(Model::C, 45.0);
  p.initial_state(2) = std::numeric_limits<double>::quiet_NaN();
  ExpectInvalid(p, "initial state x3 \\(theta2\\) is not finite");
  p = Problem(Model::C, 45.0);
  p.initial_state(1) = -kInf;
  ExpectInvalid(p, "initial state x2 \\(theta1 rate\\) is not finite");
  p = Problem(Model::C, 45.0);
  p.vehicle.torque_limit_1 = 0.0;
  ExpectInvalid(p, "torque_limit_1 must be finite and > 0");
  p = Problem(Model::C, 45.0);
  p.vehicle.torque_limit_2 = -2.0;
  ExpectInvalid(p, "torque_limit_2 must be finite and > 0");
  p = Problem(Model::C, 45.0);
  p.vehicle.mass.I2 = 0.0;
  ExpectInvalid(p, "I2 must be > 0");
  p = Problem(Model::C, 45.0);
  p.vehicle.mass.I1 = -1.0;
  ExpectInvalid(p, "I1 must be > 0");
  p = Problem(Model::C, 45.0);
  p.vehicle.model = static_cast<Model>(7);
  ExpectInvalid(p, "unknown model");
  p = Problem(Model::A, 45.0);
  p.initial_state(3) = 0.1;
  ExpectInvalid(p, "model A locks the elbow");
  p = Problem(Model::B, 45.0);
  p.initial_state(1) = 0.1;
  ExpectInvalid(p, "model B locks the shoulder");
}

TEST(BadInput, OptionsAreCheckedAndNamed) {
  PlannerOptions o;
  o.integration_tolerance = 1e-3;
  std::string error;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("integration_tolerance"), std::string::npos);
  EXPECT_THROW(
      {
        try {
          Planner planner(o);
        } catch (const std::invalid_argument& e) {
          EXPECT_NE(std::string(e.what()).find("integration_tolerance"), std::string::npos);
          throw;
        }
      },
      std::invalid_argument);
  const PlanSummary s = Solve(Problem(Model::C, 45.0), o);
  EXPECT_EQ(s.status, PlanStatus::kInvalidProblem);
  EXPECT_NE(s.message.find("invalid options"), std::string::npos);
  PlannerOptions loose;
  loose.boundary_tolerance = 1e-13;  // tighter than the integration can support
  EXPECT_FALSE(loose.IsValid(&error));
  EXPECT_NE(error.find("boundary_tolerance"), std::string::npos);
  EXPECT_TRUE(PlannerOptions().IsValid(&error));
}

TEST(BadInput, SingularProblemIsNotCalledOptimal) {
  // A balanced link 2 (centre of mass on the elbow, I4 = 0) and a pure direction: the
  // shoulder torque cannot turn link 2, H_u1 vanishes identically and u1 is singular.
  PlanningProblem p = Problem(Model::C, 90.0, kInf);
  p.vehicle.mass.I4 = 0.0;
  const PlanSummary s = Solve(p);
  EXPECT_EQ(s.status, PlanStatus::kSingularArc) << s.FullReport();
  EXPECT_NE(s.message.find("singular arc"), std::string::npos);
}

TEST(BadInput, TimeBudgetIsHonoured) {
  PlannerOptions o;
  o.max_solve_time_ms = 1e-6;
  const PlanSummary s = Solve(Problem(Model::C, 57.3), o);
  EXPECT_FALSE(s.IsOptimal());
  EXPECT_EQ(s.status, PlanStatus::kTimeLimit) << s.message;
  EXPECT_LT(s.solve_time_ms, 200.0);
}

TEST(Reports, BriefAndFullReportsNameTheEssentials) {
  const PlanSummary s = Solve(Problem(Model::C, 90.0));
  ASSERT_TRUE(s.IsOptimal());
  EXPECT_NE(s.BriefReport().find("optimal"), std::string::npos);
  EXPECT_NE(s.BriefReport().find("t_f"), std::string::npos);
  EXPECT_NE(s.FullReport().find("lambda(0)"), std::string::npos);
  EXPECT_EQ(PlanStatusName(PlanStatus::kNotConverged), "not_converged");
  ASSERT_FALSE(s.trajectory.empty());
  EXPECT_NEAR(s.trajectory.back().time, s.final_time, 1e-15);
  for (const TrajectorySample& sample : s.trajectory) EXPECT_NEAR(sample.hamiltonian, 0.0, 1e-7);
}

// ---------------------------------------------------------------------------------------------
// No degenerate segments (issue 7): switching times closer than min_segment_duration are
// merged by the rule of PlanSummary::segments, before verification.

// The schedule's shape: contiguous segments from exactly 0 to exactly t_f, none shorter than
// `tol`, and the switch lists describing exactly these segments (every interior boundary is
// a switching time of u1 or u2 or both, every switching time is an interior boundary, and
// the controls flip there and only there). Returns the shortest segment.
double ExpectWellFormedSchedule(const PlanSummary& s, double tol) {
  EXPECT_FALSE(s.segments.empty()) << s.FullReport();
  if (s.segments.empty()) return 0.0;
  double shortest = kInf;
  EXPECT_EQ(s.segments.front().start_time, 0.0);
  EXPECT_EQ(s.segments.back().end_time, s.final_time);
  double u1 = s.u1_initial, u2 = s.u2_initial;
  std::size_t i1 = 0, i2 = 0;
  for (std::size_t k = 0; k < s.segments.size(); ++k) {
    const core::TorqueSegment& g = s.segments[k];
    shortest = std::min(shortest, g.end_time - g.start_time);
    EXPECT_GE(g.end_time - g.start_time, tol) << "segment " << k << "\n" << s.FullReport();
    if (k > 0) {
      EXPECT_EQ(g.start_time, s.segments[k - 1].end_time) << "segment " << k;
      // The boundary at g.start_time: the switches listed there, and nothing else.
      bool any = false;
      while (i1 < s.u1_switch_times.size() && s.u1_switch_times[i1] == g.start_time) {
        u1 = -u1;
        ++i1;
        any = true;
      }
      while (i2 < s.u2_switch_times.size() && s.u2_switch_times[i2] == g.start_time) {
        u2 = -u2;
        ++i2;
        any = true;
      }
      EXPECT_TRUE(any) << "boundary " << g.start_time << " is no listed switching time";
    }
    EXPECT_EQ(g.u1, u1) << "segment " << k << "\n" << s.FullReport();
    EXPECT_EQ(g.u2, u2) << "segment " << k << "\n" << s.FullReport();
  }
  EXPECT_EQ(i1, s.u1_switch_times.size()) << "a u1 switch is no segment boundary\n" << s.FullReport();
  EXPECT_EQ(i2, s.u2_switch_times.size()) << "a u2 switch is no segment boundary\n" << s.FullReport();
  return shortest;
}

TEST(DegenerateSegments, TheMergeRuleCaseByCase) {
  const double tol = 1e-3;
  struct Schedule {
    double u1 = 1.0, u2 = -1.0;
    std::vector<double> t1, t2;
  };
  auto merged = [&](Schedule s, double tf = 2.0) {
    MergeShortArcs(tol, tf, &s.u1, &s.u2, &s.t1, &s.t2);
    return s;
  };
  // Nothing shorter than tol: unchanged, and reported so.
  {
    Schedule s{1.0, -1.0, {0.5, 1.5}, {1.0}};
    EXPECT_FALSE(MergeShortArcs(tol, 2.0, &s.u1, &s.u2, &s.t1, &s.t2));
    EXPECT_EQ(s.t1, (std::vector<double>{0.5, 1.5}));
    EXPECT_EQ(s.t2, (std::vector<double>{1.0}));
  }
  // Two switches of one control closer than tol cancel out.
  {
    const Schedule s = merged({1.0, -1.0, {0.5, 0.5 + 0.4 * tol, 1.5}, {1.0}});
    EXPECT_EQ(s.t1, (std::vector<double>{1.5}));
    EXPECT_EQ(s.t2, (std::vector<double>{1.0}));
    EXPECT_EQ(s.u1, 1.0);
  }
  // A switch of u1 and one of u2 closer than tol: one time, the midpoint, in both lists.
  {
    const Schedule s = merged({1.0, -1.0, {1.0}, {1.0 + 0.5 * tol}});
    ASSERT_EQ(s.t1.size(), 1u);
    ASSERT_EQ(s.t2.size(), 1u);
    EXPECT_EQ(s.t1[0], s.t2[0]);
    EXPECT_DOUBLE_EQ(s.t1[0], 1.0 + 0.25 * tol);
  }
  // Within tol of 0: the switch moves to 0 (it flips the initial control); of t_f: dropped.
  {
    const Schedule s = merged({1.0, -1.0, {0.3 * tol, 1.0}, {2.0 - 0.3 * tol}});
    EXPECT_EQ(s.u1, -1.0);
    EXPECT_EQ(s.u2, -1.0);
    EXPECT_EQ(s.t1, (std::vector<double>{1.0}));
    EXPECT_TRUE(s.t2.empty());
  }
  // A chain u1, u2, u1 each 0.6 tol apart: the shortest arc first, until none is short; the
  // u1 pair cancels, u2 stays (at 1 + 0.75 tol).
  {
    const Schedule s = merged({1.0, -1.0, {1.0, 1.0 + 1.2 * tol}, {1.0 + 0.6 * tol}});
    EXPECT_TRUE(s.t1.empty());
    ASSERT_EQ(s.t2.size(), 1u);
    EXPECT_NEAR(s.t2[0], 1.0 + 0.75 * tol, 1e-12);
  }
  // A plan shorter than tol keeps one arc.
  {
    const Schedule s = merged({1.0, -1.0, {0.2 * tol}, {0.5 * tol}}, 0.8 * tol);
    EXPECT_TRUE(s.t1.empty());
    EXPECT_TRUE(s.t2.empty());
  }
}

TEST(DegenerateSegments, SimultaneousSwitchesOfModelDGiveOneBoundary) {
  // Model D switches u1 and u2 at one instant; Newton left them 2.8e-17 apart, a segment
  // that became empty once anchored at simulation time ~139 (the plant refused it).
  PlanningProblem p = Problem(Model::D, 64.5413032937191);
  p.initial_state << 0.8001077851375924, 0.0, -0.21205480425326995, 0.0;
  const PlannerOptions options;
  ASSERT_EQ(options.min_segment_duration, 1e-10);
  const PlanSummary s = Solve(p, options);
  ExpectNecessaryConditions(p, s);
  ExpectWellFormedSchedule(s, options.min_segment_duration);
  EXPECT_NEAR(s.final_time, 0.44707594386953547, 1e-10) << s.FullReport();
  ASSERT_EQ(s.u1_switch_times.size(), 1u) << s.FullReport();
  ASSERT_EQ(s.u2_switch_times.size(), 1u) << s.FullReport();
  EXPECT_EQ(s.u1_switch_times[0], s.u2_switch_times[0]);  // put at one time
  ASSERT_EQ(s.segments.size(), 2u) << s.FullReport();
  EXPECT_NE(s.method.find("merged"), std::string::npos) << s.method;
  // Anchored where it failed, and much later, every segment stays non-empty.
  for (double anchor : {139.0, 1e4}) {
    for (const core::TorqueSegment& g : s.segments) {
      EXPECT_GT(g.end_time + anchor, g.start_time + anchor) << "anchored at " << anchor;
    }
  }
  // The option is checked and named.
  for (double bad : {0.0, -1e-10, 1e-5, std::numeric_limits<double>::quiet_NaN()}) {
    PlannerOptions o;
    o.min_segment_duration = bad;
    std::string error;
    EXPECT_FALSE(o.IsValid(&error)) << bad;
    EXPECT_NE(error.find("min_segment_duration"), std::string::npos) << error;
  }
}

TEST(DegenerateSegments, RandomPlansFromRestHaveNoShortSegment) {
  // Models C and D, from rest at random shoulder and elbow angles, random targets (both a
  // distance and a pure direction): every returned plan is well formed. Without the merge 40
  // of the 150 model D plans here had a segment of 2.8e-15..2.0e-12 (the model D switches of
  // u1 and u2 at one instant, left apart by round-off).
  const PlannerOptions options;
  std::mt19937 rng(20240707);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  const int n = 300;
  int optimal = 0, merged = 0;
  double shortest = kInf;
  for (int i = 0; i < n; ++i) {
    PlanningProblem p = Problem(i % 2 ? Model::D : Model::C, 0.0, i % 4 < 2 ? kInf : 100.0);
    p.target.angle_rad = angle(rng);
    p.initial_state << angle(rng), 0.0, angle(rng), 0.0;
    const PlanSummary s = Solve(p, options);
    if (s.segments.empty()) continue;  // no plan (a known not_converged case, see below)
    SCOPED_TRACE("plan " + std::to_string(i) + ": " + s.BriefReport());
    shortest = std::min(shortest, ExpectWellFormedSchedule(s, options.min_segment_duration));
    if (s.IsOptimal()) ++optimal;
    if (s.method.find("merged") != std::string::npos) ++merged;
  }
  // A few random states fail to converge (the known limitations in planner.hpp); the rest
  // are optimal, and the rule was exercised.
  EXPECT_GE(optimal, n * 95 / 100);
  EXPECT_GE(merged, 10);
  EXPECT_GE(shortest, options.min_segment_duration);
  std::printf("[ figures  ] %d plans, %d optimal, %d merged, shortest segment %.3g\n", n, optimal,
              merged, shortest);
}

}  // namespace
}  // namespace retarget::planner
