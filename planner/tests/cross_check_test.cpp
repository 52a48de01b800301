// Cross-check of the main planner (costates, minimizing-boundary-condition method, planner.hpp)
// against the independent switching-time optimisation (no costates,
// switching_time_optimizer.hpp), for models C and D: the paper's angles 45, 57.3, 90, 135
// and 180 deg at R = 100, and 20 random targets (fixed seed; Psi in [-180, 180] deg, R
// log-uniform in [1.5, 1000] or infinite).
//
// For every target:
//  - the planner's answer is optimal, and its schedule, re-integrated by the STO's own
//    integrator (not the planner's), stops at rest pointing at the target;
//  - the STO's structure search finds a feasible solution;
//  - the two minimum times agree to 1e-6 relative, and so do the switch counts of each
//    control (and the initial signs, except at |Psi| = 180 deg where both turn directions
//    are equally fast);
//  - the STO's best satisfies Pontryagin's sign condition (18) with the costate recovered
//    from its KKT multipliers, and that costate at t_f equals the planner's lambda(t_f);
//  - if the STO is faster by more than 1e-6, the planner missed the global minimum: that
//    is reported as such (the tolerance is never widened).
#include "retarget/planner/planner.hpp"
#include "retarget/planner/switching_time_optimizer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <ostream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace retarget::planner {
namespace {

using core::Model;
using core::State;

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kAgreement = 1e-6;  // issue 3: t_f to 1e-6 relative

struct CrossCheckCase {
  Model model = Model::C;
  double psi_deg = 0.0;
  double distance = 100.0;
  std::string label;
};

std::ostream& operator<<(std::ostream& out, const CrossCheckCase& c) {
  return out << core::ModelName(c.model) << " Psi=" << c.psi_deg << " deg R=" << c.distance;
}

std::vector<CrossCheckCase> Cases() {
  std::vector<CrossCheckCase> cases;
  for (Model model : {Model::C, Model::D}) {
    const std::string m(core::ModelName(model));
    int k = 0;
    for (double psi : {45.0, 57.3, 90.0, 135.0, 180.0}) {
      cases.push_back({model, psi, 100.0, m + "_paper_" + std::to_string(k++)});
    }
    std::mt19937 rng(3u);  // fixed seed: the same 20 targets for both models
    std::uniform_real_distribution<double> angle(-180.0, 180.0);
    std::uniform_real_distribution<double> log_distance(std::log(1.5), std::log(1000.0));
    std::uniform_int_distribution<int> pick(0, 4);
    for (int i = 0; i < 20; ++i) {
      const double psi = angle(rng);
      const double distance = pick(rng) == 0 ? kInf : std::exp(log_distance(rng));
      cases.push_back({model, psi, distance, m + "_random_" + std::to_string(i)});
    }
  }
  return cases;
}

std::string Times(const std::vector<double>& t) {
  std::ostringstream out;
  out.precision(12);
  out << "[";
  for (size_t i = 0; i < t.size(); ++i) out << (i ? ", " : "") << t[i];
  return out.str() + "]";
}

class CrossCheck : public ::testing::TestWithParam<CrossCheckCase> {};

TEST_P(CrossCheck, PlannerAndSwitchingTimeOptimisationAgree) {
  const CrossCheckCase& c = GetParam();
  PlanningProblem problem;
  problem.vehicle.model = c.model;
  problem.target.angle_rad = c.psi_deg * kPi / 180.0;
  problem.target.distance = c.distance;

  const PlanSummary plan = Solve(problem);
  const StructureSearchSummary sto =
      SearchSwitchingStructures(problem.vehicle, problem.initial_state, problem.target);
  const std::string both = "planner: " + plan.BriefReport() + "\n  u1 " + Times(plan.u1_switch_times) +
                           " u2 " + Times(plan.u2_switch_times) + "\nSTO: " + sto.BriefReport();

  ASSERT_TRUE(plan.IsOptimal()) << both;
  ASSERT_TRUE(sto.found) << both;

  // The planner's schedule through the STO's integrator: an independent re-check.
  BangBangSchedule schedule;
  schedule.final_time = plan.final_time;
  schedule.u1 = {plan.u1_initial > 0 ? +1 : -1, plan.u1_switch_times};
  schedule.u2 = {plan.u2_initial > 0 ? +1 : -1, plan.u2_switch_times};
  const State x = PropagateBangBang(problem.vehicle, problem.initial_state, schedule, 1e-13);
  EXPECT_LT(std::abs(x(1)), 1e-7) << both;
  EXPECT_LT(std::abs(x(3)), 1e-7) << both;
  EXPECT_LT(std::abs(core::PointingResidual(problem.target, x)), 1e-7) << both;
  EXPECT_TRUE(core::PointsAtTarget(problem.target, x)) << both;

  const double t_plan = plan.final_time;
  const double t_sto = sto.best.final_time;
  const double relative = (t_plan - t_sto) / t_sto;
  EXPECT_FALSE(relative > kAgreement)
      << "the STO found a faster feasible schedule (" << sto.best.effective_structure.ToString()
      << ", t_f " << t_sto << ") than the planner (t_f " << t_plan
      << "): the planner missed the global minimum\n" << both;
  EXPECT_FALSE(relative < -kAgreement)
      << "the planner's t_f is below every structure the STO tried: the STO missed it\n" << both;

  const BangBangStructure& s = sto.best.effective_structure;
  EXPECT_EQ(static_cast<int>(plan.u1_switch_times.size()), s.u1.switch_count) << both;
  EXPECT_EQ(static_cast<int>(plan.u2_switch_times.size()), s.u2.switch_count) << both;
  if (std::abs(std::abs(c.psi_deg) - 180.0) > 1e-9) {
    EXPECT_EQ(plan.u1_initial > 0 ? +1 : -1, s.u1.initial_sign) << both;
    EXPECT_EQ(plan.u2_initial > 0 ? +1 : -1, s.u2.initial_sign) << both;
  }
  // Switching times agree too (same structure, same solution), to the t_f tolerance.
  if (plan.u1_switch_times.size() == sto.best.schedule.u1.switch_times.size() &&
      plan.u2_switch_times.size() == sto.best.schedule.u2.switch_times.size() &&
      (std::abs(std::abs(c.psi_deg) - 180.0) > 1e-9)) {
    for (size_t i = 0; i < plan.u1_switch_times.size(); ++i) {
      EXPECT_NEAR(plan.u1_switch_times[i], sto.best.schedule.u1.switch_times[i], 1e-5 * t_sto) << both;
    }
    for (size_t i = 0; i < plan.u2_switch_times.size(); ++i) {
      EXPECT_NEAR(plan.u2_switch_times[i], sto.best.schedule.u2.switch_times[i], 1e-5 * t_sto) << both;
    }
  }
  // The costate at t_f recovered from the STO's KKT multipliers (no costate equation) is the
  // planner's lambda(t_f): same normalisation (lambda0 = 1, H = 0).
  ASSERT_TRUE(sto.best.sign_check.computed);
  EXPECT_LT(sto.best.sign_check.violation, 1e-6) << both;
  const double costate_difference = (sto.best.sign_check.final_costate - plan.final_costate).norm() /
                                    plan.final_costate.norm();
  if (std::abs(std::abs(c.psi_deg) - 180.0) > 1e-9) {  // at 180 deg the two may be mirror images
    EXPECT_LT(costate_difference, 1e-6) << "lambda(t_f): planner " << plan.final_costate.transpose() << ", STO "
                                        << sto.best.sign_check.final_costate.transpose() << "\n" << both;
  }
  std::printf("  %s: tf planner %.12f, STO %.12f, relative %+.1e; %s; costate(tf) relative difference %.1e; "
              "planner %.1f ms, STO %.1f ms\n",
              c.label.c_str(), t_plan, t_sto, relative, sto.best.effective_structure.ToString().c_str(),
              costate_difference, plan.solve_time_ms, sto.solve_time_ms);
  RecordProperty("tf_planner", std::to_string(t_plan));
  RecordProperty("tf_sto", std::to_string(t_sto));
}

INSTANTIATE_TEST_SUITE_P(ModelsCAndD, CrossCheck, ::testing::ValuesIn(Cases()),
                         [](const ::testing::TestParamInfo<CrossCheckCase>& case_info) { return case_info.param.label; });

}  // namespace
}  // namespace retarget::planner
