#pragma once

/// @file
/// Small file helpers for tests.

#include <chrono>
#include <string>
#include <string_view>

namespace retarget::test {

/// Creates a new empty folder $TMPDIR/<prefix>-XXXXXX (default /tmp) and returns its path.
/// @throws std::runtime_error if it cannot be created.
std::string MakeTempDir(std::string_view prefix);

/// The whole content of a file, or "" if it cannot be read.
std::string ReadFile(const std::string& path);

/// The last `max_lines` lines of `text`.
std::string LastLines(const std::string& text, int max_lines);

}  // namespace retarget::test
