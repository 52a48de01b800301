#include "retarget/dds/participant.hpp"

#include <filesystem>
#include <sstream>
#include <string>
#include <system_error>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/attributes/ServerAttributes.h>

#include "retarget/dds/detail/endpoints.hpp"
#include "retarget/dds/security.hpp"

#include "retarget/common/install_paths.hpp"

// AddressSanitizer builds (RETARGET_SANITIZE): libfastrtps 2.9.1 itself deletes an object
// through the wrong type in RTPSWriter::~RTPSWriter (ASan "new-delete-type-mismatch", 88 vs 56
// bytes), so every program deleting a DataWriter would abort. Only that one check is turned off,
// only in ASan builds of programs linking retarget_dds (this file is always linked: every
// program needs a Participant); ASAN_OPTIONS given at run time still take precedence.
#if defined(__SANITIZE_ADDRESS__)
extern "C" const char* __asan_default_options() { return "new_delete_type_mismatch=0"; }
#endif

namespace retarget::dds {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

// Relative to the executable (share/retarget/config of its prefix or build tree): nothing compiled in.
std::string DefaultConfigDir() { return config::DefaultConfigDir(); }

std::string ProfilesFileIn(const std::string& config_dir) {
  return (std::filesystem::path(config_dir) / std::string(kProfilesFileName)).string();
}

void ValidateDomainId(long long domain_id) {
  if (domain_id < 0 || domain_id > kMaxDomainId) {
    std::ostringstream message;
    message << "DDS domain id " << domain_id << " is out of range: use 0.." << kMaxDomainId
            << " (Fast DDS's default port mapping, 7400 + 250 * domain, must stay below 65536)";
    throw DdsError(message.str());
  }
}

std::string ParseDiscoveryServers(const std::string& list) {
  std::string ros_form;
  std::size_t begin = 0;
  bool any = false;
  for (;;) {
    const std::size_t end = list.find(',', begin);
    const std::string item = list.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
    if (!item.empty()) {
      const std::size_t colon = item.rfind(':');
      const std::string host = colon == std::string::npos ? std::string() : item.substr(0, colon);
      const std::string port = colon == std::string::npos ? std::string() : item.substr(colon + 1);
      bool port_ok = !port.empty() && port.size() <= 5 && port.find_first_not_of("0123456789") == std::string::npos;
      if (port_ok) port_ok = std::stoi(port) >= 1 && std::stoi(port) <= 65535;
      if (host.empty() || !port_ok || host.find_first_of(" ;") != std::string::npos) {
        throw DdsError("discovery server '" + item + "' is not HOST:PORT (e.g. 10.77.0.1:11811; port 1..65535) in '" +
                       list + "'");
      }
      any = true;
    }
    ros_form += item;
    if (end == std::string::npos) break;
    ros_form += ';';
    begin = end + 1;
  }
  if (!any) throw DdsError("discovery server list '" + list + "' names no server (HOST:PORT[,HOST:PORT])");
  return ros_form;
}

namespace {

// Makes `qos` a Discovery Server CLIENT of the servers of `list` (ParseDiscoveryServers).
void UseDiscoveryServers(const std::string& list, fdds::DomainParticipantQos& qos) {
  namespace frtps = eprosima::fastrtps::rtps;
  eprosima::fastdds::rtps::RemoteServerList_t servers;
  if (!eprosima::fastdds::rtps::load_environment_server_info(ParseDiscoveryServers(list), servers) ||
      servers.empty()) {
    throw DdsError("Fast DDS could not use the discovery server list '" + list +
                   "' (a host name that does not resolve? Fast DDS printed the details above)");
  }
  auto& discovery = qos.wire_protocol().builtin.discovery_config;
  discovery.discoveryProtocol = frtps::DiscoveryProtocol_t::CLIENT;
  discovery.m_DiscoveryServers = servers;
}

}  // namespace

namespace detail {

void MatchCounter::Set(int count) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    count_ = count;
  }
  changed_.notify_all();
}

int MatchCounter::Get() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return count_;
}

bool MatchCounter::WaitFor(int count, std::chrono::nanoseconds timeout) const {
  std::unique_lock<std::mutex> lock(mutex_);
  const auto reached = [this, count] { return count_ >= count; };
  // A timeout of more than ~100 years means "forever"; avoids overflowing now() + timeout.
  if (timeout > std::chrono::hours(24 * 365 * 100)) {
    changed_.wait(lock, reached);
    return true;
  }
  return changed_.wait_until(lock, std::chrono::steady_clock::now() + timeout, reached);
}

