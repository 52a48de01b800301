#pragma once

/// @file
/// The processes' log (spdlog): one line per event,
///
///   2026-12-16T23:04:05.123 info planner: ready (journal /var/lib/retarget/...)
///
/// with a timestamp (local time, ms), the level and the process name. Lines below `warn` go to
/// stdout, `warn` and above to stderr, each flushed at once (a supervisor or a test reading a
/// pipe sees it when it happens). The level is chosen per process with `--log-level`.
///
/// @code
///   log::Init("planner", "info");                 // once, in main(), before any thread starts
///   log::Info("ready (journal {})", path);        // fmt syntax
///   log::Warn("{} bad samples dropped", n);
/// @endcode

#include <spdlog/spdlog.h>

#include <string>
#include <vector>

namespace retarget::log {

/// The level names `--log-level` accepts, most verbose first.
const std::vector<std::string>& LevelNames();

/// Makes the process's logger: name `process`, level `level` (one of LevelNames()).
/// @throws std::invalid_argument for an unknown level name.
void Init(const std::string& process, const std::string& level = "info");

/// The process's logger (before Init: one named after the program, at info).
spdlog::logger& Logger();

template <class... Args>
void Debug(spdlog::format_string_t<Args...> format, Args&&... args) {
  Logger().debug(format, std::forward<Args>(args)...);
}
template <class... Args>
void Info(spdlog::format_string_t<Args...> format, Args&&... args) {
  Logger().info(format, std::forward<Args>(args)...);
}
template <class... Args>
void Warn(spdlog::format_string_t<Args...> format, Args&&... args) {
  Logger().warn(format, std::forward<Args>(args)...);
}
template <class... Args>
void Error(spdlog::format_string_t<Args...> format, Args&&... args) {
  Logger().error(format, std::forward<Args>(args)...);
}

}  // namespace retarget::log
