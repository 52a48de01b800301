// `retarget plan`, `retarget sweep` (the planner library, planner/, alone) and
// `retarget fleet generate`: no DDS.
//
//   retarget plan --model A|B|C|D [--inertias I1,I2,I3,I4] [--torque-limits T1,T2] --psi-deg X
//                 [--distance R] [--initial-state x1,x2,x3,x4] [--json]
//   retarget plan --fleet FILE --vehicle ID [--model M] --psi-deg X ...  (a vehicle of a fleet file)
//   retarget sweep [--model A,B,C,D] --psi-deg FROM:TO:STEP [--distance R] [--csv FILE]
//                  [--plot DIR] [--cold]
//
// plan solves one target (models A-D of minimum-time-pointing-two-link.md) for the vehicle
// given (default the paper's inertias and unit torque limits) and prints the readable report,
// or with --json one JSON object on stdout (with the schedule's `segments` and the `vehicle`); it exits 0 only when the plan is
// optimal (every necessary condition verified), 1 when it is not, 2 for bad arguments
// (exit_codes.hpp: the table every subcommand shares).
// sweep solves a range of target angles per model with a progress bar on stderr, prints the
// table of t_f and switching times, writes it as CSV, and with --plot redraws the paper's
// Figs. 3-10 as PNG (tools/plot/paper_figures.py run by Debian's /usr/bin/python3).
//   retarget fleet generate --count N [--models A,B,C,D] [--seed S] [--vary F] [--id-prefix v]
//                           [--output FILE]
// writes a fleet file of N vehicles (ids v0001, ...), checked by the fleet loader first.
#pragma once

#include <CLI/CLI.hpp>

/// Registers the `plan`, `sweep` and `fleet` subcommands on `app`. After parsing, `exit_code` holds
/// the status of the subcommand that ran (exit_codes.hpp: 0 success; 1 a plan not optimal;
/// 2 bad input; 3 output or plotting failed).
void AddOfflineCommands(CLI::App& app, int& exit_code);
