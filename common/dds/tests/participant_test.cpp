// In-process tests of Participant, Writer<T> and Reader<T>: bad set-up gives DdsError with a
// message naming the problem; delivery, vehicle filter, late-joiner history, deadlines,
// incompatible QoS and the generated types' size bounds. One process, its own domain.
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <regex>
#include <thread>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "retarget/dds/blocking_queue.hpp"
#include "retarget/dds/detail/endpoints.hpp"
#include "retarget/dds/participant.hpp"
#include "retarget/dds/reader.hpp"
#include "retarget/dds/writer.hpp"
#include "retarget/test/domain_id.hpp"
#include "retarget/test/files.hpp"

namespace retarget::dds {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

// Drake-style: the statement throws DdsError and its message matches the regex.
#define EXPECT_DDS_ERROR(statement, pattern)                                                     \
  do {                                                                                           \
    try {                                                                                        \
      statement;                                                                                 \
      ADD_FAILURE() << "expected DdsError matching '" << (pattern) << "'";                       \
    } catch (const DdsError& error) {                                                            \
      EXPECT_TRUE(std::regex_search(error.what(), std::regex(pattern)))                          \
          << "message: " << error.what() << "\nexpected to match: " << (pattern);                \
    }                                                                                            \
  } while (false)

ParticipantOptions TestOptions() {
  ParticipantOptions options;
  options.domain_id = test::UniqueDomainId(RETARGET_TEST_NAME);
  return options;
}

msg::RetargetStatus Status(const std::string& vehicle, unsigned long long request_id) {
  msg::RetargetStatus status;
  status.vehicle_id(vehicle);
  status.request_id(request_id);
  status.source(msg::StatusSource::SOURCE_OTHER);
  status.state(msg::RetargetState::RECEIVED);
  status.reason("unit test");
  return status;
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

// ------------------------------------------------------------------- set-up errors

TEST(Participant, TheLeaseDurationOptionReplacesTheProfilesAndIsChecked) {
  // The CLI announces kCliLeaseDurationS (README "Many CLIs at once"); the processes keep the
  // profile's 4 s.
  ParticipantOptions options = TestOptions();
  options.lease_duration_s = kCliLeaseDurationS;
  Participant cli(options);
  EXPECT_EQ(cli.core()->participant()->get_qos().wire_protocol().builtin.discovery_config.leaseDuration.seconds, 300);
  Participant process(TestOptions());
  EXPECT_EQ(process.core()->participant()->get_qos().wire_protocol().builtin.discovery_config.leaseDuration.seconds, 4);
  ParticipantOptions too_short = TestOptions();
  too_short.lease_duration_s = 0.5;  // not above the 1 s announcement period
  EXPECT_THROW(Participant{too_short}, DdsError);
}

TEST(ParticipantErrors, DomainIdOutOfRange) {
  ParticipantOptions options = TestOptions();
  options.domain_id = -1;
  EXPECT_DDS_ERROR(Participant{options}, "DDS domain id -1 is out of range: use 0\\.\\.232");
  options.domain_id = 233;
  EXPECT_DDS_ERROR(Participant{options}, "DDS domain id 233 is out of range");
  EXPECT_DDS_ERROR(ValidateDomainId(1LL << 40), "DDS domain id 1099511627776 is out of range");
  EXPECT_NO_THROW(ValidateDomainId(0));
  EXPECT_NO_THROW(ValidateDomainId(232));
}

TEST(ParticipantErrors, MissingProfilesFileNamesItAndTheOption) {
  ParticipantOptions options = TestOptions();
  options.profiles_file = "/nonexistent/config/dds_profiles.xml";
  EXPECT_DDS_ERROR(Participant{options},
                   "'/nonexistent/config/dds_profiles.xml' does not exist or is not a file: pass --config DIR");
  options.profiles_file = test::MakeTempDir("retarget-dds-test");  // a folder, not a file
  EXPECT_DDS_ERROR(Participant{options}, "does not exist or is not a file");
}

TEST(ParticipantErrors, InvalidXml) {
  const std::string path = test::MakeTempDir("retarget-dds-test") + "/broken_profiles.xml";
  std::ofstream(path) << "<dds><profiles><participant profile_name=\"x\"><rtps></profiles></dds>\n";
  ParticipantOptions options = TestOptions();
  options.profiles_file = path;
  EXPECT_DDS_ERROR(Participant{options}, "broken_profiles.xml' could not be loaded: it is not valid Fast DDS 2.9 XML");
}

TEST(ParticipantErrors, UnknownProfiles) {
  ParticipantOptions options = TestOptions();
  options.participant_profile = "no_such_participant";
  EXPECT_DDS_ERROR(Participant{options}, "dds_profiles.xml' has no participant profile 'no_such_participant'");

  Participant participant(TestOptions());
  WriterOptions writer_options;
  writer_options.profile = "no_such_writer";
  EXPECT_DDS_ERROR(Writer<msg::RetargetStatus>(participant, writer_options),
                   "has no data_writer profile 'no_such_writer'");
  ReaderOptions<msg::RetargetStatus> reader_options;
  reader_options.profile = "no_such_reader";
  EXPECT_DDS_ERROR(Reader<msg::RetargetStatus>(participant, reader_options),
                   "has no data_reader profile 'no_such_reader'");
}

TEST(ParticipantErrors, BadDeadlines) {
  Participant participant(TestOptions());
  for (double bad : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity(), 3e9}) {
    WriterOptions writer_options;
    writer_options.deadline_s = bad;
    EXPECT_DDS_ERROR(Writer<msg::Telemetry>(participant, writer_options),
                     "deadline_s of the writer of DDS topic 'retarget/telemetry' is .*: it must be a positive, "
                     "finite number of seconds");
    ReaderOptions<msg::Telemetry> reader_options;
    reader_options.deadline_s = bad;
    EXPECT_DDS_ERROR(Reader<msg::Telemetry>(participant, reader_options),
                     "deadline_s of the reader of DDS topic 'retarget/telemetry'");
  }
}

TEST(ParticipantErrors, TopicNameWithTwoTypes) {
  Participant participant(TestOptions());
  Writer<msg::RetargetStatus> status(participant);
  WriterOptions options;
  options.topic_name = std::string(topic::kStatus);
  options.profile = std::string(profile::kTelemetryWriter);
  EXPECT_DDS_ERROR(Writer<msg::Telemetry>(participant, options),
                   "DDS topic 'retarget/status' already exists with type 'retarget::msg::RetargetStatus', not "
                   "'retarget::msg::TelemetryBatch'");
}

// ------------------------------------------------------------------- behaviour

TEST(Participant, SeveralInOneProcessShareTheProfilesFile) {
  Participant first(TestOptions());
  Participant second(TestOptions());
  EXPECT_EQ(first.profiles_file(), second.profiles_file());
  Writer<msg::RetargetStatus> writer(first);
  Reader<msg::RetargetStatus> reader(second);
  EXPECT_TRUE(writer.WaitForReaders(1, seconds(10)));
  ASSERT_TRUE(writer.Write(Status("sc-a", 1)));
  const auto received = Collect(reader, 1, seconds(10));
  ASSERT_EQ(received.size(), 1u);
  EXPECT_EQ(received[0].vehicle_id(), "sc-a");
  EXPECT_EQ(received[0].request_id(), 1u);
  EXPECT_EQ(received[0].reason(), "unit test");
}

TEST(Participant, EndpointsMayOutliveTheParticipantObject) {
  auto participant = std::make_unique<Participant>(TestOptions());
  Writer<msg::RetargetStatus> writer(*participant);
  Reader<msg::RetargetStatus> reader(*participant);
  participant.reset();  // the DDS entities stay alive while endpoints use them
  EXPECT_TRUE(writer.WaitForReaders(1, seconds(10)));
  EXPECT_TRUE(writer.Write(Status("sc-a", 2)));
  EXPECT_EQ(Collect(reader, 1, seconds(10)).size(), 1u);
}

TEST(Reader, VehicleFilterAtTheApplicationLevel) {
  Participant participant(TestOptions());
  Writer<msg::RetargetStatus> writer(participant);
  ReaderOptions<msg::RetargetStatus> options;
  options.vehicle_ids = {"sc-b"};
  Reader<msg::RetargetStatus> reader(participant, options);
  ASSERT_TRUE(writer.WaitForReaders(1, seconds(10)));
  for (unsigned long long id = 1; id <= 4; ++id) ASSERT_TRUE(writer.Write(Status(id % 2 ? "sc-a" : "sc-b", id)));
  const auto received = Collect(reader, 2, seconds(10));
  ASSERT_EQ(received.size(), 2u);
  EXPECT_EQ(received[0].request_id(), 2u);
  EXPECT_EQ(received[1].request_id(), 4u);
  EXPECT_FALSE(reader.WaitFor(milliseconds(200)).has_value());
  EXPECT_EQ(reader.ReceivedCount(), 4u);
  EXPECT_EQ(reader.FilteredOutCount(), 2u);

  reader.SetVehicleFilter({});  // every vehicle again
  ASSERT_TRUE(writer.Write(Status("sc-a", 5)));
  const auto after = Collect(reader, 1, seconds(10));
  ASSERT_EQ(after.size(), 1u);
  EXPECT_EQ(after[0].vehicle_id(), "sc-a");
}

TEST(Reader, TelemetryBatchesAreDeliveredSampleBySampleEachCheckedOnItsOwn) {
  Participant participant(TestOptions());
  Writer<msg::Telemetry> writer(participant);
  ReaderOptions<msg::Telemetry> options;
  options.vehicle_ids = {"sc-a", "sc-c", "sc-d"};
  Reader<msg::Telemetry> reader(participant, options);
  ASSERT_TRUE(writer.WaitForReaders(1, seconds(10)));
  std::vector<msg::Telemetry> group(4);
  const char* ids[] = {"sc-a", "sc-b", "sc-c", "sc-d"};
  for (std::size_t i = 0; i < group.size(); ++i) {
    group[i].vehicle_id(ids[i]);
    group[i].sim_time(1.5);
    group[i].state({0.1 * static_cast<double>(i), 0, 0, 0});
  }
  group[2].state({0, std::numeric_limits<double>::quiet_NaN(), 0, 0});  // sc-c: invalid, dropped alone
  ASSERT_TRUE(writer.WriteBatch("sc-a", group.data(), group.size()));
  const auto received = Collect(reader, 2, seconds(10));
  ASSERT_EQ(received.size(), 2u);
  EXPECT_EQ(received[0].vehicle_id(), "sc-a");
  EXPECT_EQ(received[1].vehicle_id(), "sc-d");  // sc-b filtered out, sc-c invalid
  EXPECT_EQ(received[1].state()[0], 0.1 * 3);
  EXPECT_FALSE(reader.WaitFor(milliseconds(200)).has_value());
  EXPECT_EQ(reader.ReceivedCount(), 4u);  // samples, not batches
  EXPECT_EQ(reader.FilteredOutCount(), 1u);
  EXPECT_EQ(reader.InvalidCount(), 1u);
  // Beyond the batch bound or with an id beyond its bound: refused when written, nothing sent.
  std::vector<msg::Telemetry> too_many(kMaxTelemetryBatch + 1, group[0]);
  EXPECT_FALSE(writer.WriteBatch("sc-a", too_many.data(), too_many.size()));
  group[0].vehicle_id(std::string(kMaxVehicleIdLength + 1, 'v'));
  EXPECT_FALSE(writer.WriteBatch("sc-a", group.data(), 1));
  EXPECT_FALSE(writer.WriteBatch(std::string(kMaxVehicleIdLength + 1, 'g'), group.data() + 1, 1));
  EXPECT_EQ(writer.WriteFailures(), 3u);
  // Write() of one sample is a batch of one, keyed by the vehicle.
  ASSERT_TRUE(writer.Write(group[3]));
  const auto one = Collect(reader, 1, seconds(10));
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].vehicle_id(), "sc-d");
}

