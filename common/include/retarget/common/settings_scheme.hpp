// Declared settings (PX4's parameter files are the model): every setting of a settings file
// is declared once, with its name, type, default, bounds, unit and description, and the file
// is checked against the declarations when it is loaded:
//   - a key that is not declared is an error naming file, line and key, with a did-you-mean;
//   - a value of the wrong type, out of its bounds (the bound is named) or not finite is an error;
//   - an absent key takes the declared default (the only default the process uses).
// The declarations of the three processes are in declared_settings.hpp; the reference table
// (docs/SETTINGS.md) and the shipped YAML files are tested against them.
#pragma once

#include <cstddef>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <string_view>
#include <vector>

namespace retarget::config {

class Settings;

/// One end of the range of a numeric setting: the value and whether it is itself allowed.
struct Bound {
  double value;
  bool inclusive;
};
/// v itself allowed (>= v for a lower bound).
constexpr Bound AtLeast(double v) { return {v, true}; }
/// Strictly above v (> v).
constexpr Bound Above(double v) { return {v, false}; }
/// v itself allowed (<= v for an upper bound).
constexpr Bound AtMost(double v) { return {v, true}; }
/// Strictly below v (< v).
constexpr Bound Below(double v) { return {v, false}; }
/// No upper bound beyond finiteness (every number must be finite).
constexpr Bound kNoUpperBound = {std::numeric_limits<double>::max(), true};

/// The declaration of one setting.
struct SettingSpec {
  enum class Type { kNumber, kInteger, kBool, kString };
  std::string name;         ///< dotted key path, e.g. "drift.rate_tolerance"
  Type type = Type::kNumber;
  double default_number = 0.0;  ///< kNumber, kInteger
  bool default_bool = false;    ///< kBool
  std::string default_string;   ///< kString
  Bound min = AtLeast(-std::numeric_limits<double>::max());  ///< kNumber, kInteger
  Bound max = kNoUpperBound;                                  ///< kNumber, kInteger
  std::vector<std::string> choices;  ///< kString: the allowed values (empty: any)
  bool may_be_empty = true;          ///< kString without choices
  std::string unit;                  ///< e.g. "s", "rad", "time unit"; "" when none
  std::string description;

  /// "number", "integer", "true/false", "string" or "one of: a, b".
  std::string TypeText() const;
  /// The default as it would be written in YAML.
  std::string DefaultText() const;
  /// "(0, 1000]", "[1, 64]", "> 0", "any"; for strings the choices or "non-empty".
  std::string RangeText() const;
  /// True when a number of this setting's type is within its bounds (finite, integral for kInteger).
  bool Accepts(double value) const;
  /// "must be > 0", "must be <= 1000", ...: the first bound that `value` violates ("" if none).
  std::string Violation(double value) const;
};

class SettingValues;

/// The declarations of one settings file. Build it once (a function-local static), e.g.
///
///   static const SettingsScheme scheme = SettingsScheme("executor.yaml", "...")
///       .Number("lead_time", 0.2, Above(0), AtMost(1e3), "time unit", "...")
///       .Integer("max_replans", 8, 0, 1000, "", "...");
///
/// Declaring a name twice, a default outside its own bounds, or a name that is both a
/// setting and a group of settings ("a" and "a.b") throws std::logic_error.
class SettingsScheme {
 public:
  explicit SettingsScheme(std::string file_name, std::string description = "");

  SettingsScheme& Number(std::string name, double default_value, Bound min, Bound max, std::string unit,
                         std::string description);
  SettingsScheme& Integer(std::string name, long long default_value, long long min, long long max,
                          std::string unit, std::string description);
  SettingsScheme& Bool(std::string name, bool default_value, std::string description);
  /// A free string; `may_be_empty` false refuses "".
  SettingsScheme& String(std::string name, std::string default_value, bool may_be_empty, std::string description);
  /// A string with a fixed set of values.
  SettingsScheme& Choice(std::string name, std::string default_value, std::vector<std::string> choices,
                         std::string description);

  const std::string& file_name() const { return file_name_; }
  const std::string& description() const { return description_; }
  const std::vector<SettingSpec>& settings() const { return settings_; }
  /// The declaration of `name`, or nullptr.
  const SettingSpec* Find(std::string_view name) const;

  /// Checks `file` against the declarations and returns every declared setting's value
  /// (the file's, or the default). Throws ConfigError "FILE:LINE: KEY: what" for an
  /// undeclared key (with "did you mean 'X'?" when one is close), a key written as a
  /// dotted name instead of nested maps, a value of the wrong type, a non-finite number or
  /// one outside the declared bounds.
  SettingValues Apply(const Settings& file) const;

  /// A Markdown section: the file's description and a table of name, type, default,
  /// range, unit and description.
  std::string Reference() const;

 private:
  SettingsScheme& Add(SettingSpec spec);

  std::string file_name_;
  std::string description_;
  std::vector<SettingSpec> settings_;
  std::set<std::string> groups_;  // every proper prefix of a declared name ("drift", "a.b")
};

/// The values of every declared setting of one file, from SettingsScheme::Apply. Asking
/// for an undeclared name, or for a setting as another type than declared, is a
/// programming error (std::logic_error).
class SettingValues {
 public:
  double Number(std::string_view name) const;
  int Integer(std::string_view name) const;
  bool Bool(std::string_view name) const;
  const std::string& String(std::string_view name) const;
  /// True when the file set `name` (false: the default is used).
  bool Given(std::string_view name) const;
  /// Line (1-based) of `name` in the file, 0 when it is not given.
  int Line(std::string_view name) const;
  /// Declared settings that no getter has read yet (a loader that forgets one is caught in tests).
  std::vector<std::string> Unread() const;
  /// Throws ConfigError "FILE[:LINE]: NAME: what", for checks across settings in a loader.
  [[noreturn]] void Fail(std::string_view name, const std::string& what) const;
  /// The file (or origin) the values came from.
  const std::string& origin() const { return origin_; }

 private:
  friend class SettingsScheme;
  struct Value {
    const SettingSpec* spec = nullptr;
    double number = 0.0;
    bool boolean = false;
    std::string text;
    int line = 0;  // 0: default
  };
  const Value& Get(std::string_view name, SettingSpec::Type type) const;

  std::string origin_;
  std::map<std::string, Value, std::less<>> values_;
  mutable std::set<std::string, std::less<>> read_;
};

/// Levenshtein distance between two strings (insertions, deletions, substitutions).
std::size_t EditDistance(std::string_view a, std::string_view b);

/// The candidate closest to `key` when it is close enough to be a likely typo (at most 1
/// edit for short names, up to a third of the length for longer ones), or "".
std::string DidYouMean(std::string_view key, const std::vector<std::string>& candidates);

}  // namespace retarget::config
