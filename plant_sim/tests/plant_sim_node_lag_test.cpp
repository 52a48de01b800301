// plant_sim.node_lag: the node's real-time loop says how far it falls behind (issue 10). Its
// loop thread is stalled once for 0.4 s (inside keep_running, which the loop calls on that
// thread), far more than the 0.05 s telemetry period: the samples due meanwhile are late by a
// lower bound this test controls, whatever the machine's load; the loop then catches up.
// And a loop that stays behind (stalled at every turn) still takes the commands.
#include "retarget/common/config.hpp"
#include "retarget/dds/participant.hpp"
#include "retarget/dds/writer.hpp"
#include "retarget/plant_sim_node/plant_sim_node.hpp"
#include "retarget/test/domain_id.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

namespace retarget::plant_sim_node {
namespace {

dds::ParticipantOptions TestParticipant(const char* name) {
  dds::ParticipantOptions po;
  po.domain_id = test::UniqueDomainId(RETARGET_TEST_NAME);
  po.profiles_file = dds::ProfilesFileIn(RETARGET_TEST_CONFIG_DIR);
  po.name = name;
  return po;
}

config::Fleet ShippedFleet() {
  return config::LoadFleet(config::ConfigPath(RETARGET_TEST_CONFIG_DIR, "vehicles.yaml"));
}

TEST(PlantSimNodeLag, AStalledLoopCountsItsLateSamplesAndItsLag) {
  dds::Participant participant(TestParticipant("plant_sim_node_lag_test"));
  // 20 samples per time unit, real-time factor 1.
  PlantSimNode node(participant, ShippedFleet(), sim::PlantSimSettings{});

  bool stalled = false;
  double lag_before_stall = -1.0;
  node.Run([&] {
    if (!stalled && node.sim_time() >= 0.25) {
      lag_before_stall = node.counters().max_lag_s;
      stalled = true;
      std::this_thread::sleep_for(std::chrono::milliseconds(400));
    }
    return node.sim_time() < 1.5;
  });

  const NodeCounters c = node.counters();
  ASSERT_TRUE(stalled);
  // The instant due just after the stall began was computed >= 0.4 s - one period late.
  EXPECT_GE(c.max_lag_s, 0.35) << "late samples " << c.late_samples;
  EXPECT_GE(c.late_samples, 1u);
  // It caught up (four vehicles are cheap): the lag of the last sample is below the largest.
  EXPECT_LT(c.lag_s, c.max_lag_s);
  EXPECT_LT(lag_before_stall, c.max_lag_s);
}

// Stalled 0.06 s at every turn (> the 0.05 s period), the loop never waits for a sample's due
// time, where it used to take the commands: they must be taken all the same.
TEST(PlantSimNodeLag, ALoopAlwaysBehindStillTakesCommands) {
  dds::Participant participant(TestParticipant("plant_sim_node_lag_test"));
  dds::Participant client(TestParticipant("plant_sim_node_lag_test_client"));
  const config::Fleet fleet = ShippedFleet();
  PlantSimNode node(participant, fleet, sim::PlantSimSettings{});
  dds::Writer<msg::TorqueCommand> commands(client);
  ASSERT_TRUE(commands.WaitForReaders(1, std::chrono::seconds(30)));
  sim::Command hold;
  hold.vehicle_id = fleet.vehicles.front().id;
  hold.command_id = 7;
  hold.hold = true;
  ASSERT_TRUE(commands.Write(ToMessage(hold, 0.0)));

  node.Run([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(60));
    return node.sim_time() < 0.5;
  });
  const NodeCounters c = node.counters();
  EXPECT_GE(c.late_samples, 5u);  // behind at every turn
  EXPECT_EQ(c.commands_accepted, 1u) << "refused " << c.commands_refused;
}

}  // namespace
}  // namespace retarget::plant_sim_node
