#include "retarget/common/config.hpp"
#include "retarget/common/settings_scheme.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

namespace retarget::config {
namespace {

[[noreturn]] void Fail(const std::string& origin, const std::string& key, const std::string& what) {
  throw ConfigError(origin + ": " + key + ": " + what);
}

// 1-based line of a node parsed from text, 0 when unknown.
int LineOf(const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.is_null() ? 0 : mark.line + 1;
}

// "FILE:LINE: KEY: what" (without the line when the node has none).
[[noreturn]] void FailAt(const std::string& origin, const YAML::Node& node, const std::string& key,
                         const std::string& what) {
  const int line = LineOf(node);
  throw ConfigError(origin + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + key + ": " + what);
}

// Walks a dotted path; returns an undefined node when any part is missing. Reads the tree
// in place (const operator[] inserts nothing), so the nodes keep their line marks.
YAML::Node Lookup(const YAML::Node& node, const std::vector<std::string>& parts, std::size_t i) {
  if (i == parts.size()) return node;
  if (!node.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
  const YAML::Node child = node[parts[i]];
  if (!child.IsDefined()) return YAML::Node(YAML::NodeType::Undefined);
  return Lookup(child, parts, i + 1);
}

YAML::Node Lookup(const YAML::Node& root, const std::string& key) {
  std::vector<std::string> parts;
  std::stringstream in(key);
  std::string part;
  while (std::getline(in, part, '.')) parts.push_back(part);
  return Lookup(root, parts, 0);
}

template <typename T>
T As(const YAML::Node& node, const std::string& origin, const std::string& key, const char* type) {
  if (!node.IsScalar()) FailAt(origin, node, key, std::string("expected ") + type);
  try {
    return node.as<T>();
  } catch (const YAML::Exception&) {
    FailAt(origin, node, key, std::string("expected ") + type + ", got '" + node.Scalar() + "'");
  }
}

double FiniteDouble(const YAML::Node& node, const std::string& origin, const std::string& key) {
  const double v = As<double>(node, origin, key, "a number");
  if (!std::isfinite(v)) FailAt(origin, node, key, "must be finite, got '" + node.Scalar() + "'");
  return v;
}

std::string JoinNames(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

// Every key of `map` must be one of `allowed`: an unknown (or repeated) key is an error
// naming its line, with the closest allowed key when it looks like a typo.
void CheckKeys(const YAML::Node& map, const std::vector<std::string>& allowed, const std::string& origin,
               const std::string& prefix) {
  std::set<std::string> seen;
  for (auto it = map.begin(); it != map.end(); ++it) {
    const YAML::Node key_node = it->first;
    const std::string key = key_node.IsScalar() ? key_node.Scalar() : std::string("?");
    const std::string path = prefix.empty() ? key : prefix + "." + key;
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      const std::string guess = DidYouMean(key, allowed);
      FailAt(origin, key_node, path,
             "unknown key" + (guess.empty() ? std::string() : " (did you mean '" + guess + "'?)") +
                 "; expected one of: " + JoinNames(allowed));
    }
    if (!seen.insert(key).second) FailAt(origin, key_node, path, "given twice");
  }
}

double RequiredNumber(const YAML::Node& map, const std::string& name, const std::string& origin,
                      const std::string& prefix) {
  const std::string key = prefix + "." + name;
  if (!map[name].IsDefined()) FailAt(origin, map, key, "missing");
  return FiniteDouble(map[name], origin, key);
}

YAML::Node LoadFile(const std::string& path) {
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw ConfigError(path + ": cannot open file");
  } catch (const YAML::ParserException& e) {
    throw ConfigError(path + ": YAML syntax error: " + e.what());
  }
}

YAML::Node ParseText(const std::string& text, const std::string& origin) {
  try {
    return YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(origin + ": YAML syntax error: " + e.what());
  }
}

const std::vector<std::string> kVehicleKeys = {"id", "model", "mass_properties", "links", "torque_limits",
                                               "initial_state"};
const std::vector<std::string> kMassKeys = {"I1", "I2", "I3", "I4"};
const std::vector<std::string> kLinkKeys = {"m1", "L1", "r1", "Ic1", "m2", "r", "Ic2"};
const std::vector<std::string> kLimitKeys = {"shoulder", "elbow"};

VehicleConfig ParseVehicle(const YAML::Node& node, const std::string& origin, const std::string& prefix) {
  if (!node.IsMap()) {
    FailAt(origin, node, prefix, "expected a map with id, model, mass_properties, torque_limits");
  }
  CheckKeys(node, kVehicleKeys, origin, prefix);
  VehicleConfig vc;
  if (!node["id"].IsDefined()) FailAt(origin, node, prefix + ".id", "missing");
  vc.id = As<std::string>(node["id"], origin, prefix + ".id", "a string");
  const std::string id_problem = VehicleIdProblem(vc.id);
  if (!id_problem.empty()) FailAt(origin, node["id"], prefix + ".id", id_problem);
  if (!node["model"].IsDefined()) FailAt(origin, node, prefix + ".model", "missing");
  const std::string model = As<std::string>(node["model"], origin, prefix + ".model", "a string");
  try {
    vc.vehicle.model = core::ParseModel(model);
  } catch (const std::invalid_argument& e) {
    FailAt(origin, node["model"], prefix + ".model", e.what());
  }
  const YAML::Node mass = node["mass_properties"];
  const YAML::Node links = node["links"];
  if (mass.IsDefined() && links.IsDefined()) {
    FailAt(origin, links, prefix, "give either mass_properties or links, not both");
  }
  if (mass.IsDefined()) {
    const std::string p = prefix + ".mass_properties";
    if (!mass.IsMap()) FailAt(origin, mass, p, "expected a map {I1, I2, I3, I4}");
    CheckKeys(mass, kMassKeys, origin, p);
    vc.vehicle.mass.I1 = RequiredNumber(mass, "I1", origin, p);
    vc.vehicle.mass.I2 = RequiredNumber(mass, "I2", origin, p);
    vc.vehicle.mass.I3 = RequiredNumber(mass, "I3", origin, p);
    vc.vehicle.mass.I4 = RequiredNumber(mass, "I4", origin, p);
  } else if (links.IsDefined()) {
    const std::string p = prefix + ".links";
    if (!links.IsMap()) FailAt(origin, links, p, "expected a map {m1, L1, r1, Ic1, m2, r, Ic2}");
    CheckKeys(links, kLinkKeys, origin, p);
    vc.vehicle.mass = core::MassProperties::FromLinks(
        RequiredNumber(links, "m1", origin, p), RequiredNumber(links, "L1", origin, p),
        RequiredNumber(links, "r1", origin, p), RequiredNumber(links, "Ic1", origin, p),
        RequiredNumber(links, "m2", origin, p), RequiredNumber(links, "r", origin, p),
        RequiredNumber(links, "Ic2", origin, p));
  } else {
    FailAt(origin, node, prefix + ".mass_properties", "missing (or give links)");
  }
  try {
    vc.vehicle.mass.Validate();
  } catch (const std::invalid_argument& e) {
    FailAt(origin, mass.IsDefined() ? mass : links, prefix + (mass.IsDefined() ? ".mass_properties" : ".links"),
           e.what());
  }
  // Required: a default limit would let a typo command a vehicle beyond its real limits.
  const YAML::Node limits = node["torque_limits"];
  const std::string lp = prefix + ".torque_limits";
  if (!limits.IsDefined()) {
    FailAt(origin, node, lp, "missing: every vehicle gives its limits {shoulder, elbow} (torque unit, > 0)");
  }
  if (!limits.IsMap()) FailAt(origin, limits, lp, "expected a map {shoulder, elbow}");
  CheckKeys(limits, kLimitKeys, origin, lp);
  vc.vehicle.torque_limit_1 = RequiredNumber(limits, "shoulder", origin, lp);
  vc.vehicle.torque_limit_2 = RequiredNumber(limits, "elbow", origin, lp);
  if (!(vc.vehicle.torque_limit_1 > 0)) FailAt(origin, limits["shoulder"], lp + ".shoulder", "must be > 0");
  if (!(vc.vehicle.torque_limit_2 > 0)) FailAt(origin, limits["elbow"], lp + ".elbow", "must be > 0");
  const YAML::Node x0 = node["initial_state"];
  if (x0.IsDefined()) {
    const std::string p = prefix + ".initial_state";
    if (!x0.IsSequence() || x0.size() != 4) FailAt(origin, x0, p, "expected a list of 4 numbers [x1, x2, x3, x4]");
    for (std::size_t i = 0; i < 4; ++i) {
      vc.initial_state(static_cast<int>(i)) = FiniteDouble(x0[i], origin, p + "[" + std::to_string(i) + "]");
    }
    // The locked joint of the one-axis models does not move (the simulator refuses it too).
    if (const int rate = core::LockedRateIndex(vc.vehicle.model); rate >= 0 && vc.initial_state(rate) != 0.0) {
      FailAt(origin, x0[static_cast<std::size_t>(rate)], p + "[" + std::to_string(rate) + "]",
             "model " + std::string(core::ModelName(vc.vehicle.model)) + " locks the " +
                 (core::LockedJoint(vc.vehicle.model) == 1 ? "shoulder" : "elbow") + ": its rate x" +
                 std::to_string(rate + 1) + " must be 0");
    }
  }
  try {
    vc.vehicle.Validate();
  } catch (const std::invalid_argument& e) {
    FailAt(origin, node, prefix, e.what());
  }
  return vc;
}

Fleet FleetFrom(const YAML::Node& root, const std::string& origin) {
  if (!root.IsMap() || !root["vehicles"].IsDefined()) Fail(origin, "vehicles", "missing");
  CheckKeys(root, {"vehicles"}, origin, "");
  const YAML::Node list = root["vehicles"];
  if (!list.IsSequence() || list.size() == 0) FailAt(origin, list, "vehicles", "expected a non-empty list");
  Fleet fleet;
  std::map<std::string, std::string> ids;  // id -> key of the vehicle that has it
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string prefix = "vehicles[" + std::to_string(i) + "]";
    VehicleConfig vc = ParseVehicle(list[i], origin, prefix);
    const auto [it, inserted] = ids.emplace(vc.id, prefix);
    if (!inserted) {
      FailAt(origin, list[i]["id"], prefix + ".id", "duplicate vehicle id '" + vc.id + "' (also " + it->second + ")");
    }
    fleet.vehicles.push_back(std::move(vc));
  }
  return fleet;
}

}  // namespace

