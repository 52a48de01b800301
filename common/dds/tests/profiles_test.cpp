// config/dds_profiles.xml as Fast DDS 2.9 loads it: no parser warnings or errors, and every
// topic's writer and reader get the QoS the subsystem relies on (read back from the created
// DataWriter / DataReader, not from the file). In-process, own domain.
#include <chrono>
#include <iostream>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <fastdds/dds/log/Log.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <gtest/gtest.h>

#include "retarget/dds/participant.hpp"
#include "retarget/dds/reader.hpp"
#include "retarget/dds/writer.hpp"
#include "retarget/test/domain_id.hpp"

namespace retarget::dds {
namespace {

namespace fdds = eprosima::fastdds::dds;

// Collects every Fast DDS log entry of Warning or Error level, except one that says nothing
// about the profiles: the shared-memory transport's "Port N Zombie. Reset the port", logged
// when this participant reuses a /dev/shm port left by a process that was killed earlier
// (e.g. by the multi-process test's simulated crash). Those are printed, not counted.
class CollectingConsumer : public fdds::LogConsumer {
 public:
  explicit CollectingConsumer(std::shared_ptr<std::vector<std::string>> sink) : sink_(std::move(sink)) {}
  void Consume(const fdds::Log::Entry& entry) override {
    const std::string category = entry.context.category != nullptr ? entry.context.category : "";
    const std::string text = std::string(entry.kind == fdds::Log::Error ? "error" : "warning") + " [" + category +
                             "]: " + entry.message;
    std::lock_guard<std::mutex> lock(mutex_);
    if (entry.kind == fdds::Log::Warning && category == "RTPS_TRANSPORT_SHM" &&
        entry.message.find("Zombie. Reset the port") != std::string::npos) {
      std::cout << "[          ] not counted (stale /dev/shm port of a killed process): " << text << "\n";
      return;
    }
    sink_->push_back(text);
  }

