#include "retarget/dds/detail/endpoints.hpp"

#include <cmath>
#include <iostream>
#include <sstream>
#include <string>

#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>

namespace retarget::dds::detail {

namespace fdds = eprosima::fastdds::dds;

namespace {

const char* PolicyName(fdds::QosPolicyId_t id) {
  switch (id) {
    case fdds::DURABILITY_QOS_POLICY_ID: return "DURABILITY";
    case fdds::PRESENTATION_QOS_POLICY_ID: return "PRESENTATION";
    case fdds::DEADLINE_QOS_POLICY_ID: return "DEADLINE";
    case fdds::LATENCYBUDGET_QOS_POLICY_ID: return "LATENCY_BUDGET";
    case fdds::OWNERSHIP_QOS_POLICY_ID: return "OWNERSHIP";
    case fdds::LIVELINESS_QOS_POLICY_ID: return "LIVELINESS";
    case fdds::RELIABILITY_QOS_POLICY_ID: return "RELIABILITY";
    case fdds::DESTINATIONORDER_QOS_POLICY_ID: return "DESTINATION_ORDER";
    case fdds::DATAREPRESENTATION_QOS_POLICY_ID: return "DATA_REPRESENTATION";
    case fdds::DISABLEPOSITIVEACKS_QOS_POLICY_ID: return "DISABLE_POSITIVE_ACKS";
    default: return "another policy";
  }
}

// Deadline override: a positive, finite number of seconds that fits Fast DDS's 32-bit
// seconds field (capped far below it: a deadline of days detects nothing useful).
constexpr double kMaxDeadlineS = 1e6;

eprosima::fastrtps::Duration_t DeadlinePeriod(double seconds, const std::string& topic_name, const char* side) {
  if (!std::isfinite(seconds) || seconds <= 0.0 || seconds > kMaxDeadlineS) {
    std::ostringstream message;
    message << "deadline_s of the " << side << " of DDS topic '" << topic_name << "' is " << seconds
            << ": it must be a positive, finite number of seconds, at most " << kMaxDeadlineS;
    throw DdsError(message.str());
  }
  return eprosima::fastrtps::Duration_t(static_cast<long double>(seconds));
}

// Throttle for repeated stderr reports: the first 10, then every 1000th.
bool ShouldReport(std::uint64_t count) { return count <= 10 || count % 1000 == 0; }

}  // namespace

// ---------------------------------------------------------------------------- writer

class WriterCore::Listener : public fdds::DataWriterListener {
 public:
  explicit Listener(WriterCore& owner) : owner_(owner) {}

  void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& status) override {
    owner_.matched_.Set(status.current_count);
  }

  void on_offered_deadline_missed(fdds::DataWriter*, const fdds::OfferedDeadlineMissedStatus&) override {
    owner_.deadline_missed_.fetch_add(1);
  }

  void on_offered_incompatible_qos(fdds::DataWriter*, const fdds::OfferedIncompatibleQosStatus& status) override {
    const std::uint64_t count = owner_.incompatible_qos_.fetch_add(1) + 1;
    if (ShouldReport(count)) {
      std::cerr << "retarget_dds: the writer of '" << owner_.topic_name_
                << "' found a reader with incompatible QoS (" << PolicyName(status.last_policy_id)
                << "); they will not communicate. Check both sides' profiles and deadline_s.\n";
    }
  }

 private:
  WriterCore& owner_;
};

WriterCore::WriterCore(std::shared_ptr<ParticipantCore> participant, const WriterSettings& settings,
                       const TypeFactory& make_type)
    : participant_(std::move(participant)), topic_name_(settings.topic_name) {
  fdds::Topic* topic = participant_->FindOrCreateTopic(settings.topic_name, make_type);
  fdds::DataWriterQos qos = participant_->WriterQos(settings.profile);
  if (settings.deadline_s) qos.deadline().period = DeadlinePeriod(*settings.deadline_s, topic_name_, "writer");
  listener_ = std::make_unique<Listener>(*this);
  writer_ = participant_->publisher()->create_datawriter(topic, qos, listener_.get(), fdds::StatusMask::all());
  if (writer_ == nullptr) {
    if (!participant_->security_identity().empty()) {
      throw DdsError("Fast DDS refused to create the writer of '" + topic_name_ + "' for DDS Security identity '" +
                     participant_->security_identity() +
                     "': its permissions do not allow publishing this topic (or the QoS of profile '" +
                     settings.profile + "' is inconsistent; Fast DDS printed the reason above)");
    }
    throw DdsError("Fast DDS refused to create the writer of '" + topic_name_ + "' with profile '" +
                   settings.profile + "' of '" + participant_->profiles_file() +
                   "' (inconsistent QoS? Fast DDS printed the reason above)");
  }
}

