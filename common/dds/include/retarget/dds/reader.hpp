#pragma once

/// @file
/// Reader<T>: a typed DDS DataReader of one of the subsystem's topics, delivering samples to
/// the node's own thread through a queue (or to a callback that only enqueues).

#include "retarget/common/log.hpp"

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <type_traits>
#include <string>
#include <utility>
#include <vector>

#include "retarget/dds/blocking_queue.hpp"
#include "retarget/dds/bounds.hpp"
#include "retarget/dds/detail/endpoints.hpp"
#include "retarget/dds/participant.hpp"
#include "retarget/dds/topics.hpp"

namespace retarget::dds {

/// Overrides of a Reader's defaults; every field may be left as is.
template <class T>
struct ReaderOptions {
  /// Topic name; empty means TopicTraits<T>::kTopicName.
  std::string topic_name;
  /// Reader profile in the profiles file; empty means TopicTraits<T>::kReaderProfile.
  std::string profile;
  /// Requested deadline period, wall-clock seconds (> 0, <= 1e6), replacing the profile's.
  /// The executor sets about 2.5 telemetry periods in wall time; it must be >= the period
  /// the writers offer, or DDS will not match them.
  std::optional<double> deadline_s;
  /// true: a late joiner receives the newest durable samples of every vehicle (the profile's
  /// TRANSIENT_LOCAL). false: VOLATILE, only samples written after matching (e.g. a process
  /// that must not act on another run's leftovers). No effect on VOLATILE topics.
  bool receive_durable_history = true;
  /// Only samples of these vehicles are delivered (application-level filter on vehicle_id);
  /// empty: every vehicle. Can be changed later with Reader::SetVehicleFilter.
  std::vector<std::string> vehicle_ids;
  /// Capacity of the internal queue; when full, the oldest sample is dropped and counted.
  std::size_t queue_capacity = 4096;
  /// If set, each accepted sample is passed to this callback on the DDS listener thread
  /// INSTEAD of the internal queue. It must only copy and enqueue (e.g. into the node's own
  /// BlockingQueue) and return at once: never plan, integrate or write from it.
  std::function<void(const T&)> on_sample;
  /// Called on a DDS thread when some vehicle's samples did not arrive within the requested
  /// deadline (lost telemetry). Same rule: only record or enqueue.
  std::function<void(const DeadlineMissed&)> on_deadline_missed;
  /// Every sample taken is validated first (bounds.hpp: CutVehicleIdProblem, then
  /// SampleProblem) and an invalid one is never delivered as a valid one. If this is set,
  /// each invalid sample is passed to it with its problem (DDS listener thread: only copy and
  /// enqueue), so the node can answer it (the planner rejects a request, the plant refuses a
  /// command); if not, it is dropped with a rate-limited line on stderr. Either way it is
  /// counted in InvalidCount(). Not subject to the vehicle filter (a cut id may pass it).
  std::function<void(const T&, const std::string& problem)> on_invalid;
};

/// Subscribes to message type T (one of the five topic types, see topics.hpp).
///
/// The DDS listener thread only takes each sample, applies the vehicle filter and enqueues
/// it; node code calls Take() / WaitFor() / TakeAll() on its own thread. Thread-safe.
///
/// A process that both reads and writes one topic (the executor reads and writes status)
/// should destroy its Writer before its Reader, i.e. declare the Reader member first:
/// Fast DDS 2.9 logs "Automatically unmatching on ~WriterProxy" (harmless) when a reliable
/// reader is deleted while still matched to a writer of the same process.
template <class T>
class Reader {
 public:
  using Message = T;
  using Traits = TopicTraits<T>;
  using Options = ReaderOptions<T>;
  /// What travels on the topic: T, or a batch of T (telemetry, topics.hpp).
  using Wire = WireType<T>;

  /// Creates the reader on `participant`'s subscriber. Durable samples may be delivered as
  /// soon as the constructor returns.
  /// @throws DdsError if the profile is absent, deadline_s is not in (0, 1e6] seconds,
  ///         the topic exists with another type, or Fast DDS refuses the QoS.
  explicit Reader(Participant& participant, Options options = {})
      : state_(std::make_shared<State>(options)) {
    std::shared_ptr<State> state = state_;
    core_ = std::make_unique<detail::ReaderCore>(
        participant.core(),
        detail::ReaderSettings{
            options.topic_name.empty() ? std::string(Traits::kTopicName) : options.topic_name,
            options.profile.empty() ? std::string(Traits::kReaderProfile) : options.profile,
            options.deadline_s, options.receive_durable_history},
        [] { return new typename Traits::PubSubType(); },
        [state](eprosima::fastdds::dds::DataReader* reader) { state->Drain(reader); },
        [state](const eprosima::fastdds::dds::InstanceHandle_t& handle) { return state->VehicleOf(handle); },
        options.on_deadline_missed);
  }

  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;
  /// Movable; a moved-from Reader may only be destroyed or assigned to.
  Reader(Reader&&) noexcept = default;
  Reader& operator=(Reader&&) noexcept = default;

