// retarget: the operator's command-line tool.
//
//   retarget plan | sweep | fleet     solve offline with the planner library (no DDS)
//   retarget up | request | stop | echo | record | plot   drive and watch the running system
//   retarget security init | add-operator | permissions | revoke | check   DDS Security PKI
//
// Two programs are built from this file (tools/CMakeLists.txt):
//   retarget      (RETARGET_FRONT) links no DDS. It runs the offline commands itself and hands
//                 every command of dds_commands.hpp to retarget-dds by exec, with the same
//                 arguments, so that an offline command never loads Fast DDS.
//   retarget-dds  the DDS commands (installed in libexec/retarget/, built beside retarget).
// Each subcommand lives in its own file and registers itself on the CLI11 app; this file
// only parses and returns the subcommand's exit status, from the one table of exit_codes.hpp
// (0 success, 1 negative outcome, 2 usage error, 3 environment).
#include <CLI/CLI.hpp>

#include <cerrno>
#include <cstring>
#include <exception>
#include <iostream>
#include <string>

#include <unistd.h>

#include "dds_commands.hpp"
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
#ifdef RETARGET_FRONT
#include "retarget/common/install_paths.hpp"
#endif

namespace {

#ifdef RETARGET_FRONT
// The subcommand named on the command line: the first argument that is not an option.
std::string SubcommandOf(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (argv[i][0] != '-') return argv[i];
  }
  return "";
}

// Replaces this process by retarget-dds with the same arguments; returns only on failure.
int HandOver(char** argv, const std::string& command) {
  const std::string program =
      retarget::config::FindProgramNearSelf({"../libexec/retarget/retarget-dds", "retarget-dds"});
  if (program.empty()) {
    std::cerr << "retarget: `" << command << "` needs the program retarget-dds, which is not installed beside "
              << retarget::config::ExecutableDir() << " (looked in ../libexec/retarget/ and the same folder)\n";
    return retarget::tools::kExitEnvironment;
  }
  execv(program.c_str(), argv);
  std::cerr << "retarget: cannot run " << program << ": " << std::strerror(errno) << "\n";
  return retarget::tools::kExitEnvironment;
}
#endif

}  // namespace

int main(int argc, char** argv) {
#ifdef RETARGET_FRONT
  const std::string command = SubcommandOf(argc, argv);
  if (retarget::tools::IsDdsCommand(command)) return HandOver(argv, command);
#endif
  CLI::App app{"retarget: minimum-time retargeting of multibody spacecraft"};
  app.require_subcommand(1);
  int exit_code = 0;
#ifdef RETARGET_HAVE_OFFLINE_COMMANDS
  AddOfflineCommands(app, exit_code);
#endif
#ifdef RETARGET_FRONT
  // Listed in --help; never parsed here (handed over above).
  for (const retarget::tools::DdsCommand& c : retarget::tools::kDdsCommands) app.add_subcommand(c.name, c.description);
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
