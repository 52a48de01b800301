// The planner process's request handling without DDS: rejections with reasons, duplicate
// requests, initial states from telemetry, and a real solve through the planner library.
#include "retarget/planner_node/planner_service.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace retarget::planner_node {
namespace {

constexpr double kPi = 3.14159265358979323846;

config::Fleet PaperFleet() {
  config::Fleet fleet;
  const char* ids[] = {"sc-a", "sc-b", "sc-c", "sc-d"};
  const core::Model models[] = {core::Model::A, core::Model::B, core::Model::C, core::Model::D};
  for (int i = 0; i < 4; ++i) {
    config::VehicleConfig v;
    v.id = ids[i];
    v.vehicle.model = models[i];
    fleet.vehicles.push_back(v);
  }
  return fleet;
}

Request Make(const std::string& vehicle, std::uint64_t id, double psi, double distance = 100.0) {
  Request r;
  r.vehicle_id = vehicle;
  r.request_id = id;
  r.target_angle_rad = psi;
  r.target_distance = distance;
  return r;
}

class PlannerServiceTest : public ::testing::Test {
 protected:
  PlannerService service{PaperFleet(), planner::PlannerOptions(), ServiceOptions()};
};

TEST_F(PlannerServiceTest, BadRequestsAreRejectedWithReasons) {
  struct Case {
    Request request;
    const char* reason_part;
  } cases[] = {
      {Make("sc-x", 1, 1.0), "unknown vehicle 'sc-x' (this planner knows: sc-a, sc-b, sc-c, sc-d)"},
      {Make("sc-c", 2, std::nan("")), "target angle is not finite"},
      {Make("sc-c", 3, std::numeric_limits<double>::infinity()), "target angle is not finite"},
      {Make("sc-c", 4, 1.0, 1.0), "target distance R must be > 1"},
      {Make("sc-c", 5, 1.0, std::nan("")), "target distance R must be > 1"},
      {Make("sc-c", 0, 1.0), "request id 0 is reserved"},
  };
  for (const Case& c : cases) {
    const Admission a = service.Admit(c.request, 0.0);
    EXPECT_EQ(a.kind, Admission::Kind::kRejected) << c.reason_part;
    EXPECT_NE(a.answer.reason.find(c.reason_part), std::string::npos) << a.answer.reason;
  }
  // A good request after them is admitted.
  EXPECT_EQ(service.Admit(Make("sc-c", 6, 1.0), 0.0).kind, Admission::Kind::kNew);
}

TEST_F(PlannerServiceTest, DuplicateIdsRepeatTheAnswerOrAreRejected) {
  const Request r = Make("sc-a", 10, kPi / 2);
  ASSERT_EQ(service.Admit(r, 0.0).kind, Admission::Kind::kNew);
  EXPECT_EQ(service.Admit(r, 0.0).kind, Admission::Kind::kInProgress);
  const Answer answer = service.Plan(r);
  ASSERT_EQ(answer.kind, Answer::Kind::kPlanned) << answer.reason;
  service.Record(r, answer);
  const Admission repeat = service.Admit(r, 0.0);
  ASSERT_EQ(repeat.kind, Admission::Kind::kRepeat);
  EXPECT_EQ(repeat.answer.summary.get(), answer.summary.get());  // the same plan, not a second one
  const Admission changed = service.Admit(Make("sc-a", 10, 1.0), 0.0);
  EXPECT_EQ(changed.kind, Admission::Kind::kRejected);
  EXPECT_NE(changed.answer.reason.find("already used"), std::string::npos);
  // The same id on another vehicle is a different request.
  EXPECT_EQ(service.Admit(Make("sc-c", 10, 1.0), 0.0).kind, Admission::Kind::kNew);
}

TEST_F(PlannerServiceTest, FromRestPlansModelAFromMeasuredAnglesInClosedFormTime) {
  service.ObserveTelemetry("sc-a", 5.0, core::State(0.5, 0.0, 0.0, 0.0));
  const Request r = Make("sc-a", 1, 0.5 + kPi / 2);
  ASSERT_EQ(service.Admit(r, 0.0).kind, Admission::Kind::kNew);
  const Answer a = service.Plan(r);
  ASSERT_EQ(a.kind, Answer::Kind::kPlanned) << a.reason;
  EXPECT_LT(a.plan_start_sim_time, 0.0);
  EXPECT_EQ(a.initial_state(0), 0.5);
  EXPECT_NEAR(a.summary->final_time, 2 * std::sqrt(2 * kPi / 2), 1e-9);
}

TEST_F(PlannerServiceTest, FromRestRefusedWhileMovingAndFromCurrentNeedsTelemetry) {
  Request moving = Make("sc-c", 1, 1.0);
  service.ObserveTelemetry("sc-c", 1.0, core::State(0.1, 0.5, 0.2, -0.3));
  ASSERT_EQ(service.Admit(moving, 0.0).kind, Admission::Kind::kNew);
  const Answer refused = service.Plan(moving);
  EXPECT_EQ(refused.kind, Answer::Kind::kRejected);
  EXPECT_NE(refused.reason.find("is moving"), std::string::npos) << refused.reason;

  Request current = Make("sc-d", 2, 1.0);
  current.from_current_state = true;
  ASSERT_EQ(service.Admit(current, 0.0).kind, Admission::Kind::kNew);
  const Answer no_telemetry = service.Plan(current);
  EXPECT_EQ(no_telemetry.kind, Answer::Kind::kRejected);
  EXPECT_NE(no_telemetry.reason.find("no telemetry from sc-d"), std::string::npos);
}

TEST_F(PlannerServiceTest, FromCurrentPredictsTheStateALeadTimeAheadUnderTheLastCommand) {
  // Model A coasting at rate 0.2 and accelerating under u1 = 1 for the next 0.1 units.
  service.ObserveTelemetry("sc-a", 2.0, core::State(1.0, 0.2, 0.0, 0.0));
  service.ObserveCommand("sc-a", false, {{2.0, 2.1, 1.0, 0.0}});
  Request r = Make("sc-a", 3, 2.0);
  r.from_current_state = true;
  ASSERT_EQ(service.Admit(r, 0.0).kind, Admission::Kind::kNew);
  const Answer a = service.Plan(r);
  ASSERT_EQ(a.kind, Answer::Kind::kPlanned) << a.reason;
  const double lead = ServiceOptions().planning_lead_time;
  EXPECT_DOUBLE_EQ(a.plan_start_sim_time, 2.0 + lead);
  // x2 = 0.2 + 0.1 / 2 (inertia 2); x1 = 1 + 0.2 lead + 0.5 * 0.5 * 0.1^2 + 0.05 * (lead - 0.1)
  EXPECT_NEAR(a.initial_state(1), 0.25, 1e-12);
  EXPECT_NEAR(a.initial_state(0), 1.0 + 0.2 * lead + 0.25 * 0.01 + 0.05 * (lead - 0.1), 1e-12);
}

TEST_F(PlannerServiceTest, StaleAndPreviouslyAnsweredRequestsAreIgnored) {
  Request old = Make("sc-c", 1, 1.0);
  old.stamp_s = 100.0;
  EXPECT_EQ(service.Admit(old, 100.0 + 31.0).kind, Admission::Kind::kIgnored);
  service.ObserveAnsweredRequest("sc-c", 2);
  EXPECT_EQ(service.Admit(Make("sc-c", 2, 1.0), 0.0).kind, Admission::Kind::kIgnored);
}

}  // namespace
}  // namespace retarget::planner_node
