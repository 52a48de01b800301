#pragma once

/// @file
/// Where an installed or built program finds its data, relative to its own location (no
/// source or build path is compiled in), so an installed prefix can be moved or packaged:
///
///   <prefix>/bin/retarget                      the CLI
///   <prefix>/libexec/retarget/{planner,executor,plant_sim}
///   <prefix>/share/retarget/config/            default config (vehicles.yaml, *.yaml, dds_profiles.xml)
///   <prefix>/share/retarget/plot/              matplotlib scripts
///
/// The build tree has the same `share/retarget/` at its top (symbolic links to the source
/// tree's `config/` and `tools/plot/`, made by cmake/RetargetInstall.cmake), so a program built
/// in `build/<dir>/[<dir>/]` finds it the same way.

#include <string>
#include <vector>

namespace retarget::config {

/// Folder of the running executable (/proc/self/exe, symbolic links resolved); empty if unknown.
std::string ExecutableDir();

/// The nearest `<dir>/share/retarget` for dir = the executable's folder and up to 3 of its
/// parents; empty when there is none.
std::string ShareDir();

/// The default `--config` folder: ShareDir() + "/config". When no share folder exists, the
/// path where an installed one would be (`<exe>/../share/retarget/config`), so that the error
/// of a missing file names where it was looked for.
std::string DefaultConfigDir();

/// A file of the share folder, e.g. ShareFile("plot/plot_telemetry.py"), symbolic links
/// resolved when it exists (in a build tree: the source tree's file); as DefaultConfigDir()
/// when there is no share folder.
std::string ShareFile(const std::string& relative);

/// The first of `relative_candidates` (each relative to the executable's folder) that is an
/// executable file, as an absolute path; empty when none is.
std::string FindProgramNearSelf(const std::vector<std::string>& relative_candidates);

}  // namespace retarget::config
