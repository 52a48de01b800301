// The IDL bounds (bounds.hpp): reasons cut with a marker, and SampleProblem naming what is
// wrong with a received sample of each topic type. In-process, no DDS entities.
#include "retarget/dds/bounds.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace retarget::dds {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

bool Contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

TEST(Bounds, ReasonsFitUnchangedOrAreCutWithTheMarker) {
  EXPECT_EQ(BoundedReason("short"), "short");
  EXPECT_EQ(BoundedReason(std::string(kMaxReasonLength, 'a')), std::string(kMaxReasonLength, 'a'));
  const std::string cut = BoundedReason(std::string(15000, 'a'));
  EXPECT_EQ(cut.size(), kMaxReasonLength);
  EXPECT_EQ(cut.substr(cut.size() - kTruncationMarker.size()), kTruncationMarker);
  // A multi-byte character straddling the cut is dropped whole, never split.
  std::string utf8(kMaxReasonLength - kTruncationMarker.size() - 1, 'a');
  utf8 += "\xC3\xA9\xC3\xA9";  // "éé"
  utf8 += std::string(100, 'b');
  const std::string cut8 = BoundedReason(utf8);
  EXPECT_LE(cut8.size(), kMaxReasonLength);
  EXPECT_EQ(cut8.substr(0, cut8.size() - kTruncationMarker.size()).back(), 'a');
}

TEST(Bounds, AReasonAtItsBoundIsMarked) {
  msg::RetargetStatus s;
  s.vehicle_id("sc-c");
  s.reason(std::string(5000, 'x'));  // the generated fixed_string<1024> cuts it silently
  ASSERT_EQ(s.reason().size(), kMaxReasonLength);
  EXPECT_TRUE(ReasonNeedsMarker(s));
  MarkTruncated(s);
  EXPECT_FALSE(ReasonNeedsMarker(s));
  EXPECT_EQ(s.reason().size(), kMaxReasonLength);
  SetReason(s, "fine");
  EXPECT_FALSE(ReasonNeedsMarker(s));
}

TEST(Bounds, WriteBoundProblems) {
  msg::TorqueCommand c;
  c.vehicle_id("sc-c");
  c.segments(std::vector<msg::TorqueSegment>(kMaxSegments));
  EXPECT_EQ(WriteBoundProblem(c), "");
  c.segments(std::vector<msg::TorqueSegment>(kMaxSegments + 1));
  EXPECT_EQ(WriteBoundProblem(c), "65 segments, more than the IDL bound of 64");
  c.vehicle_id("");
  EXPECT_EQ(WriteBoundProblem(c), "vehicle id is empty");
}

msg::TorqueSegment Segment(double start, double end, double u1, double u2) {
  msg::TorqueSegment s;
  s.start_time(start);
  s.end_time(end);
  s.u1(u1);
  s.u2(u2);
  return s;
}

// A schedule SampleProblem accepts: optimal, one segment.
msg::TorqueSchedule OptimalSchedule() {
  msg::TorqueSchedule s;
  s.vehicle_id("sc-c");
  s.target_distance(10);
  s.final_time(1);
  s.segments({Segment(0, 1, 1, 1)});
  s.optimal(true);
  s.status(msg::PlanStatus::PLAN_OPTIMAL);
  return s;
}

TEST(Bounds, RequestProblems) {
  msg::RetargetRequest r;
  r.vehicle_id("sc-c");
  r.target_angle_rad(1.0);
  r.target_distance(kInf);
  EXPECT_EQ(SampleProblem(r), "");
  r.target_angle_rad(1e300);
  EXPECT_TRUE(Contains(SampleProblem(r), "too large to wrap")) << SampleProblem(r);
  r.target_angle_rad(kNaN);
  EXPECT_TRUE(Contains(SampleProblem(r), "not finite")) << SampleProblem(r);
  r.target_angle_rad(1.0);
  r.target_distance(0.5);
  EXPECT_TRUE(Contains(SampleProblem(r), "R must be > 1")) << SampleProblem(r);
  r.target_distance(10);
  r.initial_state(static_cast<msg::InitialState>(7));
  EXPECT_EQ(SampleProblem(r), "initial_state 7 is not a value of the enum");
  r.initial_state(msg::InitialState::FROM_CURRENT);
  r.vehicle_id("sc c");
  EXPECT_TRUE(Contains(SampleProblem(r), "vehicle id character 3 is not allowed")) << SampleProblem(r);
}