  /// Deletes the DataReader first (no callback runs after it), then wakes any waiter.
  ~Reader() {
    core_.reset();
    if (state_) state_->queue.Close();
  }

  /// The oldest queued sample, or nothing. Never blocks. (Empty when on_sample is set.)
  std::optional<T> Take() { return state_->queue.TryPop(); }

  /// Waits up to `timeout` for a sample; nothing on timeout.
  template <class Rep, class Period>
  std::optional<T> WaitFor(std::chrono::duration<Rep, Period> timeout) {
    return state_->queue.PopFor(detail::ToNanoseconds(timeout));
  }

  /// Every queued sample, oldest first. Never blocks.
  std::vector<T> TakeAll() { return state_->queue.PopAll(); }

  /// Replaces the vehicle filter (empty: every vehicle). Applies to samples arriving from now.
  void SetVehicleFilter(std::vector<std::string> vehicle_ids) {
    std::lock_guard<std::mutex> lock(state_->filter_mutex);
    state_->vehicle_filter = std::set<std::string>(vehicle_ids.begin(), vehicle_ids.end());
  }

  /// Writers matched now (compatible QoS, discovered).
  int MatchedWriters() const { return core_->MatchedWriters(); }

  /// Waits until at least `count` writers are matched; false on timeout.
  template <class Rep, class Period>
  bool WaitForWriters(int count, std::chrono::duration<Rep, Period> timeout) const {
    return core_->WaitForWriters(count, detail::ToNanoseconds(timeout));
  }

  /// Valid samples taken from DDS so far (before filtering).
  std::uint64_t ReceivedCount() const { return state_->received.load(); }
  /// Samples discarded by the vehicle filter.
  std::uint64_t FilteredOutCount() const { return state_->filtered_out.load(); }
  /// Samples that failed validation (passed to on_invalid, or dropped and logged).
  std::uint64_t InvalidCount() const { return state_->invalid.load(); }
  /// Samples dropped because the queue was full.
  std::uint64_t DroppedCount() const { return state_->queue.Dropped(); }
  /// Requested-deadline misses so far (all vehicles).
  std::uint64_t DeadlineMissedCount() const { return core_->RequestedDeadlineMissedCount(); }
  /// Writers found with incompatible QoS (each is also reported once on stderr).
  std::uint64_t IncompatibleQosCount() const { return core_->IncompatibleQosCount(); }
  /// Samples DDS reports lost (best-effort gaps, keep-last overwrites before delivery).
  std::uint64_t SamplesLostCount() const { return core_->SamplesLostCount(); }
  /// The topic read.
  const std::string& topic_name() const { return core_->topic_name(); }
  /// The underlying Fast DDS DataReader (e.g. to read back its QoS).
  eprosima::fastdds::dds::DataReader* native() const { return core_->native(); }

 private:
  struct State {
    explicit State(const Options& options)
        : queue(options.queue_capacity),
          on_sample(options.on_sample),
          on_invalid(options.on_invalid),
          topic(options.topic_name.empty() ? std::string(Traits::kTopicName) : options.topic_name),
          vehicle_filter(options.vehicle_ids.begin(), options.vehicle_ids.end()) {}

    // The first invalid sample is logged at once, later ones at most once per
    // kInvalidLogInterval (with the count of those not logged).
    static constexpr std::chrono::seconds kInvalidLogInterval{5};

    void Invalid(const T& sample, const std::string& problem) {
      const std::uint64_t count = invalid.fetch_add(1) + 1;
      if (on_invalid) {
        on_invalid(sample, problem);
        return;
      }
      LogDropped("sample", " (vehicle '" + Shown(std::string(sample.vehicle_id())) + "')", problem, count);
    }

