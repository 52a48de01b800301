#pragma once

/// @file
/// Topic names and QoS profile names of the retargeting subsystem, in one place, and the
/// mapping from each generated message type (idl/Retarget.idl) to its topic.
///
///   topic                 type                       written by            read by
///   retarget/request      msg::RetargetRequest       retarget tool, executor   planner
///   retarget/schedule     msg::TorqueSchedule        planner               executor, tool
///   retarget/command      msg::TorqueCommand         executor              plant_sim
///   retarget/telemetry    msg::Telemetry             plant_sim             executor, planner, tool
///   retarget/status       msg::RetargetStatus        planner, executor, plant_sim   tool, executor
///
/// QoS lives in config/dds_profiles.xml, one writer and one reader profile per topic.

#include <cstddef>
#include <string>
#include <string_view>
#include <type_traits>

#include "Retarget.h"
#include "RetargetPubSubTypes.h"

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastcdr/exceptions/Exception.h>

namespace retarget::dds {

/// DDS topic names.
namespace topic {
inline constexpr std::string_view kRequest = "retarget/request";      ///< msg::RetargetRequest
inline constexpr std::string_view kSchedule = "retarget/schedule";    ///< msg::TorqueSchedule
inline constexpr std::string_view kCommand = "retarget/command";      ///< msg::TorqueCommand
inline constexpr std::string_view kTelemetry = "retarget/telemetry";  ///< msg::TelemetryBatch of msg::Telemetry
inline constexpr std::string_view kStatus = "retarget/status";        ///< msg::RetargetStatus
}  // namespace topic

/// Profile names in config/dds_profiles.xml.
namespace profile {
inline constexpr std::string_view kParticipant = "retarget_participant";
inline constexpr std::string_view kRequestWriter = "request_writer";
inline constexpr std::string_view kRequestReader = "request_reader";
inline constexpr std::string_view kScheduleWriter = "schedule_writer";
inline constexpr std::string_view kScheduleReader = "schedule_reader";
inline constexpr std::string_view kCommandWriter = "command_writer";
inline constexpr std::string_view kCommandReader = "command_reader";
inline constexpr std::string_view kTelemetryWriter = "telemetry_writer";
inline constexpr std::string_view kTelemetryReader = "telemetry_reader";
inline constexpr std::string_view kStatusWriter = "status_writer";
inline constexpr std::string_view kStatusReader = "status_reader";
}  // namespace profile

/// The name of the XML profiles file inside a config folder (`--config DIR`).
inline constexpr std::string_view kProfilesFileName = "dds_profiles.xml";

namespace detail {
inline thread_local std::size_t received_vehicle_id_length = 0;
}  // namespace detail

/// A generated TopicDataType whose deserialize() never throws. The generated code catches
/// only fastcdr's NotEnoughMemoryException; a payload whose encapsulation header is not CDR,
/// or a boolean byte other than 0 or 1, makes fastcdr throw BadParamException (found by
/// tests/fuzz in every topic type). Fast DDS 2.9's take happens to absorb that exception
/// (common.dds.malformed passes without this guard too); the guard makes "a sample that does
/// not deserialise is dropped" explicit instead of relying on it, and is what the fuzz
/// harnesses deserialise with.
///
/// It also measures the vehicle id as it is on the wire (vehicle_id is the first member of
/// every topic type; a telemetry batch's group_id): the generated fixed_string<64> cuts a longer id, or one holding a NUL,
/// silently, so Reader<T> compares ReceivedVehicleIdLength() with the id it got and answers a
/// cut id as invalid instead of acting on another vehicle's name.
template <class Generated>
class GuardedPubSubType : public Generated {
 public:
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    detail::received_vehicle_id_length = 0;
    try {
      detail::received_vehicle_id_length = WireVehicleIdLength(payload);
      return Generated::deserialize(payload, data);
    } catch (const eprosima::fastcdr::exception::Exception&) {
      return false;
    }
  }

