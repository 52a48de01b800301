#pragma once

/// @file
/// The bounds of the topic types (idl/Retarget.idl) enforced where samples are written and
/// checked where they are received.
///
/// Writing (Writer<T>::Write applies these to every sample, so every process benefits):
///   - a segment list or switch-time list longer than its IDL bound (64) is refused: Write
///     returns false and says why on stderr; nothing is cut silently;
///   - a vehicle id that is empty is refused. The IDL bounds it to string<64>, which
///     fastddsgen 2.3 generates as fixed_string<64>: a longer std::string is cut silently
///     when assigned, so every producer of ids checks config::VehicleIdProblem first (the
///     fleet loader, the CLI); the length check below stays for a type that can hold more;
///   - a reason at its bound of 1024 characters ends with kTruncationMarker: generated
///     fixed_string<1024> fields cut longer text silently, so the writer marks a reason that
///     may have been cut. Set reasons with SetReason() (or BoundedReason()) to cut at a
///     character boundary and keep the marker.
/// Receiving: SampleProblem(sample) names the first thing wrong with a received sample
/// (bounds, finite numbers, ranges, enum values), "" when there is none, so a reader can
/// answer it with a status and a reason instead of acting on it. Reader<T> applies it to every
/// sample it takes, together with CutVehicleIdProblem() (an id cut on receipt), and never
/// delivers an invalid sample as a valid one (reader.hpp: on_invalid, or dropped, logged and
/// counted).

#include <cmath>
#include <cstddef>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "Retarget.h"
#include "retarget/common/config.hpp"
#include "retarget/core/dynamics.hpp"
#include "retarget/dds/process.hpp"

