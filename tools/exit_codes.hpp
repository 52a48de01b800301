// The exit-code table of the `retarget` CLI, the same for every subcommand (README, --help):
//
//   0  success
//   1  negative outcome: request rejected, plan failed or not optimal, aborted, timed out,
//      fewer messages or rows than asked for
//   2  usage error: unknown option, missing or malformed value, a value out of range (e.g. a
//      vehicle id over 64 characters, |Psi| too large), including CLI11's parse errors
//      (which would otherwise exit with 105-109)
//   3  environment: cannot join DDS, no planner found, a file that cannot be read or written,
//      a helper program (python3, the processes of `up`) that fails
#pragma once

#include <CLI/CLI.hpp>

#include <iostream>
#include <ostream>

namespace retarget::tools {

enum ExitCode : int {
  kExitSuccess = 0,
  kExitNegative = 1,
  kExitUsage = 2,
  kExitEnvironment = 3,
};

/// The table as shown at the end of every --help.
inline constexpr const char* kExitCodeTable =
    "Exit status (every subcommand):\n"
    "  0  success\n"
    "  1  negative outcome: rejected, plan failed or not optimal, aborted, timed out, fewer\n"
    "     messages than asked for\n"
    "  2  usage error: unknown option, missing or malformed value, value out of range\n"
    "  3  environment: cannot join DDS, no planner found, file I/O, a helper program failed";

/// Puts the table in the --help of `app` and of each of its subcommands.
inline void AddExitCodeTable(CLI::App& app) {
  app.footer(kExitCodeTable);
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) sub->footer(kExitCodeTable);
}

/// Parses and runs the subcommand (its callback sets `exit_code`); returns the process's exit
/// status: the subcommand's, 0 for --help, kExitUsage for any parse error (the message and
/// a pointer to --help go to `err`).
inline int ParseAndRun(CLI::App& app, int argc, const char* const* argv, int& exit_code,
                       std::ostream& out = std::cout, std::ostream& err = std::cerr) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e, out, err);
    return rc == 0 ? kExitSuccess : kExitUsage;
  }
  return exit_code;
}

}  // namespace retarget::tools