TEST(Bounds, AnIdentifiedVehicleMustBeOneThePlannerCanFly) {
  msg::RetargetRequest r;
  r.vehicle_id("sc-c");
  r.target_angle_rad(1.0);
  r.target_distance(kInf);
  msg::VehicleParameters v;
  v.inertias({-1.0, 0.0, kNaN, 0.0});  // not identified: ignored
  r.vehicle(v);
  EXPECT_EQ(SampleProblem(r), "");
  v.identified(true);
  v.inertias({0.25, 0.25, 1.0, 0.375});
  v.torque_limits({1.0, 1.1});
  r.vehicle(v);
  EXPECT_EQ(SampleProblem(r), "");
  v.inertias({0.25, 0.25, 1.0, 0.6});  // I2 I3 - I4^2 < 0: not positive definite
  r.vehicle(v);
  EXPECT_TRUE(Contains(SampleProblem(r), "vehicle: ")) << SampleProblem(r);
  v.inertias({0.25, 0.25, 1.0, 0.375});
  v.torque_limits({1.0, 0.0});
  r.vehicle(v);
  EXPECT_EQ(SampleProblem(r), "vehicle: a torque limit is not > 0");
  v.torque_limits({1.0, kNaN});
  r.vehicle(v);
  EXPECT_EQ(SampleProblem(r), "vehicle: a parameter is not finite");
  msg::RetargetStatus st;
  st.vehicle_id("sc-c");
  v.torque_limits({1.0, 1.0});
  v.relative_std(-1.0);
  st.identified_vehicle(v);
  EXPECT_EQ(SampleProblem(st), "identified_vehicle: relative_std is negative");
}

// A stop (`retarget stop`) has no target: none is checked; a pointing's still is.
TEST(Bounds, AStopRequestAndScheduleCarryNoTarget) {
  msg::RetargetRequest r;
  r.vehicle_id("sc-d");
  r.target_angle_rad(kNaN);
  r.manoeuvre(msg::Manoeuvre::MANOEUVRE_STOP);
  EXPECT_EQ(SampleProblem(r), "");
  r.manoeuvre(msg::Manoeuvre::MANOEUVRE_POINT);
  EXPECT_TRUE(Contains(SampleProblem(r), "not finite")) << SampleProblem(r);
  r.manoeuvre(static_cast<msg::Manoeuvre>(2));
  EXPECT_EQ(SampleProblem(r), "manoeuvre 2 is not a value of the enum");

  // A stop of a vehicle already at rest: optimal, t_f = 0, no segments.
  msg::TorqueSchedule s = OptimalSchedule();
  s.segments({});
  s.final_time(0.0);
  EXPECT_EQ(SampleProblem(s), "an optimal schedule has no segments");
  s.manoeuvre(msg::Manoeuvre::MANOEUVRE_STOP);
  EXPECT_EQ(SampleProblem(s), "");
  s.final_time(0.5);  // a stop that takes time needs its torques
  EXPECT_EQ(SampleProblem(s), "an optimal schedule has no segments");
  s.manoeuvre(static_cast<msg::Manoeuvre>(5));
  EXPECT_EQ(SampleProblem(s), "manoeuvre 5 is not a value of the enum");
  EXPECT_EQ(ToString(msg::Manoeuvre::MANOEUVRE_STOP), "stop");
}

TEST(Bounds, CommandAndScheduleProblems) {
  msg::TorqueCommand c;
  c.vehicle_id("sc-c");
  c.target_distance(10);
  EXPECT_EQ(SampleProblem(c), "neither segments nor hold");
  c.segments({Segment(0, 1, 1, -1), Segment(1, 2, -1, 1)});
  EXPECT_EQ(SampleProblem(c), "");
  c.segments({Segment(0, 1, 1.5, 0)});
  EXPECT_EQ(SampleProblem(c), "segment 0: |u1| and |u2| must be <= 1");
  c.segments({Segment(0, 1, 1, 0), Segment(0.5, 2, 1, 0)});
  EXPECT_EQ(SampleProblem(c), "segment 1: starts before the previous one ends");
  c.segments({Segment(1, 1, 1, 0)});
  EXPECT_EQ(SampleProblem(c), "segment 0: end_time must be after start_time");
  c.segments({Segment(0, kInf, 1, 0)});
  EXPECT_EQ(SampleProblem(c), "segment 0: a time or torque is not finite");
  c.segments(std::vector<msg::TorqueSegment>(kMaxSegments + 1, Segment(0, 1, 0, 0)));
  EXPECT_EQ(SampleProblem(c), "65 segments, more than the IDL bound of 64");

  msg::TorqueSchedule s = OptimalSchedule();
  EXPECT_EQ(SampleProblem(s), "");
  s.u2_switch_times(std::vector<double>(kMaxSwitchTimes + 1, 0.1));
  EXPECT_EQ(SampleProblem(s), "65 u2 switch times, more than the IDL bound of 64");
  s.u2_switch_times({kNaN});
  EXPECT_EQ(SampleProblem(s), "a switch time is not finite");
  s.u2_switch_times({});
  s.final_time(-1);
  EXPECT_EQ(SampleProblem(s), "final_time must be finite and >= 0");
}

