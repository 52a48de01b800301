// Unit tests of the switching-time optimiser (STO), the costate-free second method:
// its integrator against an independent one, its sensitivities against finite differences,
// the closed forms of models A and B (Eqs. (27), (30) and the exact x3(t_f) of Eq. (12)),
// the re-check of the constraints, the mirror symmetry of the dynamics, and bad input.
#include "retarget/planner/switching_time_optimizer.hpp"

#include "retarget/core/propagate.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>
#include <limits>
#include <string>

namespace retarget::planner {
namespace {

using core::Model;
using core::State;

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();

double Deg(double deg) { return deg * kPi / 180.0; }

core::Vehicle MakeVehicle(Model model) {
  core::Vehicle v;
  v.model = model;
  return v;
}

core::Target MakeTarget(double psi_deg, double distance) {
  core::Target t;
  t.angle_rad = Deg(psi_deg);
  t.distance = distance;
  return t;
}

// True when `text` contains the pieces of `pattern` separated by ".*", in this order: the
// part of a regular expression these tests need (std::regex draws GCC 12 false-positive
// warnings in sanitizer builds).
bool MessageMatches(const std::string& text, const std::string& pattern) {
  size_t from = 0, at = 0;
  for (;;) {
    const size_t cut = pattern.find(".*", from);
    const std::string piece = pattern.substr(from, cut == std::string::npos ? std::string::npos : cut - from);
    at = text.find(piece, at);
    if (at == std::string::npos) return false;
    at += piece.size();
    if (cut == std::string::npos) return true;
    from = cut + 2;
  }
}

// Expects `statement` to throw std::invalid_argument whose message matches `pattern`.
#define EXPECT_THROWS_MESSAGE(statement, pattern)                                         \
  do {                                                                                    \
    try {                                                                                 \
      statement;                                                                          \
      ADD_FAILURE() << "no exception from: " #statement;                                 \
    } catch (const std::invalid_argument& e) {                                            \
      EXPECT_TRUE(MessageMatches(e.what(), pattern))                                      \
          << "message '" << e.what() << "' does not match '" << pattern << "'";          \
    }                                                                                     \
  } while (0)

// Model B's final elbow angle: the root of sin(x3)/R + sin(Psi - x3) = 0 near Psi (Eq. (12)
// with x1 = 0), by Newton's method.
double ModelBFinalAngle(double psi, double distance) {
  const double inv_r = std::isinf(distance) ? 0.0 : 1.0 / distance;
  double x3 = psi;
  for (int i = 0; i < 50; ++i) {
    const double f = std::sin(x3) * inv_r + std::sin(psi - x3);
    const double df = std::cos(x3) * inv_r - std::cos(psi - x3);
    x3 -= f / df;
  }
  return x3;
}

// Checks a converged summary against an independent re-integration of its schedule.
void ExpectFeasibleOnRecheck(const SwitchingTimeProblem& problem, const SwitchingTimeSummary& s) {
  ASSERT_TRUE(s.IsConverged()) << s.BriefReport();
  const State x = PropagateBangBang(problem.vehicle, problem.initial_state, s.schedule, 1e-13);
  const double tol = 1e-10;
  if (problem.vehicle.model != Model::B) {
    EXPECT_LT(std::abs(x(1)), tol) << s.BriefReport();
  }
  if (problem.vehicle.model != Model::A) {
    EXPECT_LT(std::abs(x(3)), tol) << s.BriefReport();
  }
  EXPECT_LT(std::abs(core::PointingResidual(problem.target, x)), tol) << s.BriefReport();
  EXPECT_TRUE(core::PointsAtTarget(problem.target, x)) << s.BriefReport();
  EXPECT_LT(std::abs(core::PointingError(problem.target, x)), 1e-9);
  EXPECT_LE(s.MaxResidual(), SwitchingTimeOptions().constraint_tolerance);
  EXPECT_NEAR(s.final_state(0), x(0), 1e-10);
  EXPECT_NEAR(s.final_state(2), x(2), 1e-10);
}

// ------------------------------------------------------------------------------------------
// Propagation

TEST(PropagateBangBang, ModelAMatchesTheDoubleIntegratorExactly) {
  // Shoulder inertia 2 (elbow locked at 0): x1(T) = a/2 t1^2 + a t1 (T - t1) - a/2 (T - t1)^2.
  const core::Vehicle v = MakeVehicle(Model::A);
  BangBangSchedule s;
  s.final_time = 3.0;
  s.u1 = {+1, {1.2}};
  const State x = PropagateBangBang(v, State::Zero(), s, 1e-12);
  const double a = 0.5, t1 = 1.2, t2 = 1.8;
  EXPECT_NEAR(x(0), 0.5 * a * t1 * t1 + a * t1 * t2 - 0.5 * a * t2 * t2, 1e-13);
  EXPECT_NEAR(x(1), a * t1 - a * t2, 1e-13);
  EXPECT_EQ(x(2), 0.0);
  EXPECT_EQ(x(3), 0.0);
}

TEST(PropagateBangBang, ModelCAgreesWithTheCoreRk4AndConvergesWithTolerance) {
  // An independent integrator: core::Propagate (fixed-step RK4 onto every boundary).
  for (Model model : {Model::C, Model::D}) {
    const core::Vehicle v = MakeVehicle(model);
    BangBangSchedule s;
    s.final_time = 1.3;
    s.u1 = {-1, {0.2, 0.85}};
    s.u2 = {+1, {0.55}};
    const State x0(0.1, -0.3, 0.4, 0.7);
    std::vector<core::TorqueSegment> segments = {{0.0, 0.2, -1, 1},  {0.2, 0.55, 1, 1},
                                                 {0.55, 0.85, 1, -1}, {0.85, 1.3, -1, -1}};
    const State rk4 = core::Propagate(v, x0, 0.0, 1.3, segments, 2e-4);
    const State gbs = PropagateBangBang(v, x0, s, 1e-12);
    const State tight = PropagateBangBang(v, x0, s, 1e-14);
    // Global error: about (number of steps ~ 10) x (local tolerance) x (1 + |x| ~ 3).
    EXPECT_LT((gbs - rk4).lpNorm<Eigen::Infinity>(), 5e-11) << "model " << core::ModelName(model);
    EXPECT_LT((gbs - tight).lpNorm<Eigen::Infinity>(), 5e-11) << "model " << core::ModelName(model);
    EXPECT_LT((tight - rk4).lpNorm<Eigen::Infinity>(), 5e-12) << "model " << core::ModelName(model);
    const State loose = PropagateBangBang(v, x0, s, 1e-6);
    EXPECT_LT((loose - tight).lpNorm<Eigen::Infinity>(), 1e-5);
  }
}

TEST(PropagateBangBang, SamplesMatchPropagationToEachTime) {
  const core::Vehicle v = MakeVehicle(Model::C);
  BangBangSchedule s;
  s.final_time = 1.0;
  s.u1 = {-1, {0.3, 0.7}};
  s.u2 = {+1, {0.4}};
  const std::vector<State> samples = SampleBangBang(v, State::Zero(), s, {0.0, 0.35, 0.7, 1.0});
  ASSERT_EQ(samples.size(), 4u);
  EXPECT_EQ(samples[0], State::Zero());
  BangBangSchedule head = s;
  head.final_time = 0.35;
  head.u1.switch_times = {0.3};
  head.u2.switch_times = {};
  EXPECT_LT((samples[1] - PropagateBangBang(v, State::Zero(), head)).norm(), 1e-12);
  EXPECT_LT((samples[3] - PropagateBangBang(v, State::Zero(), s)).norm(), 1e-11);
  EXPECT_THROWS_MESSAGE(SampleBangBang(v, State::Zero(), s, {0.5, 0.2}), "sample time #2");
}

TEST(FinalStateSensitivity, MatchesCentralFiniteDifferences) {
  for (Model model : {Model::A, Model::B, Model::C, Model::D}) {
    const core::Vehicle v = MakeVehicle(model);
    BangBangSchedule s;
    s.final_time = 1.1;
    if (model != Model::B) s.u1 = {-1, {0.25, 0.8}};
    if (model != Model::A) s.u2 = {+1, {0.45}};
    const State x0 = model == Model::A   ? State(0.0, 0.2, 0.3, 0.0)
                     : model == Model::B ? State(0.1, 0.0, 0.2, -0.4)
                                         : State(0.1, 0.2, 0.3, -0.4);
    const auto S = FinalStateSensitivity(v, x0, s, 1e-13);
    const int n1 = static_cast<int>(s.u1.switch_times.size());
    const int n2 = static_cast<int>(s.u2.switch_times.size());
    ASSERT_EQ(S.cols(), n1 + n2 + 1);
    const double h = 1e-5;
    for (int j = 0; j < S.cols(); ++j) {
      BangBangSchedule plus = s, minus = s;
      auto bump = [&](BangBangSchedule& b, double d) {
        if (j < n1) {
          b.u1.switch_times[j] += d;
        } else if (j < n1 + n2) {
          b.u2.switch_times[j - n1] += d;
        } else {
          b.final_time += d;
        }
      };
      bump(plus, h);
      bump(minus, -h);
      const State fd = (PropagateBangBang(v, x0, plus, 1e-14) - PropagateBangBang(v, x0, minus, 1e-14)) / (2 * h);
      EXPECT_LT((fd - S.col(j)).lpNorm<Eigen::Infinity>(), 1e-7)
          << "model " << core::ModelName(model) << " column " << j << "\nfd " << fd.transpose()
          << "\nanalytic " << S.col(j).transpose();
    }
  }
}

// ------------------------------------------------------------------------------------------
// Closed forms of models A and B

TEST(SwitchingTimeOptimizer, ModelAReproducesEq27) {
  // t_f = 2 sqrt(2 Psi), switch at t_f / 2 (Eqs. (27), (28)); any R: the elbow is locked at 0
  // so (12) needs x1(t_f) = Psi.
  for (double psi_deg : {1.0, 30.0, 90.0, 179.0, -120.0}) {
    for (double distance : {1.5, 100.0, kInf}) {
      SwitchingTimeProblem p;
      p.vehicle = MakeVehicle(Model::A);
      p.target = MakeTarget(psi_deg, distance);
      p.structure.u1 = {psi_deg > 0 ? +1 : -1, 1};
      p.structure.u2 = {+1, 0};
      const double exact = 2.0 * std::sqrt(2.0 * std::abs(Deg(psi_deg)));
      SwitchingTimeGuess g;  // a rough guess: 20 % short, switch early (reaches ~0.47 Psi)
      g.final_time = 0.8 * exact;
      g.u1_switch_times = {0.35 * exact};
      const SwitchingTimeSummary s = SolveSwitchingTimes(p, g);
      ExpectFeasibleOnRecheck(p, s);
      EXPECT_NEAR(s.final_time / exact, 1.0, 1e-9) << psi_deg << " deg, R " << distance;
      ASSERT_EQ(s.schedule.u1.switch_times.size(), 1u);
      EXPECT_NEAR(s.schedule.u1.switch_times[0], exact / 2, 1e-9 * exact);
      EXPECT_NEAR(s.final_state(0), Deg(psi_deg), 1e-10);
    }
  }
}

TEST(SwitchingTimeOptimizer, ModelBReproducesEq30WithTheExactFinalElbowAngle) {
  // t_f = 2 sqrt(I2 x3(t_f)), x3(t_f) from (12) with the shoulder locked (ERRATA.md).
  for (double psi_deg : {5.0, 45.0, 90.0, 170.0}) {
    for (double distance : {1.5, 100.0, kInf}) {
      SwitchingTimeProblem p;
      p.vehicle = MakeVehicle(Model::B);
      p.target = MakeTarget(psi_deg, distance);
      p.structure.u1 = {+1, 0};
      p.structure.u2 = {+1, 1};
      const double x3f = ModelBFinalAngle(Deg(psi_deg), distance);
      const double exact = 2.0 * std::sqrt(0.25 * x3f);
      SwitchingTimeGuess g;  // a rough guess: 15 % long, switch late (overshoots by ~40 %)
      g.final_time = 1.15 * exact;
      g.u2_switch_times = {0.6 * exact};
      const SwitchingTimeSummary s = SolveSwitchingTimes(p, g);
      ExpectFeasibleOnRecheck(p, s);
      EXPECT_NEAR(s.final_time / exact, 1.0, 1e-9) << psi_deg << " deg, R " << distance;
      EXPECT_NEAR(s.final_state(2), x3f, 1e-10);
    }
  }
}

TEST(SwitchingTimeOptimizer, ModelAWithOtherMassAndTorqueAndAMovingStart) {
  // Double integrator with a = T1 / I, I = I3 + I2 + 2 I4, from (0, v0) to (P, 0):
  // peak rate v = sqrt(a P + v0^2 / 2), t_f = (2 v - v0) / a.
  core::Vehicle v = MakeVehicle(Model::A);
  v.mass = {0.3, 0.2, 1.2, 0.25};
  v.torque_limit_1 = 2.5;
  v.torque_limit_2 = 0.7;
  const double inertia = 1.2 + 0.2 + 0.5;
  const double a = 2.5 / inertia, P = 1.0, v0 = 0.5;
  const double peak = std::sqrt(a * P + 0.5 * v0 * v0);
  const double exact = (2 * peak - v0) / a;
  StructureSearchOptions o;
  o.starts_per_structure = 2;
  const StructureSearchSummary r =
      SearchSwitchingStructures(v, State(0.0, v0, 0.0, 0.0), MakeTarget(P * 180 / kPi, kInf), o);
  ASSERT_TRUE(r.found) << r.BriefReport();
  EXPECT_NEAR(r.best.final_time / exact, 1.0, 1e-9) << r.BriefReport();
  ASSERT_EQ(r.best.schedule.u1.switch_times.size(), 1u);
  EXPECT_NEAR(r.best.schedule.u1.switch_times[0], (peak - v0) / a, 1e-8);
  EXPECT_EQ(r.best.schedule.u1.initial_sign, +1);
}

TEST(StructureSearch, FindsTheClosedFormsOfAAndBWithoutAStructureGiven) {
  for (Model model : {Model::A, Model::B}) {
    const core::Target t = MakeTarget(-75.0, 100.0);
    const StructureSearchSummary r = SearchSwitchingStructures(MakeVehicle(model), State::Zero(), t);
    ASSERT_TRUE(r.found) << r.BriefReport();
    const double exact = model == Model::A ? 2.0 * std::sqrt(2.0 * Deg(75.0))
                                           : 2.0 * std::sqrt(0.25 * -ModelBFinalAngle(t.angle_rad, 100.0));
    EXPECT_NEAR(r.best.final_time / exact, 1.0, 1e-9) << r.BriefReport();
    const ControlStructure& driven = model == Model::A ? r.best.effective_structure.u1 : r.best.effective_structure.u2;
    EXPECT_EQ(driven.switch_count, 1);
    EXPECT_EQ(driven.initial_sign, -1);  // a negative turn starts with negative torque
    EXPECT_GT(r.runner_up_relative_gap, 0.5);  // the long way round is far slower
    EXPECT_EQ(r.candidates.size(), DefaultStructures(model).size());
  }
}

// ------------------------------------------------------------------------------------------
// Models C and D: structure handling, re-check, symmetry

TEST(SwitchingTimeOptimizer, CollapsedArcsAreRemovedAndResolvedAsTheSimplerStructure) {
  // Model C at 45 deg is optimal with one switch per control (paper, Fig. 5). Asking for
  // three u1 switches must collapse to the one-switch solution, reported as such.
  SwitchingTimeProblem p;
  p.vehicle = MakeVehicle(Model::C);
  p.target = MakeTarget(45.0, 100.0);
  p.structure.u1 = {-1, 1};
  p.structure.u2 = {+1, 1};
  SwitchingTimeGuess g;
  g.final_time = 0.6;
  g.u1_switch_times = {0.3};
  g.u2_switch_times = {0.2};
  const SwitchingTimeSummary simple = SolveSwitchingTimes(p, g);
  ExpectFeasibleOnRecheck(p, simple);
  EXPECT_EQ(simple.requested_structure, simple.effective_structure);

  p.structure.u1 = {-1, 3};
  g.u1_switch_times = {0.25, 0.4, 0.5};
  const SwitchingTimeSummary collapsed = SolveSwitchingTimes(p, g);
  ExpectFeasibleOnRecheck(p, collapsed);
  EXPECT_EQ(collapsed.requested_structure.u1.switch_count, 3);
  EXPECT_EQ(collapsed.effective_structure.u1.switch_count, 1) << collapsed.BriefReport();
  EXPECT_GE(collapsed.restarts, 1);
  EXPECT_NEAR(collapsed.final_time, simple.final_time, 1e-10);
  EXPECT_GT(collapsed.shortest_arc, 0.01);
}

TEST(SwitchingTimeOptimizer, ReportsViolatedConstraintsInsteadOfTrustingSlsqp) {
  // One unknown (t_f, no switches) cannot meet three equality constraints: whatever SLSQP
  // returns, the re-check must refuse to call it converged.
  SwitchingTimeProblem p;
  p.vehicle = MakeVehicle(Model::C);
  p.target = MakeTarget(90.0, 100.0);
  p.structure.u1 = {-1, 0};
  p.structure.u2 = {+1, 0};
  SwitchingTimeGuess g;
  g.final_time = 1.0;
  const SwitchingTimeSummary s = SolveSwitchingTimes(p, g);
  EXPECT_FALSE(s.IsConverged()) << s.BriefReport();
  EXPECT_GT(s.MaxResidual(), 1e-3);
  EXPECT_FALSE(s.message.empty());
  EXPECT_GE(s.integrations, 1);
}

TEST(SwitchingTimeOptimizer, NewtonOnTheKktConditionsFinishesWhereSlsqpStalls) {
  // Model C from rest with the elbow folded to 1.73 rad: the structure search's best (u1 -1 x2)
  // fails the signs (18) near t = 0.962, and its refinement inserts a narrow u1 pair there.
  // From that guess SLSQP stops at FTOL with the constraints met to only ~1e-5..1e-8 (a step
  // that moves the narrow pair barely changes t_f); Newton on the KKT conditions from there
  // converges. Without it this solve was constraints_violated (residual 1.5e-5).
  SwitchingTimeProblem p;
  p.vehicle = MakeVehicle(Model::C);
  p.initial_state = State(0.216265900271, 0.0, 1.72803104693, 0.0);
  p.target = MakeTarget(-8.20349996614, 32.09);
  p.structure.u1 = {-1, 4};
  p.structure.u2 = {-1, 1};
  const double tf = 1.184494615486, w = 1e-3 * tf;
  SwitchingTimeGuess g;
  g.final_time = tf;
  g.u1_switch_times = {0.221091548, 0.813338856, 0.962185 - w, 0.962185 + w};
  g.u2_switch_times = {0.642697558};
  const SwitchingTimeSummary s = SolveSwitchingTimes(p, g);
  ASSERT_TRUE(s.IsConverged()) << s.BriefReport();
  EXPECT_EQ(s.effective_structure, p.structure) << s.BriefReport();
  EXPECT_LE(s.MaxResidual(), 1e-10);
  EXPECT_LE(s.stationarity_residual, 1e-9) << s.BriefReport();
  // Faster than the two-switch schedule the pair was inserted into (1.184494615486).
  EXPECT_LT(s.final_time, tf - 1e-6) << s.BriefReport();
  // The result is a solution, checked independently of the solver: the core's RK4 flies it.
  std::vector<double> ends = s.schedule.u1.switch_times;
  ends.insert(ends.end(), s.schedule.u2.switch_times.begin(), s.schedule.u2.switch_times.end());
  ends.push_back(s.final_time);
  std::sort(ends.begin(), ends.end());
  std::vector<core::TorqueSegment> segments;
  double start = 0.0;
  for (double end : ends) {
    const core::Control u = s.schedule.ControlAt(0.5 * (start + end));
    segments.push_back({start, end, u(0), u(1)});
    start = end;
  }
  const State xf = core::Propagate(p.vehicle, p.initial_state, 0.0, s.final_time, segments, 1e-4);
  EXPECT_LE(std::abs(core::PointingError(p.target, xf)), 1e-9);
  EXPECT_LE(std::max(std::abs(xf(1)), std::abs(xf(3))), 1e-9);
}

TEST(SwitchingTimeOptimizer, AWallTimeCapStopsTheSolveAsTimeLimit) {
  // max_time_ms far below one SLSQP iteration: the solve stops at its first check, says
  // time_limit, and is not converged. The same solve without the cap converges (so the cap,
  // not the problem, stopped it).
  SwitchingTimeProblem p;
  p.vehicle = MakeVehicle(Model::D);
  p.target = MakeTarget(100.0, 5.0);
  p.structure.u1 = {+1, 1};
  p.structure.u2 = {+1, 1};
  const SwitchingTimeGuess g{1.5, {0.6}, {0.9}};
  ASSERT_TRUE(SolveSwitchingTimes(p, g).IsConverged());
  SwitchingTimeOptions o;
  o.max_time_ms = 1e-6;
  const SwitchingTimeSummary s = SolveSwitchingTimes(p, g, o);
  EXPECT_EQ(s.status, SwitchingTimeStatus::kTimeLimit) << s.BriefReport();
  EXPECT_EQ(SwitchingTimeStatusName(s.status), "time_limit");
  EXPECT_NE(s.message.find("max_time_ms"), std::string::npos) << s.message;
  o.max_time_ms = 0.0;
  std::string error;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("max_time_ms"), std::string::npos) << error;
}

TEST(StructureSearch, ABudgetTooSmallForOneSolveIsReportedAsTimedOut) {
  // The search hands each solve what is left of its budget: with less than one solve takes
  // (a few ms here), the first solve is cut short and the search says it timed out. Without
  // the hand-over the first solve ran to convergence and this failed.
  StructureSearchOptions so;
  so.max_solve_time_ms = 0.2;  // more than the set-up before the first solve, less than the solve
  const StructureSearchSummary s =
      SearchSwitchingStructures(MakeVehicle(Model::C), State::Zero(), MakeTarget(120.0, kInf), so);
  EXPECT_TRUE(s.timed_out);
  for (const SwitchingTimeSummary& c : s.candidates) EXPECT_FALSE(c.IsConverged()) << c.BriefReport();
}

TEST(SwitchingTimeOptimizer, PointingAwayIsNotAcceptedAsASolution) {
  // From rest at Psi = 180 deg, (12) already holds at t = 0 with link 2 pointing away.
  // The points-at constraint must steer the solver to a real slew.
  SwitchingTimeProblem p;
  p.vehicle = MakeVehicle(Model::C);
  p.target = MakeTarget(180.0, kInf);
  p.structure.u1 = {-1, 2};
  p.structure.u2 = {+1, 1};
  SwitchingTimeGuess g;
  g.final_time = 1.2;
  g.u1_switch_times = {0.3, 0.9};
  g.u2_switch_times = {0.6};
  const SwitchingTimeSummary s = SolveSwitchingTimes(p, g);
  ExpectFeasibleOnRecheck(p, s);
  EXPECT_GT(s.final_time, 1.0);
}

TEST(StructureSearch, MirrorTargetsGiveTheSameTimeWithOppositeSigns) {
  // The dynamics are odd in (x, u): a turn to -Psi is the mirror image of a turn to +Psi.
  for (Model model : {Model::C, Model::D}) {
    const core::Vehicle v = MakeVehicle(model);
    const StructureSearchSummary up = SearchSwitchingStructures(v, State::Zero(), MakeTarget(70.0, 3.0));
    const StructureSearchSummary down = SearchSwitchingStructures(v, State::Zero(), MakeTarget(-70.0, 3.0));
    ASSERT_TRUE(up.found && down.found);
    EXPECT_NEAR(up.best.final_time, down.best.final_time, 1e-10);
    EXPECT_EQ(up.best.effective_structure.u1.initial_sign, -down.best.effective_structure.u1.initial_sign);
    EXPECT_EQ(up.best.effective_structure.u2.initial_sign, -down.best.effective_structure.u2.initial_sign);
    EXPECT_EQ(up.best.effective_structure.u1.switch_count, down.best.effective_structure.u1.switch_count);
    EXPECT_EQ(up.best.effective_structure.u2.switch_count, down.best.effective_structure.u2.switch_count);
    ExpectFeasibleOnRecheck({v, State::Zero(), MakeTarget(-70.0, 3.0), down.best.effective_structure}, down.best);
  }
}

TEST(StructureSearch, BestIsTheFastestConvergedCandidateAndFasterThanModelB) {
  // Paper Sec. V: model C is far faster than model B, which is faster than model A.
  const core::Target t = MakeTarget(90.0, 100.0);
  const StructureSearchSummary c = SearchSwitchingStructures(MakeVehicle(Model::C), State::Zero(), t);
  ASSERT_TRUE(c.found);
  for (const SwitchingTimeSummary& k : c.candidates) {
    if (k.IsConverged()) {
      EXPECT_GE(k.final_time, c.best.final_time * (1 - 1e-12)) << k.BriefReport();
    }
  }
  ExpectFeasibleOnRecheck({MakeVehicle(Model::C), State::Zero(), t, c.best.effective_structure}, c.best);
  const double tf_b = 2.0 * std::sqrt(0.25 * ModelBFinalAngle(t.angle_rad, 100.0));
  EXPECT_LT(c.best.final_time, 0.85 * tf_b);
  EXPECT_EQ(c.best.effective_structure.u1.initial_sign, -1);  // paper: u1 < 0, u2 > 0 at start
  EXPECT_EQ(c.best.effective_structure.u2.initial_sign, +1);
  EXPECT_GT(c.solves, 0);
  EXPECT_GT(c.integrations, c.solves);
}

TEST(StructureSearch, ReplansFromAMovingState) {
  // Any initial state, not only rest: the answer must still stop at the target.
  const core::Vehicle v = MakeVehicle(Model::D);
  const State x0(0.2, 0.5, -0.3, -0.8);
  const core::Target t = MakeTarget(100.0, 20.0);
  const StructureSearchSummary r = SearchSwitchingStructures(v, x0, t);
  ASSERT_TRUE(r.found) << r.BriefReport();
  ExpectFeasibleOnRecheck({v, x0, t, r.best.effective_structure}, r.best);
}

TEST(SwitchingSignCheck, FlagsAStructureThatMissesASwitchPairAndPassesTheOptimum) {
  // Model C, R = 100, Psi = 55.3 deg: the one-switch-per-control solution is a KKT point of
  // its structure, but H_u1 changes sign late in the slew, so (18) fails there and a
  // narrow extra u1 pair makes the slew faster. The search must find that faster schedule,
  // which then passes the check.
  SwitchingTimeProblem p;
  p.vehicle = MakeVehicle(Model::C);
  p.target = MakeTarget(55.3, 100.0);
  p.structure.u1 = {-1, 1};
  p.structure.u2 = {+1, 1};
  const SwitchingTimeSummary one = SolveSwitchingTimes(p, SwitchingTimeGuess{0.7, {0.35}, {0.25}});
  ExpectFeasibleOnRecheck(p, one);
  const SwitchingSignCheck bad = CheckSwitchingSigns(p, one.schedule);
  ASSERT_TRUE(bad.computed);
  EXPECT_GT(bad.violation, 1e-4);
  EXPECT_EQ(bad.control, 0);
  EXPECT_GT(bad.time, 0.8 * one.final_time);
  EXPECT_LT(std::abs(bad.hamiltonian_final), 1e-8);  // H(t_f) = 0, Eq. (23), from the KKT point

  const StructureSearchSummary r = SearchSwitchingStructures(p.vehicle, p.initial_state, p.target);
  ASSERT_TRUE(r.found);
  ASSERT_TRUE(r.best.sign_check.computed);
  EXPECT_LT(r.best.sign_check.violation, 1e-6) << r.BriefReport();
  EXPECT_LT(r.best.final_time, one.final_time * (1 - 1e-7)) << r.BriefReport();
  EXPECT_EQ(r.best.effective_structure.u1.switch_count, 3) << r.BriefReport();
  ExpectFeasibleOnRecheck({p.vehicle, p.initial_state, p.target, r.best.effective_structure}, r.best);

  // At 45 deg the one-switch solution satisfies (18) everywhere.
  p.target = MakeTarget(45.0, 100.0);
  const SwitchingTimeSummary good = SolveSwitchingTimes(p, SwitchingTimeGuess{0.6, {0.3}, {0.2}});
  ExpectFeasibleOnRecheck(p, good);
  EXPECT_LT(CheckSwitchingSigns(p, good.schedule).violation, 1e-8);
}

// ------------------------------------------------------------------------------------------
// Bad input

TEST(MessageMatches, MatchesPiecesInOrderOnly) {  // the helper behind EXPECT_THROWS_MESSAGE
  EXPECT_TRUE(MessageMatches("guess has 2 u1 and 1 u2", "guess has.*u1.*u2"));
  EXPECT_FALSE(MessageMatches("guess has 2 u1 and 1 u2", "u2.*u1 and"));
  EXPECT_FALSE(MessageMatches("torque_limit_1", "torque_limit_2"));
}

TEST(SwitchingTimeOptimizer, RejectsBadProblemsWithAMessage) {
  SwitchingTimeProblem good;
  good.vehicle = MakeVehicle(Model::C);
  good.target = MakeTarget(90.0, 100.0);
  SwitchingTimeGuess guess;
  guess.final_time = 1.0;
  guess.u1_switch_times = {0.5};
  guess.u2_switch_times = {0.4};
  ASSERT_NO_THROW(SolveSwitchingTimes(good, guess));

  SwitchingTimeProblem p = good;
  p.target.angle_rad = std::nan("");
  EXPECT_THROWS_MESSAGE(SolveSwitchingTimes(p, guess), "target angle is not finite");
  p = good;
  p.target.distance = 1.0;
  EXPECT_THROWS_MESSAGE(SolveSwitchingTimes(p, guess), "distance R must be > 1");
  p = good;
  p.vehicle.torque_limit_2 = 0.0;
  EXPECT_THROWS_MESSAGE(SolveSwitchingTimes(p, guess), "torque_limit_2");
  p = good;
  p.vehicle.mass.I2 = -1.0;
  EXPECT_THROWS_MESSAGE(SolveSwitchingTimes(p, guess), "I2 must be > 0");
  p = good;
  p.initial_state(2) = kInf;
  EXPECT_THROWS_MESSAGE(SolveSwitchingTimes(p, guess), "initial state x3 is not finite");
  p = good;
  p.structure.u1.initial_sign = 0;
  EXPECT_THROWS_MESSAGE(SolveSwitchingTimes(p, guess), "u1 initial sign must be +1 or -1");
  p = good;
  p.structure.u2.switch_count = -1;
  EXPECT_THROWS_MESSAGE(SolveSwitchingTimes(p, guess), "u2 switch count must be in");
  p = good;
  p.vehicle.model = Model::A;
  EXPECT_THROWS_MESSAGE(SolveSwitchingTimes(p, guess), "model A locks the elbow.*switch count must be 0");
  p.structure.u2.switch_count = 0;
  p.initial_state(3) = 0.1;
  EXPECT_THROWS_MESSAGE(SolveSwitchingTimes(p, guess), "model A locks the elbow: initial elbow rate x4");
  p = good;
  p.vehicle.model = Model::B;
  p.structure.u1.switch_count = 0;
  p.initial_state(1) = 0.1;
  EXPECT_THROWS_MESSAGE(SolveSwitchingTimes(p, SwitchingTimeGuess{1.0, {}, {0.5}}), "model B locks the shoulder");
}

TEST(SwitchingTimeOptimizer, RejectsBadGuessesAndOptionsWithAMessage) {
  SwitchingTimeProblem p;
  p.vehicle = MakeVehicle(Model::D);
  p.target = MakeTarget(60.0, kInf);
  EXPECT_THROWS_MESSAGE(SolveSwitchingTimes(p, SwitchingTimeGuess{1.0, {0.2, 0.3}, {0.4}}),
                        "guess has 2 u1 and 1 u2 switch times.*needs 1 and 1");
  EXPECT_THROWS_MESSAGE(SolveSwitchingTimes(p, SwitchingTimeGuess{std::nan(""), {0.2}, {0.4}}),
                        "guess final_time must be finite and > 0");
  EXPECT_THROWS_MESSAGE(SolveSwitchingTimes(p, SwitchingTimeGuess{1.0, {1.2}, {0.4}}),
                        "bad guess: u1 switch time #1 = 1.2");
  SwitchingTimeOptions o;
  o.integration_tolerance = 0.0;
  std::string error;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("integration_tolerance"), std::string::npos) << error;
  EXPECT_THROWS_MESSAGE(SolveSwitchingTimes(p, SwitchingTimeGuess{1.0, {0.2}, {0.4}}, o),
                        "invalid SwitchingTimeOptions: integration_tolerance");
  o = SwitchingTimeOptions();
  o.solver_constraint_tolerance = 1.0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("solver_constraint_tolerance"), std::string::npos) << error;
  o = SwitchingTimeOptions();
  o.max_integration_steps = 0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("max_integration_steps"), std::string::npos) << error;

  StructureSearchOptions so;
  so.starts_per_structure = 0;
  EXPECT_THROWS_MESSAGE(SearchSwitchingStructures(p.vehicle, State::Zero(), p.target, so),
                        "starts_per_structure must be in [1, 100]");
  so = StructureSearchOptions();
  so.structures = {BangBangStructure{{2, 1}, {1, 1}}};
  EXPECT_THROWS_MESSAGE(SearchSwitchingStructures(p.vehicle, State::Zero(), p.target, so), "malformed structure");
  core::Target bad = p.target;
  bad.distance = 0.5;
  EXPECT_THROWS_MESSAGE(SearchSwitchingStructures(p.vehicle, State::Zero(), bad), "distance R must be > 1");
}

