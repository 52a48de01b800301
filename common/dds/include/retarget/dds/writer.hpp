#pragma once

/// @file
/// Writer<T>: a typed DDS DataWriter of one of the subsystem's topics.

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>

#include "retarget/dds/bounds.hpp"
#include "retarget/dds/detail/endpoints.hpp"
#include "retarget/dds/participant.hpp"
#include "retarget/dds/topics.hpp"

namespace retarget::dds {

/// Overrides of a Writer's defaults; every field may be left as is.
struct WriterOptions {
  /// Topic name; empty means TopicTraits<T>::kTopicName.
  std::string topic_name;
  /// Writer profile in the profiles file; empty means TopicTraits<T>::kWriterProfile.
  std::string profile;
  /// Offered deadline period, wall-clock seconds (> 0, <= 1e6), replacing the profile's.
  /// The plant sets it to about 1.5 telemetry periods in wall time (see dds_profiles.xml):
  /// it must not exceed the deadline its readers request, or DDS will not match them.
  std::optional<double> deadline_s;
};

/// Publishes samples of message type T (one of the five topic types, see topics.hpp).
///
/// QoS come from the topic's writer profile in the Participant's profiles file. Samples are
/// keyed by `vehicle_id`: KEEP_LAST depths count per vehicle. Thread-safe: Write() may be
/// called from several threads.
template <class T>
class Writer {
 public:
  using Message = T;
  using Traits = TopicTraits<T>;
  /// What travels on the topic: T, or a batch of T (telemetry, topics.hpp).
  using Wire = WireType<T>;

  /// Creates the writer on `participant`'s publisher.
  /// @throws DdsError if the profile is absent, deadline_s is not in (0, 1e6] seconds,
  ///         the topic exists with another type, or Fast DDS refuses the QoS.
  explicit Writer(Participant& participant, WriterOptions options = {})
      : core_(std::make_unique<detail::WriterCore>(
            participant.core(),
            detail::WriterSettings{
                options.topic_name.empty() ? std::string(Traits::kTopicName) : options.topic_name,
                options.profile.empty() ? std::string(Traits::kWriterProfile) : options.profile,
                options.deadline_s},
            [] { return new typename Traits::PubSubType(); })) {}

  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;
  Writer(Writer&&) noexcept = default;
  Writer& operator=(Writer&&) noexcept = default;
  ~Writer() = default;

  /// Publishes one sample. Never blocks for long: every profile is KEEP_LAST, so a full
  /// history replaces the vehicle's oldest sample. Returns false, prints one line to stderr
  /// naming the topic and counts it in WriteFailures() if DDS refuses it.
  /// Bounds (bounds.hpp): a sample beyond an IDL bound that cannot be repaired (segment or
  /// switch-time lists over 64, a vehicle id empty or over 64 characters) is refused the
  /// same way, naming the bound; a reason at its 1024-character bound is sent ending in
  /// kTruncationMarker (the generated fixed_string may have cut it).
  bool Write(const T& sample) {
    if constexpr (!std::is_same_v<Wire, T>) {
      return WriteBatch(std::string(sample.vehicle_id()), &sample, 1);
    } else {
      const std::string problem = WriteBoundProblem(sample);
      if (!problem.empty()) return core_->Refuse(problem);
      if (ReasonNeedsMarker(sample)) {
        T marked = sample;
        MarkTruncated(marked);
        return core_->Write(&marked);
      }
      return core_->Write(&sample);
    }
  }

  /// Telemetry only: writes the `count` samples at `samples` as one batch of group `group_id`
  /// (one DDS sample, keyed by the group: the plant writes one per group of vehicles and
  /// instant). Refused (false, logged) beyond kMaxTelemetryBatch samples or with an id out of
  /// bounds.
  template <class U = T, class = std::enable_if_t<!std::is_same_v<WireType<U>, U>>>
  bool WriteBatch(const std::string& group_id, const T* samples, std::size_t count) {
    if (group_id.size() > kMaxVehicleIdLength) {
      return core_->Refuse("group id of " + std::to_string(group_id.size()) + " characters, more than the IDL bound of " +
                           std::to_string(kMaxVehicleIdLength));
    }
    Wire batch;
    batch.group_id(group_id);
    batch.samples().assign(samples, samples + count);
    const std::string problem = WriteBoundProblem(batch);
    if (!problem.empty()) return core_->Refuse(problem);
    return core_->Write(&batch);
  }

  /// Readers matched now (compatible QoS, discovered).
  int MatchedReaders() const { return core_->MatchedReaders(); }

  /// Waits until at least `count` readers are matched; false on timeout.
  template <class Rep, class Period>
  bool WaitForReaders(int count, std::chrono::duration<Rep, Period> timeout) const {
    return core_->WaitForReaders(count, detail::ToNanoseconds(timeout));
  }

  /// Samples DDS refused so far.
  std::uint64_t WriteFailures() const { return core_->WriteFailures(); }
  /// Times this writer failed to write some vehicle within its offered deadline.
  std::uint64_t OfferedDeadlineMissedCount() const { return core_->OfferedDeadlineMissedCount(); }
  /// Readers found with incompatible QoS (each is also reported once on stderr).
  std::uint64_t IncompatibleQosCount() const { return core_->IncompatibleQosCount(); }
  /// The topic written.
  const std::string& topic_name() const { return core_->topic_name(); }
  /// The underlying Fast DDS DataWriter (e.g. to read back its QoS).
  eprosima::fastdds::dds::DataWriter* native() const { return core_->native(); }

 private:
  std::unique_ptr<detail::WriterCore> core_;
};

}  // namespace retarget::dds
