// Experiment configuration files (YAML) and command-line overrides.
#pragma once

#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace prefmarl {

// Loads a YAML file; ConfigError names the file, line and column on a syntax error, or says the
// file cannot be opened.
YAML::Node LoadYamlFile(const std::string& path);

// Parses YAML text; `what` names its origin in errors ("--set seed=3").
YAML::Node ParseYamlText(const std::string& text, const std::string& what);

// Applies overrides of the form "a.b.c=value" (value parsed as YAML) to `config` in order.
// ConfigError names the override that is malformed.
void ApplyOverrides(YAML::Node& config, const std::vector<std::string>& overrides);

// Writes `node` to `path` atomically (temporary file, then rename).
void SaveYamlFile(const YAML::Node& node, const std::string& path);

// Writes `text` to `path` atomically: a temporary file beside it, then rename, so a reader never
// sees a half-written file and a failure leaves any old file intact. Throws FileError.
void WriteFileAtomically(const std::string& path, const std::string& text);

}  // namespace prefmarl
