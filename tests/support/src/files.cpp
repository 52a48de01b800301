#include "retarget/test/files.hpp"

#include <stdlib.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace retarget::test {

std::string MakeTempDir(std::string_view prefix) {
  const char* tmpdir = std::getenv("TMPDIR");
  std::string pattern = std::string(tmpdir != nullptr && *tmpdir != '\0' ? tmpdir : "/tmp") + "/" +
                        std::string(prefix) + "-XXXXXX";
  std::vector<char> buffer(pattern.begin(), pattern.end());
  buffer.push_back('\0');
  if (::mkdtemp(buffer.data()) == nullptr) {
    throw std::runtime_error("cannot create a temporary folder '" + pattern + "': " + std::strerror(errno));
  }
  return std::string(buffer.data());
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  std::ostringstream content;
  content << in.rdbuf();
  return content.str();
}

std::string LastLines(const std::string& text, int max_lines) {
  if (max_lines <= 0 || text.empty()) return {};
  std::size_t position = text.size();
  if (text.back() == '\n') --position;  // a trailing newline ends the last line, not a new one
  int lines = 0;
  while (position > 0) {
    if (text[position - 1] == '\n' && ++lines == max_lines) break;
    --position;
  }
  return text.substr(position);
}

}  // namespace retarget::test
