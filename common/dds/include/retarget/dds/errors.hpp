#pragma once

/// @file
/// The one exception type of retarget_dds.

#include <stdexcept>

namespace retarget::dds {

/// Thrown when DDS set-up cannot proceed: a bad domain id, a missing or invalid QoS profiles
/// file, an unknown profile, a QoS Fast DDS refuses, a topic name used with two types. The
/// message names the offending value and says what to do. Run-time DDS outcomes (a write
/// refused, a deadline missed, an incompatible peer) are reported as values and counters,
/// never thrown.
class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace retarget::dds
