#include "retarget/sim/faults.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace retarget::sim {
namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;

std::string Num(double v) {
  std::ostringstream out;
  out.precision(17);
  out << v;
  return out.str();
}

bool Fail(std::string* error, const std::string& what) {
  if (error != nullptr) *error = what;
  return false;
}

std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

std::uint64_t Fnv1a(std::string_view text) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

}  // namespace

bool SensorNoise::any() const {
  return angle_std_rad != 0.0 || rate_std != 0.0 || angle_bias_rad != 0.0 || rate_bias != 0.0;
}

bool SensorNoise::IsValid(std::string* error) const {
  const std::pair<const char*, double> stds[] = {{"angle_std_rad", angle_std_rad}, {"rate_std", rate_std}};
  for (const auto& [name, value] : stds) {
    if (!(std::isfinite(value) && value >= 0.0)) {
      return Fail(error, std::string(name) + " must be finite and >= 0, got " + Num(value));
    }
  }
  const std::pair<const char*, double> biases[] = {{"angle_bias_rad", angle_bias_rad}, {"rate_bias", rate_bias}};
  for (const auto& [name, value] : biases) {
    if (!std::isfinite(value)) return Fail(error, std::string(name) + " must be finite, got " + Num(value));
  }
  return true;
}

bool ActuatorFaults::any() const {
  return torque_scale[0] != 1.0 || torque_scale[1] != 1.0 || stuck_joint != Joint::kNone;
}

bool ActuatorFaults::IsValid(std::string* error) const {
  for (int j = 0; j < 2; ++j) {
    const double s = torque_scale[j];
    if (!(std::isfinite(s) && s > 0.0 && s <= 1.0)) {
      return Fail(error, "joint" + std::to_string(j + 1) + " torque_scale must be in (0, 1], got " + Num(s));
    }
  }
  if (stuck_joint != Joint::kNone && stuck_joint != Joint::kShoulder && stuck_joint != Joint::kElbow) {
    return Fail(error, "stuck_joint must be none, 1 or 2, got " + std::to_string(static_cast<int>(stuck_joint)));
  }
  return true;
}

core::Control ActuatorFaults::Delivered(const core::Control& commanded) const {
  if (!any()) return commanded;
  core::Control u(commanded(0) * torque_scale[0], commanded(1) * torque_scale[1]);
  if (stuck_joint == Joint::kShoulder) u(0) = 0.0;
  if (stuck_joint == Joint::kElbow) u(1) = 0.0;
  return u;
}

bool SimulatedFaults::IsValid(std::string* error) const {
  std::string what;
  if (!sensor.IsValid(&what)) return Fail(error, "sensor " + what);
  if (!actuators.IsValid(&what)) return Fail(error, "actuators " + what);
  return true;
}

std::string_view JointName(Joint joint) {
  switch (joint) {
    case Joint::kNone: return "none";
    case Joint::kShoulder: return "1";
    case Joint::kElbow: return "2";
  }
  return "unknown";
}

Joint ParseJoint(std::string_view text) {
  for (Joint joint : {Joint::kNone, Joint::kShoulder, Joint::kElbow}) {
    if (text == JointName(joint)) return joint;
  }
  throw std::invalid_argument("unknown joint '" + std::string(text) + "' (expected none, 1 or 2)");
}

Sensor::Sensor(const SensorNoise& noise, std::string_view vehicle_id)
    : noise_(noise), engine_(SplitMix64(noise.seed ^ SplitMix64(Fnv1a(vehicle_id)))) {}

double Sensor::StandardNormal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  // Two uniforms: u1 in (0, 1] (log(0) avoided), u2 in [0, 1), 53 bits each.
  const double u1 = static_cast<double>((engine_() >> 11) + 1) * 0x1.0p-53;
  const double u2 = static_cast<double>(engine_() >> 11) * 0x1.0p-53;
  const double r = std::sqrt(-2.0 * std::log(u1));
  spare_ = r * std::sin(kTwoPi * u2);
  has_spare_ = true;
  return r * std::cos(kTwoPi * u2);
}

core::State Sensor::Measure(const core::State& true_state, core::Model model) {
  if (!noise_.any()) return true_state;
  core::State measured = true_state;
  // Joint j's angle is x(2j), its rate x(2j+1); the locked joint is left as simulated.
  for (int j = 0; j < 2; ++j) {
    if (core::LockedJoint(model) == j + 1) continue;
    double& angle = measured(2 * j);
    double& rate = measured(2 * j + 1);
    if (noise_.angle_bias_rad != 0.0) angle += noise_.angle_bias_rad;
    if (noise_.angle_std_rad > 0.0) angle += noise_.angle_std_rad * StandardNormal();
    if (noise_.rate_bias != 0.0) rate += noise_.rate_bias;
    if (noise_.rate_std > 0.0) rate += noise_.rate_std * StandardNormal();
  }
  return measured;
}

}  // namespace retarget::sim
