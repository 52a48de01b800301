// Cross-process tests of retarget_dds with the QoS of config/dds_profiles.xml: a writer in one
// process reaches a reader in another, durable topics reach late joiners with the newest
// samples of every vehicle, telemetry is volatile and its loss is detected by the deadline.
// The peer is retarget_dds_probe, started and ended by pid (tests/support ChildProcess), on a
// domain of this test's own (UniqueDomainId).
#include <signal.h>

#include <chrono>
#include <iostream>
#include <map>
#include <optional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "probe_samples.hpp"
#include "retarget/dds/blocking_queue.hpp"
#include "retarget/dds/participant.hpp"
#include "retarget/dds/reader.hpp"
#include "retarget/dds/writer.hpp"
#include "retarget/test/child_process.hpp"
#include "retarget/test/domain_id.hpp"

namespace retarget::dds {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

int Domain() { return test::UniqueDomainId(RETARGET_TEST_NAME); }

std::vector<std::string> ProbeCommand(std::vector<std::string> arguments) {
  std::vector<std::string> argv{RETARGET_PROCESS_RETARGET_DDS_PROBE, "--domain-id", std::to_string(Domain())};
  argv.insert(argv.end(), arguments.begin(), arguments.end());
  return argv;
}

ParticipantOptions Options() {
  ParticipantOptions options;
  options.domain_id = Domain();
  options.name = "multiprocess_test";
  return options;
}

template <class T>
std::vector<T> Collect(Reader<T>& reader, std::size_t count, std::chrono::milliseconds timeout) {
  std::vector<T> samples;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (samples.size() < count && std::chrono::steady_clock::now() < deadline) {
    if (auto sample = reader.WaitFor(milliseconds(20))) samples.push_back(std::move(*sample));
  }
  return samples;
}

// Ids received per vehicle, in arrival order.
template <class T>
std::map<std::string, std::vector<unsigned long long>> IdsByVehicle(const std::vector<T>& samples) {
  std::map<std::string, std::vector<unsigned long long>> ids;
  for (const T& sample : samples) ids[std::string(sample.vehicle_id())].push_back(probe::IdOf(sample));
  return ids;
}

std::vector<unsigned long long> Range(unsigned long long first, unsigned long long last) {
  std::vector<unsigned long long> ids;
  for (auto id = first; id <= last; ++id) ids.push_back(id);
  return ids;
}

TEST(MultiProcess, DurableTopicsReachALateJoinerWithTheNewestSamplesOfEveryVehicle) {
  // The probe publishes 20 samples per vehicle on each durable topic, then stays up.
  test::ChildProcess probe(ProbeCommand({"--publish", "request,schedule,command,status", "--vehicles", "sc-a,sc-b",
                                         "--count", "20", "--linger-s", "60"}));
  ASSERT_TRUE(probe.WaitForStdout("published 160", seconds(30))) << probe.Describe();

  // Only now does this process join.
  Participant participant(Options());
  Reader<msg::RetargetRequest> requests(participant);
  Reader<msg::TorqueSchedule> schedules(participant);
  Reader<msg::TorqueCommand> commands(participant);
  Reader<msg::RetargetStatus> statuses(participant);
  ReaderOptions<msg::RetargetStatus> only_b;
  only_b.vehicle_ids = {"sc-b"};
  Reader<msg::RetargetStatus> statuses_of_b(participant, only_b);

  // KEEP_LAST per vehicle: request 8, schedule 8, command 1, status 16 (writer side).
  const auto request_ids = IdsByVehicle(Collect(requests, 16, seconds(20)));
  const auto schedule_list = Collect(schedules, 16, seconds(20));
  const auto command_ids = IdsByVehicle(Collect(commands, 2, seconds(20)));
  const auto status_ids = IdsByVehicle(Collect(statuses, 32, seconds(20)));
  const auto b_ids = IdsByVehicle(Collect(statuses_of_b, 16, seconds(20)));
  // Nothing beyond the depths arrives.
  std::this_thread::sleep_for(milliseconds(300));
  EXPECT_FALSE(requests.Take().has_value());
  EXPECT_FALSE(schedules.Take().has_value());
  EXPECT_FALSE(commands.Take().has_value());
  EXPECT_FALSE(statuses.Take().has_value());
  EXPECT_FALSE(statuses_of_b.Take().has_value());

  for (const char* vehicle : {"sc-a", "sc-b"}) {
    SCOPED_TRACE(vehicle);
    EXPECT_EQ(request_ids.at(vehicle), Range(13, 20));
    EXPECT_EQ(IdsByVehicle(schedule_list).at(vehicle), Range(13, 20));
    EXPECT_EQ(command_ids.at(vehicle), Range(20, 20));
    EXPECT_EQ(status_ids.at(vehicle), Range(5, 20));
  }
  EXPECT_EQ(b_ids.size(), 1u);
  EXPECT_EQ(b_ids.at("sc-b"), Range(5, 20));
  EXPECT_EQ(statuses_of_b.FilteredOutCount(), 16u);

  // The schedules arrived intact (10 segments, lists, scalars).
  for (const auto& schedule : schedule_list) {
    const auto expected = probe::ProbeSchedule(schedule.vehicle_id().to_string(), static_cast<int>(schedule.request_id()));
    EXPECT_EQ(schedule, expected) << "schedule " << schedule.vehicle_id() << " " << schedule.request_id();
  }

  // The probe shuts down cleanly on SIGTERM (process.hpp handlers), exit code 0.
  const test::ExitStatus status = probe.Stop(seconds(10));
  EXPECT_TRUE(status.Succeeded()) << probe.Describe();
  EXPECT_NE(probe.ReadStdout().find("bye"), std::string::npos) << probe.Describe();
}

TEST(MultiProcess, AWriterHereReachesALateReaderInAnotherProcess) {
  Participant participant(Options());
  Writer<msg::RetargetStatus> writer(participant);
  for (int id = 1; id <= 3; ++id) ASSERT_TRUE(writer.Write(probe::ProbeStatus("sc-c", id)));

  test::ChildProcess probe(ProbeCommand({"--subscribe", "status", "--expect", "3", "--timeout-s", "30"}));
  const auto status = probe.WaitForExit(seconds(40));
  ASSERT_TRUE(status.has_value()) << probe.Describe();
  EXPECT_TRUE(status->Succeeded()) << probe.Describe();
  const std::string out = probe.ReadStdout();
  EXPECT_NE(out.find("received sc-c 1\nreceived sc-c 2\nreceived sc-c 3\ndone 3"), std::string::npos)
      << probe.Describe();
}

TEST(MultiProcess, TheLargestScheduleTheIdlAllowsArrivesIntact) {
  // 64 segments, the IDL's bound (a writer refuses more, bounds.hpp).
  test::ChildProcess probe(ProbeCommand({"--publish", "schedule", "--vehicles", "sc-d", "--count", "2",
                                         "--segments", "64", "--linger-s", "60"}));
  ASSERT_TRUE(probe.WaitForStdout("published 2", seconds(30))) << probe.Describe();
  Participant participant(Options());
  Reader<msg::TorqueSchedule> reader(participant);
  const auto received = Collect(reader, 2, seconds(20));
  ASSERT_EQ(received.size(), 2u) << probe.Describe();
  for (const auto& schedule : received) {
    EXPECT_EQ(schedule.segments().size(), 64u);
    EXPECT_EQ(schedule, probe::ProbeSchedule("sc-d", static_cast<int>(schedule.request_id()), 64));
  }
  EXPECT_TRUE(probe.Stop(seconds(10)).Succeeded()) << probe.Describe();
}

TEST(MultiProcess, TelemetryIsVolatile) {
  test::ChildProcess probe(ProbeCommand({"--publish", "telemetry", "--vehicles", "sc-c", "--count", "5",
                                         "--rate-hz", "100", "--linger-s", "60"}));
  ASSERT_TRUE(probe.WaitForStdout("published 5", seconds(30))) << probe.Describe();
  Participant participant(Options());
  Reader<msg::Telemetry> reader(participant);
  ASSERT_TRUE(reader.WaitForWriters(1, seconds(20))) << probe.Describe();
  EXPECT_FALSE(reader.WaitFor(milliseconds(500)).has_value()) << "telemetry published before joining was replayed";
  EXPECT_TRUE(probe.Stop(seconds(10)).Succeeded()) << probe.Describe();
}

TEST(MultiProcess, LostTelemetryIsDetectedByTheReadersDeadline) {
  using Clock = std::chrono::steady_clock;
  struct Arrival {
    double sim_time;
    Clock::time_point at;
  };
  struct Miss {
    DeadlineMissed event;
    Clock::time_point at;
  };
  Participant participant(Options());
  auto arrivals = std::make_shared<BlockingQueue<Arrival>>();
  auto missed = std::make_shared<BlockingQueue<Miss>>();
  ReaderOptions<msg::Telemetry> options;  // profile: requests 250 ms; the probe offers 100 ms
  options.on_sample = [arrivals](const msg::Telemetry& sample) { arrivals->Push({sample.sim_time(), Clock::now()}); };
  options.on_deadline_missed = [missed](const DeadlineMissed& event) { missed->Push({event, Clock::now()}); };
  Reader<msg::Telemetry> reader(participant, options);

  test::ChildProcess probe(ProbeCommand({"--publish", "telemetry", "--vehicles", "sc-c", "--count", "0",
                                         "--rate-hz", "50", "--wait-readers", "1"}));
  std::vector<Arrival> flowing;
  const auto give_up = Clock::now() + seconds(30);
  while (flowing.size() < 25 && Clock::now() < give_up) {
    if (auto arrival = arrivals->PopFor(milliseconds(20))) flowing.push_back(*arrival);
  }
  ASSERT_EQ(flowing.size(), 25u) << probe.Describe();
  for (std::size_t i = 1; i < flowing.size(); ++i) {
    EXPECT_GT(flowing[i].sim_time, flowing[i - 1].sim_time) << "telemetry out of order";
  }
  EXPECT_EQ(reader.IncompatibleQosCount(), 0u);
  // While telemetry flows at 50 Hz a deadline miss may only report a real gap of about the
  // requested 250 ms (e.g. this shared machine stalled a process), never a spurious one.
  for (const Miss& miss : missed->PopAll()) {
    Clock::duration gap_before_miss = Clock::duration::max();
    for (const Arrival& arrival : flowing) {
      if (arrival.at <= miss.at) gap_before_miss = miss.at - arrival.at;
    }
    std::cout << "[          ] deadline missed while flowing, "
              << std::chrono::duration<double, std::milli>(gap_before_miss).count()
              << " ms after the previous sample (a stall of this machine)\n";
    EXPECT_GE(gap_before_miss, milliseconds(200)) << "spurious deadline miss for " << miss.event.vehicle_id;
  }

  // The plant "crashes": killed by pid, no goodbye.
  probe.Kill();
  const auto killed = Clock::now();
  std::optional<Miss> miss;
  while (Clock::now() < killed + seconds(5) && !(miss = missed->PopFor(milliseconds(20)))) {
  }
  ASSERT_TRUE(miss.has_value()) << "no deadline miss within 5 s of killing the writer";
  EXPECT_EQ(miss->event.vehicle_id, "sc-c");
  const auto noticed_after = miss->at - killed;
  // Requested period 250 ms from the last sample; allow scheduling slack on a loaded machine.
  EXPECT_LT(noticed_after, milliseconds(750));
  std::cout << "[          ] lost telemetry noticed "
            << std::chrono::duration<double, std::milli>(noticed_after).count() << " ms after the kill\n";
}

TEST(MultiProcess, AFrozenWriterIsReportedAndTelemetryResumes) {
  Participant participant(Options());
  auto missed = std::make_shared<BlockingQueue<DeadlineMissed>>();
  ReaderOptions<msg::Telemetry> options;
  options.on_deadline_missed = [missed](const DeadlineMissed& event) { missed->Push(event); };
  Reader<msg::Telemetry> reader(participant, options);
  test::ChildProcess probe(ProbeCommand({"--publish", "telemetry", "--vehicles", "sc-a", "--count", "0",
                                         "--rate-hz", "50", "--wait-readers", "1"}));
  ASSERT_EQ(Collect(reader, 10, seconds(30)).size(), 10u) << probe.Describe();
  missed->PopAll();

  ASSERT_TRUE(probe.SendSignal(SIGSTOP));  // the plant freezes (by pid)
  const auto event = missed->PopFor(seconds(5));
  ASSERT_TRUE(probe.SendSignal(SIGCONT));
  ASSERT_TRUE(event.has_value()) << "a writer frozen for seconds was not reported";
  EXPECT_EQ(event->vehicle_id, "sc-a");

  reader.TakeAll();
  const auto resumed = Collect(reader, 10, seconds(10));
  EXPECT_EQ(resumed.size(), 10u) << "telemetry did not resume after SIGCONT\n" << probe.Describe();
  EXPECT_TRUE(probe.Stop(seconds(10)).Succeeded()) << probe.Describe();
}

}  // namespace
}  // namespace retarget::dds