 private:
  std::shared_ptr<std::vector<std::string>> sink_;
  std::mutex mutex_;
};

struct Expected {
  fdds::ReliabilityQosPolicyKind reliability;
  fdds::DurabilityQosPolicyKind durability;
  int writer_depth;
  int reader_depth;
  double writer_deadline_s;  // < 0: infinite
  double reader_deadline_s;
};

double Seconds(const eprosima::fastrtps::Duration_t& duration) {
  if (duration == eprosima::fastrtps::c_TimeInfinite) return -1.0;
  return duration.seconds + duration.nanosec * 1e-9;
}

template <class T>
void CheckTopic(Participant& participant, const Expected& expected) {
  const std::string topic(TopicTraits<T>::kTopicName);
  SCOPED_TRACE(topic);
  // Reader first: the writer is destroyed first, as a node should do (see reader.hpp).
  Reader<T> reader(participant);
  Writer<T> writer(participant);
  const fdds::DataWriterQos wq = writer.native()->get_qos();
  const fdds::DataReaderQos rq = reader.native()->get_qos();

  EXPECT_EQ(wq.reliability().kind, expected.reliability);
  EXPECT_EQ(rq.reliability().kind, expected.reliability);
  EXPECT_EQ(wq.durability().kind, expected.durability);
  EXPECT_EQ(rq.durability().kind, expected.durability);
  EXPECT_EQ(wq.history().kind, fdds::KEEP_LAST_HISTORY_QOS);
  EXPECT_EQ(rq.history().kind, fdds::KEEP_LAST_HISTORY_QOS);
  EXPECT_EQ(wq.history().depth, expected.writer_depth);
  EXPECT_EQ(rq.history().depth, expected.reader_depth);
  // Per vehicle instance: depth samples per instance, room for a 1024-vehicle fleet.
  EXPECT_EQ(wq.resource_limits().max_samples_per_instance, expected.writer_depth);
  EXPECT_EQ(rq.resource_limits().max_samples_per_instance, expected.reader_depth);
  EXPECT_EQ(wq.resource_limits().max_instances, 1024);
  EXPECT_EQ(rq.resource_limits().max_instances, 1024);
  EXPECT_GE(wq.resource_limits().max_samples, 1024 * expected.writer_depth);
  EXPECT_GE(rq.resource_limits().max_samples, 1024 * expected.reader_depth);
  EXPECT_DOUBLE_EQ(Seconds(wq.deadline().period), expected.writer_deadline_s);
  EXPECT_DOUBLE_EQ(Seconds(rq.deadline().period), expected.reader_deadline_s);

  // The two profiles of a topic are compatible: they match (in-process).
  EXPECT_TRUE(writer.WaitForReaders(1, std::chrono::seconds(10)));
  EXPECT_TRUE(reader.WaitForWriters(1, std::chrono::seconds(10)));
  EXPECT_EQ(writer.IncompatibleQosCount(), 0u);
  EXPECT_EQ(reader.IncompatibleQosCount(), 0u);
}

TEST(Profiles, LoadWithoutWarningsAndGiveTheDocumentedQos) {
  auto messages = std::make_shared<std::vector<std::string>>();
  fdds::Log::ClearConsumers();
  fdds::Log::RegisterConsumer(std::make_unique<CollectingConsumer>(messages));
  fdds::Log::SetVerbosity(fdds::Log::Warning);
  {
    ParticipantOptions options;  // default profiles file: the source tree's config/
    options.domain_id = test::UniqueDomainId(RETARGET_TEST_NAME);
    options.name = "profiles_test";
    Participant participant(options);
    EXPECT_EQ(participant.profiles_file(), ProfilesFileIn(DefaultConfigDir()));

    const auto participant_qos = participant.native()->get_qos();
    EXPECT_EQ(participant_qos.name().to_string(), "profiles_test");
    EXPECT_EQ(participant_qos.wire_protocol().builtin.discovery_config.leaseDuration.seconds, 4);
    EXPECT_EQ(participant_qos.wire_protocol().builtin.discovery_config.leaseDuration_announcementperiod.seconds, 1);
    // UDPv4 only: no shared-memory transport (see the comment in dds_profiles.xml).
    EXPECT_FALSE(participant_qos.transport().use_builtin_transports);
    ASSERT_EQ(participant_qos.transport().user_transports.size(), 1u);
    EXPECT_NE(dynamic_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor*>(
                  participant_qos.transport().user_transports.front().get()),
              nullptr);

    const auto reliable = fdds::RELIABLE_RELIABILITY_QOS;
    const auto durable = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
    CheckTopic<msg::RetargetRequest>(participant, {reliable, durable, 8, 8, -1.0, -1.0});
    CheckTopic<msg::TorqueSchedule>(participant, {reliable, durable, 8, 8, -1.0, -1.0});
    CheckTopic<msg::TorqueCommand>(participant, {reliable, durable, 1, 1, -1.0, -1.0});
    CheckTopic<msg::RetargetStatus>(participant, {reliable, durable, 16, 32, -1.0, -1.0});
    CheckTopic<msg::Telemetry>(participant,
                               {fdds::BEST_EFFORT_RELIABILITY_QOS, fdds::VOLATILE_DURABILITY_QOS, 1, 1, 0.1, 0.25});

    // Reliable writers repair losses quickly: heartbeat every 100 ms instead of 3 s.
    Writer<msg::TorqueCommand> command_writer(participant);
    const auto& heartbeat = command_writer.native()->get_qos().reliable_writer_qos().times.heartbeatPeriod;
    EXPECT_DOUBLE_EQ(Seconds(heartbeat), 0.1);
  }
  fdds::Log::Flush();
  std::string all;
  for (const std::string& message : *messages) all += message + "\n";
  EXPECT_TRUE(messages->empty()) << "Fast DDS logged while loading/using the profiles:\n" << all;
  fdds::Log::Reset();  // back to the default stdout consumer
}

}  // namespace
}  // namespace retarget::dds