const VehicleConfig* Fleet::Find(std::string_view id) const {
  for (const VehicleConfig& v : vehicles) {
    if (v.id == id) return &v;
  }
  return nullptr;
}

std::string VehicleIdProblem(std::string_view id) {
  if (id.empty()) return "must not be empty";
  if (id.size() > kMaxVehicleIdLength) {
    return "is " + std::to_string(id.size()) + " characters long; at most " + std::to_string(kMaxVehicleIdLength) +
           " are allowed (the DDS key bound)";
  }
  for (std::size_t i = 0; i < id.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(id[i]);
    if (c <= 0x20 || c >= 0x7f) {
      return "character " + std::to_string(i + 1) +
             " is not allowed: use printable ASCII without spaces (letters, digits, - _ . /)";
    }
  }
  return "";
}

Fleet LoadFleet(const std::string& path) { return FleetFrom(LoadFile(path), path); }

Fleet ParseFleet(const std::string& yaml_text, const std::string& origin) {
  return FleetFrom(ParseText(yaml_text, origin), origin);
}

Settings::Settings() : root_(std::make_unique<YAML::Node>(YAML::NodeType::Map)) {}
Settings::~Settings() = default;
// Copies share the (never modified) tree: YAML::Clone would drop the line marks that the
// declared-settings check reports.
Settings::Settings(const Settings& other)
    : origin_(other.origin_), root_(std::make_unique<YAML::Node>(*other.root_)) {}
