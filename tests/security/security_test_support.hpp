// Helpers of the DDS Security tests (tests/security/): running the `retarget` CLI, the PKI
// script and openssl as child processes, building forged security folders, and reading the
// counts of retarget_security_probe.
#pragma once

#include "retarget/test/child_process.hpp"
#include "retarget/test/files.hpp"

#include <sys/stat.h>

#include <chrono>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace retarget::security_test {

/// How a program run to completion ended, and what it said.
struct Outcome {
  test::ExitStatus status;
  std::string out;
  std::string err;
  std::string describe;
  int code() const { return status.exited ? status.exit_code : -1; }
};

/// Runs argv to completion (killed by pid after `timeout`).
inline Outcome RunToCompletion(std::vector<std::string> argv, std::chrono::seconds timeout = std::chrono::seconds(60),
                           std::vector<std::pair<std::string, std::string>> environment = {}) {
  test::ChildProcessOptions options;
  options.environment = std::move(environment);
  test::ChildProcess child(std::move(argv), options);
  Outcome run;
  const auto status = child.WaitForExit(timeout);
  run.status = status ? *status : child.Stop();
  run.out = child.ReadStdout();
  run.err = child.ReadStderr();
  run.describe = child.Describe();
  return run;
}

/// Runs argv and throws (failing the caller at once) unless it exits 0.
inline Outcome MustRun(std::vector<std::string> argv) {
  Outcome run = RunToCompletion(argv);
  if (run.code() != 0) throw std::runtime_error("command failed:\n" + run.describe);
  return run;
}

/// `t` as Fast DDS 2.9 reads permissions validity: local time, YYYY-MM-DDTHH:MM:SS.
inline std::string LocalTime(std::time_t t) {
  std::tm tm{};
  localtime_r(&t, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%S", &tm);
  return buffer;
}

inline void CopyFile(const std::string& from, const std::string& to) {
  std::filesystem::create_directories(std::filesystem::path(to).parent_path());
  std::filesystem::copy_file(from, to, std::filesystem::copy_options::overwrite_existing);
}

inline void WriteFile(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path, std::ios::trunc) << text;
}

/// Copies an identity folder (cert, key 0600, permissions) from one security folder to another.
inline void CopyIdentity(const std::string& from_dir, const std::string& to_dir, const std::string& identity,
                         const std::string& as = "") {
  const std::string target = to_dir + "/" + (as.empty() ? identity : as);
  for (const char* f : {"cert.pem", "key.pem", "permissions.p7s"}) CopyFile(from_dir + "/" + identity + "/" + f, target + "/" + f);
  ::chmod((target + "/key.pem").c_str(), 0600);
}

/// Replaces `from` by `to` in `text`; throws if `from` is absent (an edit never silently does nothing).
inline std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) throw std::runtime_error("'" + from + "' not found");
  return text.replace(at, from.size(), to);
}

/// S/MIME-signs `in` into `out` with a CA's certificate and key, as `retarget security` does.
inline void Sign(const std::string& in, const std::string& out, const std::string& ca_cert, const std::string& ca_key) {
  MustRun({"/usr/bin/openssl", "smime", "-sign", "-in", in, "-text", "-out", out, "-signer", ca_cert, "-inkey", ca_key});
}

/// The last "probe: counts ..." line of retarget_security_probe, as name -> value.
inline std::map<std::string, int> ProbeCounts(const std::string& out) {
  std::map<std::string, int> counts;
  const auto at = out.rfind("probe: counts ");
  if (at == std::string::npos) return counts;
  std::istringstream line(out.substr(at + 14, out.find('\n', at) - at - 14));
  std::string item;
  while (line >> item) {
    const auto eq = item.find('=');
    if (eq != std::string::npos) counts[item.substr(0, eq)] = std::stoi(item.substr(eq + 1));
  }
  return counts;
}

}  // namespace retarget::security_test
