// Tests of the CVODE integration of one vehicle under time-tagged torque segments:
// the analytic minimum-time slews of models A and B (paper Eqs. (27)-(32)), exact
// application of segment boundaries, command refusals, and invariants at zero torque.
#include "retarget/sim/vehicle_simulator.hpp"
#include "retarget/sim/analytic_slew.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace retarget::sim {
namespace {

using ::testing::HasSubstr;
using Method = IntegratorOptions::Method;

constexpr double kPi = 3.14159265358979323846;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

core::Vehicle PaperVehicle(core::Model model) {
  core::Vehicle v;
  v.model = model;
  v.mass = core::MassProperties::Paper();
  return v;
}

IntegratorOptions WithMethod(Method method) {
  IntegratorOptions o;
  o.method = method;
  return o;
}

// Model B's final elbow angle: root of the pointing condition (12) with x1 = 0,
// sin(x3)/R + sin(Psi - x3) = 0, near Psi (Newton).
double ModelBFinalElbowAngle(double psi, double distance) {
  double x3 = psi;
  for (int i = 0; i < 50; ++i) {
    const double g = std::sin(x3) / distance + std::sin(psi - x3);
    const double dg = std::cos(x3) / distance - std::cos(psi - x3);
    x3 -= g / dg;
  }
  return x3;
}

class BangBangTest : public ::testing::TestWithParam<Method> {};

// Model A, Psi = 90 deg: t_f = 2 sqrt(2 Psi) (Eq. (27)), u1 = +1 then -1 (Eq. (28)).
TEST_P(BangBangTest, ModelALandsOnAnalyticFinalState) {
  const double psi = kPi / 2.0;
  const double tf = 2.0 * std::sqrt(2.0 * psi);
  VehicleSimulator sim("sc-a", PaperVehicle(core::Model::A), core::State::Zero(),
                       WithMethod(GetParam()));
  ASSERT_TRUE(sim.ApplyCommand(1, {{0.0, tf / 2, 1.0, 0.0}, {tf / 2, tf, -1.0, 0.0}}).accepted());

  // Halfway: x1 = Psi / 2, x2 = (u1 / I) t = tf / 4 (inertia about the shoulder is 2).
  sim.AdvanceTo(tf / 2);
  EXPECT_NEAR(sim.state()(0), psi / 2, 1e-9);
  EXPECT_NEAR(sim.state()(1), tf / 4, 1e-9);
  // Right-continuous: at the switch the decelerating torque is already applied.
  EXPECT_EQ(sim.applied_control(), core::Control(-1.0, 0.0));
  // Elbow lock holds 0.3125 u1, Eq. (29) (theta2 = 0, so no centripetal term).
  EXPECT_NEAR(sim.holding_torque(), -0.3125, 1e-12);
  EXPECT_FALSE(sim.holding_torque_exceeds_limit());

  sim.AdvanceTo(tf);
  EXPECT_NEAR(sim.state()(0), psi, 1e-9);
  EXPECT_NEAR(sim.state()(1), 0.0, 1e-9);
  EXPECT_EQ(sim.state()(2), 0.0);  // the elbow stays locked exactly
  EXPECT_EQ(sim.state()(3), 0.0);
  EXPECT_EQ(sim.applied_control(), core::Control::Zero());
  EXPECT_TRUE(sim.pending_segments().empty());
  EXPECT_EQ(sim.statistics().stops, 2);
  EXPECT_LE(sim.peak_holding_torque(), 0.3125 + 1e-12);

  // At rest with zero torque it stays there.
  sim.AdvanceTo(tf + 10.0);
  EXPECT_NEAR(sim.state()(0), psi, 1e-9);
  EXPECT_NEAR(sim.state()(1), 0.0, 1e-9);
  // CVODE restarted with each new torque: the command at 0, the switch, the end.
  EXPECT_EQ(sim.statistics().restarts, 3);
}

// Model B, Psi = 90 deg, R = 100: x3(tf) solves (12), t_f = 2 sqrt(I2 x3f) (Eq. (30)).
TEST_P(BangBangTest, ModelBLandsOnAnalyticFinalStateAndFlagsTheShoulderLock) {
  const double psi = kPi / 2.0;
  const double x3f = ModelBFinalElbowAngle(psi, 100.0);
  const double tf = 2.0 * std::sqrt(0.25 * x3f);
  ASSERT_NEAR(std::sin(x3f) / 100.0 + std::sin(psi - x3f), 0.0, 1e-14);
  VehicleSimulator sim("sc-b", PaperVehicle(core::Model::B), core::State::Zero(),
                       WithMethod(GetParam()));
  ASSERT_TRUE(sim.ApplyCommand(7, {{0.0, tf / 2, 0.0, 1.0}, {tf / 2, tf, 0.0, -1.0}}).accepted());
  // At t = 0+ the shoulder lock needs (1 + 1.5 cos 0) u2 = 2.5 > 1 (Eq. (32)).
  EXPECT_NEAR(sim.holding_torque(), 2.5, 1e-12);
  EXPECT_TRUE(sim.holding_torque_exceeds_limit());

  // Eq. (32) along the way: u1 = (1 + 1.5 cos x3) u2 - 0.375 x4^2 sin x3.
  sim.AdvanceTo(0.3 * tf);
  const core::State& x = sim.state();
  EXPECT_NEAR(sim.holding_torque(),
              (1.0 + 1.5 * std::cos(x(2))) * 1.0 - 0.375 * x(3) * x(3) * std::sin(x(2)), 1e-12);
  // Double integrator with acceleration u2 / I2 = 4.
  EXPECT_NEAR(x(2), 0.5 * 4.0 * std::pow(0.3 * tf, 2), 1e-9);
  EXPECT_NEAR(x(3), 4.0 * 0.3 * tf, 1e-9);

  sim.AdvanceTo(tf);
  EXPECT_NEAR(sim.state()(2), x3f, 1e-9);
  EXPECT_NEAR(sim.state()(3), 0.0, 1e-9);
  EXPECT_EQ(sim.state()(0), 0.0);  // the shoulder stays locked exactly
  EXPECT_EQ(sim.state()(1), 0.0);
  EXPECT_NEAR(core::PointingResidual(core::Target{psi, 100.0}, sim.state()), 0.0, 1e-9);
  EXPECT_TRUE(core::PointsAtTarget(core::Target{psi, 100.0}, sim.state()));
  EXPECT_GE(sim.peak_holding_torque(), 2.5 - 1e-12);
}

// Sampling the trajectory at a telemetry rate (dense output) must not change it.
TEST_P(BangBangTest, TelemetrySamplingDoesNotPerturbTheTrajectory) {
  const double psi = kPi / 2.0;
  const double tf = 2.0 * std::sqrt(2.0 * psi);
  const std::vector<Segment> bang = {{0.0, tf / 2, 1.0, 0.0}, {tf / 2, tf, -1.0, 0.0}};
  VehicleSimulator sampled("a1", PaperVehicle(core::Model::A), core::State::Zero(),
                           WithMethod(GetParam()));
  ASSERT_TRUE(sampled.ApplyCommand(1, bang).accepted());
  for (int k = 1; k * 0.01 < tf; ++k) {
    sampled.AdvanceTo(k * 0.01);
    // Closed form between samples.
    const double t = k * 0.01;
    const double expected = t <= tf / 2 ? 0.25 * t * t
                                        : psi - 0.25 * (tf - t) * (tf - t);
    ASSERT_NEAR(sampled.state()(0), expected, 1e-9) << "t = " << t;
  }
  sampled.AdvanceTo(tf);
  EXPECT_NEAR(sampled.state()(0), psi, 1e-9);
  EXPECT_NEAR(sampled.state()(1), 0.0, 1e-9);
}

INSTANTIATE_TEST_SUITE_P(Methods, BangBangTest, ::testing::Values(Method::kAdams, Method::kBdf),
                         [](const ::testing::TestParamInfo<Method>& param_info) {
                           return std::string(MethodName(param_info.param));
                         });

// A segment that starts and ends far inside what would be one CVODE step: the vehicle
// coasts at constant rate with zero torque (CVODE's step grows without bound on that
// linear solution), then torque switches on at an odd time. Closed form of the double
// integrator theta1'' = u1 / 2.
TEST(VehicleSimulatorTest, SegmentsApplyExactlyAtTheirTimesEvenInsideALongStep) {
  const core::State x0(0.1, 0.3, 0.0, 0.0);
  VehicleSimulator sim("a", PaperVehicle(core::Model::A), x0);
  const double ts = 37.123456789, te = 38.3141592653, u = 0.6;
  ASSERT_TRUE(sim.ApplyCommand(3, {{ts, te, u, 0.0}}).accepted());
  sim.AdvanceTo(100.0);  // one call across both discontinuities

  const double a = u / 2.0, d = te - ts;
  const double x1_te = x0(0) + x0(1) * te + 0.5 * a * d * d;
  const double x2_te = x0(1) + a * d;
  EXPECT_NEAR(sim.state()(1), x2_te, 1e-10);
  EXPECT_NEAR(sim.state()(0), x1_te + x2_te * (100.0 - te), 1e-9);
  EXPECT_EQ(sim.statistics().stops, 2);
  EXPECT_EQ(sim.active_command_id(), 3u);

  // A second simulator sampled inside the segment lands at the same place.
  VehicleSimulator sampled("a", PaperVehicle(core::Model::A), x0);
  ASSERT_TRUE(sampled.ApplyCommand(3, {{ts, te, u, 0.0}}).accepted());
  sampled.AdvanceTo(37.5);
  EXPECT_NEAR(sampled.state()(1), x0(1) + a * (37.5 - ts), 1e-10);
  EXPECT_EQ(sampled.applied_control(), core::Control(u, 0.0));
  sampled.AdvanceTo(100.0);
  EXPECT_NEAR(sampled.state()(0), sim.state()(0), 1e-9);
  EXPECT_NEAR(sampled.state()(1), sim.state()(1), 1e-10);
}

// Contiguous segments, a gap of zero torque, and segments that abut exactly.
TEST(VehicleSimulatorTest, GapsBetweenSegmentsGetZeroTorque) {
  VehicleSimulator sim("a", PaperVehicle(core::Model::A), core::State::Zero());
  ASSERT_TRUE(sim.ApplyCommand(1, {{0.5, 1.5, 1.0, 0.0},
                                   {2.0, 3.0, -1.0, 0.0},
                                   {3.0, 3.25, 0.5, 0.0}})
                  .accepted());
  sim.AdvanceTo(1.75);
  EXPECT_EQ(sim.applied_control(), core::Control::Zero());
  EXPECT_NEAR(sim.state()(1), 0.5, 1e-10);  // 1 time unit at 0.5 rad/time^2
  sim.AdvanceTo(5.0);
  // Rates: +0.5 (seg 0), -0.5 (seg 1) -> 0, +0.25 * 0.25 (seg 2) = 0.0625.
  EXPECT_NEAR(sim.state()(1), 0.0625, 1e-10);
  // Angle, piece by piece (theta1'' = u1 / 2):
  const double x1_seg0 = 0.25 * 1.0;               // 0.5 a t^2, a = 0.5, t = 1
  const double x1_gap = 0.5 * 0.5;                 // rate 0.5 for 0.5
  const double x1_seg1 = 0.5 * 1.0 - 0.25 * 1.0;   // v t - 0.5 a t^2
  const double x1_seg2 = 0.5 * 0.25 * 0.25 * 0.25; // 0.5 (0.25) t^2, t = 0.25
  const double x1_tail = 0.0625 * (5.0 - 3.25);
  EXPECT_NEAR(sim.state()(0), x1_seg0 + x1_gap + x1_seg1 + x1_seg2 + x1_tail, 1e-10);
  EXPECT_EQ(sim.statistics().stops, 5);  // 0.5, 1.5, 2.0, 3.0 (abutting), 3.25
}

// A new command takes over at its first start time: what was commanded before still
// applies up to it (a re-plan hands over seamlessly); everything after is replaced.
TEST(VehicleSimulatorTest, NewCommandTakesOverAtItsStartTime) {
  VehicleSimulator sim("a", PaperVehicle(core::Model::A), core::State::Zero());
  ASSERT_TRUE(sim.ApplyCommand(1, {{0.0, 10.0, 1.0, 0.0}}).accepted());
  sim.AdvanceTo(2.0);  // acceleration 0.5 (inertia 2): rate 1, angle 1
  ASSERT_TRUE(sim.ApplyCommand(2, {{2.5, 3.5, -1.0, 0.0}}).accepted());
  EXPECT_EQ(sim.applied_control(), core::Control(1.0, 0.0));  // command 1 still applies until 2.5
  EXPECT_EQ(sim.active_command_id(), 2u);
  ASSERT_EQ(sim.pending_segments().size(), 2u);
  EXPECT_EQ(sim.pending_segments()[0].end_time, 2.5);  // command 1 truncated at the handover
  sim.AdvanceTo(6.0);
  // 2 -> 2.5 at +0.5: rate 1.25; 2.5 -> 3.5 at -0.5: rate 0.75; then coasting.
  EXPECT_NEAR(sim.state()(1), 0.75, 1e-10);
  // 1 + (1 * 0.5 + 0.25 * 0.25) + (1.25 * 1 - 0.25) + 0.75 * 2.5
  EXPECT_NEAR(sim.state()(0), 1.0 + 0.5625 + 1.0 + 1.875, 1e-10);
}

TEST(VehicleSimulatorTest, HoldCancelsPendingSegmentsAndZeroesTheTorqueNow) {
  VehicleSimulator sim("a", PaperVehicle(core::Model::A), core::State::Zero());
  ASSERT_TRUE(sim.ApplyCommand(1, {{0.0, 1.0, 1.0, 0.0}, {1.0, 2.0, -1.0, 0.0}}).accepted());
  sim.AdvanceTo(0.5);
  sim.Hold(9);
  EXPECT_TRUE(sim.pending_segments().empty());
  EXPECT_EQ(sim.applied_control(), core::Control::Zero());
  EXPECT_EQ(sim.active_command_id(), 9u);
  sim.AdvanceTo(3.0);
  EXPECT_NEAR(sim.state()(1), 0.25, 1e-10);
  EXPECT_NEAR(sim.state()(0), 0.0625 + 0.25 * 2.5, 1e-10);
}

// Each refusal names what is wrong and changes nothing.
class RefusalTest : public ::testing::Test {
 protected:
  RefusalTest() : sim_("sc-a", PaperVehicle(core::Model::A), core::State::Zero(), {}, Limits()) {
    EXPECT_TRUE(sim_.ApplyCommand(1, {{1.0, 2.0, 0.5, 0.0}, {2.0, 3.0, -0.5, 0.0}}).accepted());
    sim_.AdvanceTo(1.5);
    state_before_ = sim_.state();
  }
  static CommandLimits Limits() {
    CommandLimits l;
    l.max_segments = 3;
    l.max_horizon = 100.0;
    return l;
  }
  void ExpectRefused(std::vector<Segment> segments, CommandRefusal refusal,
                     const std::string& message) {
    const CommandOutcome outcome = sim_.ApplyCommand(2, std::move(segments));
    EXPECT_FALSE(outcome.accepted());
    EXPECT_EQ(outcome.refusal, refusal) << CommandRefusalName(outcome.refusal);
    EXPECT_THAT(outcome.reason, HasSubstr(message));
    // Nothing changed: same command, same pending segments, same torque, same state.
    EXPECT_EQ(sim_.active_command_id(), 1u);
    ASSERT_EQ(sim_.pending_segments().size(), 2u);
    EXPECT_EQ(sim_.pending_segments()[1].u1, -0.5);
    EXPECT_EQ(sim_.applied_control(), core::Control(0.5, 0.0));
    EXPECT_EQ(sim_.time(), 1.5);
    EXPECT_EQ(sim_.state(), state_before_);
  }
  VehicleSimulator sim_;
  core::State state_before_;
};

TEST_F(RefusalTest, NoSegments) {
  ExpectRefused({}, CommandRefusal::kNoSegments, "command has no segments");
}

TEST_F(RefusalTest, TooManySegments) {
  ExpectRefused({{2, 3, 0, 0}, {3, 4, 0, 0}, {4, 5, 0, 0}, {5, 6, 0, 0}},
                CommandRefusal::kTooManySegments, "command has 4 segments, more than the limit of 3");
}

TEST_F(RefusalTest, NaNTorque) {
  ExpectRefused({{2, 3, 0, 0}, {3, 4, kNaN, 0}}, CommandRefusal::kNotFinite,
                "segment 1: u1 is not finite (nan)");
}

TEST_F(RefusalTest, InfiniteEndTime) {
  ExpectRefused({{2, kInf, 0, 0}}, CommandRefusal::kNotFinite, "segment 0: end_time is not finite (inf)");
}

TEST_F(RefusalTest, NaNStartTime) {
  ExpectRefused({{kNaN, 3, 0, 0}}, CommandRefusal::kNotFinite, "segment 0: start_time is not finite");
}

TEST_F(RefusalTest, TorqueBeyondLimit) {
  ExpectRefused({{2, 3, 1.0, -1.0}, {3, 4, 0.0, -1.0000001}}, CommandRefusal::kTorqueBeyondLimit,
                "segment 1: u2 = -1.0000001 is beyond the torque limit");
}

TEST_F(RefusalTest, EndNotAfterStart) {
  ExpectRefused({{2, 3, 0, 0}, {3, 3, 0, 0}}, CommandRefusal::kEmptySegment,
                "segment 1: end_time 3 is not after start_time 3");
}

TEST_F(RefusalTest, OverlappingSegments) {
  ExpectRefused({{2, 3, 0, 0}, {2.5, 4, 0, 0}}, CommandRefusal::kOverlap,
                "segment 1 starts at 2.5, before segment 0 ends at 3");
}

TEST_F(RefusalTest, SegmentsOutOfOrder) {
  ExpectRefused({{5, 6, 0, 0}, {2, 3, 0, 0}}, CommandRefusal::kOverlap,
                "segment 1 starts at 2, before segment 0 ends at 6");
}

TEST_F(RefusalTest, StartInThePast) {
  ExpectRefused({{1.25, 3, 0.1, 0}}, CommandRefusal::kStartInPast,
                "segment 0 starts at 1.25, already past: the current simulation time is 1.5");
}

TEST_F(RefusalTest, BeyondHorizon) {
  ExpectRefused({{2, 3, 0, 0}, {3, 1000, 0, 0}}, CommandRefusal::kBeyondHorizon,
                "segment 1 ends at 1000, more than the horizon 100");
}

TEST_F(RefusalTest, StartingExactlyNowIsAccepted) {
  EXPECT_TRUE(sim_.ApplyCommand(2, {{1.5, 2.0, 1.0, 0.0}}).accepted());
  EXPECT_EQ(sim_.applied_control(), core::Control(1.0, 0.0));
}

// Model A ignores (and reports as 0) a command on its locked elbow: the lock supplies it.
TEST(VehicleSimulatorTest, LockedJointEntryOfACommandIsIgnored) {
  VehicleSimulator with_u2("a", PaperVehicle(core::Model::A), core::State::Zero());
  VehicleSimulator without("a", PaperVehicle(core::Model::A), core::State::Zero());
  ASSERT_TRUE(with_u2.ApplyCommand(1, {{0.0, 1.0, 1.0, 0.3125}}).accepted());
  ASSERT_TRUE(without.ApplyCommand(1, {{0.0, 1.0, 1.0, 0.0}}).accepted());
  EXPECT_EQ(with_u2.applied_control(), core::Control(1.0, 0.0));
  with_u2.AdvanceTo(2.0);
  without.AdvanceTo(2.0);
  EXPECT_EQ(with_u2.state(), without.state());
}

// The executor queues a vehicle's next schedule while the current one runs. A command that
// leaves the torque in force unchanged up to its first segment restarts nothing: CVODE's
// history is still the trajectory under that torque; the pair of slews lands on the closed form.
TEST(VehicleSimulatorTest, CommandQueuedAheadNeedsNoRestart) {
  const core::Vehicle vehicle = PaperVehicle(core::Model::A);
  const double psi = kPi / 2.0;
  const AnalyticSlew there = BangBangSlew(vehicle, core::State::Zero(), psi, 0.0);
  const double tf = there.final_time;
  VehicleSimulator sim("a", vehicle, core::State::Zero());
  ASSERT_TRUE(sim.ApplyCommand(1, there.segments).accepted());
  sim.AdvanceTo(tf / 4);
  const long restarts = sim.statistics().restarts;  // the command at 0
  EXPECT_EQ(restarts, 1);
  // Back again, from the end of the first slew: its first torque (-1) is the one in force then.
  const AnalyticSlew back = BangBangSlew(vehicle, core::State(psi, 0.0, 0.0, 0.0), -psi, tf);
  ASSERT_EQ(back.segments.front().u1, there.segments.back().u1);
  ASSERT_TRUE(sim.ApplyCommand(2, back.segments).accepted());
  sim.AdvanceTo(tf / 3);
  EXPECT_EQ(sim.statistics().restarts, restarts) << "queued ahead, yet CVODE restarted";
  sim.AdvanceTo(tf);
  EXPECT_NEAR(sim.state()(0), psi, 1e-9);
  EXPECT_NEAR(sim.state()(1), 0.0, 1e-9);
  sim.AdvanceTo(2.0 * tf + 1.0);
  EXPECT_NEAR(sim.state()(0), 0.0, 1e-9);
  EXPECT_NEAR(sim.state()(1), 0.0, 1e-9);
  // The switch at tf/2, the end at 2 tf; none at tf (same torque) nor for the queued command.
  EXPECT_EQ(sim.statistics().restarts, 4);
}

// The same torque now but a boundary CVODE has already stepped beyond (it stops only at the
// segments' boundaries, and outputs between them by interpolation): it must restart there.
TEST(VehicleSimulatorTest, CommandWithABoundaryBehindTheIntegratorRestartsIt) {
  const core::Vehicle vehicle = PaperVehicle(core::Model::A);  // theta1'' = u1 / 2 at theta2 = 0
  VehicleSimulator sim("a", vehicle, core::State::Zero());
  ASSERT_TRUE(sim.ApplyCommand(1, {{0.0, 4.0, 1.0, 0.0}}).accepted());
  sim.AdvanceTo(1.0);
  const double t1 = 1.0 + 1e-6;  // CVODE's steps are far longer at this tolerance
  ASSERT_TRUE(sim.ApplyCommand(2, {{t1, 2.0 * t1, -1.0, 0.0}}).accepted());
  ASSERT_NO_THROW(sim.AdvanceTo(2.0 * t1 + 1.0));
  EXPECT_NEAR(sim.state()(0), 0.5 * t1 * t1, 1e-9);  // accelerated for t1, decelerated for t1
  EXPECT_NEAR(sim.state()(1), 0.0, 1e-9);
}

// Zero torque: kinetic energy (and, for model C, angular momentum about the shoulder)
// conserved along a tumbling motion of both links.
TEST(VehicleSimulatorTest, EnergyAndMomentumConservedWithNoCommand) {
  for (core::Model model : {core::Model::C, core::Model::D}) {
    const core::State x0(0.3, 0.8, 0.5, -1.7);
    VehicleSimulator sim("c", PaperVehicle(model), x0);
    const auto mass = core::MassProperties::Paper();
    const double e0 = core::KineticEnergy(mass, x0);
    const double h0 = core::ShoulderAngularMomentum(mass, x0);
    double max_rate_change = 0.0;
    for (int k = 1; k <= 100; ++k) {
      sim.AdvanceTo(0.2 * k);
      EXPECT_NEAR(core::KineticEnergy(mass, sim.state()), e0, 1e-9 * e0) << "t = " << 0.2 * k;
      EXPECT_NEAR(core::ShoulderAngularMomentum(mass, sim.state()), h0, 1e-9) << "t = " << 0.2 * k;
      max_rate_change = std::max(max_rate_change, std::abs(sim.state()(3) - x0(3)));
    }
    EXPECT_GT(max_rate_change, 0.1) << "the links must actually exchange momentum";
    EXPECT_EQ(sim.statistics().restarts, 0);
  }
}

// Model C with u1 = 0: angular momentum about the shoulder is conserved whatever u2 does,
// across several elbow-torque switches.
TEST(VehicleSimulatorTest, ModelCMomentumConservedUnderElbowTorqueSwitches) {
  VehicleSimulator sim("c", PaperVehicle(core::Model::C), core::State(0.0, 0.4, 0.2, 0.0));
  const auto mass = core::MassProperties::Paper();
  const double h0 = core::ShoulderAngularMomentum(mass, sim.state());
  ASSERT_TRUE(sim.ApplyCommand(1, {{0.0, 0.7, 0.0, 1.0}, {0.7, 1.9, 0.0, -1.0}, {2.2, 3.0, 0.0, 0.6}})
                  .accepted());
  for (int k = 1; k <= 40; ++k) {
    sim.AdvanceTo(0.1 * k);
    EXPECT_NEAR(core::ShoulderAngularMomentum(mass, sim.state()), h0, 1e-9) << "t = " << 0.1 * k;
  }
  EXPECT_GT(std::abs(sim.state()(3)), 0.1);
}

TEST(VehicleSimulatorTest, ConstructorRefusesBadInputNamingTheVehicle) {
  auto message_of = [](auto make) -> std::string {
    try {
      make();
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "(no exception)";
  };
  EXPECT_THAT(message_of([] {
                VehicleSimulator("sc-a", PaperVehicle(core::Model::A), core::State(0, 0, 0, 0.1));
              }),
              HasSubstr("vehicle 'sc-a': model A locks the elbow: initial theta2' (x4) must be 0"));
  EXPECT_THAT(message_of([] {
                VehicleSimulator("sc-b", PaperVehicle(core::Model::B), core::State(0, 0.2, 0, 0));
              }),
              HasSubstr("vehicle 'sc-b': model B locks the shoulder"));
  EXPECT_THAT(message_of([] {
                VehicleSimulator("v", PaperVehicle(core::Model::C), core::State(0, kNaN, 0, 0));
              }),
              HasSubstr("initial state x2 is not finite"));
  EXPECT_THAT(message_of([] {
                IntegratorOptions o;
                o.relative_tolerance = -1.0;
                VehicleSimulator("v", PaperVehicle(core::Model::C), core::State::Zero(), o);
              }),
              HasSubstr("integrator relative_tolerance must be finite and > 0, got -1"));
  EXPECT_THAT(message_of([] {
                core::Vehicle v = PaperVehicle(core::Model::C);
                v.torque_limit_2 = 0.0;
                VehicleSimulator("v", v, core::State::Zero());
              }),
              HasSubstr("vehicle 'v': torque_limit_2 must be finite and > 0"));
}

TEST(VehicleSimulatorTest, AdvanceToRefusesGoingBack) {
  VehicleSimulator sim("v", PaperVehicle(core::Model::C), core::State::Zero());
  sim.AdvanceTo(2.0);
  try {
    sim.AdvanceTo(1.0);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("AdvanceTo(1) is before the current simulation time 2"));
  }
  EXPECT_EQ(sim.time(), 2.0);
}

TEST(VehicleSimulatorTest, StepBudgetExhaustedIsAnIntegrationError) {
  IntegratorOptions o;
  o.max_steps_per_advance = 5;
  VehicleSimulator sim("v", PaperVehicle(core::Model::C), core::State(0, 1, 0.5, -1), o);
  try {
    sim.AdvanceTo(50.0);
    FAIL() << "expected IntegrationError";
  } catch (const IntegrationError& e) {
    EXPECT_THAT(e.what(), HasSubstr("vehicle 'v'"));
    EXPECT_THAT(e.what(), HasSubstr("more than 5 integrator steps"));
  }
  EXPECT_LT(sim.time(), 50.0);
}

TEST(IntegratorOptionsTest, IsValidNamesTheField) {
  std::string error;
  IntegratorOptions o;
  EXPECT_TRUE(o.IsValid(&error));
  o.absolute_tolerance = kNaN;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_THAT(error, HasSubstr("absolute_tolerance"));
  o = IntegratorOptions{};
  o.max_step_size = -1.0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_THAT(error, HasSubstr("max_step_size"));
  EXPECT_EQ(ParseMethod("BDF"), Method::kBdf);
  EXPECT_THROW(ParseMethod("rk4"), std::invalid_argument);
}

}  // namespace
}  // namespace retarget::sim