Settings& Settings::operator=(const Settings& other) {
  if (this != &other) {
    origin_ = other.origin_;
    root_ = std::make_unique<YAML::Node>(*other.root_);
  }
  return *this;
}

Settings Settings::Load(const std::string& path) {
  Settings s;
  s.origin_ = path;
  YAML::Node root = LoadFile(path);
  if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) throw ConfigError(path + ": expected a map of settings at the top level");
  *s.root_ = root;
  return s;
}

Settings Settings::Parse(const std::string& yaml_text, const std::string& origin) {
  Settings s;
  s.origin_ = origin;
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(origin + ": YAML syntax error: " + e.what());
  }
  if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) throw ConfigError(origin + ": expected a map of settings at the top level");
  *s.root_ = root;
  return s;
}

bool Settings::Has(const std::string& key) const { return Lookup(*root_, key).IsDefined(); }

double Settings::GetDouble(const std::string& key, double fallback) const {
  const YAML::Node node = Lookup(*root_, key);
  return node.IsDefined() ? FiniteDouble(node, origin_, key) : fallback;
}

int Settings::GetInt(const std::string& key, int fallback) const {
  const YAML::Node node = Lookup(*root_, key);
  return node.IsDefined() ? As<int>(node, origin_, key, "an integer") : fallback;
}

std::string Settings::GetString(const std::string& key, const std::string& fallback) const {
  const YAML::Node node = Lookup(*root_, key);
  return node.IsDefined() ? As<std::string>(node, origin_, key, "a string") : fallback;
}

bool Settings::GetBool(const std::string& key, bool fallback) const {
  const YAML::Node node = Lookup(*root_, key);
  return node.IsDefined() ? As<bool>(node, origin_, key, "true or false") : fallback;
}

double Settings::GetDoubleInRange(const std::string& key, double fallback, double min, double max) const {
  const double v = GetDouble(key, fallback);
  if (!(v >= min && v <= max)) {
    std::ostringstream what;
    what << "must be in [" << min << ", " << max << "], got " << v;
    Fail(origin_, key, what.str());
  }
  return v;
}

double Settings::RequireDouble(const std::string& key) const {
  if (!Has(key)) Fail(origin_, key, "missing");
  return GetDouble(key, 0.0);
}

std::string ConfigPath(const std::string& config_dir, const std::string& file_name) {
  if (config_dir.empty()) return file_name;
  return config_dir.back() == '/' ? config_dir + file_name : config_dir + "/" + file_name;
}

}  // namespace retarget::config
