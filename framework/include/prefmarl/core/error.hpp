// Errors that the framework reports to people. Every error says what failed and what to do; the
// CLI prints what() as one line and exits non-zero. Use the most specific type so that callers
// (and tests) can tell a bad config from a broken plugin.
#pragma once

#include <stdexcept>
#include <string>

namespace prefmarl {

// Base of every error prefmarl throws on purpose.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
  ~Error() override;
};

// A configuration value, parameter or command-line argument is wrong (names the key and value).
class ConfigError : public Error {
 public:
  using Error::Error;
  ~ConfigError() override;
};

// A plugin library could not be loaded, or a component could not be found or registered.
class PluginError : public Error {
 public:
  using Error::Error;
  ~PluginError() override;
};

// A data file (episode dataset, label file, checkpoint) is unreadable, truncated or foreign.
class FileError : public Error {
 public:
  using Error::Error;
  ~FileError() override;
};

}  // namespace prefmarl
