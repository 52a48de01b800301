// plant_sim.node_lag: the node's real-time loop says how far it falls behind (issue 10). Its
// loop thread is stalled once for 0.4 s (inside keep_running, which the loop calls on that
// thread), far more than the 0.05 s telemetry period: the samples due meanwhile are late by a
// lower bound this test controls, whatever the machine's load; the loop then catches up.
// And a loop that stays behind (stalled at every turn) still takes the commands.
#include "retarget/common/config.hpp"
#include "retarget/dds/participant.hpp"
#include "retarget/dds/reader.hpp"
#include "retarget/dds/writer.hpp"
#include "retarget/plant_sim_node/plant_sim_node.hpp"
#include "retarget/test/domain_id.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <map>
#include <string>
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

// Telemetry goes out in batches, one writer and one DDS sample per group of
// telemetry.group_size vehicles and instant (issue 10: the per-vehicle writes were the plant's
// largest cost at 1,000 vehicles); a reader still gets every vehicle's samples one by one.
TEST(PlantSimNodeLag, TelemetryGoesOutInBatchesOfTheGroupSize) {
  const config::Fleet fleet = ShippedFleet();
  ASSERT_EQ(fleet.vehicles.size(), 4u);
  dds::Participant participant(TestParticipant("plant_sim_node_batches_test"));
  dds::Participant client(TestParticipant("plant_sim_node_batches_client"));
  dds::Reader<msg::Telemetry> telemetry(client);
  sim::PlantSimSettings settings;
  settings.telemetry_group_size = 3;  // groups {sc-a, sc-b, sc-c} and {sc-d}
  PlantSimNode node(participant, fleet, settings);
  ASSERT_TRUE(telemetry.WaitForWriters(2, std::chrono::seconds(10)));
  node.Run([&] { return node.sim_time() < 0.5; });
  node.FlushTelemetry();
  const NodeCounters c = node.counters();
  ASSERT_GE(c.telemetry_samples, 8u);
  EXPECT_EQ(c.telemetry_samples % 4, 0u);
  EXPECT_EQ(c.telemetry_batches, c.telemetry_samples / 2);  // two batches per instant of four samples
  EXPECT_EQ(telemetry.MatchedWriters(), 2);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  std::map<std::string, int> per_vehicle;
  for (const msg::Telemetry& t : telemetry.TakeAll()) ++per_vehicle[t.vehicle_id()];
  ASSERT_EQ(per_vehicle.size(), 4u);
  for (const auto& [id, count] : per_vehicle) EXPECT_GE(count, 1) << id;
  EXPECT_EQ(per_vehicle["sc-a"], per_vehicle["sc-b"]);  // one batch carries both
  EXPECT_EQ(per_vehicle["sc-b"], per_vehicle["sc-c"]);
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
