// retarget: the operator's command-line tool.
//
//   retarget plan | sweep             solve offline with the planner library (no DDS)
//   retarget up | request | echo | record | plot   drive and watch the running system
//   retarget security init | add-operator | permissions | revoke | check   DDS Security PKI
//
// Each subcommand lives in its own file and registers itself on the CLI11 app; this file
// only parses and returns the subcommand's exit status, from the one table of exit_codes.hpp
// (0 success, 1 negative outcome, 2 usage error, 3 environment).
#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>

#include "exit_codes.hpp"

#ifdef RETARGET_HAVE_OFFLINE_COMMANDS
#include "offline_commands.hpp"
#endif
#ifdef RETARGET_HAVE_ONLINE_COMMANDS
#include "online_commands.hpp"
#endif
#ifdef RETARGET_HAVE_SECURITY_COMMANDS
#include "security_command.hpp"
#endif

int main(int argc, char** argv) {
  CLI::App app{"retarget: minimum-time retargeting of multibody spacecraft"};
  app.require_subcommand(1);
  int exit_code = 0;
#ifdef RETARGET_HAVE_OFFLINE_COMMANDS
  AddOfflineCommands(app, exit_code);
#endif
#ifdef RETARGET_HAVE_ONLINE_COMMANDS
  AddOnlineCommands(app, exit_code);
#endif
#ifdef RETARGET_HAVE_SECURITY_COMMANDS
  retarget::tools::AddSecurityCommand(app, exit_code);
#endif
  retarget::tools::AddExitCodeTable(app);
  try {
    return retarget::tools::ParseAndRun(app, argc, argv, exit_code);
  } catch (const std::exception& e) {
    // A DDS entity the environment refuses after joining (e.g. a reader or writer the DDS
    // Security permissions do not allow) is an environment failure, not an abort.
    std::cerr << "retarget: " << e.what() << "\n";
    return retarget::tools::kExitEnvironment;
  }
}
