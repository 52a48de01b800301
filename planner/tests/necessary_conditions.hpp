// The planner's necessary conditions, re-checked in tests from a PlanSummary with the
// library's public pieces (not with the planner's own verification), and the problems the
// tests pose. Shared by the planner's test executables.
#pragma once

#include "retarget/core/propagate.hpp"
#include "retarget/planner/extremal.hpp"
#include "retarget/planner/planner.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

namespace retarget::planner::testing_support {

using core::Model;
using core::State;

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kInf = std::numeric_limits<double>::infinity();

/// The paper's vehicle of `model`, Psi in degrees, distance R, from x0 (rest at zero angles).
inline PlanningProblem Problem(Model model, double psi_deg, double distance = 100.0,
                               const State& x0 = State::Zero()) {
  PlanningProblem p;
  p.vehicle.model = model;
  p.target.angle_rad = psi_deg * kPi / 180.0;
  p.target.distance = distance;
  p.initial_state = x0;
  return p;
}

// Every necessary condition, re-checked from the summary with the library's public pieces
// (not with the planner's own verification):
//  - the published segments, propagated by core::Propagate (an independent RK4), end at rest
//    and pointing at the target;
//  - the state-costate system integrated by event location from lambda(0) reproduces the
//    segments' switching times, ends with x2 = x4 = 0, (12) = 0, (22) = 0, H = 0;
//  - along it |H| ~ 0 and u_i = -sign(H_ui) wherever H_ui is not ~0.
inline void ExpectNecessaryConditions(const PlanningProblem& p, const PlanSummary& s) {
  ASSERT_EQ(s.status, PlanStatus::kOptimal) << s.FullReport();
  ASSERT_GT(s.final_time, 0.0);
  // Segments: contiguous over [0, t_f], values +-1 on driven controls.
  ASSERT_FALSE(s.segments.empty());
  EXPECT_EQ(s.segments.front().start_time, 0.0);
  EXPECT_NEAR(s.segments.back().end_time, s.final_time, 1e-15);
  for (std::size_t k = 1; k < s.segments.size(); ++k) {
    EXPECT_EQ(s.segments[k].start_time, s.segments[k - 1].end_time);
  }
  const State x_rk4 = core::Propagate(p.vehicle, p.initial_state, 0.0, s.final_time, s.segments, 2e-4);
  EXPECT_NEAR(x_rk4(1), 0.0, 1e-7);
  EXPECT_NEAR(x_rk4(3), 0.0, 1e-7);
  EXPECT_NEAR(core::PointingResidual(p.target, x_rk4), 0.0, 1e-7);
  EXPECT_TRUE(core::PointsAtTarget(p.target, x_rk4));
  if (s.at_momentum_bound) {
    // Minimal by the bound, not by costates (u2 singular): model C, u1 held against the
    // shoulder's momentum throughout, and t_f the least time to bring that momentum to zero.
    ASSERT_EQ(p.vehicle.model, Model::C) << s.FullReport();
    const double p1 = core::ShoulderAngularMomentum(p.vehicle.mass, p.initial_state);
    EXPECT_NEAR(s.final_time, std::abs(p1) / p.vehicle.torque_limit_1, 1e-9 * s.final_time) << s.FullReport();
    EXPECT_TRUE(s.u1_switch_times.empty()) << s.FullReport();
    EXPECT_EQ(s.u1_initial, p1 > 0.0 ? -1.0 : 1.0) << s.FullReport();
    return;
  }

  ExtremalIntegrationOptions options;
  options.tolerance = 1e-12;
  options.keep_dense_output = true;
  const ExtremalTrajectory traj =
      IntegrateExtremal(p.vehicle, p.initial_state, s.initial_costate, s.final_time, options);
  ASSERT_TRUE(traj.ok) << traj.failure;
  std::vector<double> u1, u2;
  for (const SwitchEvent& e : traj.switches) (e.control == 0 ? u1 : u2).push_back(e.time);
  // The published schedule has its arcs shorter than min_segment_duration merged (the rule
  // of PlanSummary::segments): so, for the comparison, has the event-located one.
  double u1_initial = traj.initial_control(0), u2_initial = traj.initial_control(1);
  MergeShortArcs(PlannerOptions().min_segment_duration, s.final_time, &u1_initial, &u2_initial,
                 &u1, &u2);
  if (p.vehicle.model == Model::C || p.vehicle.model == Model::D) {
    EXPECT_EQ(u1_initial, s.u1_initial) << s.FullReport();
    EXPECT_EQ(u2_initial, s.u2_initial) << s.FullReport();
  }
  ASSERT_EQ(u1.size(), s.u1_switch_times.size()) << s.FullReport();
  ASSERT_EQ(u2.size(), s.u2_switch_times.size()) << s.FullReport();
  for (std::size_t k = 0; k < u1.size(); ++k) EXPECT_NEAR(u1[k], s.u1_switch_times[k], 1e-8);
  for (std::size_t k = 0; k < u2.size(); ++k) EXPECT_NEAR(u2[k], s.u2_switch_times[k], 1e-8);
  const State& xf = traj.final_state;
  EXPECT_NEAR(xf(1), 0.0, 1e-8);                                          // Eq. (11)
  EXPECT_NEAR(xf(3), 0.0, 1e-8);                                          // Eq. (11)
  EXPECT_NEAR(core::PointingResidual(p.target, xf), 0.0, 1e-8);           // Eq. (12)
  if (p.vehicle.model == Model::C || p.vehicle.model == Model::D) {
    EXPECT_NEAR(core::TransversalityResidual(p.target, xf, traj.final_costate), 0.0, 1e-8);  // (22)
  }
  EXPECT_TRUE(core::PointsAtTarget(p.target, xf));
  EXPECT_LT(traj.hamiltonian_max_abs, 1e-7);                              // Eq. (23)
  // Controls against switching-function signs, on a fine grid.
  Eigen::Vector2d scale = Eigen::Vector2d::Zero();
  const int n = 400;
  for (int k = 0; k <= n; ++k) {
    const Eigen::Matrix<double, 8, 1> z = traj.StateCostateAt(s.final_time * k / n);
    scale = scale.cwiseMax(SwitchingFunctions(p.vehicle, z.head<4>(), z.tail<4>()).cwiseAbs());
  }
  for (int k = 0; k <= n; ++k) {
    const double t = s.final_time * k / n;
    core::Control u;
    const Eigen::Matrix<double, 8, 1> z = traj.StateCostateAt(t, &u);
    const Eigen::Vector2d S = SwitchingFunctions(p.vehicle, z.head<4>(), z.tail<4>());
    EXPECT_NEAR(Hamiltonian(p.vehicle, z.head<4>(), z.tail<4>(), u), 0.0, 1e-7);
    for (int i = 0; i < 2; ++i) {
      if (scale(i) == 0.0) continue;  // undriven control of A or B
      EXPECT_LE(u(i) * S(i), 1e-7 * scale(i)) << "t = " << t << " control " << i;
    }
  }
  // The summary's own figures agree.
  EXPECT_LE(s.boundary_residual, 1e-8);
  EXPECT_LE(s.hamiltonian_max_abs, 1e-7);
  EXPECT_TRUE(s.points_at_target);
}

}  // namespace retarget::planner::testing_support