ParticipantCore::ParticipantCore(const ParticipantOptions& options) : domain_id_(options.domain_id) {
  ValidateDomainId(options.domain_id);
  const std::string given = options.profiles_file.empty() ? ProfilesFileIn(DefaultConfigDir()) : options.profiles_file;
  std::error_code error;
  if (!std::filesystem::is_regular_file(given, error)) {
    throw DdsError("DDS QoS profiles file '" + given +
                   "' does not exist or is not a file: pass --config DIR with the folder holding " +
                   std::string(kProfilesFileName) + " (default " + DefaultConfigDir() + ")");
  }
  // One spelling per file, so loading it again from another Participant is a no-op.
  const std::filesystem::path canonical = std::filesystem::canonical(given, error);
  profiles_file_ = error ? given : canonical.string();

  fdds::DomainParticipantFactory* factory = fdds::DomainParticipantFactory::get_instance();
  if (factory->load_XML_profiles_file(profiles_file_) != ReturnCode_t::RETCODE_OK) {
    throw DdsError("DDS QoS profiles file '" + profiles_file_ +
                   "' could not be loaded: it is not valid Fast DDS 2.9 XML, or its profile names clash with "
                   "a profiles file already loaded in this process (Fast DDS printed the details above)");
  }
  fdds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(options.participant_profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw DdsError("DDS QoS profiles file '" + profiles_file_ + "' has no participant profile '" +
                   options.participant_profile + "'");
  }
  if (!options.name.empty()) qos.name(options.name);
  if (!options.discovery_servers.empty()) UseDiscoveryServers(options.discovery_servers, qos);
  if (options.lease_duration_s) {
    auto& discovery = qos.wire_protocol().builtin.discovery_config;
    const double announce_s = discovery.leaseDuration_announcementperiod.seconds +
                              discovery.leaseDuration_announcementperiod.nanosec * 1e-9;
    if (!(*options.lease_duration_s > announce_s && *options.lease_duration_s <= 1e6)) {
      throw DdsError("lease duration " + std::to_string(*options.lease_duration_s) +
                     " s: must exceed the announcement period and be <= 1e6 s");
    }
    discovery.leaseDuration = eprosima::fastrtps::Duration_t(*options.lease_duration_s);
  }
  // DDS Security: every file checked first (an error names it), then the builtin plugins
  // switched on. There is no path from a security folder to an insecure participant: a
  // folder that cannot be used throws, and so does Fast DDS refusing it.
  std::string security_note;
  if (!options.security_dir.empty() || !options.security_identity.empty()) {
    const SecurityFiles files = SecurityFilesIn(options.security_dir, options.security_identity);
    CheckSecurityFiles(files);
    for (const auto& [name, value] : SecurityProperties(files)) qos.properties().properties().emplace_back(name, value);
    security_identity_ = files.identity;
    security_note = " and DDS Security identity '" + files.identity + "' of " + files.dir;
  }
  participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(options.domain_id), qos);
  if (participant_ == nullptr) {
    throw DdsError("Fast DDS could not create a participant on domain " + std::to_string(options.domain_id) +
                   " with profile '" + options.participant_profile + "' of '" + profiles_file_ + "'" + security_note +
                   " (Fast DDS printed the reason above)");
  }
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    participant_->delete_contained_entities();
    factory->delete_participant(participant_);
    participant_ = nullptr;
    throw DdsError("Fast DDS could not create the publisher/subscriber of the participant on domain " +
                   std::to_string(options.domain_id));
  }
}

ParticipantCore::~ParticipantCore() {
  if (participant_ == nullptr) return;
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

fdds::Topic* ParticipantCore::FindOrCreateTopic(const std::string& topic_name, const TypeFactory& make_type) {
  fdds::TypeSupport type(make_type());
  const std::string type_name = type.get_type_name();
  std::lock_guard<std::mutex> lock(mutex_);
  auto found = topics_.find(topic_name);
  if (found != topics_.end()) {
    if (found->second->get_type_name() != type_name) {
      throw DdsError("DDS topic '" + topic_name + "' already exists with type '" + found->second->get_type_name() +
                     "', not '" + type_name + "'");
    }
    return found->second;
  }
  if (!participant_->find_type(type_name)) {
    if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
      throw DdsError("Fast DDS refused to register type '" + type_name + "'");
    }
  }
  fdds::Topic* topic = participant_->create_topic(topic_name, type_name, fdds::TOPIC_QOS_DEFAULT);
  if (topic == nullptr) {
    throw DdsError("Fast DDS could not create topic '" + topic_name + "' of type '" + type_name + "'");
  }
  topics_.emplace(topic_name, topic);
  return topic;
}

fdds::DataWriterQos ParticipantCore::WriterQos(const std::string& profile) const {
  fdds::DataWriterQos qos;
  if (publisher_->get_datawriter_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw DdsError("DDS QoS profiles file '" + profiles_file_ + "' has no data_writer profile '" + profile + "'");
  }
  return qos;
}

fdds::DataReaderQos ParticipantCore::ReaderQos(const std::string& profile) const {
  fdds::DataReaderQos qos;
  if (subscriber_->get_datareader_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw DdsError("DDS QoS profiles file '" + profiles_file_ + "' has no data_reader profile '" + profile + "'");
  }
  return qos;
}

}  // namespace detail

Participant::Participant(ParticipantOptions options)
    : core_(std::make_shared<detail::ParticipantCore>(options)) {}

Participant::~Participant() = default;

int Participant::domain_id() const { return core_->domain_id(); }

const std::string& Participant::profiles_file() const { return core_->profiles_file(); }

bool Participant::secure() const { return !core_->security_identity().empty(); }

eprosima::fastdds::dds::DomainParticipant* Participant::native() const { return core_->participant(); }

}  // namespace retarget::dds
