// The planner process's request handling without DDS: rejections with reasons, duplicate
// requests, initial states from telemetry, and a real solve through the planner library.
#include "retarget/planner_node/planner_service.hpp"
#include "service_test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace retarget::planner_node {
namespace {

constexpr double kPi = 3.14159265358979323846;

using testing_support::Make;
using testing_support::PaperFleet;
using testing_support::SolveAll;

using lifecycle::State;

// Admits one request; returns what the service said.
std::vector<Publication> AdmitOne(PlannerService& service, const Request& r) { return service.Admit({r}); }

// The one publication about `id`, or a failed test.
const Publication& About(const std::vector<Publication>& pubs, std::uint64_t id) {
  for (const Publication& p : pubs) {
    if (p.request.request_id == id) return p;
  }
  ADD_FAILURE() << "nothing published about request " << id;
  static Publication none;
  return none;
}

class PlannerServiceTest : public ::testing::Test {
 protected:
  PlannerService service{PaperFleet(), planner::PlannerOptions(), ServiceOptions(), nullptr};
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
      {Make("sc-c", (std::uint64_t{1} << 63) | 5, 1.0), "reserved for the executor's re-plans"},
  };
  for (const Case& c : cases) {
    const auto out = AdmitOne(service, c.request);
    ASSERT_EQ(out.size(), 1u);
    EXPECT_EQ(out[0].state, State::kRejected) << c.reason_part;
    EXPECT_EQ(out[0].admission_seq, 0u);
    EXPECT_NE(out[0].reason.find(c.reason_part), std::string::npos) << out[0].reason;
  }
  // A good request after them is admitted, first of its vehicle.
  const auto ok = AdmitOne(service, Make("sc-c", 6, 1.0));
  ASSERT_EQ(ok.size(), 1u);
  EXPECT_EQ(ok[0].state, State::kReceived);
  EXPECT_EQ(ok[0].admission_seq, 1u);
}

// Back-pressure is said, not timed out: each acknowledgement names the solves ahead of it.
TEST_F(PlannerServiceTest, AcknowledgementSaysHowManySolvesAreAhead) {
  const auto first = service.Admit({Make("sc-a", 1, 1.0), Make("sc-b", 2, 1.0), Make("sc-c", 3, 1.0)});
  ASSERT_EQ(first.size(), 3u);
  EXPECT_EQ(first[0].reason.find("queued behind"), std::string::npos) << first[0].reason;
  EXPECT_NE(first[1].reason.find("; queued behind 1 solve"), std::string::npos) << first[1].reason;
  EXPECT_NE(first[2].reason.find("; queued behind 2 solves"), std::string::npos) << first[2].reason;
  const std::optional<Job> job = service.TakeJob();  // sc-a's, the oldest
  ASSERT_TRUE(job);
  EXPECT_EQ(job->request.vehicle_id, "sc-a");
  // sc-a solving, sc-b and sc-c queued: a fourth vehicle is behind three.
  const auto fourth = service.Admit({Make("sc-d", 4, 1.0)});
  ASSERT_EQ(fourth.size(), 1u);
  EXPECT_NE(fourth[0].reason.find("; queued behind 3 solves"), std::string::npos) << fourth[0].reason;
}

TEST_F(PlannerServiceTest, DuplicateIdsRepeatTheAnswerOrAreRejected) {
  const Request r = Make("sc-a", 10, kPi / 2);
  ASSERT_EQ(AdmitOne(service, r).at(0).state, State::kReceived);
  EXPECT_TRUE(AdmitOne(service, r).empty());  // being planned: nothing to say
  const auto planned = SolveAll(service);
  ASSERT_EQ(planned.size(), 1u);
  ASSERT_EQ(planned[0].state, State::kPlanned) << planned[0].reason;
  ASSERT_TRUE(planned[0].schedule);
  const auto repeat = AdmitOne(service, r);  // not acknowledged by the executor yet: re-sent
  ASSERT_EQ(repeat.size(), 1u);
  EXPECT_EQ(repeat[0].schedule.get(), planned[0].schedule.get());  // the same plan, not a second one
  service.ObserveExecutorStatus("sc-a", 10);
  EXPECT_TRUE(AdmitOne(service, r).empty());  // the executor owns it now
  const auto changed = AdmitOne(service, Make("sc-a", 10, 1.0));
  ASSERT_EQ(changed.size(), 1u);
  EXPECT_EQ(changed[0].state, State::kRejected);
  EXPECT_NE(changed[0].reason.find("already used"), std::string::npos);
  // The same id on another vehicle is a different request.
  EXPECT_EQ(AdmitOne(service, Make("sc-c", 10, 1.0)).at(0).state, State::kReceived);
}