  /// Bytes of the vehicle id (the payload's first string) before the generated type cuts it.
  /// @throws eprosima::fastcdr::exception::Exception on a payload that does not deserialise.
  static std::size_t WireVehicleIdLength(eprosima::fastrtps::rtps::SerializedPayload_t* payload) {
    eprosima::fastcdr::FastBuffer buffer(reinterpret_cast<char*>(payload->data), payload->length);
    eprosima::fastcdr::Cdr cdr(buffer, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN, eprosima::fastcdr::Cdr::DDS_CDR);
    cdr.read_encapsulation();
    std::string id;
    cdr >> id;
    return id.size();
  }
};

/// The length on the wire of the vehicle id of the sample a GuardedPubSubType deserialised
/// last on this thread (DataReader::take deserialises on the calling thread); 0 after a
/// payload that did not deserialise.
inline std::size_t ReceivedVehicleIdLength() { return detail::received_vehicle_id_length; }

/// Maps a generated message type to its generated TopicDataType, its default topic and its
/// QoS profiles (PubSubType: the generated type, guarded). Only the five topic types have
/// traits; Writer<T> / Reader<T> of any other type does not compile. Every topic type is keyed by `vehicle_id` (one instance per vehicle).
template <class Message>
struct TopicTraits;

/// Traits of retarget/request.
template <>
struct TopicTraits<msg::RetargetRequest> {
  using PubSubType = GuardedPubSubType<msg::RetargetRequestPubSubType>;
  static constexpr std::string_view kTopicName = topic::kRequest;
  static constexpr std::string_view kWriterProfile = profile::kRequestWriter;
  static constexpr std::string_view kReaderProfile = profile::kRequestReader;
};

/// Traits of retarget/schedule.
template <>
struct TopicTraits<msg::TorqueSchedule> {
  using PubSubType = GuardedPubSubType<msg::TorqueSchedulePubSubType>;
  static constexpr std::string_view kTopicName = topic::kSchedule;
  static constexpr std::string_view kWriterProfile = profile::kScheduleWriter;
  static constexpr std::string_view kReaderProfile = profile::kScheduleReader;
};

/// Traits of retarget/command.
template <>
struct TopicTraits<msg::TorqueCommand> {
  using PubSubType = GuardedPubSubType<msg::TorqueCommandPubSubType>;
  static constexpr std::string_view kTopicName = topic::kCommand;
  static constexpr std::string_view kWriterProfile = profile::kCommandWriter;
  static constexpr std::string_view kReaderProfile = profile::kCommandReader;
};

/// Traits of retarget/telemetry. Its samples travel in batches (msg::TelemetryBatch, one per
/// group of vehicles and instant, keyed by the group's id): Reader<msg::Telemetry> unpacks each
/// batch and delivers its samples one by one, validated one by one; Writer<msg::Telemetry>
/// writes a batch of one (Write) or a group's batch (WriteBatch).
template <>
struct TopicTraits<msg::Telemetry> {
  using Wire = msg::TelemetryBatch;
  using PubSubType = GuardedPubSubType<msg::TelemetryBatchPubSubType>;
  static constexpr std::string_view kTopicName = topic::kTelemetry;
  static constexpr std::string_view kWriterProfile = profile::kTelemetryWriter;
  static constexpr std::string_view kReaderProfile = profile::kTelemetryReader;
};

/// The fuzz harnesses and raw tests name the wire type: the same topic.
template <>
struct TopicTraits<msg::TelemetryBatch> : TopicTraits<msg::Telemetry> {};

/// The type a topic's samples have on the wire: T itself, but for telemetry's batches.
template <class T, class = void>
struct WireOf {
  using type = T;
};
template <class T>
struct WireOf<T, std::void_t<typename TopicTraits<T>::Wire>> {
  using type = typename TopicTraits<T>::Wire;
};
template <class T>
using WireType = typename WireOf<T>::type;

/// Traits of retarget/status.
template <>
struct TopicTraits<msg::RetargetStatus> {
  using PubSubType = GuardedPubSubType<msg::RetargetStatusPubSubType>;
  static constexpr std::string_view kTopicName = topic::kStatus;
  static constexpr std::string_view kWriterProfile = profile::kStatusWriter;
  static constexpr std::string_view kReaderProfile = profile::kStatusReader;
};

}  // namespace retarget::dds
