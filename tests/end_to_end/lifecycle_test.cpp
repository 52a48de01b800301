// The request lifecycle under concurrency and process faults (issue 7, docs/PROTOCOL.md):
// a storm of preempting requests, the executor SIGKILLed mid-manoeuvre and restarted, the
// planner SIGKILLed holding four acknowledged requests whose senders have exited, the plant
// SIGKILLed and restarted. In every case: each acknowledged request ends exactly once, with
// a reason, and per vehicle the newest admitted request is the one flown.
#include "system_fixture.hpp"

#include <random>
#include <set>

namespace retarget::e2e {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

// The distinct final states (state, reason) published about a request, by planner or executor.
std::set<std::pair<int, std::string>> DistinctFinals(const RequestHistory& h) {
  std::set<std::pair<int, std::string>> finals;
  for (const auto& s : h.statuses) {
    if (dds::IsFinal(s.state())) finals.insert({static_cast<int>(s.state()), s.reason().to_string()});
  }
  return finals;
}

// Every request of `vehicle` the planner acknowledged, by admission sequence.
std::map<std::uint64_t, std::uint64_t> Admissions(System& system, const std::string& vehicle) {
  std::map<std::uint64_t, std::uint64_t> seq_of;  // request id -> admission seq
  for (const auto& s : system.AllStatuses()) {
    if (s.vehicle_id() == vehicle && s.source() == msg::StatusSource::SOURCE_PLANNER &&
        s.state() == msg::RetargetState::RECEIVED && (s.request_id() >> 63) == 0) {
      seq_of[s.request_id()] = s.admission_seq();
    }
  }
  return seq_of;
}

// Waits until every acknowledged request of `vehicle` has a final state; true if all do.
bool AllFinal(System& system, const std::string& vehicle, const std::map<std::uint64_t, std::uint64_t>& admitted,
              seconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  for (const auto& [id, seq] : admitted) {
    const auto left = std::chrono::duration_cast<milliseconds>(until - std::chrono::steady_clock::now());
    if (!system.WaitFinal(vehicle, id, std::max(left, milliseconds(1)))) return false;
  }
  return true;
}

// Exactly one final state for each acknowledged request, with a reason.
void ExpectExactlyOnce(System& system, const std::string& vehicle, const std::map<std::uint64_t, std::uint64_t>& admitted) {
  for (const auto& [id, seq] : admitted) {
    const RequestHistory h = system.History(vehicle, id);
    const auto finals = DistinctFinals(h);
    EXPECT_EQ(finals.size(), 1u) << vehicle << " request " << id << " (admission " << seq << "):\n" << ShowHistory(h);
    for (const auto& [state, reason] : finals) EXPECT_FALSE(reason.empty()) << vehicle << " request " << id;
  }
}

// The executor's commands for `vehicle` serve requests in non-decreasing admission order:
// once a newer request's command went out, no older request is flown again.
void ExpectNewestWins(System& system, const std::string& vehicle, const std::map<std::uint64_t, std::uint64_t>& admitted) {
  std::uint64_t highest = 0;
  std::uint64_t highest_id = 0;
  for (const auto& c : system.AllCommands()) {
    if (c.vehicle_id() != vehicle || c.hold()) continue;
    const auto it = admitted.find(c.request_id());
    ASSERT_NE(it, admitted.end()) << "command " << c.command_id() << " serves request " << c.request_id()
                                  << ", which the planner never acknowledged";
    EXPECT_GE(it->second, highest) << "command " << c.command_id() << " flies request " << c.request_id()
                                   << " (admission " << it->second << ") after request " << highest_id
                                   << " (admission " << highest << ") was flown";
    if (it->second > highest) {
      highest = it->second;
      highest_id = c.request_id();
    }
  }
}

}  // namespace

