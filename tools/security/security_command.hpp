// `retarget security`: the PKI of the subsystem's DDS Security (docs/SECURITY.md):
//   init, add-operator, permissions, revoke (tools/security/retarget-security.sh), check.
#pragma once

#include <CLI/CLI.hpp>

namespace retarget::tools {

/// Registers `security` and its subcommands on `app`; the one that runs sets `exit_code`.
void AddSecurityCommand(CLI::App& app, int& exit_code);

}  // namespace retarget::tools
