#pragma once

/// @file
/// What every process's main() needs besides DDS entities: SIGINT/SIGTERM handling with a
/// shutdown flag the main thread can wait on, the wall clock used for message stamps, and
/// names of the message enums.
///
/// @code
///   int main(int argc, char** argv) {
///     retarget::dds::InstallShutdownHandlers();        // first, before any thread starts
///     ... parse options, build the participant and the node ...
///     retarget::dds::WaitForShutdownFor(std::chrono::duration<double>(duration_s));
///     node.Stop();
///     return 0;
///   }
/// @endcode

#include <chrono>
#include <optional>
#include <string_view>

#include "Retarget.h"

namespace retarget::dds {

/// Installs handlers for SIGINT and SIGTERM (idempotent). The first signal requests
/// shutdown (ShutdownRequested() becomes true and every WaitForShutdown* returns); a second
/// one while shutting down terminates the process at once with that signal (a stuck
/// shutdown can still be interrupted with a second Ctrl-C). SIGPIPE is ignored.
void InstallShutdownHandlers();

/// Requests shutdown from code (e.g. a --duration limit or a fatal node error).
void RequestShutdown();

/// True once a signal or RequestShutdown() asked the process to stop.
bool ShutdownRequested();

/// The signal that requested shutdown (SIGINT or SIGTERM), 0 if none did.
int ShutdownSignal();

/// Blocks until shutdown is requested.
void WaitForShutdown();

/// Blocks until shutdown is requested or `timeout` passes; true if shutdown was requested.
/// A non-positive timeout only polls.
bool WaitForShutdownFor(std::chrono::nanoseconds timeout);

/// Convenience for any duration type, e.g. std::chrono::duration<double>(duration_s).
template <class Rep, class Period>
bool WaitForShutdownFor(std::chrono::duration<Rep, Period> timeout) {
  using Limit = std::chrono::duration<long double, std::nano>;
  const Limit value = std::chrono::duration_cast<Limit>(timeout);
  if (value >= Limit(static_cast<long double>(std::chrono::nanoseconds::max().count()))) {
    WaitForShutdown();
    return true;
  }
  return WaitForShutdownFor(std::chrono::nanoseconds(static_cast<std::chrono::nanoseconds::rep>(
      value.count() > 0 ? value.count() : 0.0L)));
}

/// Wall-clock time, seconds since the Unix epoch (the `stamp_s` of every message).
double WallClockSeconds();

/// Lower-case name of a request state: "received", "rejected", "planned", "plan_failed",
/// "executing", "completed", "aborted"; "unknown" for a value outside the enum.
std::string_view ToString(msg::RetargetState state);

/// The state named by ToString(), or nothing for any other text.
std::optional<msg::RetargetState> RetargetStateFromString(std::string_view name);

/// True for the states after which a request sees no further status: rejected, plan_failed,
/// completed, aborted.
bool IsFinal(msg::RetargetState state);

/// "from_rest" or "from_current"; "unknown" for a value outside the enum.
std::string_view ToString(msg::InitialState initial_state);

/// "planner", "executor", "plant_sim", "other"; "unknown" for a value outside the enum.
std::string_view ToString(msg::StatusSource source);

/// The initial state named by ToString(), or nothing for any other text.
std::optional<msg::InitialState> InitialStateFromString(std::string_view name);

/// "A", "B", "C", "D"; "unknown" for a value outside the enum.
std::string_view ToString(msg::Model model);

/// "point", "stop"; "unknown" for a value outside the enum.
std::string_view ToString(msg::Manoeuvre manoeuvre);

/// The solver's status name as the planner prints it: "optimal", "invalid_problem",
/// "not_converged", "conditions_violated", "singular_arc", "time_limit"; "unknown" otherwise.
std::string_view ToString(msg::PlanStatus status);

/// The plant's refusal kind: "none", "unknown_vehicle", "vehicle_faulted", "bad_target",
/// "no_segments", "too_many_segments", "not_finite", "torque_beyond_limit", "empty_segment",
/// "overlap", "start_in_past", "beyond_horizon", "bad_vehicle_id"; "unknown" otherwise.
std::string_view ToString(msg::CommandRefusal refusal);

}  // namespace retarget::dds
