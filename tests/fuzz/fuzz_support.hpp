#pragma once

// Shared by the libFuzzer harnesses (tests/fuzz/*_fuzzer.cpp): the default fleet, CDR
// deserialisation exactly as a DataReader does it, and a check that aborts (a finding).
//
// Each harness defines LLVMFuzzerTestOneInput. Built two ways (tests/fuzz/CMakeLists.txt):
//   - with -DRETARGET_FUZZ=ON (clang): retarget_fuzz_<name>, libFuzzer + ASan + UBSan, run by
//     scripts/fuzz.sh;
//   - in every build: retarget_fuzz_replay_<name> (replay_main.cpp), ctest fuzz.replay.<name>,
//     which runs the committed corpus (seeds and every crash found, as regression inputs).

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <type_traits>
#include <string>

#include <fastdds/rtps/common/SerializedPayload.h>

#include "retarget/common/config.hpp"
#include "retarget/dds/topics.hpp"

namespace retarget::fuzz {

/// The shipped fleet (config/vehicles.yaml, compiled in: no file I/O while fuzzing).
const config::Fleet& DefaultFleet();

/// A property the harness checks failed: prints it and aborts (libFuzzer saves the input).
[[noreturn]] inline void Finding(const std::string& what) {
  std::fprintf(stderr, "FUZZ FINDING: %s\n", what.c_str());
  std::abort();
}

/// The bytes as a received DDS payload (encapsulation header included), deserialised by
/// the same TopicDataType the processes' readers use. Nothing when it refuses them.
template <class Message>
std::optional<Message> Deserialize(const std::uint8_t* data, std::size_t size) {
  static_assert(std::is_same_v<dds::WireType<Message>, Message>, "deserialise what travels: msg::TelemetryBatch");
  if (size > 1 << 20) return std::nullopt;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(size));
  if (size > 0) std::copy(data, data + size, payload.data);
  payload.length = static_cast<std::uint32_t>(size);
  typename dds::TopicTraits<Message>::PubSubType type;
  Message sample;
  if (!type.deserialize(&payload, &sample)) return std::nullopt;
  // The key (instance handle) a reader computes for the sample.
  eprosima::fastrtps::rtps::InstanceHandle_t handle;
  type.getKey(&sample, &handle, false);
  return sample;
}

/// Serialises a sample as a writer does (encapsulation header included); for seeds.
template <class Message>
std::string Serialize(const Message& sample) {
  static_assert(std::is_same_v<dds::WireType<Message>, Message>, "serialise what travels: msg::TelemetryBatch");
  typename dds::TopicTraits<Message>::PubSubType type;
  Message copy = sample;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&copy)());
  if (!type.serialize(&copy, &payload)) Finding("a seed does not serialise");
  return std::string(reinterpret_cast<const char*>(payload.data), payload.length);
}

}  // namespace retarget::fuzz
