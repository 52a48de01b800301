// Subcommands of `retarget` that talk to the running system over DDS:
//   up       start planner, executor and plant_sim, show their readiness, stop them on Ctrl-C
//   request  send a retarget request; --wait follows it to completion and reports
//   echo     print telemetry, status or schedule messages as they arrive
//   record   write telemetry, commands, schedules and status to a CSV file
//   plot     draw a recorded CSV (controls and states against time, switches marked)
#pragma once

#include <CLI/CLI.hpp>

/// Registers the online subcommands on `app`; each sets `exit_code` when it runs.
void AddOnlineCommands(CLI::App& app, int& exit_code);
