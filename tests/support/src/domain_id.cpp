#include "retarget/test/domain_id.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>

namespace retarget::test {

namespace {

constexpr int kLowestId = 1;    // 0 is the default domain of interactive runs
constexpr int kHighestId = 232; // Fast DDS default port mapping limit

std::string LockFolder() {
  const char* tmpdir = std::getenv("TMPDIR");
  return std::string(tmpdir != nullptr && *tmpdir != '\0' ? tmpdir : "/tmp") + "/retarget-test-domains";
}

// Takes the lock of `id`; the descriptor stays open (and locked) until the process exits.
bool TryClaim(const std::string& folder, int id) {
  const std::string path = folder + "/" + std::to_string(id) + ".lock";
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
  if (fd < 0) return false;
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd);
    return false;
  }
  return true;  // fd intentionally kept open: it is the claim
}

}  // namespace

int UniqueDomainId(std::string_view test_name) {
  static std::mutex mutex;
  static std::map<std::string, int> claimed;  // test name -> id, this process
  std::lock_guard<std::mutex> lock(mutex);

  if (const char* forced = std::getenv("RETARGET_TEST_DOMAIN_ID"); forced != nullptr && *forced != '\0') {
    char* end = nullptr;
    errno = 0;
    const long value = std::strtol(forced, &end, 10);
    if (errno != 0 || end == forced || *end != '\0' || value < 0 || value > kHighestId) {
      throw std::runtime_error(std::string("RETARGET_TEST_DOMAIN_ID='") + forced +
                               "' is not a DDS domain id in 0.." + std::to_string(kHighestId));
    }
    return static_cast<int>(value);
  }

  const std::string name(test_name);
  if (auto found = claimed.find(name); found != claimed.end()) return found->second;

  const std::string folder = LockFolder();
  if (::mkdir(folder.c_str(), 0777) != 0 && errno != EEXIST) {
    throw std::runtime_error("cannot create the domain-id lock folder '" + folder + "': " + std::strerror(errno));
  }
  ::chmod(folder.c_str(), 01777);  // shared by every user's tests, like /tmp (best effort)

  constexpr int kCount = kHighestId - kLowestId + 1;
  const std::size_t seed = std::hash<std::string>{}(name) ^ (static_cast<std::size_t>(::getpid()) * 2654435761u);
  const int start = static_cast<int>(seed % kCount);
  for (int step = 0; step < kCount; ++step) {
    const int id = kLowestId + (start + step) % kCount;
    bool taken_here = false;
    for (const auto& entry : claimed) taken_here = taken_here || entry.second == id;
    if (taken_here) continue;
    if (TryClaim(folder, id)) {
      claimed.emplace(name, id);
      return id;
    }
  }
  throw std::runtime_error("every DDS domain id 1.." + std::to_string(kHighestId) +
                           " is held by a running test (locks in " + folder + ")");
}

}  // namespace retarget::test
