#pragma once

/// @file
/// Conversions between the generated message types and the DDS-free types of the core,
/// shared by every node so each field is mapped in one place.

#include <array>
#include <optional>
#include <vector>

#include "Retarget.h"
#include "retarget/dds/bounds.hpp"  // BoundedReason, SetReason: reasons cut to the IDL bound with a marker
#include "retarget/core/dynamics.hpp"
#include "retarget/core/propagate.hpp"

namespace retarget::dds {

/// x1..x4 of a message's `double[4]` state field.
inline core::State ToState(const std::array<double, 4>& a) { return core::State(a[0], a[1], a[2], a[3]); }

/// A state as a message's `double[4]` field.
inline std::array<double, 4> ToArray(const core::State& x) { return {x(0), x(1), x(2), x(3)}; }

/// A vehicle model, core to message.
inline msg::Model ToMessage(core::Model model) {
  switch (model) {
    case core::Model::A: return msg::Model::MODEL_A;
    case core::Model::B: return msg::Model::MODEL_B;
    case core::Model::C: return msg::Model::MODEL_C;
    case core::Model::D: return msg::Model::MODEL_D;
  }
  return msg::Model::MODEL_C;  // not reached: every model is named above
}

/// A vehicle model, message to core; nothing for a value outside the enum (SampleProblem
/// refuses such a sample before it gets here).
inline std::optional<core::Model> FromMessage(msg::Model model) {
  switch (model) {
    case msg::Model::MODEL_A: return core::Model::A;
    case msg::Model::MODEL_B: return core::Model::B;
    case msg::Model::MODEL_C: return core::Model::C;
    case msg::Model::MODEL_D: return core::Model::D;
  }
  return std::nullopt;
}

/// A manoeuvre, core to message.
inline msg::Manoeuvre ToMessage(core::Manoeuvre manoeuvre) {
  return manoeuvre == core::Manoeuvre::kStop ? msg::Manoeuvre::MANOEUVRE_STOP : msg::Manoeuvre::MANOEUVRE_POINT;
}

/// A manoeuvre, message to core; nothing for a value outside the enum (SampleProblem refuses
/// such a sample before it gets here).
inline std::optional<core::Manoeuvre> FromMessage(msg::Manoeuvre manoeuvre) {
  switch (manoeuvre) {
    case msg::Manoeuvre::MANOEUVRE_POINT: return core::Manoeuvre::kPoint;
    case msg::Manoeuvre::MANOEUVRE_STOP: return core::Manoeuvre::kStop;
  }
  return std::nullopt;
}

/// One torque segment, message to core.
inline core::TorqueSegment FromMessage(const msg::TorqueSegment& m) {
  return core::TorqueSegment{m.start_time(), m.end_time(), m.u1(), m.u2()};
}

/// One torque segment, core to message.
inline msg::TorqueSegment ToMessage(const core::TorqueSegment& s) {
  msg::TorqueSegment m;
  m.start_time(s.start_time);
  m.end_time(s.end_time);
  m.u1(s.u1);
  m.u2(s.u2);
  return m;
}

/// The segments of a TorqueSchedule or TorqueCommand.
template <class Message>
std::vector<core::TorqueSegment> SegmentsOf(const Message& message) {
  std::vector<core::TorqueSegment> segments;
  segments.reserve(message.segments().size());
  for (const msg::TorqueSegment& m : message.segments()) segments.push_back(FromMessage(m));
  return segments;
}

/// Replaces the segments of a TorqueSchedule or TorqueCommand.
template <class Message>
void SetSegments(Message& message, const std::vector<core::TorqueSegment>& segments) {
  message.segments().clear();
  for (const core::TorqueSegment& s : segments) message.segments().push_back(ToMessage(s));
}

}  // namespace retarget::dds