TEST(Reader, CallbackInsteadOfTheQueue) {
  Participant participant(TestOptions());
  Writer<msg::RetargetStatus> writer(participant);
  auto node_queue = std::make_shared<BlockingQueue<msg::RetargetStatus>>();
  ReaderOptions<msg::RetargetStatus> options;
  options.on_sample = [node_queue](const msg::RetargetStatus& status) { node_queue->Push(status); };
  Reader<msg::RetargetStatus> reader(participant, options);
  ASSERT_TRUE(writer.WaitForReaders(1, seconds(10)));
  ASSERT_TRUE(writer.Write(Status("sc-c", 9)));
  const auto delivered = node_queue->PopFor(seconds(10));
  ASSERT_TRUE(delivered.has_value());
  EXPECT_EQ(delivered->request_id(), 9u);
  EXPECT_FALSE(reader.Take().has_value());
}

TEST(Reader, LateJoinerGetsTheNewestDurableSamplesPerVehicle) {
  Participant participant(TestOptions());
  Writer<msg::RetargetRequest> writer(participant);
  for (unsigned long long id = 1; id <= 12; ++id) {
    for (const char* vehicle : {"sc-a", "sc-b"}) {
      msg::RetargetRequest request;
      request.vehicle_id(vehicle);
      request.request_id(id);
      request.target_distance(10.0);  // a valid request: the reader drops invalid ones
      ASSERT_TRUE(writer.Write(request));
    }
  }
  Reader<msg::RetargetRequest> late(participant);  // request depth 8 per vehicle
  const auto received = Collect(late, 16, seconds(10));
  ASSERT_EQ(received.size(), 16u);
  std::vector<unsigned long long> a_ids, b_ids;
  for (const auto& request : received) (request.vehicle_id() == "sc-a" ? a_ids : b_ids).push_back(request.request_id());
  const std::vector<unsigned long long> newest{5, 6, 7, 8, 9, 10, 11, 12};
  EXPECT_EQ(a_ids, newest);
  EXPECT_EQ(b_ids, newest);
  EXPECT_FALSE(late.WaitFor(milliseconds(200)).has_value());

  ReaderOptions<msg::RetargetRequest> volatile_options;
  volatile_options.receive_durable_history = false;
  Reader<msg::RetargetRequest> fresh(participant, volatile_options);
  ASSERT_TRUE(fresh.WaitForWriters(1, seconds(10)));
  EXPECT_FALSE(fresh.WaitFor(milliseconds(300)).has_value()) << "a VOLATILE reader got durable history";
}

