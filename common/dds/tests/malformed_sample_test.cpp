// A malformed sample on a topic must not end the reading process. A raw writer (same topic,
// same type name, arbitrary bytes) sends payloads that make the generated deserialisation
// throw fastcdr's BadParamException (found by tests/fuzz); the sample is dropped (by the
// guarded TopicDataType of topics.hpp, and Fast DDS 2.9 absorbs the exception too) and the
// next good one arrives.
#include <chrono>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "retarget/dds/detail/endpoints.hpp"
#include "retarget/dds/participant.hpp"
#include "retarget/dds/reader.hpp"
#include "retarget/test/domain_id.hpp"

namespace retarget::dds {
namespace {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::InstanceHandle_t;
using eprosima::fastrtps::rtps::SerializedPayload_t;

// Sends a std::string's bytes as the whole serialised payload, under another type's name.
class RawPayloadType : public fdds::TopicDataType {
 public:
  explicit RawPayloadType(const std::string& type_name) {
    setName(type_name.c_str());
    m_typeSize = 64 * 1024;
    m_isGetKeyDefined = true;
  }
  bool serialize(void* data, SerializedPayload_t* payload) override {
    const auto* bytes = static_cast<const std::string*>(data);
    if (bytes->size() > payload->max_size) return false;
    std::memcpy(payload->data, bytes->data(), bytes->size());
    payload->length = static_cast<std::uint32_t>(bytes->size());
    return true;
  }
  bool deserialize(SerializedPayload_t*, void*) override { return false; }
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] { return static_cast<std::uint32_t>(static_cast<std::string*>(data)->size()); };
  }
  void* createData() override { return new std::string(); }
  void deleteData(void* data) override { delete static_cast<std::string*>(data); }
  bool getKey(void*, InstanceHandle_t* handle, bool) override {
    *handle = InstanceHandle_t();
    handle->value[0] = 1;
    return true;
  }
};

std::string ReadCorpusFile(const std::string& name) {
  std::ifstream in(std::string(RETARGET_FUZZ_CORPUS_DIR) + "/" + name, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

TEST(MalformedSamples, AreDroppedAndDoNotEndTheReadingProcess) {
  ParticipantOptions options;
  options.domain_id = test::UniqueDomainId(RETARGET_TEST_NAME);
  Participant reading(options);
  Reader<msg::TorqueCommand> reader(reading);

  Participant raw_side(options);
  fdds::DomainParticipant* native = raw_side.core()->participant();
  fdds::TypeSupport raw_type(new RawPayloadType("retarget::msg::TorqueCommand"));
  ASSERT_EQ(raw_type.register_type(native), eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
  fdds::Topic* topic = native->create_topic("retarget/command", "retarget::msg::TorqueCommand", fdds::TOPIC_QOS_DEFAULT);
  ASSERT_NE(topic, nullptr);
  fdds::DataWriter* writer =
      raw_side.core()->publisher()->create_datawriter(topic, raw_side.core()->WriterQos("command_writer"));
  ASSERT_NE(writer, nullptr);
  ASSERT_TRUE(reader.WaitForWriters(1, std::chrono::seconds(10)));

  std::vector<std::string> malformed = {ReadCorpusFile("command/crash-bad-encapsulation"),
                                        std::string("\x00\x61garbage", 9),  // not a CDR encapsulation
                                        std::string("\x00\x01\x00\x00\xff\xff\xff\xff", 8)};  // string length 4 G
  ASSERT_FALSE(malformed[0].empty()) << "corpus file missing";
  for (std::string& bytes : malformed) ASSERT_TRUE(writer->write(&bytes));
  std::string good = ReadCorpusFile("command/seed-0");
  ASSERT_FALSE(good.empty());
  ASSERT_TRUE(writer->write(&good));

  std::optional<msg::TorqueCommand> received;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!received && std::chrono::steady_clock::now() < deadline) received = reader.WaitFor(std::chrono::milliseconds(50));
  ASSERT_TRUE(received.has_value()) << "the good sample after the malformed ones did not arrive";
  EXPECT_EQ(received->vehicle_id(), "sc-d");
  EXPECT_EQ(received->segments().size(), 2u);

  raw_side.core()->publisher()->delete_datawriter(writer);
  native->delete_topic(topic);
}

}  // namespace
}  // namespace retarget::dds