TEST(Bounds, ATelemetryBatchIsCheckedAsAWholeThenSampleBySample) {
  msg::TelemetryBatch b;
  b.group_id("sc-a");
  b.samples(std::vector<msg::Telemetry>(kMaxTelemetryBatch));
  EXPECT_EQ(SampleProblem(b), "");  // the samples are the reader's to check, one by one
  b.samples(std::vector<msg::Telemetry>(kMaxTelemetryBatch + 1));
  EXPECT_EQ(SampleProblem(b), "65 telemetry samples in a batch, more than the IDL bound of 64");
  b.samples({});
  b.group_id("sc a");
  EXPECT_EQ(SampleProblem(b),
            "group id character 3 is not allowed: use printable ASCII without spaces (letters, digits, - _ . /)");
  msg::Telemetry t;
  t.vehicle_id(std::string(kMaxVehicleIdLength + 1, 'v'));  // an unbounded string: not cut
  EXPECT_EQ(SampleProblem(t), "vehicle id is 65 characters long; at most 64 are allowed (the DDS key bound)");
}

TEST(Bounds, CommandProblemsCarryThePlantsRefusalKind) {
  using R = msg::CommandRefusal;
  msg::TorqueCommand c;
  c.vehicle_id("sc-c");
  c.target_distance(10);
  EXPECT_EQ(CommandProblem(c).first, R::REFUSAL_NO_SEGMENTS);
  c.segments({Segment(0, 1, 1, -1)});
  EXPECT_EQ(CommandProblem(c).first, R::REFUSAL_NONE);
  EXPECT_EQ(CommandProblem(c).second, "");
  c.segments({Segment(0, 1, 1.5, 0)});
  EXPECT_EQ(CommandProblem(c).first, R::REFUSAL_TORQUE_BEYOND_LIMIT);
  c.segments({Segment(0, 1, 1, 0), Segment(0.5, 2, 1, 0)});
  EXPECT_EQ(CommandProblem(c).first, R::REFUSAL_OVERLAP);
  c.segments({Segment(1, 1, 1, 0)});
  EXPECT_EQ(CommandProblem(c).first, R::REFUSAL_EMPTY_SEGMENT);
  c.segments({Segment(0, kNaN, 1, 0)});
  EXPECT_EQ(CommandProblem(c).first, R::REFUSAL_NOT_FINITE);
  c.segments(std::vector<msg::TorqueSegment>(kMaxSegments + 1, Segment(0, 1, 0, 0)));
  EXPECT_EQ(CommandProblem(c).first, R::REFUSAL_TOO_MANY_SEGMENTS);
  c.segments({Segment(0, 1, 1, 0)});
  c.target_distance(0.5);
  EXPECT_EQ(CommandProblem(c).first, R::REFUSAL_BAD_TARGET);
  // A hold needs no target: the plant takes any hold, as this check does (the command fuzzer
  // found the two disagreeing: crash-hold-bad-target in its corpus).
  c.hold(true);
  c.segments({});
  EXPECT_EQ(CommandProblem(c).first, R::REFUSAL_NONE) << CommandProblem(c).second;
  // Nor are its segments checked: the plant ignores them (the fuzzer found a hold with
  // overlapping segments refused here and taken by the plant).
  c.segments({Segment(0, 1, 1, 0), Segment(0.5, 2, 3, 0)});
  EXPECT_EQ(CommandProblem(c).first, R::REFUSAL_NONE) << CommandProblem(c).second;
  c.hold(false);
  c.segments({Segment(0, 1, 1, 0)});
  c.target_distance(10);
  c.vehicle_id("sc\x01c");
  EXPECT_EQ(CommandProblem(c).first, R::REFUSAL_BAD_VEHICLE_ID);
  EXPECT_EQ(CommandProblem(c).second, SampleProblem(c));
}

