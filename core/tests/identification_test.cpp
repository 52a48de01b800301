// Identification in flight: the true vehicle flown (RK4, fine steps) under bang-bang torques,
// sampled as telemetry is, and identified from a model that is wrong by 10 %.
#include "retarget/core/identification.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace retarget::core {
namespace {

// Bang-bang torques of a paper-sized manoeuvre (three arcs, both joints switching).
std::vector<TorqueSegment> Torques() {
  return {{0.0, 0.45, 1, -1}, {0.45, 0.8, -1, -1}, {0.8, 1.3, -1, 1}};
}

struct Flight {
  std::vector<double> t;
  std::vector<State> x;
};

Flight Fly(const Vehicle& truth, double period, double until, const State& x0 = State::Zero()) {
  Flight f;
  State x = x0;
  double t = 0.0;
  const auto segs = Torques();
  f.t.push_back(t);
  f.x.push_back(x);
  while (t + period <= until + 1e-12) {
    x = Propagate(truth, x, t, t + period, segs, 1e-4);
    t += period;
    f.t.push_back(t);
    f.x.push_back(x);
  }
  return f;
}

Vehicle Wrong(Model model) {
  Vehicle v;
  v.model = model;
  return v;  // the paper's vehicle
}

// Every inertia off by up to 10 % (signs mixed) and the shoulder 10 % weak.
Vehicle Truth(Model model) {
  Vehicle v = Wrong(model);
  v.mass.I1 *= 1.08;
  v.mass.I2 *= 0.9;
  v.mass.I3 *= 1.1;
  v.mass.I4 *= 0.93;
  v.torque_limit_1 = 0.9;
  v.torque_limit_2 = 1.0;
  return v;
}

std::optional<VehicleEstimate> Identify(const Vehicle& model, const Flight& f, double angle_noise = 0,
                                        double rate_noise = 0, unsigned seed = 1, double span = 0.0) {
  InertiaIdentifier id(model, span);
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  for (std::size_t k = 0; k < f.t.size(); ++k) {
    State x = f.x[k];
    x(0) += angle_noise * n(rng);
    x(2) += angle_noise * n(rng);
    x(1) += rate_noise * n(rng);
    x(3) += rate_noise * n(rng);
    id.Add(f.t[k], x, Torques());
  }
  return id.Estimate();
}

// Inertia over the shoulder's torque limit: what the motion determines.
double PerT1(double inertia, const Vehicle& v) { return inertia / v.torque_limit_1; }

TEST(InertiaIdentifier, ModelsCAndDRecoverEveryRatioToTheShoulderTorque) {
  for (Model model : {Model::C, Model::D}) {
    const Vehicle truth = Truth(model);
    const auto est = Identify(Wrong(model), Fly(truth, 0.05, 1.3));
    ASSERT_TRUE(est) << ModelName(model);
    const Vehicle& v = est->vehicle;
    // 20 samples per time unit (the plant's default): each ratio to 3e-5 (it was 3e-3 with
    // the bare trapezoidal rule, 1e-3 with the correction flown on the model alone, 2e-5
    // with the rows made again on the estimate).
    auto near = [](double a, double b) { return std::abs(a - b) <= 3e-5 * std::abs(b); };
    EXPECT_PRED2(near, PerT1(v.mass.I2, v), PerT1(truth.mass.I2, truth)) << ModelName(model);
    EXPECT_PRED2(near, PerT1(v.mass.I3, v), PerT1(truth.mass.I3, truth)) << ModelName(model);
    EXPECT_PRED2(near, PerT1(v.mass.I4, v), PerT1(truth.mass.I4, truth)) << ModelName(model);
    EXPECT_PRED2(near, v.torque_limit_2 / v.torque_limit_1, truth.torque_limit_2 / truth.torque_limit_1)
        << ModelName(model);
    EXPECT_GT(est->max_relative_change, 0.05) << est->Describe();
    EXPECT_LT(est->max_relative_std, 5e-3) << est->Describe();
  }
}

TEST(InertiaIdentifier, TheIdentifiedVehicleFliesAsTheTrueOne) {
  for (Model model : {Model::A, Model::B, Model::C, Model::D}) {
    const Vehicle truth = Truth(model);
    const State x0(0.1, 0.0, 0.7, 0.0);
    const auto est = Identify(Wrong(model), Fly(truth, 0.01, 1.3, x0));
    ASSERT_TRUE(est) << ModelName(model);
    const State mid(0.3, 0.4, 0.7, -0.2);  // model A: the elbow as locked in flight
    const State by_truth = Propagate(truth, mid, 0.3, 1.3, Torques(), 1e-4);
    const State by_estimate = Propagate(est->vehicle, mid, 0.3, 1.3, Torques(), 1e-4);
    const State by_model = Propagate(Wrong(model), mid, 0.3, 1.3, Torques(), 1e-4);
    // 100 samples per time unit: the estimate's residual bias moves a one-unit flight by
    // under 3e-7 rad (3e-6 with Simpson's rule across torque switches); the model's 10 % by
    // ~1e-1.
    EXPECT_LT((by_estimate - by_truth).cwiseAbs().maxCoeff(), 3e-7) << ModelName(model) << ": " << est->Describe();
    EXPECT_GT((by_model - by_truth).cwiseAbs().maxCoeff(), 1e-2) << ModelName(model);  // the model is wrong
  }
}

TEST(InertiaIdentifier, NoEstimateBeforeTheMotionExcitesEveryParameter) {
  InertiaIdentifier id(Wrong(Model::C));
  for (int k = 0; k <= 20; ++k) id.Add(0.05 * k, State::Zero(), {});  // at rest, no torque
  EXPECT_FALSE(id.Estimate());
  EXPECT_EQ(id.windows(), 20);
  // One window only after a restart: a gap in the known torques opens no window.
  InertiaIdentifier gap(Wrong(Model::C));
  gap.Add(0.0, State::Zero(), Torques());
  gap.Restart();
  gap.Add(0.05, State::Zero(), Torques());
  EXPECT_EQ(gap.windows(), 0);
}

TEST(InertiaIdentifier, NoisyTelemetryGivesAnUnbiasedEstimateWithAnHonestSpread) {
  const Vehicle truth = Truth(Model::C);
  const Flight f = Fly(truth, 0.01, 1.3);
  int within = 0;
  const int runs = 40;
  for (int seed = 1; seed <= runs; ++seed) {
    const auto est = Identify(Wrong(Model::C), f, 1e-5, 1e-4, seed);
    ASSERT_TRUE(est);
    const double i3 = PerT1(est->vehicle.mass.I3, est->vehicle);
    const double truth_i3 = PerT1(truth.mass.I3, truth);
    // The reported spread covers the error (3 sigma) in nearly every run.
    if (std::abs(i3 - truth_i3) <= 3 * est->relative_std[1] * i3) ++within;
    EXPECT_LT(std::abs(i3 - truth_i3) / truth_i3, 2e-3) << est->Describe();
  }
  EXPECT_GE(within, runs - 3);
}

// A joint whose actuator does not act: the vehicle flown with that joint's torque limit near
// zero (the plant's stuck joint delivers none), identified from the healthy model.
TEST(InertiaIdentifier, AJointThatDoesNotRespondIsNamedAndAHealthyOneIsNot) {
  for (Model model : {Model::A, Model::B, Model::C, Model::D}) {
    for (int stuck : {0, 1, 2}) {
      if ((model == Model::A && stuck == 2) || (model == Model::B && stuck == 1)) continue;  // locked
      Vehicle truth = Truth(model);  // inertias 10 % off, the shoulder 10 % weak: still healthy
      if (stuck == 1) truth.torque_limit_1 = 1e-9;
      if (stuck == 2) truth.torque_limit_2 = 1e-9;
      InertiaIdentifier id(Wrong(model));
      const Flight f = Fly(truth, 0.05, 1.3);
      std::optional<int> found;
      for (std::size_t k = 0; k < f.t.size() && !found; ++k) {
        id.Add(f.t[k], f.x[k], Torques());
        found = id.UnresponsiveJoint();
      }
      if (stuck == 0) {
        EXPECT_FALSE(found) << ModelName(model);
        for (int joint : {1, 2}) {
          if ((model == Model::A && joint == 2) || (model == Model::B && joint == 1)) continue;
          // Each driven joint's torque per inertia against the model's: 0.9 / 1.1 and
          // 1 / 1.1 for the shoulder and the elbow of C and D, 0.9 / 1.1 for A, 1 / 0.9 for B.
          const auto g = id.JointResponse(joint);
          ASSERT_TRUE(g) << ModelName(model) << " joint " << joint;
          EXPECT_GT(*g, 0.7) << ModelName(model) << " joint " << joint;
          EXPECT_LT(*g, 1.2) << ModelName(model) << " joint " << joint;
        }
      } else {
        ASSERT_TRUE(found) << ModelName(model) << " joint " << stuck;
        EXPECT_EQ(*found, stuck) << ModelName(model);
      }
    }
  }
}

TEST(InertiaIdentifier, ALongerWindowCutsTheNoiseOfTheEstimate) {
  const Vehicle truth = Truth(Model::C);
  const Flight f = Fly(truth, 0.01, 1.3);
  const double truth_i3 = PerT1(truth.mass.I3, truth);
  double short_error = 0.0, long_error = 0.0;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const auto a = Identify(Wrong(Model::C), f, 1e-5, 1e-4, seed, 0.0);
    const auto b = Identify(Wrong(Model::C), f, 1e-5, 1e-4, seed, 0.1);
    ASSERT_TRUE(a && b);
    short_error += std::abs(PerT1(a->vehicle.mass.I3, a->vehicle) - truth_i3);
    long_error += std::abs(PerT1(b->vehicle.mass.I3, b->vehicle) - truth_i3);
  }
  EXPECT_LT(long_error, 0.5 * short_error) << "sample windows " << short_error / 20 << ", 0.1 windows "
                                            << long_error / 20;
}

TEST(InertiaIdentifier, IntegratedControlIsExactOverSegmentBoundaries) {
  const Control u = InertiaIdentifier::IntegratedControl(Torques(), 0.4, 0.9);
  EXPECT_NEAR(u(0), 0.05 - 0.35 - 0.1, 1e-15);
  EXPECT_NEAR(u(1), -0.05 - 0.35 + 0.1, 1e-15);
  EXPECT_EQ(InertiaIdentifier::IntegratedControl(Torques(), 2.0, 3.0), Control::Zero());
}

}  // namespace
}  // namespace retarget::core
