// Tests of the declared settings: the checks every settings file goes through (unknown keys
// with file, line and did-you-mean; types; bounds), and that the shipped files in config/ and
// docs/SETTINGS.md agree with the declarations in declared_settings.cpp.
#include "retarget/common/config.hpp"
#include "retarget/common/declared_settings.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <dirent.h>

#include <algorithm>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace retarget::config {
namespace {

using ::testing::HasSubstr;

const std::string kConfigDir = RETARGET_SOURCE_CONFIG_DIR;

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> YamlFilesIn(const std::string& dir) {
  std::vector<std::string> files;
  if (DIR* d = opendir(dir.c_str())) {
    while (dirent* e = readdir(d)) {
      const std::string name = e->d_name;
      if (name.size() > 5 && name.compare(name.size() - 5, 5, ".yaml") == 0) files.push_back(name);
    }
    closedir(d);
  }
  return files;
}

// A small scheme of its own, so these tests do not depend on the processes' choices.
const SettingsScheme& TestScheme() {
  static const SettingsScheme scheme = SettingsScheme("test.yaml", "test")
                                           .Number("lead_time", 0.2, Above(0), AtMost(10), "time unit", "lead")
                                           .Integer("max_replans", 8, 0, 100, "", "re-plans")
                                           .Number("drift.rate_tolerance", 1e-2, Above(0), AtMost(1), "", "rate")
                                           .Number("drift.angle_tolerance_rad", 1e-3, Above(0), AtMost(1), "rad", "angle")
                                           .Bool("solver.use_warm_start", true, "warm")
                                           .Choice("integrator.method", "adams", {"adams", "bdf"}, "method")
                                           .String("fleet_file", "vehicles.yaml", false, "fleet")
                                           .String("state_dir", "", true, "state");
  return scheme;
}

std::string ErrorOf(const std::string& yaml, const SettingsScheme& scheme = TestScheme()) {
  try {
    scheme.Apply(Settings::Parse(yaml, "test.yaml"));
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(SettingsScheme, AbsentKeysTakeTheDeclaredDefaults) {
  const SettingValues v = TestScheme().Apply(Settings::Parse("", "test.yaml"));
  EXPECT_EQ(v.Number("lead_time"), 0.2);
  EXPECT_EQ(v.Integer("max_replans"), 8);
  EXPECT_EQ(v.Number("drift.rate_tolerance"), 1e-2);
  EXPECT_TRUE(v.Bool("solver.use_warm_start"));
  EXPECT_EQ(v.String("integrator.method"), "adams");
  EXPECT_EQ(v.String("state_dir"), "");
  EXPECT_FALSE(v.Given("lead_time"));
}

TEST(SettingsScheme, GivenValuesAreReadWithTheirLines) {
  const SettingValues v = TestScheme().Apply(Settings::Parse(
      "lead_time: 0.5\ndrift:\n  rate_tolerance: 0.25\nsolver: {use_warm_start: false}\nintegrator: {method: bdf}\n"
      "max_replans: 3\n",
      "test.yaml"));
  EXPECT_EQ(v.Number("lead_time"), 0.5);
  EXPECT_EQ(v.Number("drift.rate_tolerance"), 0.25);
  EXPECT_EQ(v.Number("drift.angle_tolerance_rad"), 1e-3);
  EXPECT_FALSE(v.Bool("solver.use_warm_start"));
  EXPECT_EQ(v.String("integrator.method"), "bdf");
  EXPECT_EQ(v.Integer("max_replans"), 3);
  EXPECT_EQ(v.Line("lead_time"), 1);
  EXPECT_EQ(v.Line("drift.rate_tolerance"), 3);
  EXPECT_EQ(v.Line("drift.angle_tolerance_rad"), 0);
  try {
    v.Fail("drift.rate_tolerance", "too loose for this lead time");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "test.yaml:3: drift.rate_tolerance: too loose for this lead time");
  }
}

TEST(SettingsScheme, UnknownKeysNameFileLineAndTheClosestSetting) {
  EXPECT_EQ(ErrorOf("lead_time: 0.5\nlead_tme: 0.3\n"),
            "test.yaml:2: lead_tme: unknown setting (did you mean 'lead_time'?); the settings of test.yaml are "
            "listed in docs/SETTINGS.md");
  EXPECT_THAT(ErrorOf("drift:\n  rate_tolerence: 1\n"),
              HasSubstr("test.yaml:2: drift.rate_tolerence: unknown setting (did you mean 'drift.rate_tolerance'?)"));
  EXPECT_THAT(ErrorOf("drfit: {rate_tolerance: 1}\n"), HasSubstr("test.yaml:1: drfit: unknown setting (did you mean 'drift'?)"));
  // The right name in the wrong group.
  EXPECT_THAT(ErrorOf("solver:\n  lead_time: 1\n"),
              HasSubstr("test.yaml:2: solver.lead_time: unknown setting (did you mean 'lead_time'?)"));
  // Nothing close: no suggestion.
  EXPECT_THAT(ErrorOf("colour: blue\n"), HasSubstr("test.yaml:1: colour: unknown setting; the settings"));
  EXPECT_THAT(ErrorOf("drift.rate_tolerance: 1\n"), HasSubstr("test.yaml:1: drift.rate_tolerance: write dotted names as nested maps"));
  EXPECT_THAT(ErrorOf("lead_time: 1\nlead_time: 2\n"), HasSubstr("test.yaml:2: lead_time: given twice"));
}

TEST(SettingsScheme, OutOfRangeValuesNameTheBound) {
  EXPECT_EQ(ErrorOf("lead_time: 0"), "test.yaml:1: lead_time: must be > 0, got 0 (declared range (0, 10])");
  EXPECT_EQ(ErrorOf("\n\nlead_time: 11"), "test.yaml:3: lead_time: must be <= 10, got 11 (declared range (0, 10])");
  EXPECT_EQ(ErrorOf("max_replans: -1"), "test.yaml:1: max_replans: must be >= 0, got -1 (declared range [0, 100])");
  EXPECT_EQ(ErrorOf("max_replans: 101"), "test.yaml:1: max_replans: must be <= 100, got 101 (declared range [0, 100])");
}

TEST(SettingsScheme, WrongTypesAreErrors) {
  EXPECT_EQ(ErrorOf("lead_time: soon"), "test.yaml:1: lead_time: expected a number, got 'soon'");
  EXPECT_EQ(ErrorOf("lead_time: .nan"), "test.yaml:1: lead_time: must be finite, got '.nan'");
  EXPECT_EQ(ErrorOf("lead_time: .inf"), "test.yaml:1: lead_time: must be finite, got '.inf'");
  EXPECT_EQ(ErrorOf("max_replans: 2.5"), "test.yaml:1: max_replans: expected an integer, got '2.5'");
  EXPECT_EQ(ErrorOf("solver: {use_warm_start: maybe}"),
            "test.yaml:1: solver.use_warm_start: expected true or false, got 'maybe'");
  EXPECT_EQ(ErrorOf("integrator: {method: bfd}"),
            "test.yaml:1: integrator.method: unknown value 'bfd' (did you mean 'bdf'?); expected one of: adams, bdf");
  EXPECT_EQ(ErrorOf("fleet_file: ''"), "test.yaml:1: fleet_file: must not be empty");
  EXPECT_THAT(ErrorOf("lead_time:\n"), HasSubstr("test.yaml:1: lead_time: has no value; expected number (default 0.2)"));
  EXPECT_THAT(ErrorOf("lead_time: [1, 2]"), HasSubstr("test.yaml:1: lead_time: expected number, got a list"));
  EXPECT_THAT(ErrorOf("drift: 0.5"), HasSubstr("test.yaml:1: drift: expected a map of drift.rate_tolerance, "
                                               "drift.angle_tolerance_rad"));
  EXPECT_THAT(ErrorOf("- 1\n"), HasSubstr("expected a map of settings at the top level"));
}

TEST(SettingsScheme, BadDeclarationsAreProgrammingErrors) {
  EXPECT_THROW(SettingsScheme("x.yaml").Number("a", 0, Above(0), AtMost(1), "", "d"), std::logic_error);  // default out
  EXPECT_THROW(SettingsScheme("x.yaml").Bool("a", true, "d").Bool("a", true, "d"), std::logic_error);     // twice
  EXPECT_THROW(SettingsScheme("x.yaml").Bool("a", true, "d").Bool("a.b", true, "d"), std::logic_error);   // in a setting
  EXPECT_THROW(SettingsScheme("x.yaml").Bool("a.b", true, "d").Bool("a", true, "d"), std::logic_error);   // a group
  EXPECT_THROW(SettingsScheme("x.yaml").Bool("a", true, ""), std::logic_error);                           // undocumented
  EXPECT_THROW(SettingsScheme("x.yaml").Choice("a", "c", {"a", "b"}, "d"), std::logic_error);
  const SettingValues v = TestScheme().Apply(Settings());
  EXPECT_THROW(v.Number("nope"), std::logic_error);
  EXPECT_THROW(v.Integer("lead_time"), std::logic_error);
}

TEST(SettingsScheme, UnreadListsWhatNoGetterAsked) {
  const SettingValues v = TestScheme().Apply(Settings());
  v.Number("lead_time");
  const std::vector<std::string> unread = v.Unread();
  EXPECT_EQ(unread.size(), TestScheme().settings().size() - 1);
  EXPECT_EQ(std::count(unread.begin(), unread.end(), "lead_time"), 0);
}

TEST(DidYouMean, TyposOfTheIssue) {
  const std::vector<std::string> vehicle_keys = {"id", "model", "mass_properties", "links", "torque_limits",
                                                 "initial_state"};
  EXPECT_EQ(DidYouMean("torque_limts", vehicle_keys), "torque_limits");
  EXPECT_EQ(DidYouMean("intial_state", vehicle_keys), "initial_state");
  EXPECT_EQ(DidYouMean("Model", vehicle_keys), "model");
  EXPECT_EQ(DidYouMean("colour", vehicle_keys), "");
  EXPECT_EQ(EditDistance("kitten", "sitting"), 3u);
  EXPECT_EQ(EditDistance("", "abc"), 3u);
}

// ---------------------------------------------------------------- the processes' declarations

TEST(DeclaredSettings, EveryYamlFileInConfigIsDeclaredAndLoads) {
  const std::vector<std::string> files = YamlFilesIn(kConfigDir);
  ASSERT_GE(files.size(), 4u) << kConfigDir;
  for (const std::string& name : files) {
    const std::string path = kConfigDir + "/" + name;
    if (name == "vehicles.yaml") {
      EXPECT_NO_THROW(LoadFleet(path)) << path;
      continue;
    }
    const SettingsScheme* scheme = SchemeOf(name);
    ASSERT_NE(scheme, nullptr) << path << " has no declared scheme (declared_settings.cpp)";
    // Apply() refuses any key that is not declared and any value outside its declaration.
    EXPECT_NO_THROW(scheme->Apply(Settings::Load(path))) << path;
  }
}

// The shipped files write every declared setting, with its declared default: the code's
// defaults (the declarations) and the files cannot disagree.
TEST(DeclaredSettings, ShippedFilesWriteEverySettingWithItsDeclaredDefault) {
  for (const SettingsScheme* scheme : AllSchemes()) {
    const std::string path = kConfigDir + "/" + scheme->file_name();
    const SettingValues v = scheme->Apply(Settings::Load(path));
    for (const SettingSpec& spec : scheme->settings()) {
      EXPECT_TRUE(v.Given(spec.name)) << path << ": " << spec.name << " is declared but not written in the file";
      switch (spec.type) {
        case SettingSpec::Type::kNumber:
          EXPECT_EQ(v.Number(spec.name), spec.default_number) << path << ": " << spec.name;
          break;
        case SettingSpec::Type::kInteger:
          EXPECT_EQ(v.Integer(spec.name), spec.default_number) << path << ": " << spec.name;
          break;
        case SettingSpec::Type::kBool:
          EXPECT_EQ(v.Bool(spec.name), spec.default_bool) << path << ": " << spec.name;
          break;
        case SettingSpec::Type::kString:
          EXPECT_EQ(v.String(spec.name), spec.default_string) << path << ": " << spec.name;
          break;
      }
    }
  }
}

TEST(DeclaredSettings, SettingsDocIsGeneratedFromTheDeclarations) {
  std::istringstream doc(ReadFile(RETARGET_SETTINGS_DOC)), generated(SettingsReference());
  std::string doc_line, generated_line;
  int line = 0;
  while (true) {
    ++line;
    const bool more_doc = static_cast<bool>(std::getline(doc, doc_line));
    const bool more_generated = static_cast<bool>(std::getline(generated, generated_line));
    if (!more_doc && !more_generated) break;
    ASSERT_TRUE(more_doc == more_generated && doc_line == generated_line)
        << "docs/SETTINGS.md is out of date at line " << line << ":\n  file:      " << doc_line
        << "\n  generated: " << generated_line
        << "\nregenerate it: build/common/retarget_settings_reference > docs/SETTINGS.md";
  }
}

// The values named in the issue: the declaration is the single source, and it holds the
// values the shipped files (and the end-to-end tests) run with.
TEST(DeclaredSettings, TheDefaultsThatUsedToDisagree) {
  EXPECT_EQ(ExecutorScheme().Find("drift.rate_tolerance")->default_number, 1e-2);
  EXPECT_EQ(ExecutorScheme().Find("telemetry_timeout_s")->default_number, 0.125);
  EXPECT_FALSE(PlannerScheme().Find("solver.check_analytic_numerically")->default_bool);
  EXPECT_EQ(PlantSimScheme().Find("commands.max_segments")->max.value, 64);
}

TEST(DeclaredSettings, TheDurableStateSettingsAreAccepted) {
  for (const char* file : {"planner.yaml", "executor.yaml"}) {
    const SettingValues v =
        SchemeOf(file)->Apply(Settings::Parse("state_dir: /tmp/x\nretention: {max_records: 9}\n", file));
    EXPECT_EQ(v.String("state_dir"), "/tmp/x");
    EXPECT_EQ(v.Integer("retention.max_records"), 9);
  }
}

}  // namespace
}  // namespace retarget::config
