// Configuration files shared by every process: the fleet (config/vehicles.yaml) and each
// process's own settings file. DDS-free; reads YAML with yaml-cpp.
//
// Every error names the file and the key path (e.g. "vehicles.yaml: vehicles[2].mass_properties.I2:
// must be > 0, got -1"), so a malformed config tells its author what to fix.
#pragma once

#include "retarget/core/dynamics.hpp"

#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace YAML {
class Node;
}

namespace retarget::config {

/// A configuration file that cannot be read or holds a bad value. what() names file and key.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One vehicle of the fleet.
struct VehicleConfig {
  std::string id;                              ///< e.g. "sc-c"; the DDS key
  core::Vehicle vehicle;                       ///< model, mass properties, torque limits
  core::State initial_state = core::State::Zero();  ///< state at simulation start
};

/// The fleet: every vehicle the planner, executor and simulator know.
struct Fleet {
  std::vector<VehicleConfig> vehicles;

  /// The vehicle with this id, or nullptr.
  const VehicleConfig* Find(std::string_view id) const;
};

/// Reads a fleet file. Format:
///   vehicles:
///     - id: sc-c
///       model: C                       # A, B, C or D
///       mass_properties: {I1: 0.25, I2: 0.25, I3: 1.0, I4: 0.375}
///         # or links: {m1, L1, r1, Ic1, m2, r, Ic2} (SI), see MassProperties::FromLinks
///       torque_limits: {shoulder: 1.0, elbow: 1.0}   # torque unit, > 0
///       initial_state: [0, 0, 0, 0]    # optional; rad, rad/time
/// Throws ConfigError naming file and key on a missing file, bad YAML, a missing or
/// malformed key, an invalid vehicle (core::Vehicle::Validate) or a duplicate id.
Fleet LoadFleet(const std::string& path);

/// A process's settings file, read by dotted key path ("telemetry.rate_hz").
/// Getters return the fallback when the key is absent and throw ConfigError naming the key
/// when it is present but of the wrong type. Require* getters throw when the key is absent.
class Settings {
 public:
  /// Loads a YAML file. Throws ConfigError when it cannot be read or parsed.
  static Settings Load(const std::string& path);
  /// Parses YAML text; `origin` names it in errors.
  static Settings Parse(const std::string& yaml_text, const std::string& origin);
  /// Settings with no keys (every getter returns its fallback).
  Settings();
  ~Settings();
  Settings(const Settings&);
  Settings& operator=(const Settings&);

  bool Has(const std::string& key) const;
  double GetDouble(const std::string& key, double fallback) const;
  int GetInt(const std::string& key, int fallback) const;
  std::string GetString(const std::string& key, const std::string& fallback) const;
  bool GetBool(const std::string& key, bool fallback) const;
  /// Like GetDouble, but also throws unless min <= value <= max.
  double GetDoubleInRange(const std::string& key, double fallback, double min, double max) const;
  double RequireDouble(const std::string& key) const;

  /// Where these settings came from (file path or origin).
  const std::string& origin() const { return origin_; }

 private:
  std::string origin_;
  std::unique_ptr<YAML::Node> root_;
};

/// Joins a config directory and a file name ("config" + "vehicles.yaml").
std::string ConfigPath(const std::string& config_dir, const std::string& file_name);

}  // namespace retarget::config
