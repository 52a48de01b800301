// Executor algorithm against a fake plant (the core's propagation, possibly with a wrong
// inertia): nominal completion, drift re-plans, lost telemetry, refusals, preemption.
#include "retarget/executor/executor.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <optional>
#include <random>

namespace retarget::executor {
namespace {

constexpr double kPi = 3.14159265358979323846;

core::Vehicle ModelA() {
  core::Vehicle v;
  v.model = core::Model::A;
  return v;
}

// Model A closed-form minimum-time schedule from rest to x1 = psi (inertia 2 about the shoulder).
Schedule BangBangA(std::uint64_t request_id, double psi) {
  Schedule s;
  s.vehicle_id = "sc-a";
  s.request_id = request_id;
  s.optimal = true;
  s.target = core::Target{psi, 100.0};
  s.final_time = 2 * std::sqrt(2 * psi);
  s.segments = {{0.0, s.final_time / 2, 1, 0}, {s.final_time / 2, s.final_time, -1, 0}};
  return s;
}

// A plant that integrates the commands it is given, with its own (possibly wrong) dynamics.
struct FakePlant {
  core::Vehicle vehicle = ModelA();
  core::State x = core::State::Zero();
  double t = 0.0;
  std::vector<core::TorqueSegment> segments;
  void Apply(const Command& c) { segments = c.hold ? std::vector<core::TorqueSegment>{} : c.segments; }
  // As the real plant takes a command: what was pending is replaced from the command's first
  // start (the segments in flight before it go on).
  void Take(const Command& c) {
    const double from = c.segments.empty() ? t : c.segments.front().start_time;
    std::vector<core::TorqueSegment> kept;
    for (const core::TorqueSegment& g : segments) {
      if (g.start_time < from) kept.push_back({g.start_time, std::min(g.end_time, from), g.u1, g.u2});
    }
    if (!c.hold) kept.insert(kept.end(), c.segments.begin(), c.segments.end());
    segments = kept;
  }
  TelemetrySample Step(double dt) {
    x = core::Propagate(vehicle, x, t, t + dt, segments, 1e-4);
    t += dt;
    return TelemetrySample{"sc-a", t, x};
  }
};

// The plant takes the command and says so (COMMAND_ACCEPTED with its simulation time), as the
// real plant does: only a confirmed command's prediction is checked for drift.
void Fly(Executor& ex, FakePlant& plant, const Command& c) {
  plant.Apply(c);
  ex.OnPlantAcceptance(c.vehicle_id, c.command_id, plant.t);
}

// Telemetry every 0.01 until a status other than executing (at most 5 time units).
std::optional<StatusUpdate> RunToFinalStatus(Executor& ex, FakePlant& plant, double& wall) {
  for (int i = 0; i < 500; ++i) {
    wall += 0.01;
    for (const auto& st : ex.OnTelemetry(plant.Step(0.01), wall).statuses) {
      if (st.state != RequestState::kExecuting) return st;
    }
  }
  return std::nullopt;
}

PlannerStatus Planner(std::uint64_t request_id, lifecycle::State state, std::uint64_t seq = 0,
                      std::string reason = "", std::uint64_t superseded_by = 0) {
  PlannerStatus p;
  p.vehicle_id = "sc-a";
  p.request_id = request_id;
  p.state = state;
  p.admission_seq = seq;
  p.reason = std::move(reason);
  p.superseded_by = superseded_by;
  return p;
}

ExecutorOptions Options() {
  ExecutorOptions o;
  o.lead_time = 0.05;
  o.telemetry_timeout_s = 0.03;
  o.telemetry_lost_timeout_s = 0.5;
  return o;
}

TEST(Executor, NominalScheduleCompletesWithAchievedTimeAndTinyError) {
  Executor ex({{"sc-a", ModelA()}}, Options());
  FakePlant plant;
  double wall = 0.0;
  ex.OnTelemetry(plant.Step(0.01), wall);
  const Schedule s = BangBangA(7, kPi / 2);
  Outputs out = ex.OnSchedule(s, wall);
  ASSERT_EQ(out.commands.size(), 1u);
  EXPECT_NEAR(out.commands[0].segments.front().start_time, 0.01 + 0.05, 1e-15);  // anchored: now + lead
  ASSERT_EQ(out.statuses.size(), 1u);
  EXPECT_EQ(out.statuses[0].state, RequestState::kExecuting);
  Fly(ex, plant, out.commands[0]);
  std::optional<StatusUpdate> final_status;
  for (int i = 0; i < 500 && !final_status; ++i) {
    wall += 0.01;
    Outputs o = ex.OnTelemetry(plant.Step(0.01), wall);
    EXPECT_TRUE(o.replans.empty()) << o.statuses.at(0).reason;
    for (const auto& st : o.statuses) {
      if (st.state != RequestState::kExecuting) final_status = st;
    }
  }
  ASSERT_TRUE(final_status);
  EXPECT_EQ(final_status->state, RequestState::kCompleted) << final_status->reason;
  EXPECT_EQ(final_status->request_id, 7u);
  // Measured on the telemetry: the first torque at 0.06, completion seen at the first 0.01
  // sample at or after 0.06 + t_f (not the commanded duration t_f itself).
  const double seen_at = std::ceil((0.06 + s.final_time) / 0.01 - 1e-9) * 0.01;
  EXPECT_NEAR(final_status->achieved_time, seen_at - 0.06, 1e-9);
  EXPECT_GT(final_status->achieved_time - s.final_time, 1e-4);
  EXPECT_LT(std::abs(final_status->pointing_error_rad), 1e-9);
  EXPECT_FALSE(ex.IsExecuting("sc-a"));
  // The same schedule delivered again (durable topic, planner restart) is not executed twice.
  EXPECT_TRUE(ex.OnSchedule(s, wall).commands.empty());
}

TEST(Executor, ANotProvenMinimalPlanWithSegmentsIsFlownAndOneWithoutIsNot) {
  // The planner labels a plan singular_arc (bang-bang chatters towards a singular arc) or
  // feasible (the signs (18) fail) when it cannot prove it minimal; with segments it meets its
  // end conditions and is flown to completion. Such an answer without segments is the
  // planner's failure, and so is a non-optimal one of any other status: nothing is commanded.
  Executor ex({{"sc-a", ModelA()}}, Options());
  FakePlant plant;
  double wall = 0.0;
  ex.OnTelemetry(plant.Step(0.01), wall);
  Schedule empty = BangBangA(6, kPi / 2);
  empty.optimal = false;
  empty.singular_arc = true;
  empty.segments.clear();
  EXPECT_FALSE(empty.Flyable());
  EXPECT_TRUE(ex.OnSchedule(empty, wall).commands.empty());
  Schedule feasible_only = empty;
  feasible_only.singular_arc = false;
  feasible_only.feasible = true;
  EXPECT_FALSE(feasible_only.Flyable());
  Schedule s = BangBangA(7, kPi / 2);
  s.optimal = false;
  s.singular_arc = true;
  ASSERT_TRUE(s.Flyable());
  s.singular_arc = false;
  s.feasible = true;  // the planner's "feasible": not proven minimal, meets its end conditions
  ASSERT_TRUE(s.Flyable());
  Schedule failed = s;
  failed.feasible = false;
  EXPECT_FALSE(failed.Flyable());
  Outputs out = ex.OnSchedule(s, wall);
  ASSERT_EQ(out.commands.size(), 1u);
  Fly(ex, plant, out.commands[0]);
  const std::optional<StatusUpdate> final_status = RunToFinalStatus(ex, plant, wall);
  ASSERT_TRUE(final_status);
  EXPECT_EQ(final_status->state, RequestState::kCompleted) << final_status->reason;
  EXPECT_EQ(final_status->request_id, 7u);
}

TEST(Executor, ALateScheduleFromARestTheVehicleStillHoldsStartsLaterUnchanged) {
  // A request from the current state of a vehicle at rest, whose solve outlasted the lead:
  // its start time has passed, but the vehicle still rests where the plan begins, so the plan
  // starts at now + lead as it is (a re-plan would be as slow, and as late: seen in
  // e2e.lifecycle's storm, aborted at the re-plan limit). Where the vehicle is not at the
  // plan's start, a late schedule is still re-planned.
  Executor ex({{"sc-a", ModelA()}}, Options());  // lead_time 0.05
  FakePlant plant;
  double wall = 0.0;
  ex.OnTelemetry(plant.Step(0.01), wall);
  ex.OnTelemetry(plant.Step(0.01), wall += 0.01);  // now 0.02
  Schedule elsewhere = BangBangA(6, kPi / 2);
  elsewhere.plan_start_sim_time = 0.005;
  elsewhere.initial_state(0) = 0.1;  // not where the vehicle is
  Outputs refused = ex.OnSchedule(elsewhere, wall);
  EXPECT_TRUE(refused.commands.empty());
  EXPECT_EQ(refused.replans.size(), 1u);
  Schedule late = BangBangA(7, kPi / 2);
  late.plan_start_sim_time = 0.005;  // in the past
  Outputs out = ex.OnSchedule(late, wall);
  ASSERT_EQ(out.commands.size(), 1u);
  EXPECT_TRUE(out.replans.empty());
  EXPECT_NEAR(out.commands[0].segments.front().start_time, 0.02 + 0.05, 1e-12);
  Fly(ex, plant, out.commands[0]);
  const std::optional<StatusUpdate> final_status = RunToFinalStatus(ex, plant, wall);
  ASSERT_TRUE(final_status);
  EXPECT_EQ(final_status->state, RequestState::kCompleted) << final_status->reason;
  EXPECT_LT(std::abs(final_status->pointing_error_rad), 1e-9);
}

TEST(Executor, ModelMismatchTriggersBoundedReplansThenAborts) {
  ExecutorOptions o = Options();
  o.max_replans = 2;
  o.abort_action = ExecutorOptions::AbortAction::kFinishSegments;
  Executor ex({{"sc-a", ModelA()}}, o);
  FakePlant plant;
  plant.vehicle.mass.I3 *= 1.05;  // the real vehicle is heavier than the planner thinks
  double wall = 0.0;
  ex.OnTelemetry(plant.Step(0.01), wall);
  Outputs out = ex.OnSchedule(BangBangA(1, kPi / 2), wall);
  Fly(ex, plant, out.commands.at(0));
  std::vector<ReplanRequest> replans;
  for (int i = 0; i < 300 && replans.empty(); ++i) {
    wall += 0.01;
    Outputs step = ex.OnTelemetry(plant.Step(0.01), wall);
    replans = step.replans;
  }
  ASSERT_EQ(replans.size(), 1u) << "drift never detected";
  EXPECT_TRUE(Executor::IsReplanId(replans[0].request_id));
  EXPECT_EQ(replans[0].replaces_request_id, 1u);
  EXPECT_NEAR(replans[0].target.angle_rad, kPi / 2, 0);
  // A re-plan that starts in the past is refused and asked again, up to the limit.
  Schedule late = BangBangA(replans[0].request_id, kPi / 2);
  late.plan_start_sim_time = plant.t - 0.01;
  Outputs again = ex.OnSchedule(late, wall);
  ASSERT_EQ(again.replans.size(), 1u);
  late.request_id = again.replans[0].request_id;
  Outputs aborted = ex.OnSchedule(late, wall);
  ASSERT_EQ(aborted.statuses.size(), 1u);
  EXPECT_EQ(aborted.statuses[0].state, RequestState::kAborted);
  EXPECT_NE(aborted.statuses[0].reason.find("re-plan limit reached (2)"), std::string::npos)
      << aborted.statuses[0].reason;
  // finish_segments commands nothing: the plant finishes the segments it has.
  EXPECT_TRUE(aborted.commands.empty());
  EXPECT_NE(aborted.statuses[0].reason.find("time-tagged segments of command"), std::string::npos)
      << aborted.statuses[0].reason;
}

// Model A's one inertia about the shoulder, J = I3 + I2 + 2 I4 cos(theta2), at theta2 = 0.
double ShoulderInertia(const core::Vehicle& v) { return v.mass.I3 + v.mass.I2 + 2 * v.mass.I4; }

// Flies request 1 (pi/2) on a plant 10 % heavier about the shoulder than the model, until the
// executor asks for its first re-plan.
std::pair<ReplanRequest, double> FirstReplanOnAHeavierPlant(const ExecutorOptions& o) {
  Executor ex({{"sc-a", ModelA()}}, o);
  FakePlant plant;
  plant.vehicle.mass.I3 *= 1.1;
  double wall = 0.0;
  ex.OnTelemetry(plant.Step(0.05), wall);
  Fly(ex, plant, ex.OnSchedule(BangBangA(1, kPi / 2), wall).commands.at(0));
  for (int i = 0; i < 200; ++i) {
    const Outputs out = ex.OnTelemetry(plant.Step(0.05), wall += 0.05);  // 20 samples per time unit
    if (!out.replans.empty()) return {out.replans[0], plant.t};
  }
  ADD_FAILURE() << "no re-plan";
  return {};
}

TEST(Executor, IdentificationReplansForTheVehicleAsItIsBeforeDriftWould) {
  ExecutorOptions o = Options();
  const auto [identified, at] = FirstReplanOnAHeavierPlant(o);
  ASSERT_TRUE(identified.vehicle);
  core::Vehicle truth = ModelA();
  truth.mass.I3 *= 1.1;
  EXPECT_NEAR(ShoulderInertia(identified.vehicle->vehicle) / ShoulderInertia(truth), 1.0, 1e-3)
      << identified.vehicle->Describe();
  EXPECT_LE(identified.vehicle->max_relative_std, o.identification_max_relative_std);
  // Without identification the re-plan waits for the drift, later, and is for the model.
  o.identification = false;
  const auto [drifted, drift_at] = FirstReplanOnAHeavierPlant(o);
  EXPECT_FALSE(drifted.vehicle);
  EXPECT_LT(at, drift_at);
}

// An estimate within identification_min_relative_change (0.5 %) of the model is the model:
// a plant 0.2 % heavier is corrected by the drift and settle checks, never by re-plans for the
// "identified" vehicle (a bias that small is within the estimate's systematic errors).
TEST(Executor, AnEstimateWithinTheMinimumChangeIsTheModel) {
  Executor ex({{"sc-a", ModelA()}}, Options());
  FakePlant plant;
  plant.vehicle.mass.I3 *= 1.002;
  double wall = 0.0;
  ex.OnTelemetry(plant.Step(0.01), wall);
  Fly(ex, plant, ex.OnSchedule(BangBangA(9, kPi / 2), wall).commands.at(0));
  Outputs first;  // the first re-plan asked for (the miss a 0.2 % error leaves needs one)
  for (int i = 0; i < 1500 && first.replans.empty(); ++i) first = ex.OnTelemetry(plant.Step(0.01), wall += 0.01);
  ASSERT_EQ(first.replans.size(), 1u);
  EXPECT_FALSE(first.replans[0].vehicle) << "re-planned for " << first.replans[0].vehicle->Describe();
  EXPECT_EQ(first.statuses.at(0).reason.find("identified"), std::string::npos) << first.statuses.at(0).reason;
}

// The exact model flown, telemetry with noise of 1e-4 rad on each angle and 1e-3 rad/time on
// each rate. Returns the final status (nullopt if none within 10 time units).
std::optional<StatusUpdate> FlyNoisy(const ExecutorOptions& o, unsigned seed) {
  Executor ex({{"sc-a", ModelA()}}, o);
  FakePlant plant;
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  auto noisy = [&](TelemetrySample t) {
    t.state(0) += 1e-4 * n(rng);
    t.state(1) += 1e-3 * n(rng);
    return t;  // model A: the elbow is locked, published as simulated
  };
  double wall = 0.0;
  ex.OnTelemetry(noisy(plant.Step(0.01)), wall);
  Fly(ex, plant, ex.OnSchedule(BangBangA(7, kPi / 2), wall).commands.at(0));
  for (int i = 0; i < 1000; ++i) {
    const Outputs out = ex.OnTelemetry(noisy(plant.Step(0.01)), wall += 0.01);
    if (!out.replans.empty()) return out.statuses.at(0);  // a re-plan on noise alone
    for (const auto& st : out.statuses) {
      if (st.state != RequestState::kExecuting) return st;
    }
  }
  return std::nullopt;
}

TEST(Executor, NoisyTelemetryCompletesWithoutAReplanWhenTheNoiseIsKnown) {
  ExecutorOptions o = Options();
  o.telemetry_angle_noise_std_rad = 1e-4;
  o.telemetry_rate_noise_std = 1e-3;
  for (unsigned seed = 1; seed <= 10; ++seed) {
    const auto final_status = FlyNoisy(o, seed);
    ASSERT_TRUE(final_status) << seed;
    EXPECT_EQ(final_status->state, RequestState::kCompleted) << seed << ": " << final_status->reason;
    EXPECT_EQ(final_status->replan_count, 0u) << seed << ": " << final_status->reason;
    // Within the raised tolerance, 3 sqrt(2) sigma of the angle noise.
    EXPECT_LE(std::abs(final_status->pointing_error_rad), 3 * std::sqrt(2.0) * 1e-4) << seed;
  }
  // Told nothing of the noise, the executor takes it for misses: 7 of these 10 runs re-plan
  // or do not complete.
  int replanned = 0;
  for (unsigned seed = 1; seed <= 10; ++seed) {
    const auto final_status = FlyNoisy(Options(), seed);
    if (!final_status || final_status->state != RequestState::kCompleted) ++replanned;
  }
  EXPECT_GE(replanned, 5) << replanned;
}

TEST(Executor, ReplanFromMeasuredStateIsExecutedAtItsStartTime) {
  Executor ex({{"sc-a", ModelA()}}, Options());
  FakePlant plant;
  plant.vehicle.mass.I3 *= 1.05;
  double wall = 0.0;
  ex.OnTelemetry(plant.Step(0.01), wall);
  Fly(ex, plant, ex.OnSchedule(BangBangA(1, kPi / 2), wall).commands.at(0));
  std::vector<ReplanRequest> replans;
  while (replans.empty() && plant.t < 5) replans = ex.OnTelemetry(plant.Step(0.01), wall += 0.01).replans;
  ASSERT_FALSE(replans.empty());
  Schedule replan = BangBangA(replans[0].request_id, kPi / 2);
  replan.plan_start_sim_time = plant.t + 0.1;
  replan.initial_state = core::Propagate(plant.vehicle, plant.x, plant.t, plant.t + 0.1, plant.segments, 1e-4);
  Outputs out = ex.OnSchedule(replan, wall);
  ASSERT_EQ(out.commands.size(), 1u);
  EXPECT_NEAR(out.commands[0].segments.front().start_time, plant.t + 0.1, 1e-15);
  EXPECT_EQ(out.statuses.at(0).replan_count, 1u);
  EXPECT_NE(out.statuses[0].reason.find("re-plan 1"), std::string::npos);
}

TEST(Executor, ScheduleWaitingForFirstTelemetryStartsWhenItArrives) {
  ExecutorOptions o = Options();
  o.first_telemetry_timeout_s = 0.2;
  Executor ex({{"sc-a", ModelA()}}, o);
  EXPECT_TRUE(ex.OnSchedule(BangBangA(4, 1.0), 0.0).commands.empty());
  FakePlant plant;
  Outputs started = ex.OnTelemetry(plant.Step(0.01), 0.5);
  ASSERT_EQ(started.commands.size(), 1u);
  EXPECT_NEAR(started.commands[0].segments.front().start_time, 0.01 + 0.05, 1e-15);
  // Started: the first-telemetry deadline (0.2 s after the schedule) no longer applies, and
  // the telemetry is 20 ms old, within its 30 ms limit.
  EXPECT_TRUE(ex.Tick(0.52).statuses.empty());
}

TEST(Executor, FailedReplansAreRetriedWithinTheBudget) {
  ExecutorOptions o = Options();
  o.max_replans = 2;
  Executor ex({{"sc-a", ModelA()}}, o);
  FakePlant plant;
  plant.vehicle.mass.I3 *= 1.05;
  double wall = 0.0;
  ex.OnTelemetry(plant.Step(0.01), wall);
  Fly(ex, plant, ex.OnSchedule(BangBangA(1, kPi / 2), wall).commands.at(0));
  std::vector<ReplanRequest> replans;
  while (replans.empty() && plant.t < 5) replans = ex.OnTelemetry(plant.Step(0.01), wall += 0.01).replans;
  ASSERT_EQ(replans.size(), 1u);
  using lifecycle::State;
  Outputs retry =
      ex.OnPlannerStatus(Planner(replans[0].request_id, State::kPlanFailed, 0, "not_converged: no extremal"), wall);
  ASSERT_EQ(retry.replans.size(), 1u);
  EXPECT_NE(retry.replans[0].request_id, replans[0].request_id);
  EXPECT_NE(retry.statuses.at(0).reason.find("re-plan 1 failed: not_converged"), std::string::npos);
  // The old failure reported again (schedule and status both say so) changes nothing.
  EXPECT_TRUE(ex.OnPlannerStatus(Planner(replans[0].request_id, State::kPlanFailed, 0, "again"), wall).statuses.empty());
  Outputs last = ex.OnPlannerStatus(Planner(retry.replans[0].request_id, State::kPlanFailed, 0, "not_converged"), wall);
  ASSERT_EQ(last.statuses.size(), 1u);
  EXPECT_EQ(last.statuses[0].state, RequestState::kAborted);
  EXPECT_NE(last.statuses[0].reason.find("re-plan limit reached (2)"), std::string::npos) << last.statuses[0].reason;
}

// Telemetry lost mid-manoeuvre: by default nothing is commanded (a hold sent over a link that
// may be down would arrive late and stop the torque mid-manoeuvre, leaving the vehicle coasting);
// the plant runs the segments it has to their end. With abort_action zero_torque, a hold.
TEST(Executor, TelemetryLossAbortsAndLeavesThePlantItsSegments) {
  // kBrake does not brake on a telemetry loss (the planner could not plan from the current
  // state): it does what kFinishSegments does.
  for (const auto action : {ExecutorOptions::AbortAction::kFinishSegments, ExecutorOptions::AbortAction::kZeroTorque,
                            ExecutorOptions::AbortAction::kBrake}) {
    ExecutorOptions o = Options();
    o.abort_action = action;
    Executor ex({{"sc-a", ModelA()}}, o);
    ex.SetPlantPresent(false);  // the plant's DDS lease expired: it is gone
    FakePlant plant;
    ex.OnTelemetry(plant.Step(0.01), 0.0);
    const Outputs started = ex.OnSchedule(BangBangA(3, 1.0), 0.0);
    ASSERT_EQ(started.commands.size(), 1u);
    const Command& sent = started.commands[0];
    ex.OnTelemetry(plant.Step(0.01), 0.01);
    EXPECT_TRUE(ex.Tick(0.035).statuses.empty());  // 25 ms silent: within the 30 ms limit
    Outputs out = ex.Tick(0.045);
    ASSERT_EQ(out.statuses.size(), 1u);
    EXPECT_EQ(out.statuses[0].state, RequestState::kAborted);
    const std::string& reason = out.statuses[0].reason;
    EXPECT_NE(reason.find("telemetry lost"), std::string::npos) << reason;
    EXPECT_TRUE(out.replans.empty());
    if (action != ExecutorOptions::AbortAction::kZeroTorque) {
      EXPECT_TRUE(out.commands.empty());
      const std::string expected = "the plant finishes the " + std::to_string(sent.segments.size()) +
                                   " time-tagged segments of command " + std::to_string(sent.command_id);
      EXPECT_NE(reason.find(expected), std::string::npos) << reason;
    } else {
      ASSERT_EQ(out.commands.size(), 1u);
      EXPECT_TRUE(out.commands[0].hold);
      EXPECT_GT(out.commands[0].command_id, sent.command_id);
      EXPECT_NE(reason.find("zero torque commanded"), std::string::npos) << reason;
    }
    EXPECT_TRUE(ex.Tick(1.0).statuses.empty());  // reported once
  }
}

// A silence while the plant is still on the bus (a slow plant host, a lossy link) is waited
// out up to telemetry_lost_timeout_s: the plant runs its time-tagged segments meanwhile; the
// manoeuvre goes on when the samples come back. A longer silence aborts, saying which it was.
TEST(Executor, ASilenceWhileThePlantIsOnTheBusIsWaitedOutUpToTheLongerLimit) {
  Executor ex({{"sc-a", ModelA()}}, Options());  // limits: 30 ms without a plant, 0.5 s with one
  FakePlant plant;
  ex.OnTelemetry(plant.Step(0.01), 0.0);
  const Outputs started = ex.OnSchedule(BangBangA(1, 1.0), 0.0);
  Fly(ex, plant, started.commands.at(0));
  ex.OnTelemetry(plant.Step(0.01), 0.01);
  EXPECT_TRUE(ex.Tick(0.3).statuses.empty());  // 0.29 s silent, the plant on the bus
  for (int i = 0; i < 30; ++i) plant.Step(0.01);  // samples lost on the way
  EXPECT_TRUE(ex.OnTelemetry(plant.Step(0.01), 0.31).statuses.empty());
  EXPECT_TRUE(ex.IsExecuting("sc-a"));
  EXPECT_TRUE(ex.Tick(0.8).statuses.empty());   // 0.49 s
  const Outputs lost = ex.Tick(0.82);           // 0.51 s
  ASSERT_EQ(lost.statuses.size(), 1u);
  EXPECT_EQ(lost.statuses[0].state, RequestState::kAborted);
  EXPECT_NE(lost.statuses[0].reason.find("while the plant is on the bus"), std::string::npos) << lost.statuses[0].reason;
  // Without a plant on the bus the short limit applies.
  Executor gone({{"sc-a", ModelA()}}, Options());
  FakePlant plant2;
  gone.OnTelemetry(plant2.Step(0.01), 0.0);
  gone.OnSchedule(BangBangA(2, 1.0), 0.0);
  gone.SetPlantPresent(false);
  const Outputs at_once = gone.Tick(0.04);
  ASSERT_EQ(at_once.statuses.size(), 1u);
  EXPECT_NE(at_once.statuses[0].reason.find("no plant on the bus"), std::string::npos) << at_once.statuses[0].reason;
}

// A command on its way (or refused as late) has not moved the vehicle: a vehicle still at rest
// past the command's start is not a drift from it until the plant has accepted the command.
TEST(Executor, OnlyACommandThePlantAcceptedIsCheckedForDrift) {
  Executor ex({{"sc-a", ModelA()}}, Options());
  FakePlant plant;  // never applies the command
  ex.OnTelemetry(plant.Step(0.01), 0.0);
  const Command sent = ex.OnSchedule(BangBangA(1, 1.0), 0.0).commands.at(0);
  double wall = 0.0;
  for (int i = 0; i < 20; ++i) EXPECT_TRUE(ex.OnTelemetry(plant.Step(0.01), wall += 0.01).replans.empty());
  ex.OnPlantAcceptance("sc-a", sent.command_id, plant.t);  // accepted, but the vehicle did not move
  std::vector<ReplanRequest> replans;
  for (int i = 0; i < 20 && replans.empty(); ++i) replans = ex.OnTelemetry(plant.Step(0.01), wall += 0.01).replans;
  EXPECT_EQ(replans.size(), 1u) << "a confirmed command's drift must be seen";
}

TEST(Executor, LeadEstimatorTakesTheLargestRecentUseTimesTheFactorWithinItsBounds) {
  LeadEstimator lead(0.2, 5.0);
  EXPECT_DOUBLE_EQ(lead.Lead(), 0.2);  // nothing measured: the floor
  lead.Observe(0.05);
  EXPECT_DOUBLE_EQ(lead.Lead(), 0.2);  // 1.5 x 0.05 is below the floor
  lead.Observe(0.4);
  EXPECT_DOUBLE_EQ(lead.Lead(), 1.5 * 0.4);
  lead.Observe(std::nan(""));
  lead.Observe(-1.0);
  EXPECT_EQ(lead.size(), 2u);  // not finite or negative: ignored
  lead.Observe(100.0);
  EXPECT_DOUBLE_EQ(lead.Lead(), 5.0);  // the ceiling
  for (int i = 0; i < LeadEstimator::kWindow; ++i) lead.Observe(0.25);
  EXPECT_DOUBLE_EQ(lead.Lead(), 1.5 * 0.25);  // the spike has left the window
}

// The lead of a plan from rest follows what the plant reports: a command received 0.3 after
// the telemetry it was made from makes the next start 1.5 x 0.3 after the latest telemetry.
TEST(Executor, StartLeadFollowsThePlantsReceiptTimes) {
  Executor ex({{"sc-a", ModelA()}}, Options());  // lead_time 0.05
  FakePlant plant;
  ex.OnTelemetry(plant.Step(0.01), 0.0);
  const Command first = ex.OnSchedule(BangBangA(1, 1.0), 0.0).commands.at(0);
  EXPECT_NEAR(first.segments.front().start_time, 0.01 + 0.05, 1e-12);
  ex.OnPlantAcceptance("sc-a", first.command_id, 0.01 + 0.3);
  EXPECT_NEAR(ex.StartLead(), 1.5 * 0.3, 1e-12);
  ex.OnPlannerStatus(Planner(2, lifecycle::State::kReceived, 2), 0.1);  // preempts request 1
  Schedule next = BangBangA(2, 1.0);
  next.admission_seq = 2;
  const Outputs second = ex.OnSchedule(next, 0.1);  // the fake plant did not move: still at rest
  ASSERT_EQ(second.commands.size(), 1u);
  EXPECT_NEAR(second.commands[0].segments.front().start_time, 0.01 + 1.5 * 0.3, 1e-12);
}

// A first command of a plan from rest that reached the plant after its start time: nothing of
// it was applied and the vehicle is still at rest where the plan begins, so the same plan is
// sent again with the larger lead the refusal measured (no hold, no re-plan).
TEST(Executor, ALateFirstCommandFromRestIsSentAgainWithTheMeasuredLead) {
  Executor ex({{"sc-a", ModelA()}}, Options());
  FakePlant plant;
  ex.OnTelemetry(plant.Step(0.01), 0.0);
  const Command sent = ex.OnSchedule(BangBangA(1, 1.0), 0.0).commands.at(0);
  for (int i = 0; i < 10; ++i) ex.OnTelemetry(plant.Step(0.01), 0.01 * i);  // at rest, t = 0.11
  // The plant got it at sim time 0.11, after its start (0.06): 0.10 after the telemetry it was
  // made from. (Meanwhile the rates "drifted" from the plan that never started: that re-plan is
  // dropped, not counted.)
  Outputs late = ex.OnPlantRefusal("sc-a", sent.command_id, "command 1 refused (start_in_past): ...", 0.1, true, 0.11);
  ASSERT_EQ(late.commands.size(), 1u);
  EXPECT_FALSE(late.commands[0].hold);
  EXPECT_TRUE(late.replans.empty());
  EXPECT_NEAR(late.commands[0].segments.front().start_time, 0.11 + 1.5 * 0.10, 1e-9);
  EXPECT_NEAR(late.commands[0].segments.back().end_time - late.commands[0].segments.front().start_time,
              sent.segments.back().end_time - sent.segments.front().start_time, 1e-12);  // the same plan
  ASSERT_EQ(late.statuses.size(), 1u);
  EXPECT_EQ(late.statuses[0].state, RequestState::kExecuting);
  EXPECT_EQ(late.statuses[0].replan_count, 1u);
  EXPECT_NE(late.statuses[0].reason.find("sent again"), std::string::npos) << late.statuses[0].reason;
  // Bounded: after max_replans such refusals the request is re-planned, then aborted.
  ExecutorOptions o = Options();
  o.max_replans = 1;
  Executor bounded({{"sc-a", ModelA()}}, o);
  bounded.OnTelemetry(plant.Step(0.01), 1.0);
  Command c = bounded.OnSchedule(BangBangA(2, 1.0), 1.0).commands.at(0);
  c = bounded.OnPlantRefusal("sc-a", c.command_id, "late", 1.1, true, plant.t + 1.0).commands.at(0);
  const Outputs end = bounded.OnPlantRefusal("sc-a", c.command_id, "late", 1.2, true, plant.t + 3.0);
  ASSERT_EQ(end.statuses.size(), 1u);
  EXPECT_EQ(end.statuses[0].state, RequestState::kAborted) << end.statuses[0].reason;
}

// Open loop after the abort: a plant that gets whatever the abort commands ends at rest on
// the target (with zero_torque it would coast at the shoulder's mid-manoeuvre rate).
TEST(Executor, AVehicleAbortedMidManoeuvreEndsAtRestOnTheTarget) {
  Executor ex({{"sc-a", ModelA()}}, Options());
  FakePlant plant;
  ex.OnTelemetry(plant.Step(0.01), 0.0);
  const Outputs started = ex.OnSchedule(BangBangA(4, 1.0), 0.0);
  ASSERT_EQ(started.commands.size(), 1u);
  Fly(ex, plant, started.commands[0]);
  for (int i = 0; i < 50; ++i) ex.OnTelemetry(plant.Step(0.01), 0.01);  // half a time unit in
  const Outputs aborted = ex.Tick(1.0);  // then telemetry is lost
  ASSERT_EQ(aborted.statuses.size(), 1u);
  EXPECT_EQ(aborted.statuses[0].state, RequestState::kAborted);
  for (const Command& c : aborted.commands) plant.Apply(c);
  TelemetrySample last;
  for (int i = 0; i < 400; ++i) last = plant.Step(0.01);
  EXPECT_NEAR(last.state(1), 0.0, 1e-3);
  EXPECT_NEAR(last.state(3), 0.0, 1e-3);
  EXPECT_LT(std::abs(core::PointingError(core::Target{1.0, 100.0}, last.state)), 1e-3);
}

TEST(Executor, PlantRefusalAndNoTelemetryAbortWithReasons) {
  Executor ex({{"sc-a", ModelA()}}, Options());
  // Without telemetry the schedule waits (the plant may not be discovered yet) ...
  Outputs none = ex.OnSchedule(BangBangA(1, 1.0), 0.0);
  ASSERT_EQ(none.statuses.size(), 1u);
  EXPECT_EQ(none.statuses[0].state, RequestState::kExecuting);
  EXPECT_TRUE(none.commands.empty());
  EXPECT_TRUE(ex.Tick(4.9).statuses.empty());
  // ... and is aborted when none arrives in time.
  Outputs late = ex.Tick(5.1);
  ASSERT_EQ(late.statuses.size(), 1u);
  EXPECT_EQ(late.statuses[0].state, RequestState::kAborted);
  EXPECT_NE(late.statuses[0].reason.find("no telemetry from vehicle sc-a within 5 s"), std::string::npos)
      << late.statuses[0].reason;
  FakePlant plant;
  ex.OnTelemetry(plant.Step(0.01), 0.0);
  Outputs out = ex.OnSchedule(BangBangA(2, 1.0), 0.0);
  const std::uint64_t command_id = out.commands.at(0).command_id;
  EXPECT_TRUE(ex.OnPlantRefusal("sc-a", command_id + 100, "other", 0.0).statuses.empty());
  Outputs refused = ex.OnPlantRefusal("sc-a", command_id, "u1 beyond limit", 0.0);
  ASSERT_EQ(refused.statuses.size(), 1u);
  EXPECT_EQ(refused.statuses[0].reason.rfind("plant refused command", 0), 0u);
  EXPECT_NE(refused.statuses[0].reason.find("u1 beyond limit"), std::string::npos);
}

// A re-plan's command that arrived late: the plant applied none of it and flies on under the
// command it replaced. The executor repeats those torques on the bus (the planner predicts a
// re-plan under the last command it saw), follows them again, and asks the re-plan again with
// the larger lead the refusal measured. No hold: the vehicle does not coast.
TEST(Executor, ALateReplanCommandLeavesTheVehicleOnItsPlanAndIsReplannedNotAborted) {
  Executor ex({{"sc-a", ModelA()}}, Options());
  FakePlant plant;
  plant.vehicle.mass.I3 *= 1.05;
  double wall = 0.0;
  ex.OnTelemetry(plant.Step(0.01), wall);
  const Command first = ex.OnSchedule(BangBangA(1, kPi / 2), wall).commands.at(0);
  Fly(ex, plant, first);
  std::vector<ReplanRequest> replans;
  while (replans.empty() && plant.t < 5) replans = ex.OnTelemetry(plant.Step(0.01), wall += 0.01).replans;
  ASSERT_FALSE(replans.empty());
  EXPECT_DOUBLE_EQ(replans[0].planning_lead_time, Options().replan_lead_time);
  const double asked_at = plant.t;
  Schedule replan = BangBangA(replans[0].request_id, kPi / 2);
  replan.plan_start_sim_time = plant.t + 0.3;
  replan.initial_state = core::Propagate(plant.vehicle, plant.x, plant.t, plant.t + 0.3, plant.segments, 1e-4);
  const Outputs continued = ex.OnSchedule(replan, wall);
  ASSERT_EQ(continued.commands.size(), 1u) << (continued.statuses.empty() ? "" : continued.statuses[0].reason);
  const Command sent = continued.commands[0];
  // The plant got it 0.9 after the telemetry the re-plan was asked from.
  Outputs late = ex.OnPlantRefusal("sc-a", sent.command_id, "command 2 refused (start_in_past): ...", wall, true,
                                   asked_at + 0.9);
  EXPECT_NEAR(ex.ReplanLead(), 1.5 * 0.9, 1e-9);
  ASSERT_EQ(late.replans.size(), 1u);
  EXPECT_NEAR(late.replans[0].planning_lead_time, 1.5 * 0.9, 1e-9);
  ASSERT_EQ(late.commands.size(), 1u);
  const Command& restore = late.commands[0];
  EXPECT_FALSE(restore.hold);
  // The first command's torques from a start lead after the latest telemetry on, to its end.
  ASSERT_FALSE(restore.segments.empty());
  EXPECT_NEAR(restore.segments.front().start_time, plant.t + Options().lead_time, 1e-12);
  EXPECT_DOUBLE_EQ(restore.segments.back().end_time, first.segments.back().end_time);
  for (const core::TorqueSegment& g : restore.segments) {
    const double mid = 0.5 * (g.start_time + g.end_time);
    for (const core::TorqueSegment& f : first.segments) {
      if (f.start_time <= mid && mid < f.end_time) {
        EXPECT_EQ(g.u1, f.u1) << "at sim time " << mid;
      }
    }
  }
  ASSERT_EQ(late.statuses.size(), 1u);
  EXPECT_EQ(late.statuses[0].state, RequestState::kExecuting);
  EXPECT_NE(late.statuses[0].reason.find("flying on under the command it replaced"), std::string::npos)
      << late.statuses[0].reason;
  EXPECT_TRUE(ex.IsExecuting("sc-a"));
  // The repeat refused as late too changes nothing (the plant flies those torques anyway).
  const Outputs again = ex.OnPlantRefusal("sc-a", restore.command_id, "late", wall, true, plant.t + 0.5);
  EXPECT_TRUE(again.commands.empty() && again.statuses.empty() && again.replans.empty());
  // A malformed command is still the end of the request.
  Executor ex2({{"sc-a", ModelA()}}, Options());
  FakePlant at_rest;
  ex2.OnTelemetry(at_rest.Step(0.01), 0.0);
  const Command bad = ex2.OnSchedule(BangBangA(2, 1.0), 0.0).commands.at(0);
  Outputs refused = ex2.OnPlantRefusal("sc-a", bad.command_id, "torque_beyond_limit", 0.1, false);
  ASSERT_EQ(refused.statuses.size(), 1u);
  EXPECT_EQ(refused.statuses[0].state, RequestState::kAborted);
}

TEST(Executor, NewRequestPreemptsTheRunningOne) {
  Executor ex({{"sc-a", ModelA()}}, Options());
  FakePlant plant;
  ex.OnTelemetry(plant.Step(0.01), 0.0);
  Schedule first = BangBangA(1, 1.0);
  first.admission_seq = 1;
  Fly(ex, plant, ex.OnSchedule(first, 0.0).commands.at(0));
  for (int i = 0; i < 50; ++i) ex.OnTelemetry(plant.Step(0.01), 0.01 * i);
  // The planner's acceptance of an older (or the same) admission changes nothing ...
  EXPECT_TRUE(ex.OnPlannerStatus(Planner(1, lifecycle::State::kReceived, 1), 0.5).statuses.empty());
  // ... a newer one preempts.
  Outputs pre = ex.OnPlannerStatus(Planner(2, lifecycle::State::kReceived, 2), 0.5);
  ASSERT_EQ(pre.statuses.size(), 1u);
  EXPECT_EQ(pre.statuses[0].request_id, 1u);
  EXPECT_EQ(pre.statuses[0].state, RequestState::kAborted);
  EXPECT_EQ(pre.statuses[0].reason, "preempted by request 2");
  EXPECT_TRUE(pre.commands.empty());  // old torques keep running until the new plan starts
  EXPECT_EQ(pre.statuses[0].superseded_by, 2u);
  Schedule next = BangBangA(2, 0.5);
  next.admission_seq = 2;
  next.plan_start_sim_time = plant.t + 0.1;
  next.initial_state = plant.x;
  Outputs started = ex.OnSchedule(next, 0.5);
  ASSERT_EQ(started.commands.size(), 1u);
  EXPECT_EQ(started.commands[0].request_id, 2u);
  // A late schedule of the preempted request is answered with its final state again, never flown.
  Outputs late = ex.OnSchedule(first, 0.6);
  EXPECT_TRUE(late.commands.empty());
  ASSERT_EQ(late.statuses.size(), 1u);
  EXPECT_EQ(late.statuses[0].state, RequestState::kAborted);
  EXPECT_EQ(late.statuses[0].reason, "preempted by request 2");
}

// The ordering bug of issue 7: a schedule solved later for an older request must never be
// flown once a newer request was admitted, whatever order the messages arrive in.
TEST(Executor, OlderScheduleArrivingAfterANewerAdmissionIsClosedNotFlown) {
  Executor ex({{"sc-a", ModelA()}}, Options());
  FakePlant plant;
  ex.OnTelemetry(plant.Step(0.01), 0.0);
  Schedule newer = BangBangA(20, 0.5);
  newer.admission_seq = 5;
  ASSERT_EQ(ex.OnSchedule(newer, 0.0).commands.size(), 1u);
  Schedule older = BangBangA(10, 1.0);
  older.admission_seq = 4;
  Outputs out = ex.OnSchedule(older, 0.1);
  EXPECT_TRUE(out.commands.empty());
  ASSERT_EQ(out.statuses.size(), 1u);
  EXPECT_EQ(out.statuses[0].request_id, 10u);
  EXPECT_EQ(out.statuses[0].state, RequestState::kAborted);
  EXPECT_EQ(out.statuses[0].superseded_by, 20u);
  EXPECT_EQ(ex.ExecutingRequest("sc-a"), 20u);
  // The same when only the newer acceptance was seen (its schedule still on the way).
  Executor ex2({{"sc-a", ModelA()}}, Options());
  ex2.OnTelemetry(plant.Step(0.01), 0.0);
  ex2.OnPlannerStatus(Planner(20, lifecycle::State::kReceived, 5), 0.0);
  Outputs out2 = ex2.OnSchedule(older, 0.0);
  EXPECT_TRUE(out2.commands.empty());
  EXPECT_FALSE(ex2.IsExecuting("sc-a"));
}

TEST(Executor, PlannedStatusWithoutScheduleTimesOutWithAReason) {
  Executor ex({{"sc-a", ModelA()}}, Options());
  EXPECT_TRUE(ex.OnPlannerStatus(Planner(3, lifecycle::State::kPlanned, 1), 0.0).statuses.empty());
  EXPECT_TRUE(ex.Tick(4.0).statuses.empty());
  Outputs out = ex.Tick(5.5);
  ASSERT_EQ(out.statuses.size(), 1u);
  EXPECT_EQ(out.statuses[0].state, RequestState::kAborted);
  EXPECT_NE(out.statuses[0].reason.find("schedule did not arrive"), std::string::npos);
  EXPECT_TRUE(ex.Tick(10.0).statuses.empty());  // once
}

// A stop of model A (one-axis inertia 2 at a straight elbow) moving at rate 1: full torque
// against the rate for t_f = 2, from `start` (sim time), from the state x0 the plan starts at.
Schedule StopA(std::uint64_t request_id, double start, const core::State& x0) {
  Schedule s;
  s.vehicle_id = "sc-a";
  s.request_id = request_id;
  s.optimal = true;
  s.manoeuvre = core::Manoeuvre::kStop;
  s.target = core::Target{0.0, std::numeric_limits<double>::infinity()};
  s.initial_state = x0;
  s.plan_start_sim_time = start;
  s.final_time = 2.0 * std::abs(x0(1));
  if (s.final_time > 0) s.segments = {{0.0, s.final_time, x0(1) > 0 ? -1.0 : 1.0, 0}};
  return s;
}

// Runs the executor against the plant until a final status (at most `steps` samples of 0.01).
std::optional<StatusUpdate> RunToFinal(Executor& ex, FakePlant& plant, double& wall, int steps = 600) {
  for (int i = 0; i < steps; ++i) {
    Outputs o = ex.OnTelemetry(plant.Step(0.01), wall += 0.01);
    for (const auto& c : o.commands) Fly(ex, plant, c);
    for (const auto& st : o.statuses) {
      if (st.state != RequestState::kExecuting) return st;
    }
  }
  return std::nullopt;
}

// A stop asks rest, not alignment: it completes pointing wherever it stopped.
TEST(Executor, AStopCompletesAtRestWhereverItPoints) {
  Executor ex({{"sc-a", ModelA()}}, Options());
  FakePlant plant;
  plant.x = core::State(0.3, 1.0, 0.0, 0.0);
  double wall = 0.0;
  ex.OnTelemetry(plant.Step(0.01), wall);
  const core::State x0 = core::Propagate(plant.vehicle, plant.x, plant.t, plant.t + 0.05, {});
  Outputs out = ex.OnSchedule(StopA(5, plant.t + 0.05, x0), wall);
  ASSERT_EQ(out.commands.size(), 1u);
  EXPECT_FALSE(out.commands[0].hold);
  Fly(ex, plant, out.commands[0]);
  const std::optional<StatusUpdate> final_status = RunToFinal(ex, plant, wall);
  ASSERT_TRUE(final_status);
  EXPECT_EQ(final_status->state, RequestState::kCompleted) << final_status->reason;
  EXPECT_EQ(final_status->reason.rfind("stopped: at rest", 0), 0u) << final_status->reason;
  EXPECT_LT(std::abs(plant.x(1)), 1e-6);
  EXPECT_GT(std::abs(core::PointingError(core::Target{0.0, 100.0}, plant.x)), 0.5);  // not aligned with anything
  EXPECT_NEAR(final_status->achieved_time, 2.0, 0.01 + 1e-9);
}

// A stop of a vehicle at rest (t_f = 0, no segments) is a hold, complete at the next sample.
TEST(Executor, AStopOfAVehicleAtRestIsAHoldThatCompletes) {
  Executor ex({{"sc-a", ModelA()}}, Options());
  FakePlant plant;
  plant.x = core::State(0.3, 0.0, 0.0, 0.0);
  double wall = 0.0;
  ex.OnTelemetry(plant.Step(0.01), wall);
  Outputs out = ex.OnSchedule(StopA(6, plant.t + 0.05, plant.x), wall);
  ASSERT_EQ(out.commands.size(), 1u);
  EXPECT_TRUE(out.commands[0].hold);
  Fly(ex, plant, out.commands[0]);
  const std::optional<StatusUpdate> final_status = RunToFinal(ex, plant, wall, 50);
  ASSERT_TRUE(final_status);
  EXPECT_EQ(final_status->state, RequestState::kCompleted) << final_status->reason;
}

// abort_action brake: a request aborted while the vehicle moves (here: the re-plan limit) asks
// the planner for the stop, as a re-plan of the aborted request; its schedule is flown under
// the aborted request's id and the vehicle ends at rest. A brake answered after a newer
// request took the vehicle is not flown.
TEST(Executor, AnAbortWhileMovingBrakesToRestWithThePlannersStop) {
  for (const bool newer_request_first : {false, true}) {
    ExecutorOptions o = Options();
    o.max_replans = 0;
    o.identification = false;  // the drift re-plan (over the limit) comes when it moves at speed
    ASSERT_EQ(o.abort_action, ExecutorOptions::AbortAction::kBrake);  // the default
    Executor ex({{"sc-a", ModelA()}}, o);
    FakePlant plant;
    plant.vehicle.mass.I3 *= 1.1;  // drifts: the first re-plan is over the limit
    double wall = 0.0;
    ex.OnTelemetry(plant.Step(0.01), wall);
    Schedule first = BangBangA(1, kPi / 2);
    first.admission_seq = 1;
    Fly(ex, plant, ex.OnSchedule(first, wall).commands.at(0));
    Outputs aborted;
    for (int i = 0; i < 300 && aborted.statuses.empty(); ++i) aborted = ex.OnTelemetry(plant.Step(0.01), wall += 0.01);
    ASSERT_EQ(aborted.statuses.size(), 1u);
    EXPECT_EQ(aborted.statuses[0].state, RequestState::kAborted);
    EXPECT_NE(aborted.statuses[0].reason.find("re-plan limit reached (0)"), std::string::npos);
    EXPECT_NE(aborted.statuses[0].reason.find("braking to rest"), std::string::npos) << aborted.statuses[0].reason;
    ASSERT_EQ(aborted.replans.size(), 1u);
    const ReplanRequest& brake = aborted.replans[0];
    EXPECT_EQ(brake.manoeuvre, core::Manoeuvre::kStop);
    EXPECT_EQ(brake.replaces_request_id, 1u);
    EXPECT_TRUE(Executor::IsReplanId(brake.request_id));
    ASSERT_GT(std::abs(plant.x(1)), 0.1) << "not moving";
    if (newer_request_first) {
      Schedule next = BangBangA(2, 0.3);
      next.admission_seq = 2;
      next.initial_state = plant.x;  // not at rest: asks a re-plan, takes the vehicle
      ex.OnSchedule(next, wall);
    }
    // The planner's stop from the state a lead ahead, on the true (heavier) vehicle.
    const double start = plant.t + 0.05;
    const core::State x0 = core::Propagate(plant.vehicle, plant.x, plant.t, start, plant.segments, 1e-4);
    Schedule stop = StopA(brake.request_id, start, x0);
    stop.final_time *= ShoulderInertia(plant.vehicle) / 2.0;  // I |x2| / T1 with the true inertia
    stop.segments.back().end_time = stop.final_time;
    const Outputs flown = ex.OnSchedule(stop, wall);
    if (newer_request_first) {
      EXPECT_TRUE(flown.commands.empty());
      continue;
    }
    ASSERT_EQ(flown.commands.size(), 1u);
    EXPECT_EQ(flown.commands[0].request_id, brake.request_id);  // not the finished request's
    EXPECT_NEAR(flown.commands[0].segments.front().start_time, start, 1e-12);
    EXPECT_TRUE(flown.statuses.empty());  // the brake has no lifecycle of its own
    plant.Take(flown.commands[0]);
    while (plant.t < start + stop.final_time + 0.05) ex.OnTelemetry(plant.Step(0.01), wall += 0.01);
    EXPECT_LT(std::abs(plant.x(1)), 1e-6);
    // The same schedule again (durable topic) is not flown twice.
    EXPECT_TRUE(ex.OnSchedule(stop, wall).commands.empty());
  }
}

// A request that preempts a moving vehicle takes over a lead after its command is accepted:
// until its first segment the plant flies the previous request's torques, which this
// execution's identifier does not know. Those samples must not be identified from (CI saw a
// healthy elbow read "-9.57 of the torque commanded" and the request aborted as a stuck joint).
TEST(Executor, APreemptingRequestIdentifiesOnlyFromItsOwnTorques) {
  core::Vehicle c;
  c.model = core::Model::C;
  Executor ex({{"sc-a", c}}, Options());
  FakePlant plant;
  plant.vehicle = c;
  double wall = 0.0;
  ex.OnTelemetry(plant.Step(0.01), wall);
  // Request 1: both joints driven (its pointing does not matter here).
  Schedule first;
  first.vehicle_id = "sc-a";
  first.request_id = 1;
  first.admission_seq = 1;
  first.optimal = true;
  first.target = core::Target{1.0, 100.0};
  first.final_time = 3.0;
  first.segments = {{0.0, 1.5, 1, 1}, {1.5, 3.0, -1, -1}};
  Fly(ex, plant, ex.OnSchedule(first, wall).commands.at(0));
  for (int i = 0; i < 100; ++i) ex.OnTelemetry(plant.Step(0.01), wall += 0.01);  // at speed
  ASSERT_GT(std::abs(plant.x(1)) + std::abs(plant.x(3)), 0.5);
  // Request 2 from the state 0.3 ahead (a stop with both torques against the motion), while
  // the plant flies request 1's torques until then.
  const double start = plant.t + 0.3;
  const core::State x0 = core::Propagate(plant.vehicle, plant.x, plant.t, start, plant.segments, 1e-4);
  Schedule stop;
  stop.vehicle_id = "sc-a";
  stop.request_id = 2;
  stop.admission_seq = 2;
  stop.optimal = true;
  stop.manoeuvre = core::Manoeuvre::kStop;
  stop.target = core::Target{0.0, std::numeric_limits<double>::infinity()};
  stop.initial_state = x0;
  stop.plan_start_sim_time = start;
  stop.final_time = 0.6;
  stop.segments = {{0.0, 0.6, -1, -1}};
  const Outputs started = ex.OnSchedule(stop, wall);
  ASSERT_EQ(started.commands.size(), 1u);
  plant.Take(started.commands[0]);
  ex.OnPlantAcceptance("sc-a", started.commands[0].command_id, plant.t);
  for (int i = 0; i < 80; ++i) {  // the lead and the stop's first half
    const Outputs out = ex.OnTelemetry(plant.Step(0.01), wall += 0.01);
    for (const auto& st : out.statuses) {
      EXPECT_EQ(st.state, RequestState::kExecuting) << st.reason;
      EXPECT_EQ(st.reason.find("does not respond"), std::string::npos) << st.reason;
    }
    for (const ReplanRequest& r : out.replans) {
      EXPECT_FALSE(r.vehicle) << "identified from the previous request's torques: " << r.vehicle->Describe();
    }
  }
}

// A restarted executor adopts a stop in flight as a stop (journaled): it completes at rest.
TEST(Executor, ARestartedExecutorAdoptsAStopAsAStop) {
  journal::MemoryJournal journal;
  FakePlant plant;
  plant.x = core::State(0.3, -1.0, 0.0, 0.0);
  double wall = 0.0;
  {
    Executor ex({{"sc-a", ModelA()}}, Options(), &journal);
    ex.Recover(0.0);
    ex.OnTelemetry(plant.Step(0.01), wall);
    const core::State x0 = core::Propagate(plant.vehicle, plant.x, plant.t, plant.t + 0.05, {});
    Schedule stop = StopA(8, plant.t + 0.05, x0);
    stop.admission_seq = 1;
    Fly(ex, plant, ex.OnSchedule(stop, wall).commands.at(0));
    for (int i = 0; i < 50; ++i) ex.OnTelemetry(plant.Step(0.01), wall += 0.01);
    journal.Crash();
  }
  Executor again({{"sc-a", ModelA()}}, Options(), &journal);
  again.Recover(wall);
  ASSERT_EQ(again.ExecutingRequest("sc-a"), 8u);
  const std::optional<StatusUpdate> final_status = RunToFinal(again, plant, wall);
  ASSERT_TRUE(final_status);
  EXPECT_EQ(final_status->state, RequestState::kCompleted) << final_status->reason;
  EXPECT_EQ(final_status->replan_count, 0u) << final_status->reason;
  EXPECT_LT(std::abs(plant.x(1)), 1e-6);
}

TEST(Executor, RestartAdoptsTheManoeuvreInFlightAndRemembersFinishedRequests) {
  journal::MemoryJournal journal;
  FakePlant plant;
  Command command;
  {
    Executor ex({{"sc-a", ModelA()}}, Options(), &journal);
    ex.Recover(0.0);
    ex.OnTelemetry(plant.Step(0.01), 0.0);
    Schedule done = BangBangA(1, 0.2);
    done.admission_seq = 1;
    Fly(ex, plant, ex.OnSchedule(done, 0.0).commands.at(0));
    double wall = 0.0;
    Outputs out;
    while (out.statuses.empty() && plant.t < 5) out = ex.OnTelemetry(plant.Step(0.01), wall += 0.01);
    ASSERT_EQ(out.statuses.at(0).state, RequestState::kCompleted);
    Schedule flying = BangBangA(2, kPi / 2);  // a quarter turn from where it stopped
    flying.admission_seq = 2;
    flying.initial_state = plant.x;
    flying.target = core::Target{plant.x(0) + kPi / 2, 100.0};
    command = ex.OnSchedule(flying, wall).commands.at(0);
    Fly(ex, plant, command);
    for (int i = 0; i < 30; ++i) ex.OnTelemetry(plant.Step(0.01), wall += 0.01);
    journal.Crash();  // SIGKILL: what was synced survives
  }
  Executor again({{"sc-a", ModelA()}}, Options(), &journal);
  Outputs recovered = again.Recover(10.0);
  EXPECT_EQ(again.ExecutingRequest("sc-a"), 2u);
  bool republished = false;
  for (const auto& s : recovered.statuses) republished |= s.request_id == 1 && s.state == RequestState::kCompleted;
  EXPECT_TRUE(republished);
  // The durable schedule of the finished request replayed to the new executor: not flown again.
  Schedule done = BangBangA(1, 0.2);
  done.admission_seq = 1;
  EXPECT_TRUE(again.OnSchedule(done, 10.0).commands.empty());
  // The adopted manoeuvre completes, with no second command.
  Outputs out;
  double wall = 10.0;
  while (plant.t < 10) {
    out = again.OnTelemetry(plant.Step(0.01), wall += 0.01);
    ASSERT_TRUE(out.commands.empty());
    if (!out.statuses.empty()) break;
  }
  ASSERT_EQ(out.statuses.size(), 1u);
  EXPECT_EQ(out.statuses[0].request_id, 2u);
  EXPECT_EQ(out.statuses[0].state, RequestState::kCompleted) << out.statuses[0].reason;
  // Command ids continue above those sent before the crash.
  FakePlant p2;
  again.OnTelemetry(p2.Step(0.01), wall);
  Schedule third = BangBangA(3, 0.3);
  third.admission_seq = 3;
  Outputs started = again.OnSchedule(third, wall);
  ASSERT_EQ(started.commands.size(), 1u);
  EXPECT_GT(started.commands[0].command_id, command.command_id);
}

// A restarted executor may take longer than the telemetry-loss limits to discover the plant:
// an adopted manoeuvre waits first_telemetry_timeout_s for its first sample, not 0.125 s.
TEST(Executor, AnAdoptedManoeuvreWaitsForItsFirstSampleAsLongAsANewOne) {
  journal::MemoryJournal journal;
  FakePlant plant;
  {
    Executor ex({{"sc-a", ModelA()}}, Options(), &journal);
    ex.Recover(0.0);
    ex.OnTelemetry(plant.Step(0.01), 0.0);
    Schedule s = BangBangA(1, kPi / 2);
    s.admission_seq = 1;
    Fly(ex, plant, ex.OnSchedule(s, 0.0).commands.at(0));
    ex.OnTelemetry(plant.Step(0.01), 0.01);
    journal.Crash();
  }
  Executor again({{"sc-a", ModelA()}}, Options(), &journal);
  again.Recover(10.0);
  ASSERT_EQ(again.ExecutingRequest("sc-a"), 1u);
  again.SetPlantPresent(false);  // not discovered yet
  EXPECT_TRUE(again.Tick(10.0 + Options().telemetry_lost_timeout_s + 0.1).statuses.empty());
  EXPECT_EQ(again.ExecutingRequest("sc-a"), 1u);
  const Outputs out = again.Tick(10.0 + Options().first_telemetry_timeout_s + 0.1);
  ASSERT_EQ(out.statuses.size(), 1u);
  EXPECT_EQ(out.statuses[0].state, RequestState::kAborted);
  EXPECT_NE(out.statuses[0].reason.find("of adopting its manoeuvre after a restart"), std::string::npos)
      << out.statuses[0].reason;
}

TEST(Executor, FinishedRecordsAreBounded) {
  ExecutorOptions o = Options();
  o.records_per_vehicle = 16;
  Executor ex({{"sc-a", ModelA()}}, o);
  FakePlant plant;
  ex.OnTelemetry(plant.Step(0.01), 0.0);
  for (std::uint64_t id = 1; id <= 200; ++id) {
    ex.OnPlannerStatus(Planner(id, lifecycle::State::kReceived, id), 0.0);
    Schedule s = BangBangA(id, 0.5);
    s.admission_seq = id;
    ex.OnSchedule(s, 0.0);
  }
  EXPECT_LE(ex.RecordCount(), 16u);
}

TEST(Executor, RejectsInvalidOptionsNamingTheField) {
  ExecutorOptions o;
  o.telemetry_timeout_s = 0;
  std::string error;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_EQ(error, "telemetry_timeout_s must be > 0");
  EXPECT_THROW(Executor({}, o), std::invalid_argument);
}

}  // namespace
}  // namespace retarget::executor
