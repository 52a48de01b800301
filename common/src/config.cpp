#include "retarget/common/config.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>
#include <sstream>

namespace retarget::config {
namespace {

[[noreturn]] void Fail(const std::string& origin, const std::string& key, const std::string& what) {
  throw ConfigError(origin + ": " + key + ": " + what);
}

// Walks a dotted path; returns an undefined node when any part is missing.
YAML::Node Lookup(const YAML::Node& root, const std::string& key) {
  YAML::Node node = YAML::Clone(root);
  std::stringstream parts(key);
  std::string part;
  while (std::getline(parts, part, '.')) {
    if (!node.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    YAML::Node child = node[part];
    if (!child.IsDefined()) return YAML::Node(YAML::NodeType::Undefined);
    node = child;
  }
  return node;
}

template <typename T>
T As(const YAML::Node& node, const std::string& origin, const std::string& key, const char* type) {
  if (!node.IsScalar()) Fail(origin, key, std::string("expected ") + type);
  try {
    return node.as<T>();
  } catch (const YAML::Exception&) {
    Fail(origin, key, std::string("expected ") + type + ", got '" + node.Scalar() + "'");
  }
}

double FiniteDouble(const YAML::Node& node, const std::string& origin, const std::string& key) {
  const double v = As<double>(node, origin, key, "a number");
  if (!std::isfinite(v)) Fail(origin, key, "must be finite, got '" + node.Scalar() + "'");
  return v;
}

double RequiredNumber(const YAML::Node& map, const std::string& name, const std::string& origin,
                      const std::string& prefix) {
  const std::string key = prefix + "." + name;
  if (!map[name].IsDefined()) Fail(origin, key, "missing");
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

VehicleConfig ParseVehicle(const YAML::Node& node, const std::string& origin, const std::string& prefix) {
  if (!node.IsMap()) Fail(origin, prefix, "expected a map with id, model, mass_properties, torque_limits");
  VehicleConfig vc;
  if (!node["id"].IsDefined()) Fail(origin, prefix + ".id", "missing");
  vc.id = As<std::string>(node["id"], origin, prefix + ".id", "a string");
  if (vc.id.empty()) Fail(origin, prefix + ".id", "must not be empty");
  if (!node["model"].IsDefined()) Fail(origin, prefix + ".model", "missing");
  const std::string model = As<std::string>(node["model"], origin, prefix + ".model", "a string");
  try {
    vc.vehicle.model = core::ParseModel(model);
  } catch (const std::invalid_argument& e) {
    Fail(origin, prefix + ".model", e.what());
  }
  const YAML::Node mass = node["mass_properties"];
  const YAML::Node links = node["links"];
  if (mass.IsDefined() && links.IsDefined()) {
    Fail(origin, prefix, "give either mass_properties or links, not both");
  }
  if (mass.IsDefined()) {
    const std::string p = prefix + ".mass_properties";
    if (!mass.IsMap()) Fail(origin, p, "expected a map {I1, I2, I3, I4}");
    vc.vehicle.mass.I1 = RequiredNumber(mass, "I1", origin, p);
    vc.vehicle.mass.I2 = RequiredNumber(mass, "I2", origin, p);
    vc.vehicle.mass.I3 = RequiredNumber(mass, "I3", origin, p);
    vc.vehicle.mass.I4 = RequiredNumber(mass, "I4", origin, p);
  } else if (links.IsDefined()) {
    const std::string p = prefix + ".links";
    if (!links.IsMap()) Fail(origin, p, "expected a map {m1, L1, r1, Ic1, m2, r, Ic2}");
    vc.vehicle.mass = core::MassProperties::FromLinks(
        RequiredNumber(links, "m1", origin, p), RequiredNumber(links, "L1", origin, p),
        RequiredNumber(links, "r1", origin, p), RequiredNumber(links, "Ic1", origin, p),
        RequiredNumber(links, "m2", origin, p), RequiredNumber(links, "r", origin, p),
        RequiredNumber(links, "Ic2", origin, p));
  } else {
    Fail(origin, prefix + ".mass_properties", "missing (or give links)");
  }
  try {
    vc.vehicle.mass.Validate();
  } catch (const std::invalid_argument& e) {
    Fail(origin, prefix + (mass.IsDefined() ? ".mass_properties" : ".links"), e.what());
  }
  const YAML::Node limits = node["torque_limits"];
  if (limits.IsDefined()) {
    const std::string p = prefix + ".torque_limits";
    if (!limits.IsMap()) Fail(origin, p, "expected a map {shoulder, elbow}");
    vc.vehicle.torque_limit_1 = RequiredNumber(limits, "shoulder", origin, p);
    vc.vehicle.torque_limit_2 = RequiredNumber(limits, "elbow", origin, p);
    if (!(vc.vehicle.torque_limit_1 > 0)) Fail(origin, p + ".shoulder", "must be > 0");
    if (!(vc.vehicle.torque_limit_2 > 0)) Fail(origin, p + ".elbow", "must be > 0");
  }
  const YAML::Node x0 = node["initial_state"];
  if (x0.IsDefined()) {
    const std::string p = prefix + ".initial_state";
    if (!x0.IsSequence() || x0.size() != 4) Fail(origin, p, "expected a list of 4 numbers [x1, x2, x3, x4]");
    for (std::size_t i = 0; i < 4; ++i) {
      vc.initial_state(static_cast<int>(i)) = FiniteDouble(x0[i], origin, p + "[" + std::to_string(i) + "]");
    }
  }
  return vc;
}

}  // namespace

const VehicleConfig* Fleet::Find(std::string_view id) const {
  for (const VehicleConfig& v : vehicles) {
    if (v.id == id) return &v;
  }
  return nullptr;
}

Fleet LoadFleet(const std::string& path) {
  const YAML::Node root = LoadFile(path);
  if (!root.IsMap() || !root["vehicles"].IsDefined()) Fail(path, "vehicles", "missing");
  const YAML::Node list = root["vehicles"];
  if (!list.IsSequence() || list.size() == 0) Fail(path, "vehicles", "expected a non-empty list");
  Fleet fleet;
  std::set<std::string> ids;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string prefix = "vehicles[" + std::to_string(i) + "]";
    VehicleConfig vc = ParseVehicle(list[i], path, prefix);
    if (!ids.insert(vc.id).second) Fail(path, prefix + ".id", "duplicate vehicle id '" + vc.id + "'");
    fleet.vehicles.push_back(std::move(vc));
  }
  return fleet;
}

Settings::Settings() : root_(std::make_unique<YAML::Node>(YAML::NodeType::Map)) {}
Settings::~Settings() = default;
Settings::Settings(const Settings& other)
    : origin_(other.origin_), root_(std::make_unique<YAML::Node>(YAML::Clone(*other.root_))) {}
Settings& Settings::operator=(const Settings& other) {
  if (this != &other) {
    origin_ = other.origin_;
    root_ = std::make_unique<YAML::Node>(YAML::Clone(*other.root_));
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
