#pragma once

// The subcommands of `retarget` that talk DDS (and `plot`, which sits with them), run by the
// program `retarget-dds`. `retarget` itself is linked without Fast DDS: it runs plan, sweep and
// fleet in-process and hands every command below to `retarget-dds` by exec (same arguments),
// so an offline command or `retarget --help` never loads Fast DDS (issue 8: `--help` took
// 34 ms with it, more than a cold solve). This table is the one place their names and
// one-line descriptions live: `retarget --help` lists them from here, and each command
// registers itself with DdsCommandDescription(name).

#include <cstring>
#include <string_view>

namespace retarget::tools {

struct DdsCommand {
  const char* name;
  const char* description;
};

inline constexpr DdsCommand kDdsCommands[] = {
    {"up", "start planner, executor and plant_sim (or --only some); Ctrl-C stops them"},
    {"request", "send a retarget request to the planner (one vehicle, several, or a fleet)"},
    {"stop", "brake a vehicle to rest in minimum time (angles free), preempting what it is doing"},
    {"echo", "print telemetry, status or schedule messages as they arrive"},
    {"record", "record telemetry, commands, schedules and status to CSV"},
    {"plot", "plot a recorded CSV: controls, states, pointing error; re-plans and identifications marked"},
    {"security", "DDS Security: make the PKI (CAs, identities, governance, permissions), check it (docs/SECURITY.md)"},
};

/// The description of DDS command `name`; "" when it is not one.
inline const char* DdsCommandDescription(std::string_view name) {
  for (const DdsCommand& c : kDdsCommands) {
    if (name == c.name) return c.description;
  }
  return "";
}

/// True when `name` is one of kDdsCommands.
inline bool IsDdsCommand(std::string_view name) { return *DdsCommandDescription(name) != '\0'; }

}  // namespace retarget::tools
