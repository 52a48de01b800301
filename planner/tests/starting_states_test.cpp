// Issue 8: the planner from starting states other than the paper's (rest at zero angles):
// from rest at any joint angles, and moving. Each plan is re-checked independently
// (necessary_conditions.hpp); where the switching-time optimisation is the check, it is the
// independent method of switching_time_optimizer.hpp. The 10,000-case sets are in the
// benchmark (retarget_bench_planner --sets rest_angle,moving), these are samples of them.
#include "necessary_conditions.hpp"
#include "retarget/core/dynamics.hpp"
#include "retarget/core/propagate.hpp"
#include "retarget/planner/planner.hpp"
#include "retarget/planner/switching_time_optimizer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>

namespace retarget::planner {
namespace {

using core::Model;
using core::State;
using testing_support::ExpectNecessaryConditions;
using testing_support::kInf;
using testing_support::kPi;
using testing_support::Problem;

// No wall-time budget: the figures checked here must not depend on the machine's speed (under
// AddressSanitizer a moving-state solve takes several seconds, past the default 2 s budget).
PlanSummary SolveUnbounded(const PlanningProblem& p) {
  PlannerOptions unbounded;
  unbounded.max_solve_time_ms = 0.0;
  return planner::Solve(p, unbounded);
}

// Random targets as the benchmark draws them: Psi uniform in [-180, 180] deg, R log-uniform in
// [1.5, 1000] or, one time in five, infinite; angles uniform in [-pi, pi]; rates (when
// `moving`) uniform within +-the peak rates of the model's 180 deg slew from rest.
std::vector<PlanningProblem> RandomProblems(Model model, int n, bool moving, unsigned seed) {
  double peak1 = 0.0, peak2 = 0.0;
  if (moving) {
    const PlanSummary slew = SolveUnbounded(Problem(model, 180.0, 100.0, State::Zero()));
    for (const TrajectorySample& s : slew.trajectory) {
      peak1 = std::max(peak1, std::abs(s.state(1)));
      peak2 = std::max(peak2, std::abs(s.state(3)));
    }
  }
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> psi(-180.0, 180.0), log_r(std::log(1.5), std::log(1000.0)),
      angle(-kPi, kPi), unit(-1.0, 1.0);
  std::uniform_int_distribution<int> pick(0, 4);
  std::vector<PlanningProblem> out;
  for (int i = 0; i < n; ++i) {
    const double deg = psi(rng);
    const double r = pick(rng) == 0 ? kInf : std::exp(log_r(rng));
    State x0(angle(rng), 0.0, angle(rng), 0.0);
    if (moving) {
      x0(1) = peak1 * unit(rng);
      x0(3) = peak2 * unit(rng);
    }
    out.push_back(Problem(model, deg, r, x0));
  }
  return out;
}

std::string Describe(const PlanningProblem& p) {
  char text[256];
  std::snprintf(text, sizeof text, "model %s Psi %.9g deg R %.9g x0 %.17g,%.17g,%.17g,%.17g",
                std::string(core::ModelName(p.vehicle.model)).c_str(), p.target.angle_rad * 180.0 / kPi,
                p.target.distance, p.initial_state(0), p.initial_state(1), p.initial_state(2), p.initial_state(3));
  return text;
}

// A plan flown by the core's RK4 (independent of the planner's integrators) from x0 ends at
// rest, pointing at the target; its segments are contiguous from 0 to t_f and none is
// shorter than the merge tolerance.
void ExpectFliesToTheTarget(const PlanningProblem& p, const PlanSummary& s) {
  ASSERT_FALSE(s.segments.empty()) << s.FullReport();
  double end = 0.0;
  for (const core::TorqueSegment& seg : s.segments) {
    EXPECT_EQ(seg.start_time, end);
    EXPECT_GE(seg.end_time - seg.start_time, PlannerOptions{}.min_segment_duration);
    end = seg.end_time;
  }
  EXPECT_NEAR(end, s.final_time, 1e-12);
  const State xf = core::Propagate(p.vehicle, p.initial_state, 0.0, s.final_time, s.segments, 1e-4);
  EXPECT_LE(std::max(std::abs(xf(1)), std::abs(xf(3))), 1e-8) << s.FullReport();
  EXPECT_LE(std::abs(core::PointingError(p.target, xf)), 1e-8) << s.FullReport();
}

// No schedule of the structure search's default structures (without refinements) is faster
// than the plan.
void ExpectNoDefaultStructureIsFaster(const PlanningProblem& p, const PlanSummary& s) {
  StructureSearchOptions defaults_only;
  defaults_only.max_refinements = 0;
  const StructureSearchSummary search = SearchSwitchingStructures(p.vehicle, p.initial_state, p.target, defaults_only);
  ASSERT_TRUE(search.found);
  EXPECT_LE(s.final_time, search.best.final_time * (1.0 + 1e-12)) << search.BriefReport();
}

// Solved (no budget) to `status`, not optimal but flyable: the signs (18) fail, the core's
// RK4 flies it to the target, and no schedule of the default structures is faster.
void ExpectFlownNotProvenMinimal(const PlanningProblem& p, PlanStatus status) {
  const PlanSummary s = SolveUnbounded(p);
  EXPECT_EQ(s.status, status) << s.FullReport();
  EXPECT_FALSE(s.IsOptimal());
  EXPECT_TRUE(s.IsFlyable()) << s.FullReport();
  EXPECT_GT(s.switching_sign_violation, PlannerOptions{}.switching_sign_tolerance);
  ExpectFliesToTheTarget(p, s);
  ExpectNoDefaultStructureIsFaster(p, s);
}

TEST(StartingStates, ModelAIsCheckedNumericallyAlongTheClosedFormsTurn) {
  // From rest with the elbow locked at 1.2165 rad the closed form turns the shoulder 167 deg
  // back. The elbow's bearing of the target points the other way round; the numerical check
  // once searched only that turn (7.4 % slower) and refused the closed form as disagreeing.
  const PlanningProblem p = Problem(Model::A, -63.530847, 1.92664, State(1.1013551253039644, 0.0, 1.216540256169016, 0.0));
  const PlanSummary s = SolveUnbounded(p);
  ExpectNecessaryConditions(p, s);
  EXPECT_LE(s.analytic_check_difference, 1e-9) << s.FullReport();
  // By hand: the shoulder angle that points link 2 at the target, Eq. (12) with x3 fixed,
  // reached by the double integrator of acceleration T1 / (I3 + I2 + 2 I4 cos x3).
  const core::MassProperties& m = p.vehicle.mass;
  const double x3 = p.initial_state(2);
  const double x1f = p.target.angle_rad - x3 + std::asin(std::sin(x3) / p.target.distance);
  const double turn = core::WrapAngle(x1f - p.initial_state(0));
  const double accel = p.vehicle.torque_limit_1 / (m.I3 + m.I2 + 2.0 * m.I4 * std::cos(x3));
  EXPECT_NEAR(s.final_time, 2.0 * std::sqrt(std::abs(turn) / accel), 1e-9) << s.FullReport();
  EXPECT_LT(turn, 0.0);
}

TEST(StartingStates, OneAxisModelsFromRestAtRandomAnglesAgreeWithTheNumericalCheck) {
  for (Model model : {Model::A, Model::B}) {
    int optimal = 0;
    const std::vector<PlanningProblem> problems = RandomProblems(model, 200, false, 808u);
    for (const PlanningProblem& p : problems) {
      const PlanSummary s = SolveUnbounded(p);
      SCOPED_TRACE(Describe(p));
      ExpectNecessaryConditions(p, s);
      EXPECT_LE(s.analytic_check_difference, 1e-9) << s.FullReport();
      optimal += s.IsOptimal() ? 1 : 0;
    }
    std::printf("[ figures  ] model %s from rest at random angles: %d of %zu optimal\n",
                std::string(core::ModelName(model)).c_str(), optimal, problems.size());
  }
}

TEST(StartingStates, ModelCFromRestAtRandomAnglesIsAlwaysSolved) {
  const std::vector<PlanningProblem> problems = RandomProblems(Model::C, 60, false, 909u);
  for (const PlanningProblem& p : problems) {
    SCOPED_TRACE(Describe(p));
    ExpectNecessaryConditions(p, SolveUnbounded(p));
  }
}

TEST(StartingStates, ModelCWithShoulderMomentumReachesTheMomentumBound) {
  // A moving state whose shoulder momentum takes longer to stop than the turn needs: the
  // minimum is |p1(0)| / T1 with u1 held throughout and u2 not unique, where the costate
  // search finds nothing (it chatters); before the bound was used, not_converged.
  const PlanningProblem p =
      Problem(Model::C, 114.554241, 346.438,
              State(3.0514920066731221, 1.2588377089836833, 0.31781327310242924, 2.5294608733852653));
  const PlanSummary s = SolveUnbounded(p);
  ExpectNecessaryConditions(p, s);
  EXPECT_TRUE(s.at_momentum_bound) << s.FullReport();
  EXPECT_NEAR(s.final_time, 4.003805173, 1e-8);
  // No bang-bang schedule of the independent search is faster (the bound says none can be).
  const StructureSearchSummary sto = SearchSwitchingStructures(p.vehicle, p.initial_state, p.target);
  ASSERT_TRUE(sto.found);
  EXPECT_GE(sto.best.final_time, s.final_time * (1.0 - 1e-9));
}

TEST(StartingStates, ModelCFromRandomMovingStatesIsSolvedOrShownSingular) {
  // Every case ends optimal (verified) or singular_arc: from some moving states the fastest
  // bang-bang schedules chatter towards a singular arc of u1 (the structure search's inserted
  // switch pairs keep shortening t_f while the signs (18) fail), which no bang-bang plan
  // attains; the planner says so rather than returning the fastest extremal as optimal.
  const std::vector<PlanningProblem> problems = RandomProblems(Model::C, 20, true, 1010u);
  int at_bound = 0, optimal = 0, singular = 0;
  for (const PlanningProblem& p : problems) {
    SCOPED_TRACE(Describe(p));
    const PlanSummary s = SolveUnbounded(p);
    if (s.status == PlanStatus::kSingularArc) {
      ++singular;
      if (s.IsFlyable()) ExpectFliesToTheTarget(p, s);
      continue;
    }
    ExpectNecessaryConditions(p, s);
    optimal += s.IsOptimal() ? 1 : 0;
    at_bound += s.at_momentum_bound ? 1 : 0;
  }
  std::printf("[ figures  ] model C from %zu random moving states: %d optimal (%d at the momentum bound), %d "
              "singular_arc\n", problems.size(), optimal, at_bound, singular);
  EXPECT_GE(at_bound, 1);  // the set exercises the bound
  EXPECT_GE(optimal, 18);  // 19 measured; without the momentum bound at most 16
}

TEST(StartingStates, AFoldedElbowWhoseBangBangChattersIsFlownAsSingularArc) {
  // From rest with the elbow folded past about 2.1 rad, the fastest bang-bang schedules of C
  // and D chatter in u1 towards a singular arc: each switch pair the structure search inserts
  // shortens t_f a little while the signs (18) still fail, and no extremal is verified. The
  // plan is then the search's fastest schedule, labelled singular_arc (not optimal) and
  // flyable: it reaches the target, and no schedule of the default structures is faster.
  // Issue 8's example first; the C case is where e2e.lifecycle's storm left its vehicle.
  const std::vector<PlanningProblem> cases = {
      Problem(Model::D, -85.77, 100.0, State(-0.23187154637519655, 0.0, 2.2613698368277615, 0.0)),
      Problem(Model::D, 56.4148816878, 16.2331, State(-2.4647678774840092, 0.0, 2.2344819066281891, 0.0)),
      Problem(Model::C, 33.0, 100.0, State(0.0, 0.0, 3.85, 0.0)),
  };
  for (const PlanningProblem& p : cases) {
    SCOPED_TRACE(Describe(p));
    ExpectFlownNotProvenMinimal(p, PlanStatus::kSingularArc);
  }
}

TEST(StartingStates, WhereNoExtremalIsVerifiedTheFastestScheduleIsFlownAsFeasible) {
  // Where e2e.lifecycle's request storm left its vehicle (C, at rest, elbow folded to 3.82 rad,
  // then Psi 33 deg): no extremal is verified, and the structure search's best fails the signs
  // (18) by 7e-5 while the switch pairs it inserts do not converge. The request used to end
  // plan_failed. The plan is now that schedule, labelled feasible (not optimal, flyable): it
  // reaches the target, and no schedule of the default structures is faster.
  const PlanningProblem p = Problem(Model::C, 33.0, 100.0,
                                    State(0.35175967586544837, -6.9493784738318716e-11, 3.8187131513452028,
                                          5.5126106510635868e-11));
  ExpectFlownNotProvenMinimal(p, PlanStatus::kFeasible);
}

TEST(StartingStates, NoOptimalPlanFromAMovingStateIsBeatenByTheSwitchingTimeSearch) {
  // Never a wrong "optimal": each plan returned optimal from a random moving state of C or D
  // is at least as fast as the fastest schedule the independent structure search finds.
  int compared = 0;
  for (Model model : {Model::C, Model::D}) {
    for (const PlanningProblem& p : RandomProblems(model, 8, true, 1111u)) {
      SCOPED_TRACE(Describe(p));
      const PlanSummary s = SolveUnbounded(p);
      if (!s.IsOptimal()) continue;
      const StructureSearchSummary sto = SearchSwitchingStructures(p.vehicle, p.initial_state, p.target);
      if (!sto.found) continue;
      ++compared;
      EXPECT_GE(sto.best.final_time, s.final_time * (1.0 - 1e-6)) << s.FullReport() << "\n" << sto.BriefReport();
    }
  }
  std::printf("[ figures  ] %d optimal moving-state plans compared with the structure search\n", compared);
  EXPECT_GE(compared, 10);
}

}  // namespace
}  // namespace retarget::planner