TEST_F(PlannerServiceTest, FromRestPlansModelAFromMeasuredAnglesInClosedFormTime) {
  service.ObserveTelemetry("sc-a", 5.0, core::State(0.5, 0.0, 0.0, 0.0));
  AdmitOne(service, Make("sc-a", 1, 0.5 + kPi / 2));
  const std::optional<Job> job = service.TakeJob();
  ASSERT_TRUE(job);
  const Answer a = service.Solve(*job);
  ASSERT_EQ(a.kind, Answer::Kind::kPlanned) << a.reason;
  EXPECT_LT(a.plan_start_sim_time, 0.0);
  EXPECT_EQ(a.initial_state(0), 0.5);
  EXPECT_NEAR(a.summary->final_time, 2 * std::sqrt(2 * kPi / 2), 1e-9);
}

TEST_F(PlannerServiceTest, FromRestRefusedWhileMovingAndFromCurrentNeedsTelemetry) {
  service.ObserveTelemetry("sc-c", 1.0, core::State(0.1, 0.5, 0.2, -0.3));
  AdmitOne(service, Make("sc-c", 1, 1.0));
  Request current = Make("sc-d", 2, 1.0);
  current.from_current_state = true;
  AdmitOne(service, current);
  const auto out = SolveAll(service);
  const Publication& refused = About(out, 1);
  EXPECT_EQ(refused.state, State::kRejected);
  EXPECT_NE(refused.reason.find("is moving"), std::string::npos) << refused.reason;
  const Publication& no_telemetry = About(out, 2);
  EXPECT_EQ(no_telemetry.state, State::kRejected);
  EXPECT_NE(no_telemetry.reason.find("no telemetry from sc-d"), std::string::npos);
}

TEST_F(PlannerServiceTest, FromCurrentPredictsTheStateALeadTimeAheadUnderTheLastCommand) {
  // Model A coasting at rate 0.2 and accelerating under u1 = 1 for the next 0.1 units.
  service.ObserveTelemetry("sc-a", 2.0, core::State(1.0, 0.2, 0.0, 0.0));
  service.ObserveCommand("sc-a", false, {{2.0, 2.1, 1.0, 0.0}});
  Request r = Make("sc-a", 3, 2.0);
  r.from_current_state = true;
  AdmitOne(service, r);
  const std::optional<Job> job = service.TakeJob();
  ASSERT_TRUE(job);
  const Answer a = service.Solve(*job);
  ASSERT_EQ(a.kind, Answer::Kind::kPlanned) << a.reason;
  const double lead = ServiceOptions().planning_lead_time;
  EXPECT_DOUBLE_EQ(a.plan_start_sim_time, 2.0 + lead);
  // x2 = 0.2 + 0.1 / 2 (inertia 2); x1 = 1 + 0.2 lead + 0.5 * 0.5 * 0.1^2 + 0.05 * (lead - 0.1)
  EXPECT_NEAR(a.initial_state(1), 0.25, 1e-12);
  EXPECT_NEAR(a.initial_state(0), 1.0 + 0.2 * lead + 0.25 * 0.01 + 0.05 * (lead - 0.1), 1e-12);
}

