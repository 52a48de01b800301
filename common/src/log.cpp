#include "retarget/common/log.hpp"

#include <spdlog/sinks/base_sink.h>

#include <cerrno>  // program_invocation_short_name (glibc)
#include <cstdio>
#include <memory>
#include <mutex>
#include <stdexcept>

namespace retarget::log {
namespace {

// Below warn to stdout, warn and above to stderr; every line flushed.
class SplitSink : public spdlog::sinks::base_sink<std::mutex> {
 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    spdlog::memory_buf_t line;
    formatter_->format(msg, line);
    std::FILE* out = msg.level >= spdlog::level::warn ? stderr : stdout;
    std::fwrite(line.data(), 1, line.size(), out);
    std::fflush(out);
  }
  void flush_() override {
    std::fflush(stdout);
    std::fflush(stderr);
  }
};

std::shared_ptr<spdlog::logger> Make(const std::string& name, spdlog::level::level_enum level) {
  auto logger = std::make_shared<spdlog::logger>(name, std::make_shared<SplitSink>());
  logger->set_pattern("%Y-%m-%dT%H:%M:%S.%e %l %n: %v");
  logger->set_level(level);
  logger->flush_on(spdlog::level::trace);
  return logger;
}

std::shared_ptr<spdlog::logger>& Current() {
  static std::shared_ptr<spdlog::logger> logger = Make(program_invocation_short_name, spdlog::level::info);
  return logger;
}

}  // namespace

const std::vector<std::string>& LevelNames() {
  static const std::vector<std::string> names = {"trace", "debug", "info", "warn", "error", "off"};
  return names;
}

void Init(const std::string& process, const std::string& level) {
  const std::vector<spdlog::level::level_enum> levels = {spdlog::level::trace, spdlog::level::debug,
                                                         spdlog::level::info,  spdlog::level::warn,
                                                         spdlog::level::err,   spdlog::level::off};
  for (std::size_t i = 0; i < LevelNames().size(); ++i) {
    if (LevelNames()[i] == level) {
      Current() = Make(process, levels[i]);
      return;
    }
  }
  throw std::invalid_argument("unknown log level '" + level + "' (trace, debug, info, warn, error, off)");
}

spdlog::logger& Logger() { return *Current(); }

}  // namespace retarget::log
