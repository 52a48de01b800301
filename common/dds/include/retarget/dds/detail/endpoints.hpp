#pragma once

/// @file
/// Type-erased internals of Participant, Writer<T> and Reader<T>. Not part of the public API:
/// include writer.hpp / reader.hpp instead.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>

#include "retarget/dds/participant.hpp"

namespace retarget::dds {

/// A reader's requested deadline was missed: no sample of one vehicle within the period.
struct DeadlineMissed {
  /// The vehicle whose samples stopped ("" if none of its samples was ever delivered here,
  /// which cannot happen for Fast DDS: deadlines start counting at an instance's first sample).
  std::string vehicle_id;
  /// Deadline misses of this reader so far, all vehicles together.
  std::uint64_t total_count = 0;
};

namespace detail {

/// Makes a new TopicDataType (ownership passes to the caller).
using TypeFactory = std::function<eprosima::fastdds::dds::TopicDataType*()>;

/// Counts matched peers and lets threads wait for a number of them.
class MatchCounter {
 public:
  void Set(int count);
  int Get() const;
  bool WaitFor(int count, std::chrono::nanoseconds timeout) const;

 private:
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  int count_ = 0;
};

/// The participant, its one publisher and subscriber, and its topics.
class ParticipantCore {
 public:
  explicit ParticipantCore(const ParticipantOptions& options);
  ~ParticipantCore();
  ParticipantCore(const ParticipantCore&) = delete;
  ParticipantCore& operator=(const ParticipantCore&) = delete;

  /// Registers the type (once per type name) and creates the topic (once per topic name).
  /// @throws DdsError if `topic_name` already exists with another type.
  eprosima::fastdds::dds::Topic* FindOrCreateTopic(const std::string& topic_name, const TypeFactory& make_type);

  /// QoS of a writer / reader profile of the loaded file. @throws DdsError if absent.
  eprosima::fastdds::dds::DataWriterQos WriterQos(const std::string& profile) const;
  eprosima::fastdds::dds::DataReaderQos ReaderQos(const std::string& profile) const;

  eprosima::fastdds::dds::DomainParticipant* participant() const { return participant_; }
  eprosima::fastdds::dds::Publisher* publisher() const { return publisher_; }
  eprosima::fastdds::dds::Subscriber* subscriber() const { return subscriber_; }
  int domain_id() const { return domain_id_; }
  const std::string& profiles_file() const { return profiles_file_; }
  /// The DDS Security identity in use ("" without security), for error messages.
  const std::string& security_identity() const { return security_identity_; }

 private:
  int domain_id_ = 0;
  std::string profiles_file_;
  std::string security_identity_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::mutex mutex_;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
};

/// What a WriterCore is built from (Writer<T> fills the defaults from TopicTraits<T>).
struct WriterSettings {
  std::string topic_name;
  std::string profile;
  std::optional<double> deadline_s;
};

/// A DataWriter with its listener: match counting, deadline and incompatible-QoS counters.
class WriterCore {
 public:
  WriterCore(std::shared_ptr<ParticipantCore> participant, const WriterSettings& settings,
             const TypeFactory& make_type);
  ~WriterCore();
  WriterCore(const WriterCore&) = delete;
  WriterCore& operator=(const WriterCore&) = delete;

  bool Write(const void* sample);
  /// Counts a sample the caller will not write (beyond a bound) as a write failure and
  /// says why on stderr (throttled); returns false.
  bool Refuse(const std::string& why);
  int MatchedReaders() const { return matched_.Get(); }
  bool WaitForReaders(int count, std::chrono::nanoseconds timeout) const { return matched_.WaitFor(count, timeout); }
  std::uint64_t WriteFailures() const { return write_failures_.load(); }
  std::uint64_t OfferedDeadlineMissedCount() const { return deadline_missed_.load(); }
  std::uint64_t IncompatibleQosCount() const { return incompatible_qos_.load(); }
  const std::string& topic_name() const { return topic_name_; }
  eprosima::fastdds::dds::DataWriter* native() const { return writer_; }

 private:
  class Listener;
  std::shared_ptr<ParticipantCore> participant_;
  std::string topic_name_;
  MatchCounter matched_;
  std::atomic<std::uint64_t> write_failures_{0};
  std::atomic<std::uint64_t> deadline_missed_{0};
  std::atomic<std::uint64_t> incompatible_qos_{0};
  std::unique_ptr<Listener> listener_;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
};

/// What a ReaderCore is built from (Reader<T> fills the defaults from TopicTraits<T>).
struct ReaderSettings {
  std::string topic_name;
  std::string profile;
  std::optional<double> deadline_s;
  bool receive_durable_history = true;
};

/// A DataReader with its listener. `drain` is called on the DDS listener thread whenever
/// data is available and must take every sample from the DataReader; `vehicle_of` names the
/// vehicle of an instance handle seen by `drain`; `on_deadline_missed` (may be empty) is
/// called on a DDS thread for every requested-deadline miss. All three may run as soon as
/// the DataReader exists, i.e. before the constructor returns.
class ReaderCore {
 public:
  using Drain = std::function<void(eprosima::fastdds::dds::DataReader*)>;
  using VehicleLookup = std::function<std::string(const eprosima::fastdds::dds::InstanceHandle_t&)>;
  using DeadlineCallback = std::function<void(const DeadlineMissed&)>;

  ReaderCore(std::shared_ptr<ParticipantCore> participant, const ReaderSettings& settings,
             const TypeFactory& make_type, Drain drain, VehicleLookup vehicle_of,
             DeadlineCallback on_deadline_missed);
  ~ReaderCore();
  ReaderCore(const ReaderCore&) = delete;
  ReaderCore& operator=(const ReaderCore&) = delete;

  int MatchedWriters() const { return matched_.Get(); }
  bool WaitForWriters(int count, std::chrono::nanoseconds timeout) const { return matched_.WaitFor(count, timeout); }
  std::uint64_t RequestedDeadlineMissedCount() const { return deadline_missed_.load(); }
  std::uint64_t IncompatibleQosCount() const { return incompatible_qos_.load(); }
  std::uint64_t SamplesLostCount() const { return samples_lost_.load(); }
  const std::string& topic_name() const { return topic_name_; }
  eprosima::fastdds::dds::DataReader* native() const { return reader_; }

 private:
  class Listener;
  void OnDeadlineMissed(const eprosima::fastdds::dds::InstanceHandle_t& handle);

  std::shared_ptr<ParticipantCore> participant_;
  std::string topic_name_;
  Drain drain_;
  VehicleLookup vehicle_of_;
  DeadlineCallback on_deadline_missed_;
  MatchCounter matched_;
  std::atomic<std::uint64_t> deadline_missed_{0};
  std::atomic<std::uint64_t> incompatible_qos_{0};
  std::atomic<std::uint64_t> samples_lost_{0};
  std::unique_ptr<Listener> listener_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
};

/// Converts a std::chrono duration to nanoseconds, saturating instead of overflowing.
template <class Rep, class Period>
std::chrono::nanoseconds ToNanoseconds(std::chrono::duration<Rep, Period> duration) {
  using Limit = std::chrono::duration<long double, std::nano>;
  const Limit value = std::chrono::duration_cast<Limit>(duration);
  if (value.count() <= 0) return std::chrono::nanoseconds(0);
  if (value >= Limit(static_cast<long double>(std::chrono::nanoseconds::max().count()))) {
    return std::chrono::nanoseconds::max();
  }
  return std::chrono::nanoseconds(static_cast<std::chrono::nanoseconds::rep>(value.count()));
}

}  // namespace detail
}  // namespace retarget::dds