// A stop (`retarget stop`) has no target: a NaN one is not a reason to refuse it. The planner
// brakes the predicted state to rest: model A coasting at rate 0.5 with inertia 2 takes 1.
TEST_F(PlannerServiceTest, AStopIsPlannedFromTheCurrentStateWhateverItsTarget) {
  service.ObserveTelemetry("sc-a", 2.0, core::State(1.0, 0.5, 0.0, 0.0));
  Request r = Make("sc-a", 4, std::nan(""));
  r.from_current_state = true;
  r.manoeuvre = core::Manoeuvre::kStop;
  const std::vector<Publication> admitted = AdmitOne(service, r);
  const Publication& ack = About(admitted, 4);
  EXPECT_EQ(ack.state, State::kReceived) << ack.reason;
  EXPECT_NE(ack.reason.find("planning a stop"), std::string::npos) << ack.reason;
  const std::optional<Job> job = service.TakeJob();
  ASSERT_TRUE(job);
  const Answer a = service.Solve(*job);
  ASSERT_EQ(a.kind, Answer::Kind::kPlanned) << a.reason;
  EXPECT_EQ(a.summary->manoeuvre, core::Manoeuvre::kStop);
  EXPECT_NEAR(a.summary->final_time, 2.0 * 0.5, 1e-12);
  // The same id again for a pointing is another request: refused.
  Request point = Make("sc-a", 4, 1.0);
  point.from_current_state = true;
  const std::vector<Publication> again = AdmitOne(service, point);
  EXPECT_EQ(About(again, 4).state, State::kRejected);
}

// Issue 7's ordering bug: with the requests of one vehicle solved one at a time and only the
// newest solved, no schedule of an older request is ever published after a newer admission.
TEST_F(PlannerServiceTest, NewestRequestOfAVehicleWinsWhateverTheSolveOrder) {
  AdmitOne(service, Make("sc-c", 1, 1.0));
  const std::optional<Job> first = service.TakeJob();  // request 1 is being solved ...
  ASSERT_TRUE(first);
  EXPECT_FALSE(service.TakeJob());                     // ... and nothing else of sc-c may start
  const auto second = AdmitOne(service, Make("sc-c", 2, 1.5));
  EXPECT_EQ(second.at(0).admission_seq, 2u);
  const auto third = AdmitOne(service, Make("sc-c", 3, 0.5));  // closes the queued request 2
  const Publication& closed = About(third, 2);
  EXPECT_EQ(closed.state, State::kAborted);
  EXPECT_EQ(closed.superseded_by, 3u);
  // The solve of request 1 ends after 2 and 3 were admitted: closed, its schedule not published.
  const auto finished = service.Finish(*first, service.Solve(*first));
  ASSERT_EQ(finished.size(), 1u);
  EXPECT_EQ(finished[0].state, State::kAborted);
  EXPECT_FALSE(finished[0].schedule);
  EXPECT_EQ(finished[0].superseded_by, 3u);
  const auto last = SolveAll(service);
  ASSERT_EQ(last.size(), 1u);
  EXPECT_EQ(last[0].request.request_id, 3u);
  EXPECT_EQ(last[0].state, State::kPlanned);
  EXPECT_EQ(last[0].admission_seq, 3u);
}

TEST_F(PlannerServiceTest, ReplansBelongToTheirRequestAndAreSupersededWithIt) {
  AdmitOne(service, Make("sc-a", 1, 1.0));
  SolveAll(service);
  Request replan = Make("sc-a", (std::uint64_t{1} << 63) | 1, 1.0);
  replan.replaces_request_id = 1;
  replan.from_current_state = true;
  service.ObserveTelemetry("sc-a", 1.0, core::State(0.2, 0.1, 0.0, 0.0));
  const auto received = AdmitOne(service, replan);
  EXPECT_EQ(received.at(0).state, State::kReceived);
  EXPECT_EQ(received.at(0).admission_seq, 1u);  // the order of the request it serves
  // A newer operator request closes the queued re-plan at once.
  const auto out = AdmitOne(service, Make("sc-a", 2, 0.5));
  EXPECT_EQ(About(out, replan.request_id).state, State::kAborted);
  EXPECT_EQ(About(out, replan.request_id).superseded_by, 2u);
  EXPECT_EQ(SolveAll(service).size(), 1u);  // request 2 only
  Request unknown = replan;
  unknown.request_id += 1;
  unknown.replaces_request_id = 77;
  // A re-plan of a request the planner does not remember is a replay of the executor's
  // durable history: ignored (answering it could give its id a second final state).
  EXPECT_TRUE(AdmitOne(service, unknown).empty());
}

