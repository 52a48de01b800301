// Propagation under piecewise-constant torque: exact on the double integrator of model A,
// and segment boundaries honoured wherever they fall.
#include "retarget/core/propagate.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace retarget::core {
namespace {

TEST(Propagate, ModelABangBangIsExactAtAnyStep) {
  Vehicle v;
  v.model = Model::A;
  const double psi = 3.14159265358979323846 / 2;
  const double tf = 2 * std::sqrt(2 * psi);
  const std::vector<TorqueSegment> segs = {{0.0, tf / 2, 1, 0}, {tf / 2, tf, -1, 0}};
  // RK4 integrates a double integrator exactly, so even a coarse step lands on Psi at rest
  // provided the switch at tf/2 (not a multiple of the step) is stepped onto exactly.
  const State xf = Propagate(v, State::Zero(), 0.0, tf + 0.5, segs, 0.37);
  EXPECT_NEAR(xf(0), psi, 1e-12);
  EXPECT_NEAR(xf(1), 0.0, 1e-12);
}

TEST(Propagate, ZeroTorqueOutsideSegmentsAndShift) {
  Vehicle v;
  v.model = Model::A;
  const std::vector<TorqueSegment> segs = ShiftSegments({{0.0, 1.0, 1, 0}}, 2.0);
  EXPECT_EQ(ControlAt(segs, 1.999), Control::Zero());
  EXPECT_EQ(ControlAt(segs, 2.0), Control(1, 0));
  EXPECT_EQ(ControlAt(segs, 3.0), Control::Zero());
  // Accelerates only on [2, 3): x2 = 1/2 (inertia 2), then coasts for one unit.
  const State x = Propagate(v, State::Zero(), 0.0, 4.0, segs);
  EXPECT_NEAR(x(1), 0.5, 1e-13);
  EXPECT_NEAR(x(0), 0.25 + 0.5, 1e-13);
}

TEST(Propagate, ModelCConvergesWithStep) {
  Vehicle v;  // model C, paper constants
  const std::vector<TorqueSegment> segs = {{0.0, 0.8, -1, 1}, {0.8, 1.3, 1, 1}, {1.3, 2.0, 1, -1}};
  const State reference = Propagate(v, State::Zero(), 0.0, 2.0, segs, 1.25e-4);
  const double error_h = (Propagate(v, State::Zero(), 0.0, 2.0, segs, 1e-3) - reference).norm();
  const double error_h2 = (Propagate(v, State::Zero(), 0.0, 2.0, segs, 5e-4) - reference).norm();
  // Fourth order: halving the step divides the error by ~16 (third order would give 8, fifth 32;
  // at these steps the measured ratio is ~18.6, not yet fully asymptotic).
  EXPECT_GT(error_h / error_h2, 12.0);
  EXPECT_LT(error_h / error_h2, 24.0);
  EXPECT_LT(error_h, 1e-8);  // the accuracy the default step promises in propagate.hpp
  EXPECT_GT(reference.norm(), 0.1);  // it moved
}

}  // namespace
}  // namespace retarget::core