// A storm: 32 requests to one moving vehicle, 50-100 ms apart, from the current state, with
// two planner workers whose solves take 0-250 ms (as solves from moving states do under
// load), so they end out of order; then the last one. The last one is flown and completes;
// every other ends once (preempted or superseded), and no older request is flown after a
// newer one.
TEST(Lifecycle, RequestStormTheNewestRequestWinsAndEveryRequestEndsOnce) {
  System system(
      RETARGET_TEST_NAME,
      [](const std::string& dir) {
        EditConfig(dir, "planner.yaml", "worker_threads: 2", "worker_threads: 2");  // asserts the shipped value
      },
      {{"RETARGET_FAULT_SOLVE_DELAY_S", "0:0.25"}});
  std::mt19937_64 random(20261216);
  std::uniform_real_distribution<double> angle(-170.0, 170.0);
  std::uniform_int_distribution<int> gap_ms(50, 100);
  std::vector<std::uint64_t> sent{system.Send("sc-c", 120.0)};
  ASSERT_TRUE(system.WaitState("sc-c", sent[0], msg::RetargetState::EXECUTING, seconds(20))) << system.Describe();
  for (int i = 0; i < 32; ++i) {
    std::this_thread::sleep_for(milliseconds(gap_ms(random)));
    sent.push_back(system.Send("sc-c", angle(random), 100.0, /*from_current=*/true));
  }
  const double last_psi = 33.0;
  sent.push_back(system.Send("sc-c", last_psi, 100.0, true));
  const auto last = system.WaitFinal("sc-c", sent.back(), seconds(60));
  ASSERT_TRUE(last) << system.Describe();
  EXPECT_EQ(last->state(), msg::RetargetState::COMPLETED) << Show(last) << "\n" << system.Describe();
  EXPECT_LE(std::abs(last->pointing_error_rad()), 1e-4) << Show(last);
  const auto admitted = Admissions(system, "sc-c");
  EXPECT_EQ(admitted.size(), sent.size()) << "every request was acknowledged";
  ASSERT_TRUE(AllFinal(system, "sc-c", admitted, seconds(20))) << system.Describe();
  ExpectExactlyOnce(system, "sc-c", admitted);
  ExpectNewestWins(system, "sc-c", admitted);
  // The vehicle ends on the last target, serving the last request.
  const auto t = system.WaitTelemetry("sc-c", system.LatestTelemetry("sc-c")->sim_time(), seconds(5));
  ASSERT_TRUE(t);
  EXPECT_EQ(t->active_request_id(), sent.back());
  EXPECT_NEAR(t->target_angle_rad(), last_psi * kPi / 180.0, 1e-12);
  int completed = 0;
  for (const auto& [id, seq] : admitted) {
    const auto f = system.WaitFinal("sc-c", id, milliseconds(1));
    completed += f && f->state() == msg::RetargetState::COMPLETED;
  }
  std::printf("storm: %zu requests acknowledged, all ended once; %d completed, last error %.2e rad\n",
              admitted.size(), completed, last->pointing_error_rad());
}