TEST(Reader, DeadlineMissedNamesTheVehicle) {
  Participant participant(TestOptions());
  WriterOptions writer_options;
  writer_options.deadline_s = 0.05;
  Writer<msg::Telemetry> writer(participant, writer_options);
  auto missed = std::make_shared<BlockingQueue<DeadlineMissed>>();
  ReaderOptions<msg::Telemetry> options;
  options.deadline_s = 0.1;
  options.on_deadline_missed = [missed](const DeadlineMissed& event) { missed->Push(event); };
  Reader<msg::Telemetry> reader(participant, options);
  ASSERT_TRUE(writer.WaitForReaders(1, seconds(10)));
  msg::Telemetry telemetry;
  telemetry.vehicle_id("sc-d");
  for (int i = 0; i < 5; ++i) {
    telemetry.sim_time(0.02 * i);
    ASSERT_TRUE(writer.Write(telemetry));
    std::this_thread::sleep_for(milliseconds(20));
  }
  EXPECT_EQ(Collect(reader, 5, seconds(5)).size(), 5u);
  EXPECT_FALSE(missed->TryPop().has_value()) << "deadline reported while samples were flowing";
  const auto stopped = std::chrono::steady_clock::now();
  const auto event = missed->PopFor(seconds(5));
  ASSERT_TRUE(event.has_value());
  EXPECT_EQ(event->vehicle_id, "sc-d");
  EXPECT_GE(event->total_count, 1u);
  EXPECT_LT(std::chrono::steady_clock::now() - stopped, milliseconds(600));
  EXPECT_GE(reader.DeadlineMissedCount(), 1u);
  EXPECT_GE(writer.OfferedDeadlineMissedCount(), 1u);
}

