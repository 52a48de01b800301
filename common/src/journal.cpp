#include "retarget/common/journal.hpp"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <fcntl.h>
#include <unistd.h>

namespace retarget::journal {
namespace {

std::runtime_error IoError(const std::string& what, const std::string& path) {
  return std::runtime_error(what + " " + path + ": " + std::strerror(errno));
}

void WriteAll(int fd, const std::string& data, const std::string& path) {
  const char* p = data.data();
  std::size_t left = data.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw IoError("cannot write journal", path);
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
}

void FsyncFolder(const std::string& path) {
  const std::string folder = std::filesystem::path(path).parent_path().string();
  const int fd = ::open(folder.empty() ? "." : folder.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

bool Plain(char c) {
  return c > ' ' && c != '%' && c != 0x7f;
}

}  // namespace

FileJournal::FileJournal(std::string path) : path_(std::move(path)) {
  const std::filesystem::path folder = std::filesystem::path(path_).parent_path();
  std::error_code ec;
  if (!folder.empty()) std::filesystem::create_directories(folder, ec);
  if (ec) throw std::runtime_error("cannot create state folder " + folder.string() + ": " + ec.message());
  Open();
}

FileJournal::~FileJournal() {
  if (fd_ >= 0) ::close(fd_);
}

void FileJournal::Open() {
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0600);
  if (fd_ < 0) throw IoError("cannot open journal", path_);
}

std::vector<std::string> FileJournal::Load() {
  std::ifstream in(path_, std::ios::binary);
  std::vector<std::string> records;
  std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::size_t begin = 0;
  for (;;) {
    const std::size_t end = all.find('\n', begin);
    if (end == std::string::npos) break;  // a torn last line has no newline: dropped
    if (end > begin) records.push_back(all.substr(begin, end - begin));
    begin = end + 1;
  }
  return records;
}

void FileJournal::Append(const std::string& record) {
  pending_ += record;
  pending_ += '\n';
}

void FileJournal::Sync() {
  if (pending_.empty()) return;
  WriteAll(fd_, pending_, path_);
  pending_.clear();
  if (::fdatasync(fd_) != 0) throw IoError("cannot sync journal", path_);
}

void FileJournal::Rewrite(const std::vector<std::string>& records) {
  const std::string temporary = path_ + ".new";
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0) throw IoError("cannot create", temporary);
  std::string data;
  for (const std::string& r : records) {
    data += r;
    data += '\n';
  }
  try {
    WriteAll(fd, data, temporary);
  } catch (...) {
    ::close(fd);
    throw;
  }
  if (::fsync(fd) != 0) {
    ::close(fd);
    throw IoError("cannot sync", temporary);
  }
  ::close(fd);
  if (::rename(temporary.c_str(), path_.c_str()) != 0) throw IoError("cannot rename over", path_);
  FsyncFolder(path_);
  ::close(fd_);
  pending_.clear();
  Open();
}

Fields::Fields(std::string_view tag) : text_(tag) {}

Fields& Fields::Add(std::string_view text) {
  text_ += ' ';
  if (text.empty()) {
    text_ += '%';  // a lone '%' stands for the empty string
    return *this;
  }
  static const char* kHex = "0123456789ABCDEF";
  for (const char c : text) {
    if (Plain(c)) {
      text_ += c;
    } else {
      const auto u = static_cast<unsigned char>(c);
      text_ += '%';
      text_ += kHex[u >> 4];
      text_ += kHex[u & 15];
    }
  }
  return *this;
}

Fields& Fields::Add(std::uint64_t value) {
  text_ += ' ';
  text_ += std::to_string(value);
  return *this;
}

Fields& Fields::Add(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%a", value);
  text_ += ' ';
  text_ += buffer;
  return *this;
}

Record::Record(const std::string& line) {
  std::istringstream in(line);
  std::string field;
  while (in >> field) fields_.push_back(field);
  if (fields_.empty()) throw std::runtime_error("empty journal record");
}

const std::string& Record::At(std::size_t i) const {
  if (i >= fields_.size()) throw std::runtime_error("journal record '" + tag() + "' has no field " + std::to_string(i));
  return fields_[i];
}

std::string Record::Text(std::size_t i) const {
  const std::string& f = At(i);
  if (f == "%") return "";
  std::string out;
  for (std::size_t k = 0; k < f.size(); ++k) {
    if (f[k] != '%') {
      out += f[k];
      continue;
    }
    if (k + 2 >= f.size()) throw std::runtime_error("bad escape in journal record");
    const std::string hex = f.substr(k + 1, 2);
    std::size_t used = 0;
    int value = 0;
    try {
      value = std::stoi(hex, &used, 16);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != 2) throw std::runtime_error("bad escape in journal record");
    out += static_cast<char>(value);
    k += 2;
  }
  return out;
}

std::uint64_t Record::Unsigned(std::size_t i) const {
  const std::string& f = At(i);
  char* end = nullptr;
  errno = 0;
  const unsigned long long v = std::strtoull(f.c_str(), &end, 10);
  if (errno != 0 || end == f.c_str() || *end != '\0') throw std::runtime_error("bad number in journal record");
  return v;
}

double Record::Number(std::size_t i) const {
  const std::string& f = At(i);
  char* end = nullptr;
  const double v = std::strtod(f.c_str(), &end);
  if (end == f.c_str() || *end != '\0') throw std::runtime_error("bad number in journal record");
  return v;
}

std::string DefaultStateDir(int domain_id, const std::string& process) {
  std::string base;
  if (const char* s = std::getenv("RETARGET_STATE_DIR"); s && *s) {
    base = s;
  } else if (const char* x = std::getenv("XDG_STATE_HOME"); x && *x) {
    base = std::string(x) + "/retarget";
  } else if (const char* h = std::getenv("HOME"); h && *h) {
    base = std::string(h) + "/.local/state/retarget";
  } else {
    base = "/tmp/retarget-state";
  }
  return base + "/domain-" + std::to_string(domain_id) + "/" + process;
}

}  // namespace retarget::journal
