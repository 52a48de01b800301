#include "retarget/common/settings_scheme.hpp"

#include "retarget/common/config.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace retarget::config {
namespace {

constexpr double kHuge = std::numeric_limits<double>::max();

std::string Num(double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.10g", v);
  return buffer;
}

std::string Join(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string LastPart(std::string_view name) {
  const std::size_t dot = name.rfind('.');
  return std::string(dot == std::string_view::npos ? name : name.substr(dot + 1));
}

int LineOf(const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.is_null() ? 0 : mark.line + 1;
}

[[noreturn]] void FailLine(const std::string& origin, int line, const std::string& key, const std::string& what) {
  throw ConfigError(origin + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + key + ": " + what);
}

bool IsWhole(double v) { return std::isfinite(v) && std::floor(v) == v; }

}  // namespace

// ------------------------------------------------------------------------------ SettingSpec

std::string SettingSpec::TypeText() const {
  switch (type) {
    case Type::kNumber: return "number";
    case Type::kInteger: return "integer";
    case Type::kBool: return "true/false";
    case Type::kString: return choices.empty() ? "string" : "one of: " + Join(choices);
  }
  return "?";
}

std::string SettingSpec::DefaultText() const {
  switch (type) {
    case Type::kNumber: return Num(default_number);
    case Type::kInteger: return Num(default_number);
    case Type::kBool: return default_bool ? "true" : "false";
    case Type::kString: return default_string.empty() ? "\"\"" : default_string;
  }
  return "?";
}

std::string SettingSpec::RangeText() const {
  if (type == Type::kBool) return "true, false";
  if (type == Type::kString) {
    if (!choices.empty()) return Join(choices);
    return may_be_empty ? "any" : "non-empty";
  }
  const bool has_min = min.value > -kHuge;
  const bool has_max = max.value < kHuge;
  if (has_min && has_max) {
    return std::string(min.inclusive ? "[" : "(") + Num(min.value) + ", " + Num(max.value) + (max.inclusive ? "]" : ")");
  }
  if (has_min) return std::string(min.inclusive ? ">= " : "> ") + Num(min.value);
  if (has_max) return std::string(max.inclusive ? "<= " : "< ") + Num(max.value);
  return "any";
}

std::string SettingSpec::Violation(double value) const {
  if (!std::isfinite(value)) return "must be finite";
  if (type == Type::kInteger && !IsWhole(value)) return "must be an integer";
  if (!(min.inclusive ? value >= min.value : value > min.value)) {
    return std::string("must be ") + (min.inclusive ? ">= " : "> ") + Num(min.value);
  }
  if (!(max.inclusive ? value <= max.value : value < max.value)) {
    return std::string("must be ") + (max.inclusive ? "<= " : "< ") + Num(max.value);
  }
  return "";
}

bool SettingSpec::Accepts(double value) const { return Violation(value).empty(); }

// --------------------------------------------------------------------------- SettingsScheme

SettingsScheme::SettingsScheme(std::string file_name, std::string description)
    : file_name_(std::move(file_name)), description_(std::move(description)) {}

SettingsScheme& SettingsScheme::Add(SettingSpec spec) {
  const std::string& name = spec.name;
  auto bad = [&](const std::string& what) { throw std::logic_error(file_name_ + ": setting '" + name + "' " + what); };
  if (name.empty() || name.front() == '.' || name.back() == '.' || name.find("..") != std::string::npos) {
    bad("is not a dotted name");
  }
  if (Find(name) != nullptr) bad("is declared twice");
  if (groups_.count(name) > 0) bad("is also a group of settings");
  for (std::size_t dot = name.find('.'); dot != std::string::npos; dot = name.find('.', dot + 1)) {
    if (Find(name.substr(0, dot)) != nullptr) bad("is inside the setting '" + name.substr(0, dot) + "'");
  }
  if (spec.type == SettingSpec::Type::kNumber || spec.type == SettingSpec::Type::kInteger) {
    const std::string why = spec.Violation(spec.default_number);
    if (!why.empty()) bad("has a default of " + Num(spec.default_number) + " that " + why);
  }
  if (spec.type == SettingSpec::Type::kString) {
    if (!spec.choices.empty() &&
        std::find(spec.choices.begin(), spec.choices.end(), spec.default_string) == spec.choices.end()) {
      bad("has a default that is not one of its choices");
    }
    if (!spec.may_be_empty && spec.default_string.empty()) bad("has an empty default but may not be empty");
  }
  if (spec.description.empty()) bad("has no description");
  for (std::size_t dot = name.find('.'); dot != std::string::npos; dot = name.find('.', dot + 1)) {
    groups_.insert(name.substr(0, dot));
  }
  settings_.push_back(std::move(spec));
  return *this;
}

SettingsScheme& SettingsScheme::Number(std::string name, double default_value, Bound min, Bound max, std::string unit,
                                       std::string description) {
  SettingSpec s;
  s.name = std::move(name);
  s.type = SettingSpec::Type::kNumber;
  s.default_number = default_value;
  s.min = min;
  s.max = max;
  s.unit = std::move(unit);
  s.description = std::move(description);
  return Add(std::move(s));
}

SettingsScheme& SettingsScheme::Integer(std::string name, long long default_value, long long min, long long max,
                                        std::string unit, std::string description) {
  if (min < std::numeric_limits<int>::min() || max > std::numeric_limits<int>::max() || min > max) {
    throw std::logic_error(file_name_ + ": setting '" + name + "' has bounds outside int or reversed");
  }
  SettingSpec s;
  s.name = std::move(name);
  s.type = SettingSpec::Type::kInteger;
  s.default_number = static_cast<double>(default_value);
  s.min = AtLeast(static_cast<double>(min));
  s.max = AtMost(static_cast<double>(max));
  s.unit = std::move(unit);
  s.description = std::move(description);
  return Add(std::move(s));
}

SettingsScheme& SettingsScheme::Bool(std::string name, bool default_value, std::string description) {
  SettingSpec s;
  s.name = std::move(name);
  s.type = SettingSpec::Type::kBool;
  s.default_bool = default_value;
  s.description = std::move(description);
  return Add(std::move(s));
}

SettingsScheme& SettingsScheme::String(std::string name, std::string default_value, bool may_be_empty,
                                       std::string description) {
  SettingSpec s;
  s.name = std::move(name);
  s.type = SettingSpec::Type::kString;
  s.default_string = std::move(default_value);
  s.may_be_empty = may_be_empty;
  s.description = std::move(description);
  return Add(std::move(s));
}

SettingsScheme& SettingsScheme::Choice(std::string name, std::string default_value, std::vector<std::string> choices,
                                       std::string description) {
  if (choices.empty()) throw std::logic_error(file_name_ + ": setting '" + name + "' has no choices");
  SettingSpec s;
  s.name = std::move(name);
  s.type = SettingSpec::Type::kString;
  s.default_string = std::move(default_value);
  s.choices = std::move(choices);
  s.may_be_empty = false;
  s.description = std::move(description);
  return Add(std::move(s));
}

const SettingSpec* SettingsScheme::Find(std::string_view name) const {
  for (const SettingSpec& s : settings_) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

namespace {

// Reads one declared setting's value from its YAML node.
void ReadValue(const SettingSpec& spec, const YAML::Node& node, const std::string& origin, int line,
               double* number, bool* boolean, std::string* text) {
  auto fail = [&](const std::string& what) { FailLine(origin, line, spec.name, what); };
  if (node.IsNull()) fail("has no value; expected " + spec.TypeText() + " (default " + spec.DefaultText() + ")");
  if (!node.IsScalar()) fail("expected " + spec.TypeText() + ", got a " + (node.IsMap() ? "map" : "list"));
  const std::string& raw = node.Scalar();
  switch (spec.type) {
    case SettingSpec::Type::kNumber: {
      double v = 0.0;
      try {
        v = node.as<double>();
      } catch (const YAML::Exception&) {
        fail("expected a number, got '" + raw + "'");
      }
      if (!std::isfinite(v)) fail("must be finite, got '" + raw + "'");
      const std::string why = spec.Violation(v);
      if (!why.empty()) fail(why + ", got " + raw + " (declared range " + spec.RangeText() + ")");
      *number = v;
      break;
    }
    case SettingSpec::Type::kInteger: {
      long long v = 0;
      try {
        v = node.as<long long>();
      } catch (const YAML::Exception&) {
        fail("expected an integer, got '" + raw + "'");
      }
      const std::string why = spec.Violation(static_cast<double>(v));
      if (!why.empty()) fail(why + ", got " + raw + " (declared range " + spec.RangeText() + ")");
      *number = static_cast<double>(v);
      break;
    }
    case SettingSpec::Type::kBool: {
      try {
        *boolean = node.as<bool>();
      } catch (const YAML::Exception&) {
        fail("expected true or false, got '" + raw + "'");
      }
      break;
    }
    case SettingSpec::Type::kString: {
      if (!spec.choices.empty() && std::find(spec.choices.begin(), spec.choices.end(), raw) == spec.choices.end()) {
        const std::string guess = DidYouMean(raw, spec.choices);
        fail("unknown value '" + raw + "'" + (guess.empty() ? std::string() : " (did you mean '" + guess + "'?)") +
             "; expected one of: " + Join(spec.choices));
      }
      if (!spec.may_be_empty && raw.empty()) fail("must not be empty");
      *text = raw;
      break;
    }
  }
}

}  // namespace

SettingValues SettingsScheme::Apply(const Settings& file) const {
  SettingValues out;
  out.origin_ = file.origin();
  for (const SettingSpec& spec : settings_) {
    SettingValues::Value v;
    v.spec = &spec;
    v.number = spec.default_number;
    v.boolean = spec.default_bool;
    v.text = spec.default_string;
    out.values_.emplace(spec.name, std::move(v));
  }
  std::vector<std::string> candidates;
  for (const SettingSpec& spec : settings_) candidates.push_back(spec.name);
  for (const std::string& g : groups_) candidates.push_back(g);

  const std::string& origin = file.origin();
  // Depth-first over the file's maps; every key must be a declared setting or group.
  struct Walker {
    const SettingsScheme& scheme;
    const std::vector<std::string>& candidates;
    const std::string& origin;
    SettingValues& out;
    void Walk(const YAML::Node& map, const std::string& prefix) {
      std::set<std::string> seen;
      for (auto it = map.begin(); it != map.end(); ++it) {
        const YAML::Node key_node = it->first;
        const int line = LineOf(key_node);
        if (!key_node.IsScalar()) FailLine(origin, line, prefix.empty() ? "(top level)" : prefix, "a key must be a name");
        const std::string key = key_node.Scalar();
        const std::string name = prefix.empty() ? key : prefix + "." + key;
        if (!seen.insert(key).second) FailLine(origin, line, name, "given twice");
        if (key.empty() || key.find('.') != std::string::npos) {
          const bool declared = scheme.Find(name) != nullptr;
          FailLine(origin, line, name,
                   declared ? "write dotted names as nested maps (e.g. a: {b: 1}), not as one key"
                            : "unknown setting; keys are plain names, nested as maps");
        }
        if (const SettingSpec* spec = scheme.Find(name)) {
          SettingValues::Value& v = out.values_.at(name);
          ReadValue(*spec, it->second, origin, line, &v.number, &v.boolean, &v.text);
          v.line = line;
          continue;
        }
        if (scheme.groups_.count(name) > 0) {
          if (!it->second.IsMap()) {
            std::vector<std::string> children;
            for (const SettingSpec& s : scheme.settings_) {
              if (s.name.compare(0, name.size() + 1, name + ".") == 0) children.push_back(s.name);
            }
            FailLine(origin, line, name, "expected a map of " + Join(children));
          }
          Walk(it->second, name);
          continue;
        }
        const std::string guess = DidYouMean(name, candidates);
        FailLine(origin, line, name,
                 "unknown setting" + (guess.empty() ? std::string() : " (did you mean '" + guess + "'?)") +
                     "; the settings of " + scheme.file_name_ + " are listed in docs/SETTINGS.md");
      }
    }
  };
  Walker{*this, candidates, origin, out}.Walk(*file.root_, "");
  return out;
}

std::string SettingsScheme::Reference() const {
  auto cell = [](std::string s) {
    std::string out;
    for (char c : s) out += (c == '|') ? std::string("\\|") : std::string(1, c);
    return out;
  };
  std::ostringstream out;
  out << "## " << file_name_ << "\n\n";
  if (!description_.empty()) out << description_ << "\n\n";
  out << "| setting | type | default | range | unit | description |\n";
  out << "| --- | --- | --- | --- | --- | --- |\n";
  for (const SettingSpec& s : settings_) {
    out << "| `" << s.name << "` | " << cell(s.type == SettingSpec::Type::kString && !s.choices.empty() ? "choice" : s.TypeText())
        << " | `" << cell(s.DefaultText()) << "` | " << cell(s.RangeText()) << " | " << cell(s.unit.empty() ? "-" : s.unit)
        << " | " << cell(s.description) << " |\n";
  }
  return out.str();
}

// ---------------------------------------------------------------------------- SettingValues

const SettingValues::Value& SettingValues::Get(std::string_view name, SettingSpec::Type type) const {
  const auto it = values_.find(name);
  if (it == values_.end()) {
    throw std::logic_error(origin_ + ": setting '" + std::string(name) + "' is not declared");
  }
  if (it->second.spec->type != type) {
    throw std::logic_error(origin_ + ": setting '" + std::string(name) + "' is read as another type than declared");
  }
  read_.insert(it->first);
  return it->second;
}

double SettingValues::Number(std::string_view name) const { return Get(name, SettingSpec::Type::kNumber).number; }
int SettingValues::Integer(std::string_view name) const {
  return static_cast<int>(Get(name, SettingSpec::Type::kInteger).number);
}
bool SettingValues::Bool(std::string_view name) const { return Get(name, SettingSpec::Type::kBool).boolean; }
const std::string& SettingValues::String(std::string_view name) const {
  return Get(name, SettingSpec::Type::kString).text;
}

bool SettingValues::Given(std::string_view name) const { return Line(name) > 0; }

int SettingValues::Line(std::string_view name) const {
  const auto it = values_.find(name);
  if (it == values_.end()) throw std::logic_error(origin_ + ": setting '" + std::string(name) + "' is not declared");
  return it->second.line;
}

std::vector<std::string> SettingValues::Unread() const {
  std::vector<std::string> unread;
  for (const auto& [name, value] : values_) {
    if (read_.count(name) == 0) unread.push_back(name);
  }
  return unread;
}

void SettingValues::Fail(std::string_view name, const std::string& what) const {
  const auto it = values_.find(name);
  FailLine(origin_, it == values_.end() ? 0 : it->second.line, std::string(name), what);
}

// ------------------------------------------------------------------------------ suggestions

std::size_t EditDistance(std::string_view a, std::string_view b) {
  // Optimal string alignment: insertions, deletions, substitutions and transpositions of
  // two neighbours ("drfit" -> "drift") each cost 1.
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[n][m];
}

std::string DidYouMean(std::string_view key, const std::vector<std::string>& candidates) {
  if (key.size() > 256) return "";  // nothing declared is that long; keeps the work bounded
  const std::string lower = Lower(key);
  auto close_enough = [](std::size_t distance, std::size_t length) {
    return distance <= std::max<std::size_t>(1, length / 3);
  };
  // The whole name, e.g. "solver.max_solve_tme_ms" -> "solver.max_solve_time_ms".
  std::string best;
  std::size_t best_distance = std::numeric_limits<std::size_t>::max();
  for (const std::string& c : candidates) {
    const std::size_t d = EditDistance(lower, Lower(c));
    if (d < best_distance) {
      best_distance = d;
      best = c;
    }
  }
  if (!best.empty() && close_enough(best_distance, key.size())) return best;
  // The right name in the wrong group, e.g. "solver.rest_rate_tolerance" -> "rest_rate_tolerance".
  const std::string last = Lower(LastPart(key));
  best.clear();
  best_distance = std::numeric_limits<std::size_t>::max();
  for (const std::string& c : candidates) {
    const std::size_t d = EditDistance(last, Lower(LastPart(c)));
    if (d < best_distance) {
      best_distance = d;
      best = c;
    }
  }
  if (!best.empty() && best_distance == 0) return best;
  if (!best.empty() && last.size() >= 4 && close_enough(best_distance, last.size())) return best;
  return "";
}

}  // namespace retarget::config
