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

  msg::TorqueSchedule s;
  s.vehicle_id("sc-c");
  s.target_distance(10);
  s.final_time(1);
  s.segments({Segment(0, 1, 1, 1)});
  s.optimal(true);
  EXPECT_EQ(SampleProblem(s), "");
  s.u2_switch_times(std::vector<double>(kMaxSwitchTimes + 1, 0.1));
  EXPECT_EQ(SampleProblem(s), "65 u2 switch times, more than the IDL bound of 64");
  s.u2_switch_times({kNaN});
  EXPECT_EQ(SampleProblem(s), "a switch time is not finite");
  s.u2_switch_times({});
  s.final_time(-1);
  EXPECT_EQ(SampleProblem(s), "final_time must be finite and >= 0");
}

TEST(Bounds, TelemetryAndStatusProblems) {
  msg::Telemetry t;
  t.vehicle_id("sc-a");
  EXPECT_EQ(SampleProblem(t), "");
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