namespace retarget::dds {

/// IDL bounds.
inline constexpr std::size_t kMaxVehicleIdLength = config::kMaxVehicleIdLength;  ///< string<64> vehicle_id
inline constexpr std::size_t kMaxReasonLength = 1024;                           ///< string<1024> reason
inline constexpr std::size_t kMaxSegments = 64;      ///< sequence<TorqueSegment, 64>
inline constexpr std::size_t kMaxSwitchTimes = 64;   ///< sequence<double, 64>
inline constexpr std::size_t kMaxTelemetryBatch = 64;  ///< sequence<Telemetry, 64> of a TelemetryBatch

// The IDL's vehicle_id bound is the constant the fleet loader and the CLI check.
static_assert(std::remove_reference_t<decltype(std::declval<msg::RetargetRequest&>().vehicle_id())>::max_size ==
                  kMaxVehicleIdLength,
              "idl/Retarget.idl: vehicle_id must be string<config::kMaxVehicleIdLength>");

/// Ends a reason that was (or may have been) cut at kMaxReasonLength.
inline constexpr std::string_view kTruncationMarker = " [...truncated]";

/// `reason` unchanged when it fits in kMaxReasonLength characters; otherwise cut (at a UTF-8
/// character boundary) so that, with kTruncationMarker appended, it is exactly at the bound.
inline std::string BoundedReason(std::string_view reason) {
  if (reason.size() <= kMaxReasonLength) return std::string(reason);
  std::size_t keep = kMaxReasonLength - kTruncationMarker.size();
  // Do not cut a multi-byte UTF-8 character: back off over continuation bytes.
  while (keep > 0 && (static_cast<unsigned char>(reason[keep]) & 0xC0) == 0x80) --keep;
  std::string out(reason.substr(0, keep));
  out += kTruncationMarker;
  return out;
}

/// Sets the reason of a TorqueSchedule or RetargetStatus through BoundedReason().
template <class Message>
void SetReason(Message& message, std::string_view reason) {
  message.reason(BoundedReason(reason));
}

namespace detail {

template <class S>
std::size_t LengthOf(const S& s) {
  if constexpr (std::is_same_v<S, std::string>) {
    return s.size();
  } else {
    return s.size();  // eprosima::fastrtps::fixed_string<N>
  }
}

template <class S>
std::string TextOf(const S& s) {
  if constexpr (std::is_same_v<S, std::string>) {
    return s;
  } else {
    return s.to_string();
  }
}

inline std::string Count(std::size_t n, const char* what, std::size_t bound) {
  return std::to_string(n) + " " + what + ", more than the IDL bound of " + std::to_string(bound);
}

inline std::string VehicleIdProblemOf(const std::string& id) {
  const std::string problem = config::VehicleIdProblem(id);
  return problem.empty() ? problem : "vehicle id " + problem;
}

// The key of a sample: its vehicle id, or a telemetry batch's group id.
template <class Message>
const auto& KeyOf(const Message& sample) {
  if constexpr (std::is_same_v<Message, msg::TelemetryBatch>) {
    return sample.group_id();
  } else {
    return sample.vehicle_id();
  }
}

template <class Message>
constexpr bool kHasReason = std::is_same_v<Message, msg::TorqueSchedule> || std::is_same_v<Message, msg::RetargetStatus>;
template <class Message>
constexpr bool kHasSegments = std::is_same_v<Message, msg::TorqueSchedule> || std::is_same_v<Message, msg::TorqueCommand>;

}  // namespace detail

/// Why `sample` cannot be written within the IDL's bounds ("" when it can): the vehicle id,
/// and the lengths of its segment and switch-time lists.
template <class Message>
std::string WriteBoundProblem(const Message& sample) {
  if constexpr (std::is_same_v<Message, msg::TelemetryBatch>) {
    if (sample.group_id().size() == 0) return "group id is empty";
    if (sample.samples().size() > kMaxTelemetryBatch) {
      return detail::Count(sample.samples().size(), "telemetry samples in a batch", kMaxTelemetryBatch);
    }
    for (const msg::Telemetry& t : sample.samples()) {
      if (std::string p = WriteBoundProblem(t); !p.empty()) return p;
    }
    return "";
  }
  const std::size_t id_length = detail::LengthOf(detail::KeyOf(sample));
  if (id_length == 0) return "vehicle id is empty";
  if (id_length > kMaxVehicleIdLength) {
    return "vehicle id of " + std::to_string(id_length) + " characters, more than the IDL bound of " +
           std::to_string(kMaxVehicleIdLength);
  }
  if constexpr (detail::kHasSegments<Message>) {
    if (sample.segments().size() > kMaxSegments) return detail::Count(sample.segments().size(), "segments", kMaxSegments);
  }
  if constexpr (std::is_same_v<Message, msg::TorqueSchedule>) {
    if (sample.u1_switch_times().size() > kMaxSwitchTimes) {
      return detail::Count(sample.u1_switch_times().size(), "u1 switch times", kMaxSwitchTimes);
    }
    if (sample.u2_switch_times().size() > kMaxSwitchTimes) {
      return detail::Count(sample.u2_switch_times().size(), "u2 switch times", kMaxSwitchTimes);
    }
  }
  return "";
}

/// True when `sample`'s reason is at its bound without ending in kTruncationMarker (it may
/// have been cut by the generated fixed_string); MarkTruncated() then marks it.
template <class Message>
bool ReasonNeedsMarker(const Message& sample) {
  if constexpr (detail::kHasReason<Message>) {
    const auto& r = sample.reason();
    if (r.size() < kMaxReasonLength) return false;
    const std::string_view text(r.c_str(), r.size());
    return text.substr(text.size() - kTruncationMarker.size()) != kTruncationMarker;
  } else {
    (void)sample;
    return false;
  }
}

/// Replaces the end of a reason at its bound by kTruncationMarker.
template <class Message>
void MarkTruncated(Message& sample) {
  if constexpr (detail::kHasReason<Message>) {
    std::string text = sample.reason().to_string() + std::string(kMaxReasonLength, 'x');  // forces the cut
    sample.reason(BoundedReason(text));
  } else {
    (void)sample;
  }
}

namespace detail {

inline bool Finite(double v) { return std::isfinite(v); }

// An enum field outside its enumerators (ToString names every enumerator and answers
// "unknown" for anything else).
template <class E>
std::string EnumProblem(const E& value, const char* field) {
  if constexpr (std::is_enum_v<E>) {
    if (ToString(value) == "unknown") {
      return std::string(field) + " " + std::to_string(static_cast<unsigned long long>(value)) +
             " is not a value of the enum";
    }
  }
  return "";
}

// What is wrong with a segment list, and the plant's refusal kind for it.
inline std::pair<msg::CommandRefusal, std::string> SegmentsProblem(const std::vector<msg::TorqueSegment>& segments) {
  using R = msg::CommandRefusal;
  if (segments.size() > kMaxSegments) return {R::REFUSAL_TOO_MANY_SEGMENTS, Count(segments.size(), "segments", kMaxSegments)};
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const msg::TorqueSegment& s = segments[i];
    const std::string which = "segment " + std::to_string(i) + ": ";
    if (!Finite(s.start_time()) || !Finite(s.end_time()) || !Finite(s.u1()) || !Finite(s.u2())) {
      return {R::REFUSAL_NOT_FINITE, which + "a time or torque is not finite"};
    }
    if (!(s.end_time() > s.start_time())) return {R::REFUSAL_EMPTY_SEGMENT, which + "end_time must be after start_time"};
    if (std::abs(s.u1()) > 1.0 || std::abs(s.u2()) > 1.0) return {R::REFUSAL_TORQUE_BEYOND_LIMIT, which + "|u1| and |u2| must be <= 1"};
    if (i > 0 && s.start_time() < segments[i - 1].end_time()) return {R::REFUSAL_OVERLAP, which + "starts before the previous one ends"};
  }
  return {R::REFUSAL_NONE, ""};
}

inline std::string TargetProblem(double angle_rad, double distance) {
  try {
    core::Target{angle_rad, distance}.Validate();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

template <class Array>
bool AllFinite(const Array& a) {
  for (double v : a) {
    if (!Finite(v)) return false;
  }
  return true;
}

/// An identified vehicle must be one the planner can fly: positive-definite mass properties,
/// positive finite torque limits, a finite spread. Not identified: the rest is ignored.
inline std::string VehicleParametersProblem(const msg::VehicleParameters& v, const char* field) {
  if (!v.identified()) return "";
  const std::string name(field);
  if (!AllFinite(v.inertias()) || !AllFinite(v.torque_limits()) || !Finite(v.relative_std())) {
    return name + ": a parameter is not finite";
  }
  if (!(v.torque_limits()[0] > 0.0 && v.torque_limits()[1] > 0.0)) return name + ": a torque limit is not > 0";
  if (!(v.relative_std() >= 0.0)) return name + ": relative_std is negative";
  try {
    core::MassProperties{v.inertias()[0], v.inertias()[1], v.inertias()[2], v.inertias()[3]}.Validate();
  } catch (const std::exception& e) {
    return name + ": " + e.what();
  }
  return "";
}

}  // namespace detail

/// Largest lead a request may ask of the planner, time unit (a plan starting later than this
/// after the telemetry it was made from is not a plan from the current state).
inline constexpr double kMaxPlanningLeadTime = 60.0;

/// The first thing wrong with a received sample, "" when nothing is: bounds, finite
/// numbers, ranges and enum values, as each process would check them before acting on it.
/// (The planner's admission and the plant's command checks add what only they can know:
/// the fleet, the current time.)
inline std::string SampleProblem(const msg::RetargetRequest& r) {
  if (auto p = detail::VehicleIdProblemOf(detail::TextOf(r.vehicle_id())); !p.empty()) return p;
  if (auto p = detail::EnumProblem(r.initial_state(), "initial_state"); !p.empty()) return p;
  if (!detail::Finite(r.stamp_s())) return "stamp_s is not finite";
  if (!(r.planning_lead_time() >= 0.0 && r.planning_lead_time() <= kMaxPlanningLeadTime)) {
    return "planning_lead_time " + std::to_string(r.planning_lead_time()) + " is outside [0, " +
           std::to_string(kMaxPlanningLeadTime) + "]";
  }
  if (auto p = detail::VehicleParametersProblem(r.vehicle(), "vehicle"); !p.empty()) return p;
  if (auto p = detail::EnumProblem(r.manoeuvre(), "manoeuvre"); !p.empty()) return p;
  if (r.manoeuvre() == msg::Manoeuvre::MANOEUVRE_STOP) return "";  // a stop has no target
  return detail::TargetProblem(r.target_angle_rad(), r.target_distance());
}

inline std::string SampleProblem(const msg::TorqueSchedule& s) {
  if (auto p = detail::VehicleIdProblemOf(detail::TextOf(s.vehicle_id())); !p.empty()) return p;
  if (auto p = detail::EnumProblem(s.model(), "model"); !p.empty()) return p;
  if (auto p = detail::EnumProblem(s.status(), "status"); !p.empty()) return p;
  if (auto p = detail::EnumProblem(s.manoeuvre(), "manoeuvre"); !p.empty()) return p;
  if (s.optimal() != (s.status() == msg::PlanStatus::PLAN_OPTIMAL)) {
    return std::string("optimal is ") + (s.optimal() ? "true" : "false") + " but status is " + std::string(ToString(s.status()));
  }
  if (auto p = detail::SegmentsProblem(s.segments()).second; !p.empty()) return p;
  if (s.u1_switch_times().size() > kMaxSwitchTimes) return detail::Count(s.u1_switch_times().size(), "u1 switch times", kMaxSwitchTimes);
  if (s.u2_switch_times().size() > kMaxSwitchTimes) return detail::Count(s.u2_switch_times().size(), "u2 switch times", kMaxSwitchTimes);
  if (!detail::AllFinite(s.u1_switch_times()) || !detail::AllFinite(s.u2_switch_times())) return "a switch time is not finite";
  if (!detail::AllFinite(s.initial_state()) || !detail::AllFinite(s.predicted_final_state())) return "a state is not finite";
  if (!detail::Finite(s.final_time()) || s.final_time() < 0) return "final_time must be finite and >= 0";
  if (!detail::Finite(s.plan_start_sim_time())) return "plan_start_sim_time is not finite";
  const bool stop = s.manoeuvre() == msg::Manoeuvre::MANOEUVRE_STOP;
  // A stop of a vehicle already at rest takes no time and no torque.
  if (s.optimal() && s.segments().empty() && !(stop && s.final_time() == 0.0)) {
    return "an optimal schedule has no segments";
  }
  if (stop) return "";  // a stop has no target
  return detail::TargetProblem(s.target_angle_rad(), s.target_distance());
}

/// What is wrong with a received command and the plant's refusal kind for it ({REFUSAL_NONE,
/// ""} when nothing is): the plant answers a command that fails here with COMMAND_REFUSED of
/// that kind before its own checks (PlantSimulation::HandleCommand, which knows the fleet and
/// the time) see it.
inline std::pair<msg::CommandRefusal, std::string> CommandProblem(const msg::TorqueCommand& c) {
  using R = msg::CommandRefusal;
  if (auto p = detail::VehicleIdProblemOf(detail::TextOf(c.vehicle_id())); !p.empty()) return {R::REFUSAL_BAD_VEHICLE_ID, p};
  // A hold stops the torque whatever else it carries: the plant ignores its segments (and says
  // so in its acceptance), so they are not checked here either (the command fuzzer holds the
  // reader and the plant to the same answer).
  if (c.hold()) return {R::REFUSAL_NONE, ""};
  if (auto p = detail::SegmentsProblem(c.segments()); !p.second.empty()) return p;
  if (c.segments().empty()) return {R::REFUSAL_NO_SEGMENTS, "neither segments nor hold"};
  // A hold needs no target either: the plant keeps the target it had when the hold's is not
  // valid (PlantSimulation::HandleCommand).
  if (auto p = detail::TargetProblem(c.target_angle_rad(), c.target_distance()); !p.empty()) {
    return {R::REFUSAL_BAD_TARGET, p};
  }
  return {R::REFUSAL_NONE, ""};
}

inline std::string SampleProblem(const msg::TorqueCommand& c) { return CommandProblem(c).second; }

inline std::string SampleProblem(const msg::Telemetry& t) {
  if (auto p = detail::VehicleIdProblemOf(detail::TextOf(t.vehicle_id())); !p.empty()) return p;
  if (auto p = detail::EnumProblem(t.model(), "model"); !p.empty()) return p;
  if (!detail::Finite(t.sim_time())) return "sim_time is not finite";
  if (!detail::AllFinite(t.state())) return "the state is not finite";
  if (!detail::AllFinite(t.applied_u()) || !detail::AllFinite(t.holding_torque())) return "a torque is not finite";
  // NaN is the plant's "no target yet" (before its first command); an infinity is nothing.
  if (std::isinf(t.pointing_error_rad())) return "pointing_error_rad is infinite";
  return "";
}

/// A batch as a whole: its group id and its size. Its samples are checked one by one
/// (SampleProblem of each), so that one bad sample does not cost the group's others.
inline std::string SampleProblem(const msg::TelemetryBatch& b) {
  if (const std::string p = config::VehicleIdProblem(b.group_id().to_string()); !p.empty()) return "group id " + p;
  if (b.samples().size() > kMaxTelemetryBatch) {
    return detail::Count(b.samples().size(), "telemetry samples in a batch", kMaxTelemetryBatch);
  }
  return "";
}

inline std::string SampleProblem(const msg::RetargetStatus& s) {
  if (auto p = detail::VehicleIdProblemOf(detail::TextOf(s.vehicle_id())); !p.empty()) return p;
  if (auto p = detail::EnumProblem(s.state(), "state"); !p.empty()) return p;
  if (auto p = detail::EnumProblem(s.source(), "source"); !p.empty()) return p;
  if (auto p = detail::EnumProblem(s.refusal(), "refusal"); !p.empty()) return p;
  if (!detail::Finite(s.planned_time()) || !detail::Finite(s.achieved_time())) return "a time is not finite";
  if (auto p = detail::VehicleParametersProblem(s.identified_vehicle(), "identified_vehicle"); !p.empty()) return p;
  return "";
}

/// Why the vehicle id of a received sample is not what was sent ("" when it is): the
/// generated fixed_string<64> keeps the first 64 characters of a longer id and stops at a NUL,
/// silently. `wire_length` is the id's length on the wire (ReceivedVehicleIdLength()).
template <class Message>
std::string CutVehicleIdProblem(const Message& sample, std::size_t wire_length) {
  const std::size_t got = detail::LengthOf(detail::KeyOf(sample));
  if (wire_length == got) return "";
  const char* what = std::is_same_v<Message, msg::TelemetryBatch> ? "group id" : "vehicle id";
  if (wire_length > kMaxVehicleIdLength) {
    return std::string(what) + " of " + std::to_string(wire_length) + " characters, more than the IDL bound of " +
           std::to_string(kMaxVehicleIdLength) + " (cut on receipt to '" + detail::TextOf(detail::KeyOf(sample)) + "')";
  }
  return std::string(what) + " holds a NUL character at position " + std::to_string(got + 1) + " (cut on receipt to '" +
         detail::TextOf(detail::KeyOf(sample)) + "')";
}

/// What a reader finds wrong with a sample it received ("" when nothing is): an id cut on
/// receipt first (`wire_length`: ReceivedVehicleIdLength() of topics.hpp), then SampleProblem.
template <class Message>
std::string ReceivedSampleProblem(const Message& sample, std::size_t wire_length) {
  std::string problem = CutVehicleIdProblem(sample, wire_length);
  return problem.empty() ? SampleProblem(sample) : problem;
}

}  // namespace retarget::dds
