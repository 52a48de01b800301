#pragma once

/// @file
/// DDS Security files of the subsystem (docs/SECURITY.md) and the Fast DDS 2.9 participant
/// properties that switch the builtin plugins on: PKI-DH authentication, Access-Permissions
/// access control, AES-GCM-GMAC cryptography.
///
/// A security folder is made by `retarget security init DIR` (tools/security/):
///
///   DIR/identity_ca.pem          identity CA certificate: every participant trusts it
///   DIR/identity_crl.pem         optional: revoked identity certificates (`retarget security revoke`)
///   DIR/permissions_ca.pem       permissions CA certificate: signs governance and permissions
///   DIR/governance.p7s           the domain's governance, S/MIME signed by the permissions CA
///   DIR/<identity>/cert.pem      the identity's certificate, signed by the identity CA
///   DIR/<identity>/key.pem       its private key (mode 0600)
///   DIR/<identity>/permissions.p7s  its permissions, S/MIME signed by the permissions CA
///   DIR/ca/                      the CAs' private keys (keep offline; not read by processes)
///
/// `<identity>` is a role (planner, executor, plant_sim, operator) or an identity added later
/// (`retarget security add-operator DIR NAME` makes operator-NAME).

#include <array>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace retarget::dds {

/// The roles of the subsystem, one identity each (the identity a process uses by default).
inline constexpr std::array<std::string_view, 4> kSecurityRoles = {"planner", "executor", "plant_sim", "operator"};

/// The files of one identity of a security folder (absolute or as given).
struct SecurityFiles {
  std::string dir;                   ///< the security folder
  std::string identity;              ///< the identity folder's name
  std::string identity_ca;           ///< dds.sec.auth.builtin.PKI-DH.identity_ca
  std::string identity_crl;          ///< dds.sec.auth.builtin.PKI-DH.identity_crl; empty if there is none
  std::string identity_certificate;  ///< dds.sec.auth.builtin.PKI-DH.identity_certificate
  std::string private_key;           ///< dds.sec.auth.builtin.PKI-DH.private_key
  std::string permissions_ca;        ///< dds.sec.access.builtin.Access-Permissions.permissions_ca
  std::string governance;            ///< dds.sec.access.builtin.Access-Permissions.governance
  std::string permissions;           ///< dds.sec.access.builtin.Access-Permissions.permissions
};

/// The files of `identity` in `dir` (see the layout above). Does not look at them.
/// @throws DdsError if `dir` or `identity` is empty or `identity` is not a plain folder name.
SecurityFiles SecurityFilesIn(const std::string& dir, const std::string& identity);

/// Checks, before Fast DDS sees them, that the files can be used, and throws DdsError naming
/// the file and the problem otherwise:
///   - each exists, is a readable file, parses (PEM certificate / key, S/MIME document);
///   - the private key is not readable by group or others, and matches the certificate;
///   - the certificate is signed by the identity CA, within its validity, not revoked
///     (identity_crl);
///   - governance and permissions are signed by the permissions CA;
///   - the permissions hold a grant for the certificate's subject whose validity period
///     contains now (read as Fast DDS 2.9 reads it: local time).
/// Fast DDS checks all of this again (and more) when the participant is created; this check
/// exists so the error names the file instead of "participant could not be created".
void CheckSecurityFiles(const SecurityFiles& files);

/// The Fast DDS participant properties (name, value) for these files: the three builtin
/// plugins and their file:// URIs.
std::vector<std::pair<std::string, std::string>> SecurityProperties(const SecurityFiles& files);

}  // namespace retarget::dds