WriterCore::~WriterCore() {
  if (writer_ != nullptr) {
    writer_->set_listener(nullptr);
    participant_->publisher()->delete_datawriter(writer_);
  }
}

bool WriterCore::Write(const void* sample) {
  // Fast DDS's write() takes a non-const pointer but only reads the sample.
  if (writer_->write(const_cast<void*>(sample))) return true;
  const std::uint64_t count = write_failures_.fetch_add(1) + 1;
  if (ShouldReport(count)) {
    std::cerr << "retarget_dds: DDS refused a sample on '" << topic_name_ << "' (failure " << count
              << "); Fast DDS printed the reason above if it gave one\n";
  }
  return false;
}

bool WriterCore::Refuse(const std::string& why) {
  const std::uint64_t count = write_failures_.fetch_add(1) + 1;
  if (ShouldReport(count)) {
    std::cerr << "retarget_dds: refused to write a sample on '" << topic_name_ << "' (failure " << count
              << "): " << why << "\n";
  }
  return false;
}

// ---------------------------------------------------------------------------- reader

class ReaderCore::Listener : public fdds::DataReaderListener {
 public:
  explicit Listener(ReaderCore& owner) : owner_(owner) {}

  void on_data_available(fdds::DataReader* reader) override { owner_.drain_(reader); }

  void on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus& status) override {
    owner_.matched_.Set(status.current_count);
  }

  void on_requested_deadline_missed(fdds::DataReader*, const fdds::RequestedDeadlineMissedStatus& status) override {
    owner_.OnDeadlineMissed(status.last_instance_handle);
  }

  void on_requested_incompatible_qos(fdds::DataReader*, const fdds::RequestedIncompatibleQosStatus& status) override {
    const std::uint64_t count = owner_.incompatible_qos_.fetch_add(1) + 1;
    if (ShouldReport(count)) {
      std::cerr << "retarget_dds: the reader of '" << owner_.topic_name_
                << "' found a writer with incompatible QoS (" << PolicyName(status.last_policy_id)
                << "); they will not communicate. Check both sides' profiles and deadline_s.\n";
    }
  }

  void on_sample_lost(fdds::DataReader*, const fdds::SampleLostStatus& status) override {
    owner_.samples_lost_.store(static_cast<std::uint64_t>(status.total_count));
  }

 private:
  ReaderCore& owner_;
};

ReaderCore::ReaderCore(std::shared_ptr<ParticipantCore> participant, const ReaderSettings& settings,
                       const TypeFactory& make_type, Drain drain, VehicleLookup vehicle_of,
                       DeadlineCallback on_deadline_missed)
    : participant_(std::move(participant)),
      topic_name_(settings.topic_name),
      drain_(std::move(drain)),
      vehicle_of_(std::move(vehicle_of)),
      on_deadline_missed_(std::move(on_deadline_missed)) {
  fdds::Topic* topic = participant_->FindOrCreateTopic(settings.topic_name, make_type);
  fdds::DataReaderQos qos = participant_->ReaderQos(settings.profile);
  if (settings.deadline_s) qos.deadline().period = DeadlinePeriod(*settings.deadline_s, topic_name_, "reader");
  if (!settings.receive_durable_history) qos.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
  listener_ = std::make_unique<Listener>(*this);
  reader_ = participant_->subscriber()->create_datareader(topic, qos, listener_.get(), fdds::StatusMask::all());
  if (reader_ == nullptr) {
    if (!participant_->security_identity().empty()) {
      throw DdsError("Fast DDS refused to create the reader of '" + topic_name_ + "' for DDS Security identity '" +
                     participant_->security_identity() +
                     "': its permissions do not allow subscribing to this topic (or the QoS of profile '" +
                     settings.profile + "' is inconsistent; Fast DDS printed the reason above)");
    }
    throw DdsError("Fast DDS refused to create the reader of '" + topic_name_ + "' with profile '" +
                   settings.profile + "' of '" + participant_->profiles_file() +
                   "' (inconsistent QoS? Fast DDS printed the reason above)");
  }
}

ReaderCore::~ReaderCore() {
  if (reader_ != nullptr) {
    reader_->set_listener(nullptr);
    participant_->subscriber()->delete_datareader(reader_);
  }
}

void ReaderCore::OnDeadlineMissed(const fdds::InstanceHandle_t& handle) {
  const std::uint64_t total = deadline_missed_.fetch_add(1) + 1;
  if (!on_deadline_missed_) return;
  DeadlineMissed missed;
  missed.vehicle_id = vehicle_of_ ? vehicle_of_(handle) : std::string();
  missed.total_count = total;
  on_deadline_missed_(missed);
}

}  // namespace retarget::dds::detail