// The executor SIGKILLed mid-manoeuvre and restarted: the restarted executor adopts the
// manoeuvre (its journal holds the command in flight), follows it to the end and completes
// the request: one final state, not none and not two.
TEST(Lifecycle, ExecutorKilledMidManoeuvreIsAdoptedAfterRestartAndEndsOnce) {
  System system(RETARGET_TEST_NAME);
  const std::uint64_t id = system.Send("sc-c", 150.0);
  ASSERT_TRUE(system.WaitState("sc-c", id, msg::RetargetState::EXECUTING, seconds(20))) << system.Describe();
  const auto start = system.LatestTelemetry("sc-c");
  ASSERT_TRUE(system.WaitTelemetry("sc-c", start->sim_time() + 0.4, seconds(5)));
  system.executor().Kill();
  std::this_thread::sleep_for(milliseconds(300));  // the vehicle flies on its time-tagged torques
  system.StartExecutor();
  const auto final_status = system.WaitFinal("sc-c", id, seconds(30));
  ASSERT_TRUE(final_status) << system.Describe();
  EXPECT_EQ(final_status->state(), msg::RetargetState::COMPLETED) << Show(final_status) << "\n" << system.Describe();
  EXPECT_LE(std::abs(final_status->pointing_error_rad()), 1e-6) << Show(final_status);
  std::this_thread::sleep_for(seconds(1));  // room for a second, conflicting final to show up
  const RequestHistory h = system.History("sc-c", id);
  EXPECT_EQ(DistinctFinals(h).size(), 1u) << ShowHistory(h);
  bool adopted = false;
  for (const auto& s : h.statuses) adopted |= s.reason().to_string().find("adopted after an executor restart") == 0;
  EXPECT_TRUE(adopted) << ShowHistory(h);
  // The restarted executor serves new requests.
  const std::uint64_t next = system.Send("sc-c", 10.0);
  const auto next_final = system.WaitFinal("sc-c", next, seconds(30));
  ASSERT_TRUE(next_final) << system.Describe();
  EXPECT_EQ(next_final->state(), msg::RetargetState::COMPLETED) << Show(next_final);
}

// The planner SIGKILLed while it holds four acknowledged requests whose senders (`retarget
// request` without --wait) have already exited, so no durable copy of them is left on the
// bus: the restarted planner replays its journal and every one of them is flown and ends once.
TEST(Lifecycle, PlannerKilledWithFourAcknowledgedRequestsOfExitedSendersAnswersThemAfterRestart) {
  System system(RETARGET_TEST_NAME, nullptr, {{"RETARGET_FAULT_SOLVE_DELAY_S", "60"}});
  const std::vector<std::pair<std::string, double>> targets = {{"sc-a", 40.0}, {"sc-b", -30.0}, {"sc-c", 70.0},
                                                               {"sc-d", -55.0}};
  for (const auto& [vehicle, psi] : targets) {
    test::ChildProcess sender({RETARGET_PROCESS_RETARGET, "request", "--domain-id", std::to_string(system.domain()),
                               "--config", system.config_dir(), "--vehicle", vehicle, "--psi-deg",
                               std::to_string(psi)});
    const auto status = sender.WaitForExit(seconds(20));
    ASSERT_TRUE(status && status->Succeeded()) << sender.Describe();  // exits once acknowledged
  }
  std::map<std::string, std::map<std::uint64_t, std::uint64_t>> admitted;
  for (const auto& [vehicle, psi] : targets) {
    admitted[vehicle] = Admissions(system, vehicle);
    ASSERT_EQ(admitted[vehicle].size(), 1u) << vehicle << "\n" << system.Describe();
    const std::uint64_t id = admitted[vehicle].begin()->first;
    EXPECT_FALSE(system.WaitState(vehicle, id, msg::RetargetState::PLANNED, milliseconds(1))) << "solved already";
  }
  system.planner().Kill();
  system.StartPlanner();
  for (const auto& [vehicle, psi] : targets) {
    const std::uint64_t id = admitted[vehicle].begin()->first;
    const auto f = system.WaitFinal(vehicle, id, seconds(40));
    ASSERT_TRUE(f) << vehicle << "\n" << system.Describe();
    EXPECT_EQ(f->state(), msg::RetargetState::COMPLETED) << vehicle << ": " << Show(f);
    EXPECT_LE(std::abs(f->pointing_error_rad()), 1e-6) << vehicle << ": " << Show(f);
    const auto t = system.LatestTelemetry(vehicle);
    ASSERT_TRUE(t);
    EXPECT_EQ(t->active_request_id(), id);
  }
  std::this_thread::sleep_for(seconds(1));
  for (const auto& [vehicle, requests] : admitted) ExpectExactlyOnce(system, vehicle, requests);
}

