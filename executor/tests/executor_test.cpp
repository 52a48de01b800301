// Executor algorithm against a fake plant (the core's propagation, possibly with a wrong
// inertia): nominal completion, drift re-plans, lost telemetry, refusals, preemption.
#include "retarget/executor/executor.hpp"

#include <gtest/gtest.h>

#include <cmath>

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
  TelemetrySample Step(double dt) {
    x = core::Propagate(vehicle, x, t, t + dt, segments, 1e-4);
    t += dt;
    return TelemetrySample{"sc-a", t, x};
  }
};

ExecutorOptions Options() {
  ExecutorOptions o;
  o.lead_time = 0.05;
  o.telemetry_timeout_s = 0.03;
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
  plant.Apply(out.commands[0]);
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
  EXPECT_NEAR(final_status->achieved_time, s.final_time, 1e-12);
  EXPECT_LT(std::abs(final_status->pointing_error_rad), 1e-9);
  EXPECT_FALSE(ex.IsExecuting("sc-a"));
  // The same schedule delivered again (durable topic, planner restart) is not executed twice.
  EXPECT_TRUE(ex.OnSchedule(s, wall).commands.empty());
}

TEST(Executor, ModelMismatchTriggersBoundedReplansThenAborts) {
  ExecutorOptions o = Options();
  o.max_replans = 2;
  Executor ex({{"sc-a", ModelA()}}, o);
  FakePlant plant;
  plant.vehicle.mass.I3 *= 1.05;  // the real vehicle is heavier than the planner thinks
  double wall = 0.0;
  ex.OnTelemetry(plant.Step(0.01), wall);
  Outputs out = ex.OnSchedule(BangBangA(1, kPi / 2), wall);
  plant.Apply(out.commands.at(0));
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
  ASSERT_EQ(aborted.commands.size(), 1u);
  EXPECT_TRUE(aborted.commands[0].hold);  // zero torque on abort
}

TEST(Executor, ReplanFromMeasuredStateIsExecutedAtItsStartTime) {
  Executor ex({{"sc-a", ModelA()}}, Options());
  FakePlant plant;
  plant.vehicle.mass.I3 *= 1.05;
  double wall = 0.0;
  ex.OnTelemetry(plant.Step(0.01), wall);
  plant.Apply(ex.OnSchedule(BangBangA(1, kPi / 2), wall).commands.at(0));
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
  plant.Apply(ex.OnSchedule(BangBangA(1, kPi / 2), wall).commands.at(0));
  std::vector<ReplanRequest> replans;
  while (replans.empty() && plant.t < 5) replans = ex.OnTelemetry(plant.Step(0.01), wall += 0.01).replans;
  ASSERT_EQ(replans.size(), 1u);
  Outputs retry = ex.OnPlannerFailure("sc-a", replans[0].request_id, "not_converged: no extremal", wall);
  ASSERT_EQ(retry.replans.size(), 1u);
  EXPECT_NE(retry.replans[0].request_id, replans[0].request_id);
  EXPECT_NE(retry.statuses.at(0).reason.find("re-plan 1 failed: not_converged"), std::string::npos);
  // The old failure reported again (schedule and status both say so) changes nothing.
  EXPECT_TRUE(ex.OnPlannerFailure("sc-a", replans[0].request_id, "again", wall).statuses.empty());
  Outputs last = ex.OnPlannerFailure("sc-a", retry.replans[0].request_id, "not_converged", wall);
  ASSERT_EQ(last.statuses.size(), 1u);
  EXPECT_EQ(last.statuses[0].state, RequestState::kAborted);
  EXPECT_NE(last.statuses[0].reason.find("re-plan limit reached (2)"), std::string::npos) << last.statuses[0].reason;
}

TEST(Executor, TelemetryLossAbortsWithHold) {
  Executor ex({{"sc-a", ModelA()}}, Options());
  FakePlant plant;
  ex.OnTelemetry(plant.Step(0.01), 0.0);
  ex.OnSchedule(BangBangA(3, 1.0), 0.0);
  ex.OnTelemetry(plant.Step(0.01), 0.01);
  EXPECT_TRUE(ex.Tick(0.035).statuses.empty());  // 25 ms silent: within the 30 ms limit
  Outputs out = ex.Tick(0.045);
  ASSERT_EQ(out.statuses.size(), 1u);
  EXPECT_EQ(out.statuses[0].state, RequestState::kAborted);
  EXPECT_NE(out.statuses[0].reason.find("telemetry lost"), std::string::npos);
  ASSERT_EQ(out.commands.size(), 1u);
  EXPECT_TRUE(out.commands[0].hold);
  EXPECT_TRUE(ex.Tick(1.0).statuses.empty());  // reported once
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

TEST(Executor, NewRequestPreemptsTheRunningOne) {
  Executor ex({{"sc-a", ModelA()}}, Options());
  FakePlant plant;
  ex.OnTelemetry(plant.Step(0.01), 0.0);
  plant.Apply(ex.OnSchedule(BangBangA(1, 1.0), 0.0).commands.at(0));
  for (int i = 0; i < 50; ++i) ex.OnTelemetry(plant.Step(0.01), 0.01 * i);
  Outputs pre = ex.OnOperatorRequest("sc-a", 2, 0.5);
  ASSERT_EQ(pre.statuses.size(), 1u);
  EXPECT_EQ(pre.statuses[0].request_id, 1u);
  EXPECT_EQ(pre.statuses[0].state, RequestState::kAborted);
  EXPECT_EQ(pre.statuses[0].reason, "preempted by request 2");
  EXPECT_TRUE(pre.commands.empty());  // old torques keep running until the new plan starts
  Schedule next = BangBangA(2, 0.5);
  next.plan_start_sim_time = plant.t + 0.1;
  next.initial_state = plant.x;
  Outputs started = ex.OnSchedule(next, 0.5);
  ASSERT_EQ(started.commands.size(), 1u);
  EXPECT_EQ(started.commands[0].request_id, 2u);
  // A late schedule of the preempted request is ignored.
  EXPECT_TRUE(ex.OnSchedule(BangBangA(1, 1.0), 0.6).commands.empty());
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
