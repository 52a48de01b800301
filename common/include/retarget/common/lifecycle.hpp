// The lifecycle of a retarget request, without DDS (docs/PROTOCOL.md). The DDS nodes map
// these one to one onto msg::RetargetState.
#pragma once

#include <cstdint>

namespace retarget::lifecycle {

enum class State : std::uint8_t {
  kReceived,    ///< planner: accepted and journaled, admission sequence assigned
  kRejected,    ///< final, planner: refused before planning
  kPlanned,     ///< planner: schedule published; the executor owns the request from here
  kPlanFailed,  ///< final, planner: no optimal schedule
  kExecuting,   ///< executor: torques commanded (or re-planning)
  kCompleted,   ///< final, executor: at rest and aligned
  kAborted,     ///< final, planner (superseded before a schedule) or executor (after)
};

inline constexpr bool IsFinal(State s) {
  return s == State::kRejected || s == State::kPlanFailed || s == State::kCompleted || s == State::kAborted;
}

inline constexpr const char* Name(State s) {
  switch (s) {
    case State::kReceived: return "received";
    case State::kRejected: return "rejected";
    case State::kPlanned: return "planned";
    case State::kPlanFailed: return "plan_failed";
    case State::kExecuting: return "executing";
    case State::kCompleted: return "completed";
    case State::kAborted: return "aborted";
  }
  return "unknown";
}

/// Ids the executor gives its own re-plan requests have the top bit set; operator requests
/// never do (the planner rejects them).
inline constexpr bool IsReplanId(std::uint64_t request_id) { return (request_id >> 63) != 0; }

}  // namespace retarget::lifecycle