TEST_F(PlannerServiceTest, RecordsAreBoundedPerVehicle) {
  ServiceOptions o;
  o.records_per_vehicle = 8;
  PlannerService small(PaperFleet(), planner::PlannerOptions(), o, nullptr);
  for (std::uint64_t id = 1; id <= 100; ++id) {
    AdmitOne(small, Make("sc-a", id, 1.0 + 1e-3 * static_cast<double>(id)));
    SolveAll(small);
    small.ObserveExecutorStatus("sc-a", id);
  }
  EXPECT_LE(small.RecordCount(), 9u);
}

TEST(PlannerServiceJournal, AcknowledgedRequestsSurviveACrashAndAreSolvedOnce) {
  journal::MemoryJournal journal;
  std::uint64_t schedules = 0;
  {
    PlannerService before(PaperFleet(), planner::PlannerOptions(), ServiceOptions(), &journal);
    before.Recover();
    AdmitOne(before, Make("sc-a", 1, 1.0));
    for (const auto& p : SolveAll(before)) schedules += p.schedule != nullptr;
    before.ObserveExecutorStatus("sc-a", 1);
    for (std::uint64_t id = 2; id <= 5; ++id) AdmitOne(before, Make("sc-b", id, 0.5 + 0.1 * static_cast<double>(id)));
    AdmitOne(before, Make("sc-c", 9, 1.0));
    AdmitOne(before, Make("sc-x", 10, 1.0));  // rejected: not journaled, nothing to recover
    journal.Crash();  // SIGKILL before any of them was solved
  }
  PlannerService after(PaperFleet(), planner::PlannerOptions(), ServiceOptions(), &journal);
  const auto recovered = after.Recover();
  // sc-b's older requests were each superseded by the next one while queued: closed now.
  for (std::uint64_t id = 2; id <= 4; ++id) {
    const Publication& p = About(recovered, id);
    EXPECT_EQ(p.state, State::kAborted);
    EXPECT_EQ(p.superseded_by, id + 1);
  }
  const auto out = SolveAll(after);
  EXPECT_EQ(About(out, 5).state, State::kPlanned);
  EXPECT_EQ(About(out, 9).state, State::kPlanned);
  EXPECT_EQ(out.size(), 2u);  // request 1 was handed over and acknowledged: not planned again
  // Admission order continues above what was journaled.
  EXPECT_EQ(AdmitOne(after, Make("sc-b", 11, 1.0)).at(0).admission_seq, 5u);
  EXPECT_EQ(schedules, 1u);
}

// A stop admitted before a crash is recovered as a stop (the journal's manoeuvre field).
TEST(PlannerServiceJournal, AStopIsRecoveredAsAStop) {
  journal::MemoryJournal journal;
  {
    PlannerService before(PaperFleet(), planner::PlannerOptions(), ServiceOptions(), &journal);
    before.Recover();
    before.ObserveTelemetry("sc-a", 1.0, core::State(0.0, -0.25, 0.0, 0.0));
    Request r = Make("sc-a", 3, std::nan(""));
    r.from_current_state = true;
    r.manoeuvre = core::Manoeuvre::kStop;
    AdmitOne(before, r);
    journal.Crash();
  }
  PlannerService after(PaperFleet(), planner::PlannerOptions(), ServiceOptions(), &journal);
  after.Recover();
  after.ObserveTelemetry("sc-a", 1.5, core::State(0.0, -0.25, 0.0, 0.0));
  const auto out = SolveAll(after);
  ASSERT_EQ(About(out, 3).state, State::kPlanned) << About(out, 3).reason;
  ASSERT_TRUE(About(out, 3).schedule);
  EXPECT_EQ(About(out, 3).schedule->summary->manoeuvre, core::Manoeuvre::kStop);
}

}  // namespace
}  // namespace retarget::planner_node
