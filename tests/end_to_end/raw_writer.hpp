// A raw DDS writer for end-to-end tests: publishes payload bytes on one of the subsystem's
// topics under its type name, from a participant of its own, so a test can send what the
// generated types cannot express: a vehicle id longer than the IDL's string<64> (the
// generated fixed_string<64> would cut it before it is sent) or holding a NUL. The key hash
// sent is the MD5 of the CDR key of the id given, as a writer of an unbounded type sends it.
#pragma once

#include <cstdint>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastrtps/utils/md5.h>

#include "retarget/dds/detail/endpoints.hpp"
#include "retarget/dds/participant.hpp"
#include "retarget/dds/topics.hpp"

namespace retarget::e2e {

/// A sample as a writer of `Message` would serialise it, but with `vehicle_id` (any length,
/// any bytes) as its id. vehicle_id is the first member of every topic type: the generated
/// serialisation of a placeholder id of the same length modulo 8 is spliced, so every later
/// member keeps its alignment.
template <class Message>
std::string PayloadWithVehicleId(Message sample, const std::string& vehicle_id) {
  std::size_t placeholder = vehicle_id.size() % 8;
  if (placeholder == 0) placeholder = 8;
  sample.vehicle_id(std::string(placeholder, 'x'));
  typename dds::TopicTraits<Message>::PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&sample)());
  if (!type.serialize(&sample, &payload)) throw std::runtime_error("PayloadWithVehicleId: does not serialise");
  const std::string bytes(reinterpret_cast<const char*>(payload.data), payload.length);
  if (bytes.size() < 8 || bytes[1] != 0x01) throw std::runtime_error("PayloadWithVehicleId: not little-endian CDR");
  const std::uint32_t length = static_cast<std::uint32_t>(vehicle_id.size() + 1);
  std::string out = bytes.substr(0, 4);
  out.append(reinterpret_cast<const char*>(&length), 4);  // little-endian on this host, as the header says
  out += vehicle_id;
  out.push_back('\0');
  out += bytes.substr(8 + placeholder + 1);
  return out;
}

class RawWriter {
 public:
  /// A writer on `topic` (e.g. "retarget/request") of type `type_name` (e.g.
  /// "retarget::msg::RetargetRequest") with the writer profile `profile` of the profiles file.
  RawWriter(const dds::ParticipantOptions& options, const std::string& topic, const std::string& type_name,
            const std::string& profile)
      : participant_(std::make_unique<dds::Participant>(options)) {
    namespace fdds = eprosima::fastdds::dds;
    fdds::DomainParticipant* native = participant_->core()->participant();
    fdds::TypeSupport type(new RawType(type_name));
    if (type.register_type(native) != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("RawWriter: cannot register " + type_name);
    }
    topic_ = native->create_topic(topic, type_name, fdds::TOPIC_QOS_DEFAULT);
    if (topic_ == nullptr) throw std::runtime_error("RawWriter: cannot create " + topic);
    writer_ = participant_->core()->publisher()->create_datawriter(topic_, participant_->core()->WriterQos(profile));
    if (writer_ == nullptr) throw std::runtime_error("RawWriter: cannot create a writer on " + topic);
  }

  ~RawWriter() {
    participant_->core()->publisher()->delete_datawriter(writer_);
    participant_->core()->participant()->delete_topic(topic_);
  }

  RawWriter(const RawWriter&) = delete;
  RawWriter& operator=(const RawWriter&) = delete;

  /// Readers matched now.
  int MatchedReaders() const {
    eprosima::fastdds::dds::PublicationMatchedStatus status;
    writer_->get_publication_matched_status(status);
    return status.current_count;
  }

  /// Sends `payload` (encapsulation header included) as the sample of instance `vehicle_id`.
  bool Write(const std::string& payload, const std::string& vehicle_id) {
    Sample sample{payload, vehicle_id};
    return writer_->write(&sample);
  }

 private:
  struct Sample {
    std::string payload;
    std::string vehicle_id;
  };

  class RawType : public eprosima::fastdds::dds::TopicDataType {
   public:
    explicit RawType(const std::string& type_name) {
      setName(type_name.c_str());
      m_typeSize = 64 * 1024;
      m_isGetKeyDefined = true;
    }
    bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override {
      const auto* sample = static_cast<const Sample*>(data);
      if (sample->payload.size() > payload->max_size) return false;
      std::memcpy(payload->data, sample->payload.data(), sample->payload.size());
      payload->length = static_cast<std::uint32_t>(sample->payload.size());
      return true;
    }
    bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t*, void*) override { return false; }
    std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
      return [data] { return static_cast<std::uint32_t>(static_cast<Sample*>(data)->payload.size()); };
    }
    void* createData() override { return new Sample(); }
    void deleteData(void* data) override { delete static_cast<Sample*>(data); }
    // The key hash of an unbounded string key: MD5 of its big-endian CDR (length with the
    // NUL, the bytes, the NUL).
    bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle, bool) override {
      const std::string& id = static_cast<Sample*>(data)->vehicle_id;
      const std::uint32_t n = static_cast<std::uint32_t>(id.size() + 1);
      std::string key = {static_cast<char>(n >> 24), static_cast<char>(n >> 16), static_cast<char>(n >> 8),
                         static_cast<char>(n)};
      key += id;
      key.push_back('\0');
      ::MD5 md5;
      md5.init();
      md5.update(key.data(), static_cast<unsigned int>(key.size()));
      md5.finalize();
      for (int i = 0; i < 16; ++i) handle->value[i] = md5.digest[i];
      return true;
    }
  };

  std::unique_ptr<dds::Participant> participant_;
  eprosima::fastdds::dds::Topic* topic_ = nullptr;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
};

}  // namespace retarget::e2e
