// Bad requests of each kind are rejected with reasons and the system keeps serving; a bad
// command sent straight to the plant is refused with a reason and changes nothing.
#include "system_fixture.hpp"

#include <limits>

namespace retarget::e2e {
namespace {

TEST(EndToEnd, BadRequestsAreRejectedWithReasonsAndAGoodOneStillCompletes) {
  System system(RETARGET_TEST_NAME);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    std::string vehicle;
    double psi_deg, distance;
    const char* reason;
  };
  const std::vector<Case> cases = {
      {"sc-x", 45, 100, "unknown vehicle 'sc-x'"},
      {"sc-c", nan, 100, "target angle is not finite"},
      {"sc-c", inf, 100, "target angle is not finite"},
      {"sc-c", 45, 1.0, "target distance R must be > 1"},
      {"sc-c", 45, 0.5, "target distance R must be > 1"},
      {"sc-c", 45, nan, "target distance R must be > 1"},
  };
  for (const Case& c : cases) {
    const std::uint64_t id = system.Send(c.vehicle, c.psi_deg, c.distance);
    const auto s = system.WaitFinal(c.vehicle, id, std::chrono::seconds(10));
    ASSERT_TRUE(s) << c.reason << "\n" << system.Describe();
    EXPECT_EQ(s->state(), msg::RetargetState::REJECTED) << Show(s);
    EXPECT_NE(s->reason().to_string().find(c.reason), std::string::npos) << Show(s);
  }
  // A request id reused with different content is rejected; the original is unaffected.
  const std::uint64_t good = system.Send("sc-c", 60.0, 100.0, false, 777);
  const std::uint64_t clash = system.Send("sc-c", 61.0, 100.0, false, 777);
  ASSERT_EQ(good, clash);
  bool rejected = false;
  for (int i = 0; i < 200 && !rejected; ++i) {
    for (const auto& s : system.History("sc-c", 777).statuses) {
      rejected = rejected || (s.state() == msg::RetargetState::REJECTED &&
                              s.reason().to_string().find("already used") != std::string::npos);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_TRUE(rejected) << "duplicate id with different content not rejected";
  // A bad request for the same vehicle while it executes is rejected and preempts nothing.
  ASSERT_TRUE(system.WaitState("sc-c", 777, msg::RetargetState::EXECUTING, std::chrono::seconds(20)));
  const std::uint64_t bad_while_moving = system.Send("sc-c", nan, 100.0);
  const auto bad_final = system.WaitFinal("sc-c", bad_while_moving, std::chrono::seconds(10));
  ASSERT_TRUE(bad_final);
  EXPECT_EQ(bad_final->state(), msg::RetargetState::REJECTED) << Show(bad_final);
  bool completed = false;
  for (int i = 0; i < 1500 && !completed; ++i) {
    for (const auto& s : system.History("sc-c", 777).statuses) {
      completed = completed || s.state() == msg::RetargetState::COMPLETED;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_TRUE(completed) << system.Describe();
  // The same request sent again is answered again, not planned twice: one schedule, the same.
  const std::uint64_t again = system.Send("sc-c", 60.0, 100.0, false, 777);
  (void)again;
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  int planned = 0;
  for (const auto& s : system.History("sc-c", 777).statuses) planned += s.state() == msg::RetargetState::RECEIVED;
  EXPECT_EQ(planned, 1) << "a repeated request was planned again";
}

TEST(EndToEnd, PlantRefusesBadCommandsWithReasonsAndKeepsRunning) {
  System system(RETARGET_TEST_NAME);
  const auto before = system.WaitTelemetry("sc-d", 0.0, std::chrono::seconds(5));
  ASSERT_TRUE(before) << system.Describe();
  struct Case {
    double start_offset, end_offset, u1, u2;
    const char* reason;
  } cases[] = {
      {0.5, 1.0, 2.0, 0.0, "limit"},
      {0.5, 1.0, std::numeric_limits<double>::quiet_NaN(), 0.0, "finite"},
      {0.5, 0.4, 1.0, 0.0, "end"},
      {-5.0, 1.0, 1.0, 0.0, "past"},
  };
  std::uint64_t command_id = 1000;
  for (const Case& c : cases) {
    const double now = system.LatestTelemetry("sc-d")->sim_time();
    msg::TorqueCommand command;
    command.vehicle_id("sc-d");
    command.command_id(++command_id);
    command.request_id(0);
    command.target_angle_rad(1.0);
    command.target_distance(100.0);
    msg::TorqueSegment s;
    s.start_time(now + c.start_offset);
    s.end_time(now + c.end_offset);
    s.u1(c.u1);
    s.u2(c.u2);
    command.segments().push_back(s);
    system.SendCommand(command);
    std::optional<msg::RetargetStatus> refusal;
    for (int i = 0; i < 300 && !refusal; ++i) {
      for (const auto& st : system.AllStatuses()) {
        if (st.source() == msg::StatusSource::SOURCE_PLANT_SIM && st.command_id() == command_id) refusal = st;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ASSERT_TRUE(refusal) << c.reason << "\n" << system.Describe();
    EXPECT_EQ(refusal->state(), msg::RetargetState::COMMAND_REFUSED);
    EXPECT_NE(refusal->reason().to_string().find(c.reason), std::string::npos) << refusal->reason().to_string();
  }
  // Nothing moved and telemetry still flows.
  const auto after = system.WaitTelemetry("sc-d", before->sim_time() + 0.5, std::chrono::seconds(5));
  ASSERT_TRUE(after) << system.Describe();
  for (int i = 0; i < 4; ++i) EXPECT_EQ(after->state()[i], before->state()[i]);
  EXPECT_TRUE(system.plant().IsRunning());
}

}  // namespace
}  // namespace retarget::e2e