TEST(Bounds, TheVehicleIdIsBoundedInTheIdlByTheConfigConstant) {
  msg::RetargetRequest r;
  r.vehicle_id(std::string(kMaxVehicleIdLength + 10, 'a'));  // the generated fixed_string cuts it silently
  EXPECT_EQ(r.vehicle_id().size(), kMaxVehicleIdLength);
  EXPECT_EQ(kMaxVehicleIdLength, config::kMaxVehicleIdLength);
  // ... which a reader detects from the id's length on the wire.
  EXPECT_EQ(CutVehicleIdProblem(r, kMaxVehicleIdLength), "");
  EXPECT_EQ(CutVehicleIdProblem(r, 74),
            "vehicle id of 74 characters, more than the IDL bound of 64 (cut on receipt to '" +
                std::string(kMaxVehicleIdLength, 'a') + "')");
  r.vehicle_id("sc-c");
  EXPECT_EQ(CutVehicleIdProblem(r, 9), "vehicle id holds a NUL character at position 5 (cut on receipt to 'sc-c')");
}

TEST(Bounds, EnumFieldsOutsideTheirValuesAreProblems) {
  msg::TorqueSchedule s = OptimalSchedule();
  s.model(msg::Model::MODEL_D);
  EXPECT_EQ(SampleProblem(s), "");
  s.model(static_cast<msg::Model>(4));
  EXPECT_EQ(SampleProblem(s), "model 4 is not a value of the enum");
  s.model(msg::Model::MODEL_C);
  s.status(static_cast<msg::PlanStatus>(7));
  EXPECT_EQ(SampleProblem(s), "status 7 is not a value of the enum");
  s.status(msg::PlanStatus::PLAN_FEASIBLE);
  EXPECT_EQ(SampleProblem(s), "optimal is true but status is feasible");
  s.status(msg::PlanStatus::PLAN_NOT_CONVERGED);
  EXPECT_EQ(SampleProblem(s), "optimal is true but status is not_converged");
  s.optimal(false);
  EXPECT_EQ(SampleProblem(s), "");
  msg::Telemetry t;
  t.vehicle_id("sc-a");
  t.model(static_cast<msg::Model>(9));
  EXPECT_EQ(SampleProblem(t), "model 9 is not a value of the enum");
  msg::RetargetStatus st;
  st.vehicle_id("sc-a");
  st.refusal(static_cast<msg::CommandRefusal>(13));
  EXPECT_EQ(SampleProblem(st), "refusal 13 is not a value of the enum");
  st.refusal(msg::CommandRefusal::REFUSAL_BAD_VEHICLE_ID);
  EXPECT_EQ(SampleProblem(st), "");
  EXPECT_EQ(ToString(msg::Model::MODEL_B), "B");
  EXPECT_EQ(ToString(msg::PlanStatus::PLAN_TIME_LIMIT), "time_limit");
  EXPECT_EQ(ToString(msg::PlanStatus::PLAN_FEASIBLE), "feasible");
  EXPECT_EQ(ToString(msg::CommandRefusal::REFUSAL_BAD_VEHICLE_ID), "bad_vehicle_id");
}

TEST(Bounds, TelemetryAndStatusProblems) {
  msg::Telemetry t;
  t.vehicle_id("sc-a");
  EXPECT_EQ(SampleProblem(t), "");
  t.pointing_error_rad(kNaN);  // the plant before its first command: no target
  EXPECT_EQ(SampleProblem(t), "");
  t.pointing_error_rad(kInf);
  EXPECT_EQ(SampleProblem(t), "pointing_error_rad is infinite");
  t.pointing_error_rad(0.0);
  t.state({0, kNaN, 0, 0});
  EXPECT_EQ(SampleProblem(t), "the state is not finite");
  msg::RetargetStatus st;
  st.vehicle_id("sc-a");
  EXPECT_EQ(SampleProblem(st), "");
  st.state(static_cast<msg::RetargetState>(99));
  EXPECT_EQ(SampleProblem(st), "state 99 is not a value of the enum");
}

}  // namespace
}  // namespace retarget::dds
