// Tests of the analytic bang-bang slew helper against the paper's formulas (27), (30) and
// against the simulator.
#include "retarget/sim/analytic_slew.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

namespace retarget::sim {
namespace {

using ::testing::HasSubstr;
constexpr double kPi = 3.14159265358979323846;

core::Vehicle PaperVehicle(core::Model model) {
  core::Vehicle v;
  v.model = model;
  return v;
}

TEST(AnalyticSlewTest, FinalTimesAreThePapers) {
  const double psi = kPi / 2;
  EXPECT_NEAR(BangBangSlew(PaperVehicle(core::Model::A), core::State::Zero(), psi, 0.0).final_time,
              2.0 * std::sqrt(2.0 * psi), 1e-15);  // Eq. (27)
  EXPECT_NEAR(BangBangSlew(PaperVehicle(core::Model::B), core::State::Zero(), psi, 0.0).final_time,
              2.0 * std::sqrt(0.25 * psi), 1e-15);  // Eq. (30)
}

TEST(AnalyticSlewTest, SegmentsAndClosedFormForANegativeSlew) {
  const AnalyticSlew s = BangBangSlew(PaperVehicle(core::Model::A), core::State(0.3, 0, 0, 0), -1.0, 5.0);
  ASSERT_EQ(s.segments.size(), 2u);
  EXPECT_EQ(s.segments[0].u1, -1.0);
  EXPECT_EQ(s.segments[1].u1, 1.0);
  EXPECT_EQ(s.segments[0].start_time, 5.0);
  EXPECT_EQ(s.segments[0].end_time, s.segments[1].start_time);
  EXPECT_NEAR(s.segments[1].end_time, 5.0 + s.final_time, 1e-15);
  EXPECT_NEAR(s.FinalState()(0), -0.7, 1e-15);
  EXPECT_EQ(s.FinalState()(1), 0.0);
  EXPECT_EQ(s.StateAt(0.0)(0), 0.3);
  EXPECT_NEAR(s.StateAt(5.0 + s.final_time / 2)(1), -0.5 * s.final_time / 2, 1e-15);
}

TEST(AnalyticSlewTest, SimulatorFollowsTheClosedFormThroughout) {
  for (core::Model model : {core::Model::A, core::Model::B}) {
    const AnalyticSlew s = BangBangSlew(PaperVehicle(model), core::State::Zero(), 2.0, 0.37);
    VehicleSimulator sim("v", PaperVehicle(model), core::State::Zero());
    ASSERT_TRUE(sim.ApplyCommand(1, s.segments).accepted());
    for (double t = 0.0; t < s.start_time + s.final_time + 0.5; t += 0.01) {
      sim.AdvanceTo(t);
      const core::State expected = s.StateAt(t);
      for (int i = 0; i < 4; ++i) ASSERT_NEAR(sim.state()(i), expected(i), 1e-9) << "x" << i + 1 << " t = " << t;
    }
  }
}

TEST(AnalyticSlewTest, RefusesWhatItCannotSolve) {
  try {
    BangBangSlew(PaperVehicle(core::Model::C), core::State::Zero(), 1.0, 0.0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("model C has two free joints"));
  }
  try {
    BangBangSlew(PaperVehicle(core::Model::A), core::State(0, 0.1, 0, 0), 1.0, 0.0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("must start at rest"));
  }
  EXPECT_THROW(BangBangSlew(PaperVehicle(core::Model::A), core::State::Zero(), 0.0, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace retarget::sim
