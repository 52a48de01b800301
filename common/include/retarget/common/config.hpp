// Configuration files shared by every process: the fleet (config/vehicles.yaml) and each
// process's own settings file. DDS-free; reads YAML with yaml-cpp.
//
// Every error names the file and the key path (e.g. "vehicles.yaml: vehicles[2].mass_properties.I2:
// must be > 0, got -1"), so a malformed config tells its author what to fix.
#pragma once

#include "retarget/common/settings_scheme.hpp"  // SettingsScheme, SettingValues: declared settings
#include "retarget/core/dynamics.hpp"

#include <cstddef>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace YAML {
class Node;
}

namespace retarget::config {

/// The longest vehicle id, in bytes: the IDL bounds vehicle_id to string<64> (a longer id
/// cannot be serialised as a DDS key). Checked by the fleet loader and the CLI.
inline constexpr std::size_t kMaxVehicleIdLength = 64;

/// Why `id` cannot be a vehicle id ("" when it can): it must be 1..kMaxVehicleIdLength
/// bytes of printable ASCII without spaces (letters, digits, punctuation such as - _ . /).
std::string VehicleIdProblem(std::string_view id);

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
///       torque_limits: {shoulder: 1.0, elbow: 1.0}   # required; torque unit, > 0
///       initial_state: [0, 0, 0, 0]    # optional; rad, rad/time
/// The fleet is checked as a whole, the same way in every process (they all load it with
/// this function): no key outside the format above (an unknown key is an error naming file,
/// line and key, with a did-you-mean), ids valid (VehicleIdProblem) and unique, every
/// vehicle valid (core::Vehicle::Validate), torque limits given, the locked joint of models
/// A (elbow) and B (shoulder) at rest in initial_state, every number finite.
/// Throws ConfigError "FILE:LINE: KEY: what" (e.g. "vehicles.yaml:12:
/// vehicles[2].torque_limts: unknown key (did you mean 'torque_limits'?)").
Fleet LoadFleet(const std::string& path);

/// LoadFleet on YAML text; `origin` names it in errors.
Fleet ParseFleet(const std::string& yaml_text, const std::string& origin);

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
  friend class SettingsScheme;  // walks the file's keys (with their lines) to check them
  std::string origin_;
  std::unique_ptr<YAML::Node> root_;
};

/// Joins a config directory and a file name ("config" + "vehicles.yaml").
std::string ConfigPath(const std::string& config_dir, const std::string& file_name);

}  // namespace retarget::config
