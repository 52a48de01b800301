#pragma once

/// @file
/// One DDS domain participant per process: loads the QoS profiles file, registers each topic
/// type and creates each topic once, owns one Publisher and one Subscriber.
///
/// Typical main():
/// @code
///   retarget::dds::ParticipantOptions options;
///   options.domain_id = domain_id;                                   // --domain-id
///   options.profiles_file = retarget::dds::ProfilesFileIn(config_dir);  // --config
///   options.name = "plant_sim";
///   retarget::dds::Participant participant(options);
///   retarget::dds::Writer<retarget::msg::Telemetry> telemetry(participant);
///   retarget::dds::Reader<retarget::msg::TorqueCommand> commands(participant);
/// @endcode

#include <memory>
#include <optional>
#include <string>

#include "retarget/dds/errors.hpp"
#include "retarget/dds/topics.hpp"

namespace eprosima::fastdds::dds {
class DomainParticipant;
}  // namespace eprosima::fastdds::dds

namespace retarget::dds {

/// Largest DDS domain id usable with Fast DDS's default port mapping (RTPS port
/// 7400 + 250 * domain + 11 must stay <= 65535).
inline constexpr int kMaxDomainId = 232;

/// Every process's default `--config`: `share/retarget/config` of the executable's prefix
/// (installed) or build tree (a link to the source tree's config/), found relative to the
/// executable (config::DefaultConfigDir in retarget/common/install_paths.hpp).
std::string DefaultConfigDir();

/// `<config_dir>/dds_profiles.xml`, the profiles file of a config folder.
std::string ProfilesFileIn(const std::string& config_dir);

/// Throws DdsError naming the value unless 0 <= domain_id <= kMaxDomainId.
void ValidateDomainId(long long domain_id);

/// Checks a `--discovery-server` list, "HOST:PORT[,HOST:PORT...]" (IPv4 address or host name,
/// port 1..65535; an empty item keeps its server id unused). Returns it in Fast DDS's
/// ROS_DISCOVERY_SERVER form ("HOST:PORT;HOST:PORT"). Throws DdsError naming the bad item.
std::string ParseDiscoveryServers(const std::string& list);

/// How to build a Participant. Every field has a usable default.
struct ParticipantOptions {
  /// DDS domain, 0..kMaxDomainId. Processes that must talk share it; tests use their own.
  int domain_id = 0;
  /// Fast DDS XML profiles file; empty means ProfilesFileIn(DefaultConfigDir()).
  std::string profiles_file;
  /// Participant profile inside that file.
  std::string participant_profile = std::string(profile::kParticipant);
  /// Participant name shown by discovery tools (e.g. "plant_sim"); empty keeps the profile's.
  std::string name;
  /// DDS Security (docs/SECURITY.md): the folder made by `retarget security init` (processes'
  /// `--security DIR`). Empty: a plain participant without security. Otherwise the participant
  /// authenticates with the identity `security_identity` of that folder, is access-controlled
  /// by its governance and permissions, and encrypts/signs as the governance says; every file
  /// is checked first (SecurityFilesIn, CheckSecurityFiles in security.hpp) and a missing or
  /// invalid one is a DdsError naming it, never a fall-back to an insecure participant.
  std::string security_dir;
  /// The identity folder inside `security_dir`: a role ("planner", "executor", "plant_sim",
  /// "operator") or an identity added later (e.g. "operator-alice"). Required with security_dir.
  std::string security_identity;
  /// Fast DDS Discovery Server instead of multicast discovery (`--discovery-server`):
  /// "HOST:PORT[,HOST:PORT...]", the i-th being the server of id i (`fastdds discovery -i i -l
  /// HOST -p PORT`, GUID prefix 44.53.<i>.5f.45.50.52.4f.53.49.4d.41). The participant is then a
  /// discovery CLIENT of every listed server (several: redundancy) and sends no multicast.
  /// Empty: the profile's discovery (SIMPLE multicast by default). See ParseDiscoveryServers.
  std::string discovery_servers;
  /// Liveliness lease this participant announces, seconds (> its 1 s announcement period),
  /// replacing the profile's 4 s; unset: the profile's. Peers check a participant's lease
  /// once per lease; `retarget` CLIs announce kCliLeaseDurationS (README, "Many CLIs at once").
  std::optional<double> lease_duration_s;
};

/// The lease the CLI announces: a peer first checks it this long after discovering the CLI,
/// so a CLI that exits before (every normal run) is removed by its goodbye alone, never while
/// the peer's lease check for it runs (Fast DDS 2.9.1's PDP.cpp:1140 assertion race).
inline constexpr double kCliLeaseDurationS = 300.0;

namespace detail {
class ParticipantCore;
}  // namespace detail

/// A Fast DDS DomainParticipant with the subsystem's profiles loaded.
///
/// Writers and Readers created from it share ownership of the underlying DDS entities, so
/// destruction order does not matter: the participant and its publisher, subscriber and
/// topics are deleted when the Participant and the last of its Writers/Readers are gone.
/// Thread-safe: Writers and Readers may be created from any thread.
class Participant {
 public:
  /// Validates the options, loads `profiles_file` and creates the participant.
  /// @throws DdsError naming the problem: domain id out of range, profiles file missing or
  ///         not valid Fast DDS XML, participant profile absent, Fast DDS refusing to create it.
  explicit Participant(ParticipantOptions options = {});
  ~Participant();

  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  /// The DDS domain id.
  int domain_id() const;
  /// The profiles file loaded (absolute or as given).
  const std::string& profiles_file() const;
  /// True when the participant runs with DDS Security (ParticipantOptions::security_dir).
  bool secure() const;
  /// The underlying Fast DDS participant (for what this wrapper does not cover).
  eprosima::fastdds::dds::DomainParticipant* native() const;

  /// Shared internals used by Writer<T> and Reader<T>.
  const std::shared_ptr<detail::ParticipantCore>& core() const { return core_; }

 private:
  std::shared_ptr<detail::ParticipantCore> core_;
};

}  // namespace retarget::dds
