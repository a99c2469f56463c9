#include "prefmarl/core/logging.hpp"

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>

#include "prefmarl/core/error.hpp"

namespace prefmarl {

spdlog::logger& Log() {
  static std::shared_ptr<spdlog::logger> logger = [] {
    auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
    auto made = std::make_shared<spdlog::logger>("prefmarl", sink);
    made->set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
    made->set_level(spdlog::level::info);
    // Every line reaches its file when it is logged, so a killed run's log ends on a whole line.
    made->flush_on(spdlog::level::trace);
    return made;
  }();
  return *logger;
}

void SetLogLevel(const std::string& level) {
  static const char* kLevels[] = {"trace", "debug", "info", "warn", "error", "off"};
  for (const char* name : kLevels) {
    if (level == name) {
      Log().set_level(spdlog::level::from_str(level));
      return;
    }
  }
  throw ConfigError("unknown log level '" + level + "'; valid levels: trace, debug, info, warn, error, off");
}

void AddLogFile(const std::string& path) {
  auto sink = std::make_shared<spdlog::sinks::basic_file_sink_mt>(path, false);
  sink->set_pattern("[%Y-%m-%d %H:%M:%S.%e] [%l] %v");
  Log().sinks().push_back(sink);
}

}  // namespace prefmarl
