// Two planners serving one fleet (issue 10, docs/PROTOCOL.md "Several planners"): each
// vehicle is served by one of them; one is SIGKILLed while it holds acknowledged requests
// that it is still solving (RETARGET_FAULT_SOLVE_DELAY_S), and a request arrives while
// nobody serves its vehicle. The survivor takes the dead planner's vehicles over: every
// acknowledged request ends exactly once, with a reason, and the newest is flown. The killed
// planner then restarts with its journal, gets its vehicles back and answers nothing again.
// Prints the time from the SIGKILL to the survivor's first answer (not asserted).
#include "retarget/planner_node/planner_service.hpp"
#include "system_fixture.hpp"

#include <set>

namespace retarget::e2e {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

// Planner ids that split the four vehicles between the two planners.
std::pair<std::string, std::string> SplittingIds() {
  const std::vector<std::string> vehicles{"sc-a", "sc-b", "sc-c", "sc-d"};
  for (int i = 1;; ++i) {
    const std::string a = "planner-a" + std::to_string(i), b = "planner-b" + std::to_string(i);
    int of_a = 0;
    for (const auto& v : vehicles) of_a += planner_node::PlannerService::OwnerOf({a, b}, v) == a;
    if (of_a == 2) return {a, b};
  }
}

// Every acknowledged operator request of `vehicle`: request id -> admission sequence.
std::map<std::uint64_t, std::uint64_t> Admitted(System& system, const std::string& vehicle) {
  std::map<std::uint64_t, std::uint64_t> seq_of;
  for (const auto& s : system.AllStatuses()) {
    if (s.vehicle_id() == vehicle && s.source() == msg::StatusSource::SOURCE_PLANNER &&
        s.state() == msg::RetargetState::RECEIVED && (s.request_id() >> 63) == 0) {
      seq_of[s.request_id()] = s.admission_seq();
    }
  }
  return seq_of;
}

// The distinct final states (state, reason) published about a request.
std::set<std::pair<int, std::string>> Finals(const RequestHistory& h) {
  std::set<std::pair<int, std::string>> finals;
  for (const auto& s : h.statuses) {
    if (dds::IsFinal(s.state())) finals.insert({static_cast<int>(s.state()), s.reason().to_string()});
  }
  return finals;
}

TEST(Failover, ASurvivingPlannerTakesOverAKilledPlannersVehiclesAndEveryRequestEndsOnce) {
  const auto split = SplittingIds();
  const std::string id_a = split.first, id_b = split.second;
  auto set_id = [](const std::string& dir, const std::string& id) {
    EditConfig(dir, "planner.yaml", "planner_id: \"\"", "planner_id: " + id);
  };
  // Planner A: every solve waits 60 s, so what it acknowledges is still pending when it dies.
  System system(
      RETARGET_TEST_NAME, [&](const std::string& dir) { set_id(dir, id_a); },
      {{"RETARGET_FAULT_SOLVE_DELAY_S", "60"}});
  // Planner B: its own config folder (its id) and state folder, solves at full speed.
  const std::string config_b = test::MakeTempDir("retarget-e2e-config-b");
  for (const char* file : {"vehicles.yaml", "plant_sim.yaml", "planner.yaml", "executor.yaml", "dds_profiles.xml"}) {
    std::ofstream(config_b + "/" + file) << test::ReadFile(system.config_dir() + "/" + file);
  }
  EditConfig(config_b, "planner.yaml", "planner_id: " + id_a, "planner_id: " + id_b);
  const std::string state_b = test::MakeTempDir("retarget-e2e-state-b");
  test::ChildProcess planner_b({RETARGET_PROCESS_PLANNER, "--domain-id", std::to_string(system.domain()), "--config",
                                config_b, "--duration", "250", "--state-dir", state_b});
  auto describe = [&] { return system.Describe() + planner_b.Describe(); };
  ASSERT_TRUE(planner_b.WaitForStdout("planner: ready", seconds(20))) << describe();

  std::vector<std::string> of_a, of_b;
  for (const std::string v : {"sc-a", "sc-b", "sc-c", "sc-d"}) {
    (planner_node::PlannerService::OwnerOf({id_a, id_b}, v) == id_a ? of_a : of_b).push_back(v);
  }
  for (const auto& v : of_b) {  // B serves its vehicles once A has let them go
    ASSERT_TRUE(planner_b.WaitForStdout(v + " taken over by planner '" + id_b + "'", seconds(20))) << describe();
    ASSERT_TRUE(system.planner().WaitForStdout(v + " is served by planner '" + id_b + "'", seconds(5))) << describe();
  }
  // B's vehicles are served by B (A would take 60 s).
  std::map<std::string, std::uint64_t> first_of_b;
  for (const auto& v : of_b) first_of_b[v] = system.Send(v, 45.0);
  for (const auto& [v, id] : first_of_b) {
    const auto f = system.WaitFinal(v, id, seconds(40));
    ASSERT_TRUE(f) << v << "\n" << describe();
    EXPECT_EQ(f->state(), msg::RetargetState::COMPLETED) << v << ": " << Show(f);
  }
  // A's vehicles: two acknowledged requests each (one solving, one queued behind it).
  std::map<std::string, std::vector<std::uint64_t>> sent;
  for (const auto& v : of_a) {
    for (const double psi : {40.0, 70.0}) {
      sent[v].push_back(system.Send(v, psi));
      ASSERT_TRUE(system.WaitState(v, sent[v].back(), msg::RetargetState::RECEIVED, seconds(10))) << describe();
    }
  }
  std::this_thread::sleep_for(milliseconds(300));
  for (const auto& [v, ids] : sent) {
    for (const std::uint64_t id : ids) EXPECT_FALSE(system.WaitState(v, id, msg::RetargetState::PLANNED, milliseconds(1)));
  }
  system.planner().Kill();
  const auto killed_at = std::chrono::steady_clock::now();
  // One more per vehicle while nobody serves it: read by B, admitted at the takeover.
  for (const auto& v : of_a) sent[v].push_back(system.Send(v, -30.0));

  for (const auto& [v, ids] : sent) {
    const auto last = system.WaitFinal(v, ids.back(), seconds(60));
    ASSERT_TRUE(last) << v << "\n" << describe();
    EXPECT_EQ(last->state(), msg::RetargetState::COMPLETED) << v << ": " << Show(last);
    EXPECT_LE(std::abs(last->pointing_error_rad()), 1e-6) << Show(last);
    EXPECT_TRUE(planner_b.WaitForStdout(v + " taken over by planner '" + id_b + "': admission floor 3, 2 acknowledged requests adopted, 0 ended, 1 unacknowledged admitted",
                                        seconds(1)))
        << describe();
  }
  // The figure: SIGKILL -> the survivor's first status about a request of a dead planner's vehicle.
  double first_answer_s = 1e9, planned_s = 1e9;
  for (const auto& [v, ids] : sent) {
    for (const std::uint64_t id : ids) {
      for (const auto state : {msg::RetargetState::RECEIVED, msg::RetargetState::ABORTED, msg::RetargetState::PLANNED}) {
        const auto at = system.ArrivalOf(v, id, state);
        if (!at || *at < killed_at) continue;
        const double s = std::chrono::duration<double>(*at - killed_at).count();
        first_answer_s = std::min(first_answer_s, s);
        if (state == msg::RetargetState::PLANNED) planned_s = std::min(planned_s, s);
      }
    }
  }
  std::printf("failover: SIGKILL -> survivor's first answer for a dead planner's vehicle %.3f s, -> first planned %.3f s "
              "(lease 2 s + takeover delay 2 s, shipped)\n",
              first_answer_s, planned_s);
  EXPECT_LT(first_answer_s, 30.0) << "sanity bound only";

  // Exactly once, and the newest admitted is the one flown: the older two were superseded.
  std::this_thread::sleep_for(seconds(1));
  for (const auto& [v, ids] : sent) {
    const auto admitted = Admitted(system, v);
    EXPECT_EQ(admitted.size(), ids.size()) << v;
    std::uint64_t previous_seq = 0;
    for (const std::uint64_t id : ids) {
      ASSERT_TRUE(admitted.count(id)) << v << " request " << id << " never acknowledged\n" << describe();
      EXPECT_GT(admitted.at(id), previous_seq) << "admission order of " << v;
      previous_seq = admitted.at(id);
      const auto f = system.WaitFinal(v, id, seconds(10));
      ASSERT_TRUE(f) << v << " request " << id << "\n" << describe();
      const RequestHistory h = system.History(v, id);
      EXPECT_EQ(Finals(h).size(), 1u) << v << " request " << id << ":\n" << ShowHistory(h);
      EXPECT_FALSE(f->reason().to_string().empty());
      if (id != ids.back()) {
        EXPECT_EQ(f->state(), msg::RetargetState::ABORTED) << Show(f);
      }
    }
  }

  // A restarts with its journal (and without the slow solves): it gets its vehicles back
  // once B has finished with them, and says nothing new about what B ended.
  std::map<std::pair<std::string, std::uint64_t>, std::size_t> said;
  for (const auto& [v, ids] : sent) {
    for (const std::uint64_t id : ids) said[{v, id}] = system.History(v, id).statuses.size();
  }
  system.StartPlanner();
  for (const auto& v : of_a) {
    ASSERT_TRUE(system.planner().WaitForStdout(v + " taken over by planner '" + id_a + "'", seconds(20))) << describe();
  }
  std::this_thread::sleep_for(seconds(2));
  for (const auto& [v, ids] : sent) {
    for (const std::uint64_t id : ids) {
      const RequestHistory h = system.History(v, id);
      EXPECT_EQ(Finals(h).size(), 1u) << v << " request " << id << ":\n" << ShowHistory(h);
      for (std::size_t i = said[{v, id}]; i < h.statuses.size(); ++i) {
        EXPECT_NE(h.statuses[i].source(), msg::StatusSource::SOURCE_PLANNER)
            << v << " request " << id << " answered again by a planner:\n" << ShowHistory(h);
      }
    }
  }
  for (const auto& v : of_a) {
    const std::uint64_t next = system.Send(v, 10.0);
    const auto f = system.WaitFinal(v, next, seconds(40));
    ASSERT_TRUE(f) << v << "\n" << describe();
    EXPECT_EQ(f->state(), msg::RetargetState::COMPLETED) << Show(f);
    EXPECT_GT(Admitted(system, v).at(next), Admitted(system, v).at(sent[v].back())) << "admission order of " << v;
  }
}

}  // namespace
}  // namespace retarget::e2e
