// The planner returns the fastest extremal, not just an extremal: several control
// structures satisfy the necessary conditions for one target (from random costate starts the
// same solver machinery finds many, most far slower). None of them may beat the planner.
#include "retarget/planner/planner.hpp"

#include "../src/solver.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace retarget::planner {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Case {
  core::Model model;
  double deg;
};

class GlobalMinimum : public ::testing::TestWithParam<Case> {};

TEST_P(GlobalMinimum, NoVerifiedExtremalFromRandomStartsIsFaster) {
  const Case c = GetParam();
  PlanningProblem problem;
  problem.vehicle.model = c.model;
  problem.target.angle_rad = c.deg * kPi / 180.0;
  const PlanSummary best = Solve(problem);
  ASSERT_TRUE(best.IsOptimal()) << best.FullReport();

  detail::ShootingProblem P;
  P.vehicle = problem.vehicle;
  P.target = problem.target;
  detail::SearchSettings settings;
  settings.use_mbc = false;  // plain Newton from each start: many different extremals
  std::mt19937 rng(static_cast<unsigned>(c.deg * 1000) + static_cast<unsigned>(c.model));
  std::normal_distribution<double> N(0.0, 1.0);
  std::uniform_real_distribution<double> T(0.3, 3.0);
  std::vector<double> found;
  for (int k = 0; k < 50; ++k) {
    Costate l0(N(rng), N(rng), N(rng), N(rng));
    const core::Control u = BangBangControl(P.vehicle, P.initial_state, l0);
    const double lf = l0.dot(core::StateDerivative(P.vehicle, P.initial_state, u));
    if (!(lf < 0.0)) continue;
    l0 /= -lf;  // H(0) = 0
    detail::WorkCounters counters;
    detail::Deadline deadline(2000.0);
    detail::Extremal e;
    detail::Failure why;
    if (!detail::SolveFromGuess(P, l0, T(rng), settings, &counters, deadline, &e, &why)) continue;
    if (!detail::Polish(P, settings, &counters, deadline, &e, &why)) continue;
    const core::State& xf = e.trajectory.final_state;
    // Only genuine extremals: at rest, pointing at the target.
    if (std::abs(xf(1)) > 1e-8 || std::abs(xf(3)) > 1e-8 ||
        std::abs(core::PointingResidual(P.target, xf)) > 1e-8 || !core::PointsAtTarget(P.target, xf)) {
      continue;
    }
    found.push_back(e.final_time);
  }
  std::sort(found.begin(), found.end());
  found.erase(std::unique(found.begin(), found.end(),
                          [](double a, double b) { return std::abs(a - b) < 1e-7; }),
              found.end());
  // The search is not vacuous: it finds several distinct extremals...
  EXPECT_GE(found.size(), 2u);
  // ... and none is faster than the planner's answer.
  ASSERT_FALSE(found.empty());
  EXPECT_GE(found.front(), best.final_time * (1.0 - 1e-9))
      << "a faster extremal exists: " << found.front() << " < " << best.final_time;
  std::string list;
  for (double t : found) list += " " + std::to_string(t);
  RecordProperty("extremals", list);
  std::printf("model %s Psi %.1f deg: planner t_f %.9f; extremals from random starts:%s\n",
              std::string(core::ModelName(c.model)).c_str(), c.deg, best.final_time, list.c_str());
}

INSTANTIATE_TEST_SUITE_P(PaperAngles, GlobalMinimum,
                         ::testing::Values(Case{core::Model::C, 45.0}, Case{core::Model::C, 57.3},
                                           Case{core::Model::C, 90.0}, Case{core::Model::C, 180.0},
                                           Case{core::Model::D, 45.0}, Case{core::Model::D, 64.0},
                                           Case{core::Model::D, 135.0}));

}  // namespace
}  // namespace retarget::planner