TEST(Reader, IncompatibleDeadlineIsCountedAndDoesNotMatch) {
  Participant participant(TestOptions());
  Writer<msg::Telemetry> writer(participant);  // offers 100 ms (profile)
  ReaderOptions<msg::Telemetry> options;
  options.deadline_s = 0.05;                   // requests 50 ms: stricter than offered
  Reader<msg::Telemetry> reader(participant, options);
  const auto deadline = std::chrono::steady_clock::now() + seconds(10);
  while (reader.IncompatibleQosCount() == 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(milliseconds(10));
  }
  EXPECT_GE(reader.IncompatibleQosCount(), 1u);
  EXPECT_GE(writer.IncompatibleQosCount(), 1u);
  EXPECT_EQ(reader.MatchedWriters(), 0);
  EXPECT_FALSE(writer.WaitForReaders(1, milliseconds(200)));
}

TEST(Writer, SamplesAtTheIdlBoundsArriveIntactAndBeyondThemAreRefused) {
  // The IDL bounds segment lists to 64 and reasons to 1024 characters (bounds.hpp). The
  // largest schedule the IDL allows arrives intact; one more segment is refused before
  // writing, naming the bound; a longer reason arrives cut to the bound, with the marker.
  Participant participant(TestOptions());
  Writer<msg::TorqueSchedule> writer(participant);
  Reader<msg::TorqueSchedule> reader(participant);
  ASSERT_TRUE(writer.WaitForReaders(1, seconds(10)));
  auto schedule_with = [](std::size_t segments, std::size_t reason_length) {
    msg::TorqueSchedule schedule;
    schedule.vehicle_id("sc-c");
    schedule.request_id(segments);
    schedule.target_distance(10.0);
    std::vector<msg::TorqueSegment> list(segments);
    for (std::size_t i = 0; i < segments; ++i) {  // valid segments: the reader drops invalid samples
      list[i].start_time(static_cast<double>(i));
      list[i].end_time(static_cast<double>(i + 1));
      list[i].u1(i % 2 ? 1.0 : -1.0);
    }
    schedule.segments(list);
    schedule.u1_switch_times(std::vector<double>(kMaxSwitchTimes, 0.5));
    SetReason(schedule, std::string(reason_length, 'r'));
    return schedule;
  };
  for (std::size_t segments : {std::size_t{10}, kMaxSegments}) {
    const msg::TorqueSchedule schedule = schedule_with(segments, kMaxReasonLength - 1);
    ASSERT_TRUE(writer.Write(schedule)) << segments << " segments";
    const auto received = Collect(reader, 1, seconds(10));
    ASSERT_EQ(received.size(), 1u) << segments << " segments";
    EXPECT_EQ(received[0], schedule) << segments << " segments";
  }
  EXPECT_EQ(writer.WriteFailures(), 0u);

  EXPECT_FALSE(writer.Write(schedule_with(kMaxSegments + 1, 10)));
  EXPECT_FALSE(writer.Write(schedule_with(5000, 10)));
  msg::TorqueSchedule too_many_switches = schedule_with(1, 10);
  too_many_switches.u2_switch_times(std::vector<double>(kMaxSwitchTimes + 1, 0.5));
  EXPECT_FALSE(writer.Write(too_many_switches));
  EXPECT_EQ(writer.WriteFailures(), 3u);
  EXPECT_TRUE(Collect(reader, 1, milliseconds(300)).empty()) << "a refused sample was sent";

  // 15,000 characters: cut to the bound by SetReason, marker at the end.
  ASSERT_TRUE(writer.Write(schedule_with(3, 15000)));
  auto received = Collect(reader, 1, seconds(10));
  ASSERT_EQ(received.size(), 1u);
  std::string reason = received[0].reason().to_string();
  EXPECT_EQ(reason.size(), kMaxReasonLength);
  EXPECT_EQ(reason.substr(reason.size() - kTruncationMarker.size()), kTruncationMarker);
  // Assigned directly, the generated fixed_string cuts silently: the writer adds the marker.
  msg::TorqueSchedule direct = schedule_with(3, 10);
  direct.reason(std::string(15000, 'd'));
  ASSERT_TRUE(writer.Write(direct));
  received = Collect(reader, 1, seconds(10));
  ASSERT_EQ(received.size(), 1u);
  reason = received[0].reason().to_string();
  EXPECT_EQ(reason.size(), kMaxReasonLength);
  EXPECT_EQ(reason.substr(reason.size() - kTruncationMarker.size()), kTruncationMarker);
}

TEST(Writer, VehicleIdsBeyondTheKeyBoundAreRefusedNotAborted) {
  // A 300-character vehicle id ended the process with fastcdr's NotEnoughMemoryException
  // when it was serialised as the key; it is refused before writing.
  Participant participant(TestOptions());
  Writer<msg::RetargetRequest> writer(participant);
  msg::RetargetRequest request;
  request.vehicle_id(std::string(300, 'v'));
  request.request_id(1);
  request.target_distance(10.0);
  if (request.vehicle_id().size() > kMaxVehicleIdLength) {  // an unbounded IDL string
    EXPECT_FALSE(writer.Write(request));
    EXPECT_EQ(writer.WriteFailures(), 1u);
  } else {  // string<64>: the generated type cut it; it is written (the CLI and config refuse long ids)
    EXPECT_TRUE(writer.Write(request));
  }
  request.vehicle_id("");
  EXPECT_FALSE(writer.Write(request));
  request.vehicle_id(std::string(kMaxVehicleIdLength, 'v'));
  EXPECT_TRUE(writer.Write(request));
}

}  // namespace
}  // namespace retarget::dds
