// The declaration of every setting of every process, in one place (declared_settings.cpp),
// PX4-parameter style: name, default, bounds, unit and description together.
//
//   planner.yaml    PlannerScheme()    read by planner_node::LoadNodeOptions
//   executor.yaml   ExecutorScheme()   read by executor_node::LoadNodeOptions
//   plant_sim.yaml  PlantSimScheme()   read by sim::LoadPlantSimSettings
//
// The loaders take every default from here (an absent key), the shipped files in config/ and
// the reference docs/SETTINGS.md are tested against these declarations
// (common/tests/declared_settings_test.cpp).
//
// To add a setting: add one line to the file's scheme in declared_settings.cpp, e.g.
//     .Integer("retention.max_records", 10000, 1, 10000000, "records", "...")
// read it in the loader (values.Integer("retention.max_records")), write it with its
// default into the shipped YAML file, and regenerate docs/SETTINGS.md
// (`build/common/retarget_settings_reference > docs/SETTINGS.md`).
#pragma once

#include "retarget/common/settings_scheme.hpp"

#include <string>
#include <vector>

namespace retarget::config {

/// planner.yaml.
const SettingsScheme& PlannerScheme();
/// executor.yaml.
const SettingsScheme& ExecutorScheme();
/// plant_sim.yaml.
const SettingsScheme& PlantSimScheme();
/// The three, in the order above.
std::vector<const SettingsScheme*> AllSchemes();
/// The scheme of a settings file name ("planner.yaml"), or nullptr.
const SettingsScheme* SchemeOf(const std::string& file_name);

/// docs/SETTINGS.md: every scheme's Reference() under one title.
std::string SettingsReference();

}  // namespace retarget::config
