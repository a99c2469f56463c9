// Logging through spdlog. One logger, "prefmarl", writes to stderr; a run adds its folder's log
// file with AddLogFile(). The level comes from the CLI (--log-level) or a config's `log_level`.
#pragma once

#include <string>

#include <spdlog/spdlog.h>

namespace prefmarl {

// "trace", "debug", "info", "warn", "error", "off"; throws ConfigError naming the valid levels.
void SetLogLevel(const std::string& level);
// Adds a file sink (appending) to the prefmarl logger.
void AddLogFile(const std::string& path);
// The prefmarl logger (created on first use).
spdlog::logger& Log();

}  // namespace prefmarl
