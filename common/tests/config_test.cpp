// Tests of the configuration reader: the shipped fleet loads, and every malformed file names
// the key that is wrong.
#include "retarget/common/config.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <regex>

namespace retarget::config {
namespace {

std::string WriteTemp(const std::string& text) {
  static int counter = 0;
  const std::string path = ::testing::TempDir() + "/config_test_" + std::to_string(counter++) + ".yaml";
  std::ofstream(path) << text;
  return path;
}

std::string LoadError(const std::string& text) {
  try {
    LoadFleet(WriteTemp(text));
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

const char* kGoodVehicle = R"(
vehicles:
  - id: v1
    model: C
    mass_properties: {I1: 0.25, I2: 0.25, I3: 1.0, I4: 0.375}
    torque_limits: {shoulder: 2.0, elbow: 0.5}
)";

TEST(Fleet, ShippedDefaultFleetHasOneVehicleOfEachModel) {
  const Fleet fleet = LoadFleet(std::string(RETARGET_SOURCE_CONFIG_DIR) + "/vehicles.yaml");
  ASSERT_EQ(fleet.vehicles.size(), 4u);
  const char* ids[] = {"sc-a", "sc-b", "sc-c", "sc-d"};
  const core::Model models[] = {core::Model::A, core::Model::B, core::Model::C, core::Model::D};
  for (int i = 0; i < 4; ++i) {
    const VehicleConfig* v = fleet.Find(ids[i]);
    ASSERT_NE(v, nullptr) << ids[i];
    EXPECT_EQ(v->vehicle.model, models[i]);
    EXPECT_EQ(v->vehicle.mass.I3, 1.0);
    EXPECT_EQ(v->vehicle.mass.I4, 0.375);
    EXPECT_EQ(v->vehicle.torque_limit_1, 1.0);
    EXPECT_EQ(v->initial_state, core::State::Zero());
  }
  EXPECT_EQ(fleet.Find("sc-x"), nullptr);
}

TEST(Fleet, PerJointTorqueLimitsAndLinks) {
  const Fleet fleet = LoadFleet(WriteTemp(kGoodVehicle));
  EXPECT_EQ(fleet.vehicles.at(0).vehicle.torque_limit_1, 2.0);
  EXPECT_EQ(fleet.vehicles.at(0).vehicle.torque_limit_2, 0.5);
  const Fleet links = LoadFleet(WriteTemp(R"(
vehicles:
  - id: si
    model: D
    links: {m1: 0.75, L1: 1.0, r1: 0.5, Ic1: 0.0625, m2: 0.75, r: 0.5, Ic2: 0.0625}
    torque_limits: {shoulder: 1.0, elbow: 1.0}
)"));
  EXPECT_NEAR(links.vehicles.at(0).vehicle.mass.I4, 0.375, 1e-15);
}

TEST(Fleet, ErrorsNameTheKey) {
  EXPECT_PRED2([](const std::string& e, const std::string& re) { return std::regex_search(e, std::regex(re)); },
               LoadError("vehicles: []"), "vehicles: expected a non-empty list");
  auto expect = [](const std::string& text, const std::string& pattern) {
    const std::string error = LoadError(text);
    EXPECT_TRUE(std::regex_search(error, std::regex(pattern))) << "error was: " << error;
  };
  expect("nothing: 1", "vehicles: missing");
  expect("vehicles: [ {id: a, model: Q, mass_properties: {I1: 1, I2: 1, I3: 2, I4: 0.1}} ]",
         R"(vehicles\[0\]\.model: unknown model 'Q')");
  expect("vehicles: [ {id: a, model: C, mass_properties: {I1: 1, I2: -1, I3: 2, I4: 0.1}} ]",
         R"(vehicles\[0\]\.mass_properties: I2 must be > 0)");
  expect("vehicles: [ {id: a, model: C, mass_properties: {I1: 1, I3: 2, I4: 0.1}} ]",
         R"(vehicles\[0\]\.mass_properties\.I2: missing)");
  expect("vehicles: [ {id: a, model: C, mass_properties: {I1: 1, I2: abc, I3: 2, I4: 0.1}} ]",
         R"(vehicles\[0\]\.mass_properties\.I2: expected a number, got 'abc')");
  expect("vehicles: [ {id: a, model: C, mass_properties: {I1: 1, I2: 1, I3: 2, I4: 0.1}, "
         "torque_limits: {shoulder: 0, elbow: 1}} ]",
         R"(vehicles\[0\]\.torque_limits\.shoulder: must be > 0)");
  expect("vehicles: [ {id: a, model: C, mass_properties: {I1: 1, I2: 1, I3: 2, I4: 0.1}, "
         "torque_limits: {shoulder: 1, elbow: 1}, initial_state: [1, 2]} ]",
         R"(vehicles\[0\]\.initial_state: expected a list of 4)");
  expect("vehicles: [ {id: a, model: C, mass_properties: {I1: 1, I2: 1, I3: 2, I4: 0.1}, "
         "torque_limits: {shoulder: 1, elbow: 1}},"
         " {id: a, model: D, mass_properties: {I1: 1, I2: 1, I3: 2, I4: 0.1}, torque_limits: {shoulder: 1, elbow: 1}} ]",
         R"(vehicles\[1\]\.id: duplicate vehicle id 'a')");
  expect("vehicles: [ {id: a, model: C, mass_properties: {I1: 1, I2: 1, I3: 2, I4: .nan}} ]",
         R"(vehicles\[0\]\.mass_properties\.I4: must be finite)");
  expect("vehicles: [ {id: a, model: C", "YAML syntax error");
  EXPECT_TRUE(std::regex_search(LoadError(""), std::regex("vehicles: missing")));
  try {
    LoadFleet("/nonexistent/vehicles.yaml");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/vehicles.yaml: cannot open file");
  }
}

std::string FleetError(const std::string& text) {
  try {
    ParseFleet(text, "vehicles.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

// A valid vehicle with one line replaced: `key` is the line's key, `line` the new text.
std::string VehicleWith(const std::string& key, const std::string& line) {
  std::string text = "vehicles:\n"
                     "  - id: v1\n"
                     "    model: C\n"
                     "    mass_properties: {I1: 0.25, I2: 0.25, I3: 1.0, I4: 0.375}\n"
                     "    torque_limits: {shoulder: 0.5, elbow: 0.5}\n"
                     "    initial_state: [0, 0, 0, 0]\n";
  std::size_t at = text.find("    " + key + ":");
  if (at == std::string::npos) at = text.find("  - " + key + ":");
  if (at == std::string::npos) return text + line + "\n";
  const std::size_t end = text.find('\n', at);
  return text.replace(at, end - at, line);
}

TEST(Fleet, TyposAreErrorsNamingFileLineKeyAndTheClosestKey) {
  // The issue's case: with the limits misspelled the vehicle ran with default limits of 1.0.
  EXPECT_EQ(FleetError(VehicleWith("torque_limits", "    torque_limts: {shoulder: 0.5, elbow: 0.5}")),
            "vehicles.yaml:5: vehicles[0].torque_limts: unknown key (did you mean 'torque_limits'?); expected one "
            "of: id, model, mass_properties, links, torque_limits, initial_state");
  EXPECT_THAT(FleetError(VehicleWith("initial_state", "    intial_state: [0, 0, 0, 0]")),
              ::testing::HasSubstr("vehicles.yaml:6: vehicles[0].intial_state: unknown key (did you mean 'initial_state'?)"));
  EXPECT_THAT(FleetError(VehicleWith("torque_limits", "    torque_limits: {shoulder: 0.5, elbw: 0.5}")),
              ::testing::HasSubstr("vehicles.yaml:5: vehicles[0].torque_limits.elbw: unknown key (did you mean 'elbow'?)"));
  EXPECT_THAT(FleetError(VehicleWith("mass_properties", "    mass_properties: {I1: 0.25, I2: 0.25, I3: 1.0, i4: 0.375}")),
              ::testing::HasSubstr("vehicles.yaml:4: vehicles[0].mass_properties.i4: unknown key (did you mean 'I4'?)"));
  EXPECT_THAT(FleetError("vehicle:\n  - id: a\n"), ::testing::HasSubstr("vehicles: missing"));
  EXPECT_THAT(FleetError(VehicleWith("x", "fleet_name: demo")),
              ::testing::HasSubstr("vehicles.yaml:7: fleet_name: unknown key; expected one of: vehicles"));
  EXPECT_THAT(FleetError(VehicleWith("model", "    model: C\n    model: D")),
              ::testing::HasSubstr("vehicles.yaml:4: vehicles[0].model: given twice"));
}

TEST(Fleet, TorqueLimitsAreRequired) {
  EXPECT_EQ(FleetError(VehicleWith("torque_limits", "")),
            "vehicles.yaml:2: vehicles[0].torque_limits: missing: every vehicle gives its limits {shoulder, elbow} "
            "(torque unit, > 0)");
  EXPECT_THAT(FleetError(VehicleWith("torque_limits", "    torque_limits: {shoulder: 0.5}")),
              ::testing::HasSubstr("vehicles[0].torque_limits.elbow: missing"));
  EXPECT_THAT(FleetError(VehicleWith("torque_limits", "    torque_limits: {shoulder: 0.5, elbow: -1}")),
              ::testing::HasSubstr("vehicles.yaml:5: vehicles[0].torque_limits.elbow: must be > 0"));
}

TEST(Fleet, VehicleIdsAreBoundedAndPrintable) {
  EXPECT_EQ(VehicleIdProblem("sc-c"), "");
  EXPECT_EQ(VehicleIdProblem(std::string(kMaxVehicleIdLength, 'x')), "");
  EXPECT_THAT(VehicleIdProblem(std::string(kMaxVehicleIdLength + 1, 'x')),
              ::testing::HasSubstr("is 65 characters long; at most 64"));
  EXPECT_THAT(VehicleIdProblem("sc c"), ::testing::HasSubstr("character 3 is not allowed"));
  EXPECT_THAT(VehicleIdProblem("sc\tc"), ::testing::HasSubstr("character 3 is not allowed"));
  EXPECT_EQ(VehicleIdProblem(""), "must not be empty");
  // The issue's case: a 300-character id was accepted, then plant_sim failed in fastcdr.
  EXPECT_THAT(FleetError(VehicleWith("id", "  - id: " + std::string(300, 'v'))),
              ::testing::HasSubstr("vehicles.yaml:2: vehicles[0].id: is 300 characters long; at most 64 are allowed"));
  EXPECT_THAT(FleetError(VehicleWith("id", "  - id: ''")), ::testing::HasSubstr("vehicles[0].id: must not be empty"));
}

TEST(Fleet, ValidatedAsAWhole) {
  const std::string two = "vehicles:\n"
                          "  - {id: a, model: C, mass_properties: {I1: 1, I2: 1, I3: 2, I4: 0.1}, "
                          "torque_limits: {shoulder: 1, elbow: 1}}\n"
                          "  - {id: a, model: D, mass_properties: {I1: 1, I2: 1, I3: 2, I4: 0.1}, "
                          "torque_limits: {shoulder: 1, elbow: 1}}\n";
  EXPECT_THAT(FleetError(two),
              ::testing::HasSubstr("vehicles.yaml:3: vehicles[1].id: duplicate vehicle id 'a' (also vehicles[0])"));
  // The locked joint of models A and B cannot start moving.
  std::string a = VehicleWith("model", "    model: A");
  EXPECT_THAT(FleetError(a.replace(a.find("[0, 0, 0, 0]"), 12, "[0, 0, 0, 0.5]")),
              ::testing::HasSubstr("vehicles.yaml:6: vehicles[0].initial_state[3]: model A locks the elbow"));
  std::string b = VehicleWith("model", "    model: B");
  EXPECT_THAT(FleetError(b.replace(b.find("[0, 0, 0, 0]"), 12, "[0, 0.5, 0, 0]")),
              ::testing::HasSubstr("vehicles.yaml:6: vehicles[0].initial_state[1]: model B locks the shoulder"));
  std::string b_ok = VehicleWith("model", "    model: B");
  EXPECT_EQ(FleetError(b_ok.replace(b_ok.find("[0, 0, 0, 0]"), 12, "[0, 0, 0, 0.5]")), "no error");
  EXPECT_EQ(FleetError(VehicleWith("x", "")), "no error");
}

TEST(Settings, DottedKeysFallbacksAndTypeErrors) {
  const Settings s = Settings::Parse("telemetry: {rate_hz: 50, enabled: true}\nname: sim\n", "plant_sim.yaml");
  EXPECT_EQ(s.GetDouble("telemetry.rate_hz", 1.0), 50.0);
  EXPECT_EQ(s.GetInt("telemetry.rate_hz", 1), 50);
  EXPECT_TRUE(s.GetBool("telemetry.enabled", false));
  EXPECT_EQ(s.GetString("name", ""), "sim");
  EXPECT_EQ(s.GetDouble("telemetry.missing", 3.5), 3.5);
  EXPECT_EQ(s.GetDouble("nothing.here.at_all", 2.0), 2.0);
  EXPECT_FALSE(s.Has("telemetry.missing"));
  try {
    s.GetDouble("name", 0.0);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "plant_sim.yaml:2: name: expected a number, got 'sim'");
  }
  try {
    s.GetDoubleInRange("telemetry.rate_hz", 1.0, 0.1, 10.0);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "plant_sim.yaml: telemetry.rate_hz: must be in [0.1, 10], got 50");
  }
  EXPECT_THROW(s.RequireDouble("telemetry.period"), ConfigError);
  EXPECT_THROW(Settings::Parse("- 1\n- 2\n", "x.yaml"), ConfigError);
  const Settings copy = s;
  EXPECT_EQ(copy.GetDouble("telemetry.rate_hz", 0), 50.0);
}

}  // namespace
}  // namespace retarget::config