// `retarget request --wait --json` reports the final state the request reached, whichever it
// is, with the exit code of the table (0 completed, 1 any other final state): three CLIs at
// once, one preempted by the next, one for a vehicle the planner does not know.
TEST(Lifecycle, RequestWaitReportsTheFinalStateReachedAndItsExitCode) {
  System system(RETARGET_TEST_NAME);
  auto cli = [&](const std::string& vehicle, double psi, bool from_current) {
    std::vector<std::string> argv{RETARGET_PROCESS_RETARGET, "request", "--domain-id", std::to_string(system.domain()),
                                  "--config", system.config_dir(), "--vehicle", vehicle, "--psi-deg",
                                  std::to_string(psi), "--wait", "--json", "--timeout", "60"};
    if (from_current) argv.push_back("--from-current");
    return std::make_unique<test::ChildProcess>(argv);
  };
  auto first = cli("sc-c", 150.0, false);
  // Wait until the first is executing, then preempt it from a second CLI.
  bool executing = false;
  for (int i = 0; i < 400 && !executing; ++i) {
    for (const auto& st : system.AllStatuses()) {
      executing |= st.vehicle_id() == "sc-c" && st.state() == msg::RetargetState::EXECUTING;
    }
    std::this_thread::sleep_for(milliseconds(50));
  }
  ASSERT_TRUE(executing) << first->Describe();
  auto second = cli("sc-c", -20.0, true);
  auto unknown = cli("sc-zz", 10.0, false);
  struct Expect {
    test::ChildProcess* process;
    const char* state;
    int exit_code;
  } cases[] = {{first.get(), "\"state\":\"aborted\"", 1},
               {second.get(), "\"state\":\"completed\"", 0},
               {unknown.get(), "\"state\":\"rejected\"", 1}};
  for (const Expect& c : cases) {
    const auto status = c.process->WaitForExit(seconds(60));
    ASSERT_TRUE(status) << c.process->Describe();
    EXPECT_EQ(status->exit_code, c.exit_code) << c.process->Describe();
    EXPECT_TRUE(c.process->WaitForStdout(c.state, seconds(1))) << c.state << "\n" << c.process->Describe();
  }
}

// The plant SIGKILLed mid-manoeuvre and restarted: the request in flight is aborted once
// (telemetry lost), and after the restart the next request completes.
TEST(Lifecycle, PlantKilledAndRestartedAbortsTheRequestOnceAndServesTheNext) {
  System system(RETARGET_TEST_NAME);
  const std::uint64_t id = system.Send("sc-d", 120.0);
  ASSERT_TRUE(system.WaitState("sc-d", id, msg::RetargetState::EXECUTING, seconds(20))) << system.Describe();
  const auto start = system.LatestTelemetry("sc-d");
  ASSERT_TRUE(system.WaitTelemetry("sc-d", start->sim_time() + 0.3, seconds(5)));
  system.plant().Kill();
  const auto aborted = system.WaitFinal("sc-d", id, seconds(5));
  ASSERT_TRUE(aborted) << system.Describe();
  EXPECT_EQ(aborted->state(), msg::RetargetState::ABORTED) << Show(aborted);
  system.StartPlant();
  ASSERT_TRUE(system.WaitTelemetry("sc-d", -1.0, seconds(10)));
  const double restarted_at = system.LatestTelemetry("sc-d")->sim_time();
  ASSERT_TRUE(system.WaitTelemetry("sc-d", restarted_at + 0.3, seconds(5)));
  const std::uint64_t next = system.Send("sc-d", 45.0);
  const auto done = system.WaitFinal("sc-d", next, seconds(30));
  ASSERT_TRUE(done) << system.Describe();
  EXPECT_EQ(done->state(), msg::RetargetState::COMPLETED) << Show(done);
  EXPECT_LE(std::abs(done->pointing_error_rad()), 1e-6) << Show(done);
  std::this_thread::sleep_for(seconds(1));
  const auto admitted = Admissions(system, "sc-d");
  EXPECT_EQ(admitted.size(), 2u);
  ExpectExactlyOnce(system, "sc-d", admitted);
}

}  // namespace retarget::e2e