TEST(PropagateBangBang, RejectsBadSchedules) {
  const core::Vehicle v = MakeVehicle(Model::C);
  BangBangSchedule s;
  s.final_time = 1.0;
  s.u1 = {+1, {0.6, 0.4}};
  EXPECT_THROWS_MESSAGE(PropagateBangBang(v, State::Zero(), s), "u1 switch time #2 = 0.4.*ascending");
  s.u1 = {+1, {}};
  s.u2 = {3, {}};
  EXPECT_THROWS_MESSAGE(PropagateBangBang(v, State::Zero(), s), "u2 initial sign");
  s.u2 = {+1, {}};
  s.final_time = -1.0;
  EXPECT_THROWS_MESSAGE(PropagateBangBang(v, State::Zero(), s), "final_time must be finite and >= 0");
  s.final_time = 1.0;
  EXPECT_THROWS_MESSAGE(PropagateBangBang(v, State::Zero(), s, 0.1), "tolerance must be in");
  EXPECT_THROWS_MESSAGE(PropagateBangBang(v, State(std::nan(""), 0, 0, 0), s), "x1 is not finite");
}

TEST(PropagateBangBang, StepBudgetIsReportedNotHung) {
  // A long full-torque spin-up needs many steps; a small budget must fail with a message.
  const core::Vehicle v = MakeVehicle(Model::C);
  BangBangSchedule s;
  s.final_time = 60.0;
  EXPECT_THROW(PropagateBangBang(v, State::Zero(), s, 1e-12, nullptr, 20), std::runtime_error);
}

}  // namespace
}  // namespace retarget::planner