    // "dropped an invalid <what> on <topic><where>: <problem> (<count> invalid so far)": the
    // first at once, later ones at most once per kInvalidLogInterval.
    void LogDropped(const char* what, const std::string& where, const std::string& problem, std::uint64_t count) {
      const auto now = std::chrono::steady_clock::now();
      std::lock_guard<std::mutex> lock(log_mutex);
      if (logged_invalid != 0 && now - last_invalid_log < kInvalidLogInterval) return;
      log::Warn("dropped an invalid {} on {}{}: {} ({} invalid so far)", what, topic, where, problem, count);
      last_invalid_log = now;
      logged_invalid = count;
    }

    // An id as the log shows it: at most kMaxVehicleIdLength characters (then "..."), control
    // and non-ASCII bytes as '?' (a telemetry sample's id is unbounded and comes from outside).
    static std::string Shown(std::string id) {
      if (id.size() > kMaxVehicleIdLength) id = id.substr(0, kMaxVehicleIdLength) + "...";
      for (char& c : id) {
        const unsigned char u = static_cast<unsigned char>(c);
        if (u < 0x20 || u >= 0x7f) c = '?';
      }
      return id;
    }

    void NoteInstance(const eprosima::fastdds::dds::InstanceHandle_t& handle, const std::string& vehicle_id) {
      std::lock_guard<std::mutex> lock(instances_mutex);
      auto found = instance_vehicle.find(handle);
      if (found == instance_vehicle.end()) instance_vehicle.emplace(handle, vehicle_id);
    }

    std::string VehicleOf(const eprosima::fastdds::dds::InstanceHandle_t& handle) {
      std::lock_guard<std::mutex> lock(instances_mutex);
      auto found = instance_vehicle.find(handle);
      return found == instance_vehicle.end() ? std::string() : found->second;
    }

    bool Accepts(const std::string& vehicle_id) {
      std::lock_guard<std::mutex> lock(filter_mutex);
      return vehicle_filter.empty() || vehicle_filter.count(vehicle_id) != 0;
    }

    // Runs on the DDS listener thread: take, filter, enqueue; nothing else.
    void Drain(eprosima::fastdds::dds::DataReader* reader) {
      Wire wire;
      eprosima::fastdds::dds::SampleInfo info;
      while (reader->take_next_sample(&wire, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;  // dispose / unregister notifications carry no data
        if constexpr (std::is_same_v<Wire, T>) {
          received.fetch_add(1);
          if (const std::string problem = ReceivedSampleProblem(wire, ReceivedVehicleIdLength()); !problem.empty()) {
            Invalid(wire, problem);
            continue;
          }
          NoteInstance(info.instance_handle, std::string(wire.vehicle_id()));
          Deliver(wire);
        } else {
          // A batch (telemetry): the batch as a whole, then each of its samples on its own.
          if (const std::string problem = ReceivedSampleProblem(wire, ReceivedVehicleIdLength()); !problem.empty()) {
            received.fetch_add(1);
            InvalidBatch(problem);
            continue;
          }
          NoteInstance(info.instance_handle, wire.group_id().to_string());
          for (const T& sample : wire.samples()) {
            received.fetch_add(1);
            if (const std::string problem = SampleProblem(sample); !problem.empty()) {
              Invalid(sample, problem);
              continue;
            }
            Deliver(sample);
          }
        }
      }
    }

    void Deliver(const T& sample) {
      if (!Accepts(std::string(sample.vehicle_id()))) {
        filtered_out.fetch_add(1);
        return;
      }
      if (on_sample) {
        on_sample(sample);
      } else {
        queue.Push(sample);
      }
    }

    // A batch refused as a whole (its group id, its size): counted once, logged like an
    // invalid sample (on_invalid takes samples, not batches).
    void InvalidBatch(const std::string& problem) { LogDropped("batch", "", problem, invalid.fetch_add(1) + 1); }

    BlockingQueue<T> queue;
    std::function<void(const T&)> on_sample;
    std::function<void(const T&, const std::string&)> on_invalid;
    std::string topic;
    std::atomic<std::uint64_t> invalid{0};
    std::mutex log_mutex;
    std::chrono::steady_clock::time_point last_invalid_log;
    std::uint64_t logged_invalid = 0;
    std::mutex filter_mutex;
    std::set<std::string> vehicle_filter;
    std::atomic<std::uint64_t> received{0};
    std::atomic<std::uint64_t> filtered_out{0};
    std::mutex instances_mutex;
    std::map<eprosima::fastdds::dds::InstanceHandle_t, std::string> instance_vehicle;
  };

  std::shared_ptr<State> state_;                // outlives core_: callbacks use it
  std::unique_ptr<detail::ReaderCore> core_;    // destroyed first (member order)
};

}  // namespace retarget::dds
